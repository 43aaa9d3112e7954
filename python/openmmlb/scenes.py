"""Ready-made scenes: a System whose box is the fluid grid, and the Couette cell of the paper.

    system, fluid, integrator = openmmlb.fluidBox((60, 84, 84), tau=1.0, wall_speed=0.05)
    fluid.setVelocityField(context, openmmlb.couetteProfile(fluid, 0.05))
"""

import math

import numpy as np
import openmm as mm

from .core import FibreIntegrator, LBFluidForce
from .units import viscosityFromTau
from . import _deprecated


def fluidBox(shape, spacing=1.0, step=1.0, tau=None, viscosity=None, density=1.0,
              equilibrium=LBFluidForce.Quadratic, wall_speed=None, precision=None):
    """A System with an LBFluidForce filling its periodic box, and a FibreIntegrator.

    Parameters
    ----------
    shape : (nx, ny, nz) nodes
    spacing : dx in nm; step : dt in ps (paper-style lattice units: 1 and 1)
    tau : relaxation time, or viscosity : nm^2/ps (give one; tau sets nu = (tau - 1/2)/3 dx^2/dt)
    density : amu/nm^3
    equilibrium : LBFluidForce.Quadratic or LBFluidForce.Linear (Stokes, R = 0)
    wall_speed : nm/ps or None; if given, walls at x = 0 and nx dx move at -/+wall_speed along y
    precision : LBFluidForce.Double (default) or LBFluidForce.Single population storage
    Returns (system, fluid, integrator).
    """
    if (tau is None) == (viscosity is None):
        raise ValueError("fluidBox: give exactly one of tau and viscosity (tau = %r, viscosity = %r)" % (tau, viscosity))
    nx, ny, nz = (int(n) for n in shape)
    if viscosity is None:
        viscosity = viscosityFromTau(tau, spacing, step)
    fluid = LBFluidForce(nx, ny, nz, spacing)
    fluid.setViscosity(viscosity)
    fluid.setDensity(density)
    fluid.setEquilibrium(equilibrium)
    if precision is not None:
        fluid.setPrecision(precision)
    if wall_speed is not None:
        fluid.setWalls(0, mm.Vec3(0, -wall_speed, 0), mm.Vec3(0, wall_speed, 0))
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(nx * spacing, 0, 0), mm.Vec3(0, ny * spacing, 0), mm.Vec3(0, 0, nz * spacing))
    system.addForce(fluid)
    return system, fluid, FibreIntegrator(step)


def couetteProfile(fluid, wall_speed):
    """The steady Couette flow between walls on x moving at -/+wall_speed along y:
    u_y = (2 U/H)(x - H/2) at the nodes x = (i + 1/2) dx, as an (nx, ny, nz, 3) array in nm/ps."""
    nx, ny, nz = fluid.getGridSize()
    dx = fluid.getSpacing()
    height = nx * dx
    x = (np.arange(nx) + 0.5) * dx
    u = np.zeros((nx, ny, nz, 3))
    u[..., 1] = (2 * wall_speed / height * (x - height / 2))[:, None, None]
    return u


def couetteCellSize(spheres, diameter):
    """The paper's Couette cell for a fibre of `spheres` spheres of diameter D (L = N D, in nodes):
    H = 1.5 L nodes across the gap (x), W = 2.1 L along the flow (y) and the vorticity (z), each
    rounded to the nearest node. Returns (H, W)."""
    length = spheres * diameter
    return int(round(1.5 * length)), int(round(2.1 * length))


def couetteCell(spheres, diameter, wall_speed, tau=1.0, equilibrium=LBFluidForce.Quadratic, precision=None):
    """:func:`fluidBox` of the paper's Couette cell (:func:`couetteCellSize`, lattice units) with
    walls on x moving at -/+wall_speed along y. Returns (system, fluid, integrator, shear rate
    lambda = 2 U/H)."""
    H, W = couetteCellSize(spheres, diameter)
    system, fluid, integrator = fluidBox((H, W, W), tau=tau, equilibrium=equilibrium, wall_speed=wall_speed,
                                          precision=precision)
    return system, fluid, integrator, 2 * wall_speed / H


def tumblingPeriod(platform, diameter=8.0, tau=1.0, wall_speed=0.05, equilibrium=LBFluidForce.Quadratic,
                    rigid=False, young_modulus=37.5, n_spheres=5, max_periods=1.2):
    """Case e1 of Qi (2007), section 3.2: a fibre of touching spheres in a Couette cell
    1.5 L x 2.1 L x 2.1 L (L = n D) tumbles in Jeffery orbits; returns (T lambda, R = lambda L^2/nu).

    The fibre starts in the flow-gradient plane 95 degrees from the gradient axis x; the period is
    twice the time between two successive zero crossings of the end sphere's displacement from the
    centre sphere along x (analysis.displacementCrossings, the definition of
    analysis.periodFromDisplacement). Lattice units: dx = 1 nm, dt = 1 ps, rho = 1.
    """
    periods, R = tumblingHalfPeriods(platform, 1, diameter, tau, wall_speed, equilibrium, rigid, young_modulus,
                                       n_spheres, max_periods)
    return periods[0], R


