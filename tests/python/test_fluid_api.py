"""The Python face of LBFluidForce and FibreIntegrator: fields, state, serialization, errors."""

import copy

import numpy as np
import openmm as mm
import pytest
from openmm import unit

import openmmlb
import conftest
from conftest import fluid_context, fluid_system, node_coordinates, tau_to_viscosity


def small_fluid(walls=True):
    fluid = openmmlb.LBFluidForce(6, 4, 3, 0.5)
    fluid.setViscosity(tau_to_viscosity(0.9, 0.5, 0.25))
    fluid.setDensity(10.0)
    if walls:
        fluid.setWalls(0, mm.Vec3(0, -0.05, 0.02), mm.Vec3(0, 0.08, 0))
    fluid.setBodyAcceleration(mm.Vec3(0, 1e-4, 0))
    return fluid


@pytest.mark.device
def test_fields_are_numpy_in_openmm_units(platform):
    fluid = small_fluid()
    context, integrator = fluid_context(fluid, platform, dt=0.25)
    u = fluid.getVelocityField(context)
    rho = fluid.getDensityField(context)
    assert u.shape == (6, 4, 3, 3) and rho.shape == (6, 4, 3)
    assert np.allclose(rho, 10.0, rtol=0, atol=1e-12)
    # A fresh fluid is at rest at the set density: mass = rho * box volume.
    assert fluid.getTotalMass(context) == pytest.approx(10.0 * 3.0 * 2.0 * 1.5, rel=1e-14)
    # setVelocityField accepts a Quantity and reads back exactly what was set (nm/ps).
    rng = np.random.default_rng(1)
    target = rng.uniform(-0.01, 0.01, size=(6, 4, 3, 3))
    fluid.setVelocityField(context, target * unit.nanometer / unit.picosecond)
    assert np.allclose(fluid.getVelocityField(context), target, rtol=0, atol=1e-15)
    p = fluid.getTotalMomentum(context)
    expected = 10.0 * 0.5 ** 3 * target.sum(axis=(0, 1, 2))
    assert np.allclose([p.x, p.y, p.z], expected, rtol=1e-12, atol=1e-15)
    with pytest.raises(ValueError, match=r"\(6, 4, 3, 3\)"):
        fluid.setVelocityField(context, np.zeros((6, 4, 3)))


def run_with_state_queries(platform, query):
    fluid = small_fluid()
    context, integrator = fluid_context(fluid, platform, dt=0.25)
    for _ in range(20):
        if query:
            context.getState(getForces=True, getEnergy=True, getVelocities=True)
        integrator.step(1)
    return fluid.getVelocityField(context)


@pytest.mark.device
def test_force_queries_do_not_advance_the_fluid(platform):
    quiet = run_with_state_queries(platform, False)
    queried = run_with_state_queries(platform, True)
    assert np.array_equal(quiet, queried)
    assert np.abs(quiet).max() > 0.0  # the walls and body force did drive the fluid


@pytest.mark.device
def test_checkpoint_and_reinitialize_keep_the_fluid(platform):
    fluid = small_fluid()
    context, integrator = fluid_context(fluid, platform, dt=0.25)
    integrator.step(30)
    checkpoint = context.createCheckpoint()
    integrator.step(30)
    first = fluid.getVelocityField(context)
    context.loadCheckpoint(checkpoint)
    assert context.getState().getStepCount() == 30
    integrator.step(30)
    assert np.array_equal(first, fluid.getVelocityField(context))
    before = fluid.getVelocityField(context)
    context.reinitialize(preserveState=True)
    assert np.array_equal(before, fluid.getVelocityField(context))
    context.reinitialize(preserveState=False)
    assert np.abs(fluid.getVelocityField(context)).max() < 1e-15  # a new fluid, at rest


