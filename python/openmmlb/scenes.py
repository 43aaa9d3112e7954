"""Ready-made scenes: a System whose box is the fluid grid, and the Couette cell of the paper.

    system, fluid, integrator = openmmlb.fluid_box((60, 84, 84), tau=1.0, wall_speed=0.05)
    fluid.setVelocityField(context, openmmlb.couette_profile(fluid, 0.05))
"""

import numpy as np
import openmm as mm

from .core import FibreIntegrator, LBFluidForce


def fluid_box(shape, spacing=1.0, step=1.0, tau=None, viscosity=None, density=1.0,
              equilibrium=LBFluidForce.Quadratic, wall_speed=None):
    """A System with an LBFluidForce filling its periodic box, and a FibreIntegrator.

    Parameters
    ----------
    shape : (nx, ny, nz) nodes
    spacing : dx in nm; step : dt in ps (paper-style lattice units: 1 and 1)
    tau : relaxation time, or viscosity : nm^2/ps (give one; tau sets nu = (tau - 1/2)/3 dx^2/dt)
    density : amu/nm^3
    equilibrium : LBFluidForce.Quadratic or LBFluidForce.Linear (Stokes, R = 0)
    wall_speed : nm/ps or None; if given, walls at x = 0 and nx dx move at -/+wall_speed along y
    Returns (system, fluid, integrator).
    """
    if (tau is None) == (viscosity is None):
        raise ValueError("fluid_box: give exactly one of tau and viscosity (tau = %r, viscosity = %r)" % (tau, viscosity))
    nx, ny, nz = (int(n) for n in shape)
    if viscosity is None:
        viscosity = (tau - 0.5) / 3.0 * spacing * spacing / step
    fluid = LBFluidForce(nx, ny, nz, spacing)
    fluid.setViscosity(viscosity)
    fluid.setDensity(density)
    fluid.setEquilibrium(equilibrium)
    if wall_speed is not None:
        fluid.setWalls(0, mm.Vec3(0, -wall_speed, 0), mm.Vec3(0, wall_speed, 0))
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(nx * spacing, 0, 0), mm.Vec3(0, ny * spacing, 0), mm.Vec3(0, 0, nz * spacing))
    system.addForce(fluid)
    return system, fluid, FibreIntegrator(step)


def couette_profile(fluid, wall_speed):
    """The steady Couette flow between walls on x moving at -/+wall_speed along y:
    u_y = (2 U/H)(x - H/2) at the nodes x = (i + 1/2) dx, as an (nx, ny, nz, 3) array in nm/ps."""
    nx, ny, nz = fluid.getGridSize()
    dx = fluid.getSpacing()
    height = nx * dx
    x = (np.arange(nx) + 0.5) * dx
    u = np.zeros((nx, ny, nz, 3))
    u[..., 1] = (2 * wall_speed / height * (x - height / 2))[:, None, None]
    return u


def tumbling_period(platform, diameter=8.0, tau=1.0, wall_speed=0.05, equilibrium=LBFluidForce.Quadratic,
                    rigid=False, young_modulus=37.5, n_spheres=5, max_periods=1.2):
    """Case e1 of Qi (2007), section 3.2: a fibre of touching spheres in a Couette cell
    1.5 L x 2.1 L x 2.1 L (L = n D) tumbles in Jeffery orbits; returns (T lambda, R = lambda L^2/nu).

    The fibre starts in the flow-gradient plane 95 degrees from the gradient axis x; the period is
    twice the steps between its end-to-end vector passing 110 and 290 degrees (the orientation of
    a symmetric fibre repeats every half period). Lattice units: dx = 1 nm, dt = 1 ps, rho = 1.
    """
    periods, R = tumbling_half_periods(platform, 1, diameter, tau, wall_speed, equilibrium, rigid, young_modulus,
                                       n_spheres, max_periods)
    return periods[0], R


def tumbling_half_periods(platform, count, diameter=8.0, tau=1.0, wall_speed=0.05, equilibrium=LBFluidForce.Quadratic,
                          rigid=False, young_modulus=37.5, n_spheres=5, max_periods=1.2):
    """As :func:`tumbling_period`, for ``count`` successive half periods (between the end-to-end
    vector passing 110 + 180 k degrees, k = 0..count); returns ([T lambda of each], R)."""
    import math

    from .fibres import FibreBuilder

    length = n_spheres * diameter
    H, W = int(round(1.5 * length)), int(round(2.1 * length))
    system, fluid, integrator = fluid_box((H, W, W), tau=tau, equilibrium=equilibrium, wall_speed=wall_speed)
    builder = FibreBuilder(system, integrator, fluid)
    axis = np.array([math.cos(math.radians(95)), math.sin(math.radians(95)), 0.0])
    centre = np.array([H / 2, W / 2, W / 2])
    fibre = builder.add_fibre(n_spheres, diameter, centre - (n_spheres - 1) / 2 * diameter * axis, axis, 1.0,
                              young_modulus, rigid=rigid)
    context = mm.Context(system, integrator, platform)
    context.setPositions(builder.get_positions())
    fluid.setVelocityField(context, couette_profile(fluid, wall_speed))
    shear = 2 * wall_speed / H
    first, last = fibre.particles[0], fibre.particles[-1]
    crossings, turned, turned_before, previous, step = [], None, None, None, 0
    while len(crossings) <= count:
        if step > (max_periods + 0.5 * (count - 1)) * 40 / shear:
            raise RuntimeError("tumbling_period: %d half periods not reached within %d steps" % (count, step))
        integrator.step(10)
        step += 10
        x = context.getState(getPositions=True).getPositions(asNumpy=True)._value
        angle = math.degrees(math.atan2(x[last, 1] - x[first, 1], x[last, 0] - x[first, 0]))
        turned = angle if previous is None else turned + (angle - previous + 180) % 360 - 180  # unwrapped
        target = 110 + 180 * len(crossings)
        if previous is not None and turned >= target > turned_before:
            crossings.append(step - 10 * (turned - target) / (turned - turned_before))
        previous, turned_before = angle, turned
    nu = (tau - 0.5) / 3
    return [2 * (b - a) * shear for a, b in zip(crossings[:-1], crossings[1:])], shear * length * length / nu
