"""Stiff fibres through the Python API: the automatic substep count, setting it, and which part of
the method an instability is blamed on. The sub-cycled physics (bonds, straightness, turning, the
e1 period's independence of E, leap-frog at the substep) is tested in C++ (tests/TestFibreIntegrator.h)."""

import math

import numpy as np

import openmm as mm
import pytest

import openmmlb
import conftest


def couette_fibre(platform, young, shear, wall_speed=0.05, tau=1.0, substeps=None, diameter=4.0):
    """A 5-sphere fibre (rho_s = rho_f = 1) at 80 degrees to the flow in a Couette cell 24 x 32 x 32."""
    H, W = 24, 32
    fluid = openmmlb.LBFluidForce(H, W, W, 1.0)
    fluid.setViscosity(openmmlb.units.viscosityFromTau(tau))
    fluid.setDensity(1.0)
    fluid.setWalls(0, mm.Vec3(0, -wall_speed, 0), mm.Vec3(0, wall_speed, 0))
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(H, 0, 0), mm.Vec3(0, W, 0), mm.Vec3(0, 0, W))
    system.addForce(fluid)
    integrator = openmmlb.FibreIntegrator(1.0)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    axis = (math.cos(math.radians(80)), math.sin(math.radians(80)), 0)
    start = [c - 2 * diameter * a for c, a in zip((H / 2, W / 2, W / 2), axis)]
    builder.addFibre(5, diameter, start, axis, 1.0, young, shear_modulus=shear)
    if substeps is not None:
        integrator.setFibreSubsteps(0, substeps)
    context = mm.Context(system, integrator, platform)
    context.setPositions(builder.getPositions())
    fluid.setVelocityField(context, openmmlb.scenes.couetteProfile(fluid, wall_speed))
    context._keep = (system, builder)
    return fluid, integrator, context


def mode_frequency(young, shear, diameter=4.0, density=1.0):
    """The estimate of docs/method.md: omega^2 = max(16 kb/(D^2 m), 4 k_t/I), kb = E pi a^4/(4 D),
    k_t = G pi a^3/4, m = rho pi D^3/6, I = (2/5) m a^2."""
    a = diameter / 2
    m = density * math.pi * diameter ** 3 / 6
    kb = young * math.pi * a ** 4 / 4 / diameter
    kt = shear * math.pi * a ** 3 / 4
    return math.sqrt(max(16 * kb / (diameter ** 2 * m), 4 * kt / (0.4 * m * a * a)))


@pytest.mark.parametrize("young", [37.5, 1e3, 1e4])
def test_substeps_follow_the_stiffest_mode(platform, young):
    fluid, integrator, context = couette_fibre(platform, young, young / 2.6)
    omega = mode_frequency(young, young / 2.6)
    assert integrator.getFibreModeFrequency(0) == pytest.approx(omega, rel=1e-12)
    assert integrator.getFibreSubsteps(0) == 0  # automatic
    assert integrator.getSubsteps() == math.ceil(omega)  # omega h <= 1
    integrator.step(20)
    # Stable: the fluid stays slower than the walls that drive it (measured 0.04815 at every E, 4%
    # below; not a strict maximum principle, as bodies move in it, but a runaway elastic mode would
    # throw the fluid near the fibre far past the walls' 0.05).
    assert np.abs(fluid.getVelocityField(context)).max() < 0.05


def test_substeps_can_be_set_and_are_checked(platform):
    fluid, integrator, context = couette_fibre(platform, 37.5, 37.5 / 2.6, substeps=7)
    assert integrator.getFibreSubsteps(0) == 7 and integrator.getSubsteps() == 7
    with pytest.raises(mm.OpenMMException, match=r"setFibreSubsteps: fibres are fixed once a Context exists"):
        integrator.setFibreSubsteps(0, 2)
    fresh = openmmlb.FibreIntegrator(1.0)
    fresh.addFibre([0, 1])
    with pytest.raises(mm.OpenMMException, match=r"setFibreSubsteps: substeps = -1 is not allowed: use 0 \(automatic\) or 1 or more"):
        fresh.setFibreSubsteps(0, -1)
    with pytest.raises(mm.OpenMMException, match=r"fibre = 3 is out of range 0..0"):
        fresh.setFibreSubsteps(3, 1)
    with pytest.raises(mm.OpenMMException, match=r"step: steps = -5 is not allowed: it must be 0 or more"):
        integrator.step(-5)


def test_too_few_substeps_blame_the_fibre(platform):
    # E = 1e3, G = E/2.6 at D = 4: omega dt = 13.4, far beyond leap-frog's 2 with one substep.
    fluid, integrator, context = couette_fibre(platform, 1e3, 1e3 / 2.6, substeps=1)
    with pytest.raises(mm.OpenMMException) as error:
        integrator.step(200)
    message = str(error.value)
    assert "FibreIntegrator: fibre 0 (particles 0..4) went unstable" in message
    assert "torsional stiffness k_t = %.6g kJ/mol/rad" % (1e3 / 2.6 * math.pi * 8 / 4) in message
    assert "omega h = 13.4" in message and "setFibreSubsteps(0, 0)" in message and "make the fibre rigid" in message
    assert "fluid went unstable" not in message
    # the Context is left as it was before the step that ran away
    conftest.assert_failed_step_is_undone(lambda: couette_fibre(platform, 1e3, 1e3 / 2.6, substeps=1), 200)


def test_an_unstable_fluid_is_blamed_on_the_fluid(platform):
    # tau = 0.51 with walls at 0.2 dx/dt (the largest allowed): the fluid itself blows up; the fibre (automatic substeps) does not.
    fluid, integrator, context = couette_fibre(platform, 37.5, 37.5 / 2.6, wall_speed=0.2, tau=0.51)
    with pytest.raises(mm.OpenMMException) as error:
        integrator.step(2000)
    message = str(error.value)
    assert "LBFluidForce: the fluid went unstable" in message and "FibreIntegrator" not in message