def test_xml_round_trip_and_cast():
    fluid = small_fluid()
    fluid.setEquilibrium(openmmlb.LBFluidForce.Linear)
    fluid.setForceGroup(2)
    fluid.setName("water")
    system = fluid_system(fluid)
    system.addForce(mm.HarmonicBondForce())
    clone = mm.XmlSerializer.deserialize(mm.XmlSerializer.serialize(system))
    assert not openmmlb.LBFluidForce.isinstance(clone.getForce(1))
    with pytest.raises(mm.OpenMMException, match="not an LBFluidForce"):
        openmmlb.LBFluidForce.cast(clone.getForce(1))
    copyForce = openmmlb.LBFluidForce.cast(clone.getForce(0))
    assert copyForce.getGridSize() == [6, 4, 3]
    assert copyForce.getSpacing() == 0.5 and copyForce.getDensity() == 10.0
    assert copyForce.getViscosity() == fluid.getViscosity()
    assert copyForce.getEquilibrium() == openmmlb.LBFluidForce.Linear
    assert copyForce.getForceGroup() == 2 and copyForce.getName() == "water"
    assert [copyForce.hasWalls(a) for a in range(3)] == [True, False, False]
    assert copyForce.getWallVelocities(0) == fluid.getWallVelocities(0)
    assert copyForce.getBodyAcceleration() == fluid.getBodyAcceleration()
    deep = copy.deepcopy(fluid)
    del fluid, system
    assert deep.getViscosity() == tau_to_viscosity(0.9, 0.5, 0.25) and deep.getName() == "water"
    assert openmmlb.FibreIntegrator.isinstance(copy.copy(openmmlb.FibreIntegrator(0.5)))
    integrator = openmmlb.FibreIntegrator(0.02 * unit.picosecond)
    restored = mm.XmlSerializer.deserialize(mm.XmlSerializer.serialize(integrator))
    assert openmmlb.FibreIntegrator.isinstance(restored)
    assert openmmlb.FibreIntegrator.cast(restored).getStepSize() == 0.02 * unit.picosecond


@pytest.mark.device
def test_update_parameters_in_context(platform):
    fluid = small_fluid()
    context, integrator = fluid_context(fluid, platform, dt=0.25)
    fluid.setWalls(0, mm.Vec3(0, 0.01, 0), mm.Vec3(0, 0.01, 0))
    fluid.setBodyAcceleration(mm.Vec3(0, 0, 0))
    fluid.updateParametersInContext(context)
    integrator.step(3000)  # both walls at 0.01 along y and no body force: uniform flow
    u = fluid.getVelocityField(context)
    assert np.allclose(u[..., 1], 0.01, rtol=0, atol=1e-6)
    fluid.setDensity(11.0)
    with pytest.raises(mm.OpenMMException, match="density"):
        fluid.updateParametersInContext(context)
    fluid.setDensity(10.0)
    fluid.removeWalls(0)
    with pytest.raises(mm.OpenMMException, match="axis 0"):
        fluid.updateParametersInContext(context)


@pytest.mark.device
def test_viscosity_and_equilibrium_changes_reach_the_context(platform):
    # A shear wave u_y = A sin(kx) on a uniform flow u_x = U: its amplitude decays at nu k^2 and,
    # with the quadratic equilibrium only, its phase moves at -k U per step. Changing the viscosity
    # and the equilibrium through updateParametersInContext must change both.
    n, U, A = 32, 0.05, 1e-3
    fluid = openmmlb.LBFluidForce(n, 1, 1, 1.0)
    fluid.setViscosity(tau_to_viscosity(0.8))
    fluid.setDensity(1.0)
    fluid.setEquilibrium(openmmlb.LBFluidForce.Linear)
    context, integrator = fluid_context(fluid, platform)
    k = 2 * np.pi / n
    x = node_coordinates(n)
    u0 = np.zeros((n, 1, 1, 3))
    u0[:, 0, 0, 0] = U
    u0[:, 0, 0, 1] = A * np.sin(k * x)
    fluid.setVelocityField(context, u0)

    def mode():
        return np.sum(fluid.getVelocityField(context)[:, 0, 0, 1] * np.exp(-1j * k * x))

    def rate_and_phase(steps):
        integrator.step(20)  # let the populations settle to the current parameters
        a = mode()
        integrator.step(steps)
        b = mode()
        return np.log(abs(a) / abs(b)) / steps, np.angle(b / a)

    # openmmlb.LBFluidForce.Linear, tau = 0.8 (measured rate error +0.2% at n = 32), then the viscosity of tau = 1.0
    # (measured -3e-6), then the quadratic equilibrium: the phase moves at -k U (measured 4e-5).
    rate, phase = rate_and_phase(200)
    assert rate == pytest.approx(tau_to_viscosity(0.8) * k * k, rel=5e-3)
    assert abs(phase) < 1e-10  # linear equilibrium: no advection
    fluid.setViscosity(tau_to_viscosity(1.0))
    fluid.updateParametersInContext(context)
    rate, phase = rate_and_phase(200)
    assert rate == pytest.approx(tau_to_viscosity(1.0) * k * k, rel=5e-3)
    assert abs(phase) < 1e-10
    fluid.setEquilibrium(openmmlb.LBFluidForce.Quadratic)
    fluid.updateParametersInContext(context)
    rate, phase = rate_and_phase(200)
    assert phase == pytest.approx(-k * U * 200, rel=1e-3)


