"""Flows with known solutions: Poiseuille channel, shear-wave decay, advection, Couette start-up."""

import numpy as np
import openmm as mm
import pytest

import openmmlb
from conftest import fluid_context, node_coordinates, tau_to_viscosity

pytestmark = pytest.mark.device  # no bodies: every test here runs on the device platforms too

Linear, Quadratic = openmmlb.LBFluidForce.Linear, openmmlb.LBFluidForce.Quadratic


def channel_slip(tau, a, nu):
    """Uniform slip of half-way bounce-back in Poiseuille flow with BGK (lattice units):
    u_s = a (16 L - 3)/(24 nu), L = (tau - 1/2)^2, zero at tau = 1/2 + sqrt(3)/4
    (Ginzburg & Adler 1994; He, Zou, Luo & Dembo, J. Stat. Phys. 87 (1997) 115)."""
    magic = (tau - 0.5) ** 2
    return a * (16 * magic - 3) / (24 * nu)


@pytest.mark.parametrize("tau,equilibrium", [(0.6, Linear), (0.8, Linear), (1.0, Linear), (1.5, Linear), (0.8, Quadratic)])
def test_channel_is_parabola_plus_tau_dependent_slip(platform, tau, equilibrium):
    H, a = 16, 1e-6
    nu = tau_to_viscosity(tau)
    fluid = openmmlb.LBFluidForce(H, 1, 1, 1.0)
    fluid.setViscosity(nu)
    fluid.setDensity(1.0)
    fluid.setEquilibrium(equilibrium)
    fluid.setWalls(0, mm.Vec3(0, 0, 0), mm.Vec3(0, 0, 0))
    fluid.setBodyAcceleration(mm.Vec3(0, a, 0))
    context, integrator = fluid_context(fluid, platform)
    integrator.step(int(30 * H * H / (np.pi ** 2 * nu)))  # 30 e-folds of the slowest mode
    u = fluid.getVelocityField(context)
    x = node_coordinates(H)
    parabola = a / (2 * nu) * x * (H - x)  # walls exactly at 0 and H
    umax = a * H * H / (8 * nu)
    # The error against the parabola is the stated uniform slip, nothing else (H-independent).
    assert np.max(np.abs(u[:, 0, 0, 1] - parabola - channel_slip(tau, a, nu))) < 1e-7 * umax
    assert np.max(np.abs(u[:, 0, 0, [0, 2]])) < 1e-9 * umax  # round-off only
    # The slip relative to u_max is (16 L - 3)/(3 H^2): 0.13% at tau = 1 for H = 16, -0.31% at tau = 0.6.


def shear_wave_rate(platform, tau, n=64, dx=1.0, dt=1.0, amplitude=1e-3):
    """Measured decay rate (1/ps) of u_y = A sin(2 pi x/L) in a periodic box."""
    nu = tau_to_viscosity(tau, dx, dt)
    fluid = openmmlb.LBFluidForce(n, 1, 1, dx)
    fluid.setViscosity(nu)
    fluid.setDensity(602.2)
    context, integrator = fluid_context(fluid, platform, dt)
    k = 2 * np.pi / (n * dx)
    x = node_coordinates(n, dx)
    u0 = np.zeros((n, 1, 1, 3))
    u0[:, 0, 0, 1] = amplitude * dx / dt * np.sin(k * x)
    fluid.setVelocityField(context, u0)

    def mode():
        return 2.0 / n * np.sum(fluid.getVelocityField(context)[:, 0, 0, 1] * np.sin(k * x))

    steps = int(0.25 / (nu * k * k * dt))  # a quarter e-folding time between samples
    integrator.step(steps)  # let the start from equilibrium populations relax
    a1 = mode()
    integrator.step(2 * steps)
    a2 = mode()
    return np.log(a1 / a2) / (2 * steps * dt), nu * k * k


@pytest.mark.parametrize("tau", [0.55, 0.8, 1.0, 1.5])
def test_shear_wave_decay_gives_viscosity(platform, tau):
    measured, expected = shear_wave_rate(platform, tau)
    assert abs(measured / expected - 1) < 0.005


def test_shear_wave_in_physical_units(platform):
    # dx = 2 nm, dt = 0.5 ps: the decay rate nu k^2 must come out in 1/ps.
    measured, expected = shear_wave_rate(platform, 0.8, n=32, dx=2.0, dt=0.5)
    assert abs(measured / expected - 1) < 0.005


def advected_phase(platform, equilibrium, n=32, U=0.05, steps=200):
    """Phase shift of a shear wave u_y = A sin(kx) riding on a uniform flow u_x = U."""
    fluid = openmmlb.LBFluidForce(n, 1, 1, 1.0)
    fluid.setViscosity(tau_to_viscosity(0.8))
    fluid.setDensity(1.0)
    fluid.setEquilibrium(equilibrium)
    context, integrator = fluid_context(fluid, platform)
    k = 2 * np.pi / n
    x = node_coordinates(n)
    u0 = np.zeros((n, 1, 1, 3))
    u0[:, 0, 0, 0] = U
    u0[:, 0, 0, 1] = 1e-3 * np.sin(k * x)
    fluid.setVelocityField(context, u0)

    def phase():
        return np.angle(np.sum(fluid.getVelocityField(context)[:, 0, 0, 1] * np.exp(-1j * k * x)))

    p0 = phase()
    integrator.step(steps)
    return np.angle(np.exp(1j * (phase() - p0))), -k * U * steps


def test_quadratic_equilibrium_advects(platform):
    shift, expected = advected_phase(platform, Quadratic)
    assert abs(shift / expected - 1) < 5e-5  # measured 4.6e-6 (a 2% error in the quadratic term gives 2%)


def test_linear_equilibrium_does_not_advect(platform):
    shift, expected = advected_phase(platform, Linear)
    assert abs(expected) > 1.5
    assert abs(shift) < 1e-10


def test_couette_start_up_decays_at_diffusive_rate(platform):
    # From rest, u(x, t) -> linear profile; the slowest mode decays as exp(-pi^2 nu t/H^2) (a2).
    H, U = 30, 0.05
    nu = tau_to_viscosity(1.0)
    fluid = openmmlb.LBFluidForce(H, 1, 1, 1.0)
    fluid.setViscosity(nu)
    fluid.setDensity(1.0)
    fluid.setEquilibrium(Linear)
    fluid.setWalls(0, mm.Vec3(0, -U, 0), mm.Vec3(0, U, 0))
    context, integrator = fluid_context(fluid, platform)
    x = node_coordinates(H)
    steady = 2 * U / H * (x - H / 2)
    # The deviation is odd about the centre; its slowest mode is sin(2 pi x/H).
    mode = np.sin(2 * np.pi * x / H)
    rate = 4 * np.pi ** 2 * nu / H ** 2
    samples = []
    for _ in range(3):
        integrator.step(int(0.5 / rate))
        samples.append(np.sum((fluid.getVelocityField(context)[:, 0, 0, 1] - steady) * mode))
    measured = np.log(samples[1] / samples[2]) / int(0.5 / rate)
    assert abs(measured / rate - 1) < 0.01

