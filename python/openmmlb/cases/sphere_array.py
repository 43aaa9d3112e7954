"""Case c1: a fixed sphere of radius a at the centre of a periodic cube of side L (one cell of a
simple cubic array), the fluid driven by a uniform body acceleration g (Stokes flow, tau = 1). The
steady drag gives the hydrodynamic radius a_h through Hasimoto's series,
F = 6 pi eta a_h U/H(a_h/L), with Hasimoto's F and U (docs/method.md, "Hasimoto's force and mean
velocity"): F the driving force per cell, rho g L^3 (the drag the fluid puts on the sphere,
rho g (L^3 - V), plus the load the equivalent pressure gradient puts on the sphere's own volume), U
the superficial velocity, the volume flux per unit area (the whole cell's mean, the sphere's nodes
counting zero). The fluid starts at the velocity Hasimoto's drag predicts for radius a; the run goes
on in blocks of L^2/(3 nu) until the force changes by less than 1e-4 over a block."""

import dataclasses

import numpy as np
import openmm as mm

from . import _common
from ..analysis import hasimotoFactor, hydrodynamicRadius
from ..fibres import FibreBuilder
from ..scenes import fluidBox
from ..core import LBFluidForce
from ..units import viscosityFromTau

NAMES = ("sphere_array",)


@dataclasses.dataclass
class Params:
    radius: float = 4.0
    boxes: tuple = (28, 32)
    g: float = 1e-6
    tau: float = 1.0


def defaults(name):
    return Params()


PAPER = {"sphere_array": {}}


def steady_drag(platform, box, a=4.0, g=1e-6, tau=1.0, properties=None, precision=None):
    """(a_h, force, blocks, context, fluid, integrator) for one box."""
    nu = viscosityFromTau(tau)
    system, fluid, integrator = fluidBox((box, box, box), tau=tau, equilibrium=LBFluidForce.Linear, precision=precision)
    builder = FibreBuilder(system, integrator, fluid)
    builder.addSphere((box / 2,) * 3, 2 * a, 1.0, fixed=True)
    fluid.setBodyAcceleration(mm.Vec3(g, 0, 0))
    context = mm.Context(system, integrator, platform, properties or {})
    context.setPositions(builder.getPositions())
    context._keep = (system, builder)
    fluid_nodes = fluid.getSolidField(context) < 0
    u = np.zeros((box, box, box, 3))
    # Hasimoto's U for radius a under the force per cell g L^3, carried by the fluid nodes
    U = box ** 3 * g * hasimotoFactor(a / box) / (6 * np.pi * nu * a)
    u[fluid_nodes, 0] = U * box ** 3 / fluid_nodes.sum()
    fluid.setVelocityField(context, u)
    # blocks of L^2/(3 nu): a_h as with blocks of L^2/nu to 1e-6 at L = 24 and 28, in half the steps (measured)
    block = int(round(box * box / (3 * nu)))
    previous = None
    for blocks in range(1, 31):
        integrator.step(block)
        force = context.getState(getForces=True).getForces(asNumpy=True)._value[0, 0]
        if previous is not None and abs(force - previous) < 1e-4 * abs(force):
            break
        previous = force
    else:
        raise RuntimeError("sphere_array: no steady drag after %d blocks of L^2/(3 nu)" % blocks)
    superficial = fluid.getVelocityField(context)[..., 0][fluid_nodes].sum() / box ** 3
    per_cell = force * box ** 3 / fluid_nodes.sum()  # the drag is rho g per fluid node; Hasimoto's F is rho g L^3
    return hydrodynamicRadius(per_cell, nu, superficial, box), force, blocks, context, fluid, integrator


def run(name, p, platform_name, threads, out, quiet=False):
    platform, properties = _common.platform_and_properties(platform_name, threads)
    progress = _common.Progress(1, name, quiet=True)
    measured = {}
    for box in p.boxes:
        a_h, force, blocks, context, fluid, integrator = steady_drag(platform, box, p.radius, p.g, p.tau, properties)
        measured["a_h_L%d" % box] = a_h
        measured["a_h_minus_a_L%d" % box] = a_h - p.radius
        _draw(out, box, p.radius, a_h, fluid, context)
    return dict(case=name, params=dataclasses.asdict(p), measured=measured, paper=PAPER[name], platform=platform_name,
                wall_s=progress.elapsed(), notes=["a_h from Hasimoto's series; a_h - a is the staircase surface's offset, a fraction of a node at tau = 1 "
                                                    "(results/error_vs_runtime.md: the relative error against the sphere's size)"])


def _draw(out, box, a, a_h, fluid, context):
    plt = _common.pyplot()
    k = box // 2
    u = fluid.getVelocityField(context)[:, :, k, 0]
    solid = fluid.getSolidField(context)[:, :, k] >= 0
    fig, ax = plt.subplots(figsize=(4.6, 3.8))
    image = ax.imshow(u.T, origin="lower", cmap="viridis")
    fig.colorbar(image, ax=ax, label="u_x (nm/ps)")
    ax.contour(solid.T.astype(float), levels=[0.5], colors="w", linewidths=0.8)
    ax.add_patch(plt.Circle((box / 2 - 0.5, box / 2 - 0.5), a, fill=False, color="r", lw=0.8, ls="--"))
    ax.set_xlabel("x (nodes; the flow is along x)")
    ax.set_ylabel("y (nodes)")
    ax.set_title("L = %d: a = %g, a_h = %.3f (Hasimoto)" % (box, a, a_h), fontsize=9)
    _common.save_figure(fig, out, "flow_L%d.png" % box)
