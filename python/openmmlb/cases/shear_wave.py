"""Case a3: a decaying shear wave u_y = A sin(2 pi x/n) in a periodic n x 4 x 4 box; the decay rate
of its amplitude against nu k^2, with nu = (tau - 1/2)/3 (lattice units)."""

import dataclasses
import math

import numpy as np
import openmm as mm

from . import _common
from ..core import LBFluidForce
from ..scenes import fluidBox
from ..units import viscosityFromTau

NAMES = ("shear_wave",)


@dataclasses.dataclass
class Params:
    n: int = 64
    tau: float = 0.8
    amplitude: float = 1e-3
    quadratic: bool = False


def defaults(name):
    return Params()


PAPER = {"shear_wave": {}}  # the reference is exact: nu = (tau - 1/2)/3


def measure(p, platform, properties, precision=None, history=None):
    """(measured nu, exact nu, steps) of a shear wave; (step, amplitude) pairs are appended to history
    if given."""
    system, fluid, integrator = fluidBox((p.n, 4, 4), tau=p.tau, precision=precision,
                                          equilibrium=LBFluidForce.Quadratic if p.quadratic else LBFluidForce.Linear)
    system.addParticle(0.0)
    context = mm.Context(system, integrator, platform, properties)
    context.setPositions([mm.Vec3(0, 0, 0)])
    x = np.arange(p.n) + 0.5
    u = np.zeros((p.n, 4, 4, 3))
    u[:, :, :, 1] = p.amplitude * np.sin(2 * math.pi * x / p.n)[:, None, None]
    fluid.setVelocityField(context, u)
    nu = viscosityFromTau(p.tau)
    k = 2 * math.pi / p.n
    steps = int(round(0.5 / (nu * k * k)))  # about half an e-folding, after a tenth of one to settle
    amplitude = lambda: float(np.sum(fluid.getVelocityField(context)[:, 0, 0, 1] * np.sin(2 * math.pi * x / p.n)) * 2 / p.n)
    if history is not None:
        history.append((0, amplitude()))
    integrator.step(steps // 5)
    a0 = amplitude()
    if history is None:
        integrator.step(steps)
    else:
        history.append((steps // 5, a0))
        done = 0
        for chunk in range(10):
            n = steps // 10 if chunk < 9 else steps - done
            integrator.step(n)
            done += n
            history.append((steps // 5 + done, amplitude()))
    a1 = amplitude()
    return math.log(a0 / a1) / steps / (k * k), nu, steps + steps // 5


def run(name, p, platform_name, threads, out, quiet=False):
    platform, properties = _common.platform_and_properties(platform_name, threads)
    progress = _common.Progress(1, name, quiet=True)
    history = []
    measured_nu, nu, steps = measure(p, platform, properties, history=history)
    _draw(out, p, history, nu)
    return dict(case=name, params=dataclasses.asdict(p),
                measured=dict(viscosity=measured_nu, exact_viscosity=nu, viscosity_error=measured_nu / nu - 1, steps=steps),
                paper=PAPER[name], platform=platform_name, wall_s=progress.elapsed(),
                notes=["the reference: nu = (tau - 1/2)/3; the error falls as 1/n^2 (results/error_vs_runtime.md)"])


def _draw(out, p, history, nu):
    plt = _common.pyplot()
    t, a = np.array(history).T
    k = 2 * math.pi / p.n
    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.semilogy(t, a / p.amplitude, "o", ms=4, label="measured amplitude")
    ax.semilogy(t, a[1] / p.amplitude * np.exp(-nu * k * k * (t - t[1])), "-", label="exp(-\u03bd k\u00b2 t), \u03bd = (\u03c4 - 1/2)/3")
    ax.set_xlabel("step")
    ax.set_ylabel("amplitude / initial")
    ax.set_title("shear wave, n = %d, \u03c4 = %g" % (p.n, p.tau))
    ax.legend(fontsize=8)
    _common.save_figure(fig, out, "decay.png")
