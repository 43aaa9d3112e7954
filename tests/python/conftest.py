"""Shared fixtures: every test body runs on every platform that has openmm-lb's kernels."""

import numpy as np
import openmm as mm
import pytest

import openmmlb

PLATFORMS = ["Reference", "CPU"]
# The device platforms (OpenCL where an OpenCL runtime is installed: PoCL in CI, which is slow; CUDA where OpenMM
# has it, a GPU): the tests marked device run on them too, in double precision (their Precision property; float
# arithmetic is tested on its own in test_opencl.py).
DEVICE_PLATFORMS = [name for name in openmmlb.platformNames() if name in ("OpenCL", "CUDA")]
FLUID_PLATFORMS = PLATFORMS + DEVICE_PLATFORMS
for _name in DEVICE_PLATFORMS:
    mm.Platform.getPlatformByName(_name).setPropertyDefaultValue("Precision", "double")


def pytest_configure(config):
    config.addinivalue_line("markers", "device: the test runs on the device platforms (OpenCL, CUDA) too (chosen to "
                                       "cover them at a cost PoCL can bear in CI)")


def pytest_generate_tests(metafunc):
    if "platform" in metafunc.fixturenames:
        names = FLUID_PLATFORMS if metafunc.definition.get_closest_marker("device") else PLATFORMS
        metafunc.parametrize("platform", names, indirect=True)


@pytest.fixture
def platform(request):
    return mm.Platform.getPlatformByName(request.param)


def fluid_system(fluid):
    """A System holding only the fluid; OpenMM needs one particle, so it gets a massless (fixed) one."""
    system = mm.System()
    system.addParticle(0.0)
    nx, ny, nz = fluid.getGridSize()
    dx = fluid.getSpacing()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(nx * dx, 0, 0), mm.Vec3(0, ny * dx, 0), mm.Vec3(0, 0, nz * dx))
    system.addForce(fluid)
    return system


def fluid_context(fluid, platform, dt=1.0, positions=None):
    """A Context for a fluid-only System with FibreIntegrator(dt); returns (context, integrator)."""
    system = fluid_system(fluid)
    integrator = openmmlb.FibreIntegrator(dt)
    context = mm.Context(system, integrator, platform)
    context.setPositions(positions if positions is not None else [mm.Vec3(0, 0, 0)])
    # keep the System alive as long as the Context
    context._system = system
    return context, integrator


def node_coordinates(n, dx=1.0):
    """Node centres (i + 1/2) dx along an axis."""
    return (np.arange(n) + 0.5) * dx


def tau_to_viscosity(tau, dx=1.0, dt=1.0):
    """nu = (tau - 1/2)/3 in lattice units (eq. 12), converted to nm^2/ps."""
    return openmmlb.units.viscosityFromTau(tau, dx, dt)


def sphere_box(platform, centres, radii, masses=None, walls=True, n=20, properties=None):
    """A cube of n^3 nodes (tau = 1, lattice units) with no-slip walls on x (or periodic) and free
    spheres of the given radii and masses (default 10) at the centres; returns (fluid, integrator, context)."""
    fluid = openmmlb.LBFluidForce(n, n, n, 1.0)
    fluid.setViscosity(1 / 6)
    fluid.setDensity(1.0)
    if walls:
        fluid.setWalls(0, mm.Vec3(0, 0, 0), mm.Vec3(0, 0, 0))
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(n, 0, 0), mm.Vec3(0, n, 0), mm.Vec3(0, 0, n))
    system.addForce(fluid)
    for i, radius in enumerate(radii):
        fluid.addSphere(system.addParticle(10.0 if masses is None else masses[i]), radius)
    integrator = openmmlb.FibreIntegrator(1.0)
    context = mm.Context(system, integrator, platform, properties or {})
    context.setPositions([mm.Vec3(*c) for c in centres])
    context._keep = system
    return fluid, integrator, context


def full_state(fluid, integrator, context):
    """Everything a step changes: positions, velocities, spins, the fluid's fields, time and step count."""
    state = context.getState(getPositions=True, getVelocities=True)
    return (state.getPositions(asNumpy=True)._value.copy(), state.getVelocities(asNumpy=True)._value.copy(),
            np.array([list(w) for w in integrator.getAngularVelocities()]), fluid.getVelocityField(context).copy(),
            fluid.getDensityField(context).copy(), state.getTime()._value, context.getStepCount())


def assert_failed_step_is_undone(make, steps):
    """make() builds a scene (fluid, integrator, context) whose run of `steps` steps fails: after the
    error the Context equals, to the bit, the same scene stepped to just before the failed step.
    Returns the error message."""
    fluid, integrator, context = make()
    start = context.getStepCount()
    with pytest.raises(mm.OpenMMException, match=r"The Context is as it was before this step \(step (\d+)\)") as failure:
        integrator.step(steps)
    failed = context.getStepCount()
    assert start <= failed < start + steps and f"(step {failed})" in str(failure.value)
    twin = make()
    twin[1].setRecoveryInterval(0)
    twin[1].step(failed - start)
    for here, there in zip(full_state(fluid, integrator, context), full_state(*twin)):
        assert np.array_equal(here, there)
    return str(failure.value)