def test_free_particles_follow_leap_frog_exactly(platform):
    # Constant force F on a particle: x_n = x_0 + n dt v_{-1/2} + dt^2 (F/m) n(n+1)/2; a massless one stays put.
    fluid = openmmlb.LBFluidForce(4, 4, 4, 1.0)
    fluid.setViscosity(0.2)
    system = fluid_system(fluid)
    system.addParticle(3.0)
    push = mm.CustomExternalForce("-0.6*x + 0.3*z")
    push.addParticle(1)
    push.addParticle(0)
    system.addForce(push)
    dt = 0.1
    integrator = openmmlb.FibreIntegrator(dt)
    context = mm.Context(system, integrator, platform)
    context.setPositions([mm.Vec3(1, 1, 1), mm.Vec3(2, 2, 2)])
    v0 = np.array([0.01, -0.02, 0.0])
    context.setVelocities([mm.Vec3(0, 0, 0), mm.Vec3(*v0)])
    n = 25
    integrator.step(n)
    state = context.getState(getPositions=True, getVelocities=True, getEnergy=True)
    x = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
    a = np.array([0.6, 0.0, -0.3]) / 3.0
    assert np.allclose(x[1], np.array([2, 2, 2]) + n * dt * v0 + dt * dt * a * n * (n + 1) / 2, rtol=0, atol=1e-12)
    assert np.array_equal(x[0], [1, 1, 1])
    # kinetic energy at the full step: v(t) = v(t - dt/2) + (dt/2) a
    v_full = v0 + (n + 0.5) * dt * a
    ke = state.getKineticEnergy().value_in_unit(unit.kilojoule_per_mole)
    assert ke == pytest.approx(0.5 * 3.0 * v_full.dot(v_full), rel=1e-12)
    assert state.getTime().value_in_unit(unit.picosecond) == pytest.approx(n * dt)


@pytest.mark.device
def test_errors_name_the_parameter_and_value(platform):
    with pytest.raises(mm.OpenMMException, match=r"LBFluidForce.*ny = -1"):
        openmmlb.LBFluidForce(4, -1, 4, 1.0)
    fluid = openmmlb.LBFluidForce(4, 4, 4, 1.0)
    with pytest.raises(mm.OpenMMException, match=r"setViscosity.*-0.5"):
        fluid.setViscosity(-0.5)
    with pytest.raises(mm.OpenMMException, match=r"setWalls.*axis = 5"):
        fluid.setWalls(5, mm.Vec3(0, 0, 0), mm.Vec3(0, 0, 0))
    with pytest.raises(mm.OpenMMException, match=r"tangentially"):
        fluid.setWalls(2, mm.Vec3(0, 0, 0), mm.Vec3(0, 0, 0.1))
    with pytest.raises(mm.OpenMMException, match=r"FibreIntegrator.*stepSize = -1"):
        openmmlb.FibreIntegrator(-1.0)
    fluid.setViscosity(0.1)
    system = fluid_system(fluid)
    with pytest.raises(mm.OpenMMException, match="FibreIntegrator"):
        mm.Context(system, mm.VerletIntegrator(1.0), platform)
    system.setDefaultPeriodicBoxVectors(mm.Vec3(4, 0, 0), mm.Vec3(0, 4.5, 0), mm.Vec3(0, 0, 4))
    with pytest.raises(mm.OpenMMException, match=r"4 x 4.5 x 4.*4 x 4 x 4 nm"):
        mm.Context(system, openmmlb.FibreIntegrator(1.0), platform)
    system.setDefaultPeriodicBoxVectors(mm.Vec3(4, 0, 0), mm.Vec3(0, 4, 0), mm.Vec3(0, 0, 4))
    fluid = openmmlb.LBFluidForce.cast(system.getForce(0))
    fluid.setViscosity(0.001)
    with pytest.raises(mm.OpenMMException, match=r"tau.*0.503.*Raise the viscosity to at least 0.00333"):
        mm.Context(system, openmmlb.FibreIntegrator(1.0), platform)
    system2 = fluid_system(openmmlb.LBFluidForce(4, 4, 4, 1.0))
    system2.addForce(openmmlb.LBFluidForce(4, 4, 4, 1.0))
    with pytest.raises(mm.OpenMMException, match="at most 1"):
        mm.Context(system2, openmmlb.FibreIntegrator(1.0), platform)
    system3 = fluid_system(openmmlb.LBFluidForce(4, 4, 4, 1.0))
    system3.addParticle(1.0)
    system3.addParticle(1.0)
    system3.addConstraint(1, 2, 1.0)
    with pytest.raises(mm.OpenMMException, match="constraints"):
        mm.Context(system3, openmmlb.FibreIntegrator(1.0), platform)


