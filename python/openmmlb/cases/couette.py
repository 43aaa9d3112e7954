"""Case a1: a Couette cell without particles, 60 x 4 x 4 (walls on x moving at -/+U_w along y),
started from rest, run until the slowest mode has decayed by 1e-12; the steady profile against the
exact solution of the lattice equations with half-way bounce-back, u_y = lambda (x - H/2), linear
through the wall planes."""

import dataclasses
import math

import numpy as np
import openmm as mm

from . import _common
from ..core import LBFluidForce
from ..scenes import fluidBox
from ..units import viscosityFromTau

NAMES = ("couette",)


@dataclasses.dataclass
class Params:
    H: int = 60
    tau: float = 1.0
    wall_speed: float = 0.05
    quadratic: bool = False


def defaults(name):
    return Params()


PAPER = {"couette": {}}  # the reference is the exact steady solution


def run(name, p, platform_name, threads, out, quiet=False):
    platform, properties = _common.platform_and_properties(platform_name, threads)
    system, fluid, integrator = fluidBox((p.H, 4, 4), tau=p.tau, wall_speed=p.wall_speed,
                                          equilibrium=LBFluidForce.Quadratic if p.quadratic else LBFluidForce.Linear)
    system.addParticle(0.0)
    context = mm.Context(system, integrator, platform, properties)
    context.setPositions([mm.Vec3(0, 0, 0)])
    nu = viscosityFromTau(p.tau)
    steps = int(math.ceil(12 * math.log(10) * p.H ** 2 / (math.pi ** 2 * nu)))  # exp(-pi^2 nu t/H^2) = 1e-12
    progress = _common.Progress(steps, name, quiet=quiet)
    done = 0
    while done < steps:
        n = min(5000, steps - done)
        integrator.step(n)
        done += n
        progress(done)
    u = fluid.getVelocityField(context)[:, 0, 0, 1]
    x = np.arange(p.H) + 0.5
    exact = 2 * p.wall_speed / p.H * (x - p.H / 2)
    error = float(np.abs(u - exact).max() / p.wall_speed)
    plt = _common.pyplot()
    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.plot(x, u, "o", ms=3, label="nodes")
    ax.plot([0, p.H], [-p.wall_speed, p.wall_speed], "-", label="exact")
    ax.set_xlabel("x (nodes)")
    ax.set_ylabel("u_y (nm/ps)")
    ax.legend()
    _common.save_figure(fig, out, "profile.png")
    return dict(case=name, params=dataclasses.asdict(p), measured=dict(profile_error=error, steps=steps),
                paper=PAPER[name], platform=platform_name, wall_s=progress.elapsed(),
                notes=["the reference: the exact line through the wall planes (half-way bounce-back); profile_error is in units of U_w"])
