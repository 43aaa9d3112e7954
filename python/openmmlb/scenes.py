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