def tumblingHalfPeriods(platform, count, diameter=8.0, tau=1.0, wall_speed=0.05, equilibrium=LBFluidForce.Quadratic,
                          rigid=False, young_modulus=37.5, n_spheres=5, max_periods=1.2, threads=None, return_steps=False):
    """As :func:`tumblingPeriod`, for ``count`` successive half periods (between count + 1 successive
    displacement crossings); returns ([T lambda of each], R), and the number of steps run if
    return_steps. threads: the CPU platform's thread count (default: all)."""
    from .analysis import displacementCrossings
    from .fibres import FibreBuilder

    length = n_spheres * diameter
    system, fluid, integrator, shear = couetteCell(n_spheres, diameter, wall_speed, tau, equilibrium)
    H, W = couetteCellSize(n_spheres, diameter)
    builder = FibreBuilder(system, integrator, fluid)
    axis = np.array([math.cos(math.radians(95)), math.sin(math.radians(95)), 0.0])
    centre = np.array([H / 2, W / 2, W / 2])
    fibre = builder.addFibre(n_spheres, diameter, centre - (n_spheres - 1) / 2 * diameter * axis, axis, 1.0,
                              young_modulus, rigid=rigid)
    properties = {"Threads": str(threads)} if threads is not None and platform.getName() == "CPU" else {}
    context = mm.Context(system, integrator, platform, properties)
    context.setPositions(builder.getPositions())
    fluid.setVelocityField(context, couetteProfile(fluid, wall_speed))
    chain = [fibre.particles[0], fibre.particles[n_spheres // 2], fibre.particles[-1]]
    times, frames, crossings, step = [], [], [], 0
    while len(crossings) <= count:
        if step > (max_periods + 0.5 * count) * 40 / shear:
            raise RuntimeError("tumblingPeriod: %d half periods not reached within %d steps" % (count, step))
        integrator.step(10)
        step += 10
        times.append(step)
        frames.append(context.getState(getPositions=True).getPositions(asNumpy=True)._value[chain])
        crossings = displacementCrossings(times, frames)
    nu = viscosityFromTau(tau)
    periods = [2 * (b - a) * shear for a, b in zip(crossings[:count], crossings[1:count + 1])]
    if return_steps:
        return periods, shear * length * length / nu, step
    return periods, shear * length * length / nu


# ---- a free sphere in shear (case b1; the tests' fixtures build on it) ---------------------------

def _sphere_cell(platform, diameter, density_ratio, offset, wall_speed, tau, properties=None, precision=None,
                 spacing=1.0, step=1.0, density=1.0):
    """A cube 5 D wide (Stokes) with one free sphere at its centre plus offset; Couette walls on x when
    wall_speed is given. diameter and offset in nodes, wall_speed in dx/dt; spacing dx (nm), step dt (ps)
    and fluid density (amu/nm^3) give the units (1, 1, 1: lattice units). Returns (context, fluid,
    integrator, box in nodes)."""
    box = int(round(5 * diameter))
    system, fluid, integrator = fluidBox((box, box, box), spacing=spacing, step=step, tau=tau, density=density,
                                          equilibrium=LBFluidForce.Linear,
                                          wall_speed=None if wall_speed is None else wall_speed * spacing / step,
                                          precision=precision)
    from .fibres import FibreBuilder

    builder = FibreBuilder(system, integrator, fluid)
    builder.addSphere((np.full(3, box / 2) + np.asarray(offset, dtype=float)) * spacing, diameter * spacing,
                       density_ratio * density)
    context = mm.Context(system, integrator, platform, properties or {})
    context.setPositions(builder.getPositions())
    context._keep = (system, builder)
    return context, fluid, integrator, box


def sphereInShear(platform, diameter, density_ratio, offset=(0, 0, 0), steps=1200, tau=1.0, wall_speed=0.02, properties=None,
                    precision=None, history=None, spacing=1.0, step=1.0, density=1.0):
    """A free sphere of density density_ratio (fluid: 1) in a Couette cell 5 D wide, started on the
    Couette profile: returns Omega_z/lambda averaged over the last half of the run (a torque-free
    sphere in simple shear spins at 1/2) and the largest |U|/(lambda D) of its centre seen; (step,
    Omega_z/lambda) pairs are appended to history if given. diameter and offset in nodes, wall_speed
    in dx/dt; spacing (nm), step (ps) and density (amu/nm^3) set the units: the results do not depend
    on them."""
    context, fluid, integrator, box = _sphere_cell(platform, diameter, density_ratio, offset, wall_speed, tau, properties,
                                                   precision, spacing, step, density)
    fluid.setVelocityField(context, couetteProfile(fluid, wall_speed * spacing / step))
    shear = 2 * wall_speed / (box * step)
    diameter = diameter * spacing
    spins, drift = [], 0.0
    samples = 20
    for k in range(samples):
        integrator.step(steps // samples)
        spin = integrator.getAngularVelocities()[0].z / shear
        if k >= samples // 2:
            spins.append(spin)
        if history is not None:
            history.append(((k + 1) * (steps // samples), spin))
        v = context.getState(getVelocities=True).getVelocities(asNumpy=True)._value[0]
        drift = max(drift, float(np.abs(v).max()) / (shear * diameter))
    return float(np.mean(spins)), drift


_deprecated.functions(globals(), ("fluid_box", "couette_profile", "tumbling_period", "tumbling_half_periods",
                                   "sphere_in_shear"))
