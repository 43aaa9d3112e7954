"""Case a3: a decaying shear wave u_y = A sin(2 pi x/n) in a periodic n x 4 x 4 box; the decay rate
of its amplitude against nu k^2, with nu = (tau - 1/2)/3 (lattice units)."""

import dataclasses
import math

import numpy as np
import openmm as mm

from . import _common
from ..core import LBFluidForce
from ..scenes import fluid_box

NAMES = ("shear_wave",)


@dataclasses.dataclass
class Params:
    n: int = 64
    tau: float = 0.8
    amplitude: float = 1e-3
    quadratic: bool = False


def defaults(name):
    return Params()


PAPER = {"shear_wave": {"viscosity_error": "within 0.5% for tau 0.55 to 1.5"}}


def measure(p, platform, properties):
    """(measured nu, exact nu, steps) of a shear wave."""
    system, fluid, integrator = fluid_box((p.n, 4, 4), tau=p.tau,
                                          equilibrium=LBFluidForce.Quadratic if p.quadratic else LBFluidForce.Linear)
    system.addParticle(0.0)
    context = mm.Context(system, integrator, platform, properties)
    context.setPositions([mm.Vec3(0, 0, 0)])
    x = np.arange(p.n) + 0.5
    u = np.zeros((p.n, 4, 4, 3))
    u[:, :, :, 1] = p.amplitude * np.sin(2 * math.pi * x / p.n)[:, None, None]
    fluid.setVelocityField(context, u)
    nu = (p.tau - 0.5) / 3
    k = 2 * math.pi / p.n
    steps = int(round(0.5 / (nu * k * k)))  # about half an e-folding, after a tenth of one to settle
    integrator.step(steps // 5)
    amplitude = lambda: float(np.sum(fluid.getVelocityField(context)[:, 0, 0, 1] * np.sin(2 * math.pi * x / p.n)) * 2 / p.n)
    a0 = amplitude()
    integrator.step(steps)
    a1 = amplitude()
    return math.log(a0 / a1) / steps / (k * k), nu, steps + steps // 5


def run(name, p, platform_name, threads, out, quiet=False):
    platform, properties = _common.platform_and_properties(platform_name, threads)
    progress = _common.Progress(1, name, quiet=True)
    measured_nu, nu, steps = measure(p, platform, properties)
    return dict(case=name, params=dataclasses.asdict(p),
                measured=dict(viscosity=measured_nu, exact_viscosity=nu, viscosity_error=measured_nu / nu - 1, steps=steps),
                paper=PAPER[name], platform=platform_name, wall_s=progress.elapsed())