@pytest.mark.device
def test_unstable_fluid_stops_with_a_message(platform):
    fluid = openmmlb.LBFluidForce(8, 1, 1, 1.0)
    fluid.setViscosity(tau_to_viscosity(0.52))
    fluid.setBodyAcceleration(mm.Vec3(0.02, 0, 0))
    context, integrator = fluid_context(fluid, platform)
    with pytest.raises(mm.OpenMMException, match=r"unstable.*Mach"):
        integrator.step(100)

    # and leaves the Context as it was before the step that blew up
    def scene():
        fluid = openmmlb.LBFluidForce(8, 1, 1, 1.0)
        fluid.setViscosity(tau_to_viscosity(0.52))
        fluid.setBodyAcceleration(mm.Vec3(0.02, 0, 0))
        context, integrator = fluid_context(fluid, platform)
        return fluid, integrator, context
    assert "the fluid went unstable" in conftest.assert_failed_step_is_undone(scene, 100)


def _sheared_box(platform_name):
    fluid = openmmlb.LBFluidForce(12, 10, 8, 1.0)
    fluid.setViscosity(0.1)
    fluid.setWalls(0, mm.Vec3(0, -0.02, 0), mm.Vec3(0, 0.02, 0))
    fluid.setBodyAcceleration(mm.Vec3(0, 0, 1e-5))
    properties = {"Precision": "double"} if platform_name in ("OpenCL", "CUDA") else {}
    system = fluid_system(fluid)
    integrator = openmmlb.FibreIntegrator(1.0)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName(platform_name), properties)
    context.setPositions([mm.Vec3(0, 0, 0)])
    context._system = system
    return fluid, integrator, context


@pytest.mark.parametrize("source, destination", [(a, b) for a in conftest.FLUID_PLATFORMS for b in conftest.FLUID_PLATFORMS if a != b])
def test_fluid_state_moves_a_run_to_another_platform(source, destination):
    """createFluidState on one platform, loadFluidState on another: the run goes on to the same bits as
    one that never moved (the platforms agree to the bit in double precision); OpenMM's own checkpoint
    is refused there."""
    fluid, integrator, context = _sheared_box("Reference")
    integrator.step(50)
    expected = fluid.getVelocityField(context)
    fluid, integrator, context = _sheared_box(source)
    integrator.step(30)
    state = fluid.createFluidState(context)
    moved, moved_integrator, moved_context = _sheared_box(destination)
    moved_integrator.step(3)  # to be overwritten
    with pytest.raises(mm.OpenMMException, match="different Platform"):
        moved_context.loadCheckpoint(context.createCheckpoint())
    moved.loadFluidState(moved_context, state)
    moved_integrator.step(20)
    assert np.array_equal(moved.getVelocityField(moved_context), expected)
    with pytest.raises(mm.OpenMMException, match=r"loadFluidState.*truncated, corrupt"):
        moved.loadFluidState(moved_context, b"not a fluid state")
    with pytest.raises(mm.OpenMMException, match=r"loadFluidState.*12 x 10 x 8.*6 x 5 x 4"):
        small = openmmlb.LBFluidForce(6, 5, 4, 1.0)
        small.setViscosity(0.1)
        small_context, _ = fluid_context(small, mm.Platform.getPlatformByName(destination))
        small.loadFluidState(small_context, state)
