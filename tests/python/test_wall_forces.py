"""The force of the fluid on the walls (LBFluidForce.getWallForces) against the shear stress of
Couette flow and the force balance of a driven duct."""

import numpy as np
import openmm as mm
import pytest

import openmmlb
from conftest import fluid_context, tau_to_viscosity

pytestmark = pytest.mark.device  # no bodies: every test here runs on the device platforms too

Linear, Quadratic = openmmlb.LBFluidForce.Linear, openmmlb.LBFluidForce.Quadratic


@pytest.mark.parametrize("tau,equilibrium", [(0.8, Linear), (1.0, Quadratic)])
def test_couette_wall_forces_are_the_shear_stress_times_the_area(platform, tau, equilibrium):
    # Walls on x at -/+U along y: the steady flow is u_y = lambda (x - H/2), lambda = 2U/H, and the
    # fluid pulls the walls with the viscous stress mu lambda: +mu lambda A on the low wall (moving at
    # -U, the fluid beside it is faster), -mu lambda A on the high one; mu = rho nu.
    H, ny, nz, dx, dt, rho = 12, 2, 3, 0.5, 0.25, 602.2
    U = 0.02 * dx / dt
    nu = tau_to_viscosity(tau, dx, dt)
    fluid = openmmlb.LBFluidForce(H, ny, nz, dx)
    fluid.setViscosity(nu)
    fluid.setDensity(rho)
    fluid.setEquilibrium(equilibrium)
    fluid.setWalls(0, mm.Vec3(0, -U, 0), mm.Vec3(0, U, 0))
    context, integrator = fluid_context(fluid, platform, dt)
    assert np.all(fluid.getWallForces(context) == 0)  # before the first step
    fluid.setVelocityField(context, openmmlb.couetteProfile(fluid, U))
    integrator.step(int(30 * (H * dx) ** 2 / (np.pi ** 2 * nu * dt)))  # 30 e-folds of the slowest mode
    forces = fluid.getWallForces(context)
    stress = rho * nu * (2 * U / (H * dx)) * (ny * dx) * (nz * dx)
    assert forces[0, 0, 1] == pytest.approx(stress, rel=1e-6)
    assert forces[0, 1, 1] == pytest.approx(-stress, rel=1e-6)
    # no normal force beyond the reference pressure (the density stays 1), nothing along z
    assert np.max(np.abs(forces[0][:, [0, 2]])) < 1e-9 * stress
    assert np.all(forces[1:] == 0)  # periodic axes have no walls
    # populations set from outside are not a step's: no force until the next step
    fluid.setVelocityField(context, openmmlb.couetteProfile(fluid, U))
    assert np.all(fluid.getWallForces(context) == 0)
    integrator.step(1)
    assert fluid.getWallForces(context)[0, 0, 1] > 0


def test_driven_duct_walls_carry_the_body_force(platform):
    # A square duct (walls on x and y) driven along z by a body acceleration a: in the steady state
    # the walls take all the momentum the force puts in, M a with M the fluid's mass, a quarter on
    # each wall by symmetry (links through the duct's edges shared between their two walls).
    n, nz, dx, dt, rho, tau = 8, 2, 1.0, 1.0, 1.0, 0.8
    a = 1e-6
    nu = tau_to_viscosity(tau, dx, dt)
    fluid = openmmlb.LBFluidForce(n, n, nz, dx)
    fluid.setViscosity(nu)
    fluid.setDensity(rho)
    fluid.setEquilibrium(Linear)
    fluid.setWalls(0, mm.Vec3(0, 0, 0), mm.Vec3(0, 0, 0))
    fluid.setWalls(1, mm.Vec3(0, 0, 0), mm.Vec3(0, 0, 0))
    fluid.setBodyAcceleration(mm.Vec3(0, 0, a))
    context, integrator = fluid_context(fluid, platform, dt)
    integrator.step(int(40 * n * n / (2 * np.pi ** 2 * nu)))  # 40 e-folds of the slowest duct mode
    forces = fluid.getWallForces(context)
    mass = fluid.getTotalMass(context)
    assert mass == pytest.approx(rho * n * n * nz * dx ** 3, rel=1e-12)
    assert forces[:2, :, 2].sum() == pytest.approx(mass * a, rel=1e-6)
    assert forces[:2, :, 2] == pytest.approx(np.full((2, 2), mass * a / 4), rel=1e-6)
    assert np.all(forces[2] == 0)  # z is periodic: no walls
