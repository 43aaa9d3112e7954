"""The OpenCL platform's own tests (where an OpenCL runtime is installed: PoCL in CI): fixed spheres, fibres and
free spheres against the Reference platform, its float arithmetic, and which platform openmm-lb takes when none
is named. The physics tests marked opencl run on it as on the other platforms."""

import re

import numpy as np
import openmm as mm
import pytest

import openmmlb
from conftest import fluid_system, node_coordinates
from test_fluid_3d import PRECISIONS, Double, box, lattice_shear_rate, shear_wave_along_z

pytestmark = pytest.mark.skipif("OpenCL" not in openmmlb.platformNames(),
                                reason="no OpenCL runtime here (Debian: pocl-opencl-icd)")


def opencl_context(fluid, precision):
    system = fluid_system(fluid)
    integrator = openmmlb.FibreIntegrator(1.0)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName("OpenCL"), {"Precision": precision})
    context.setPositions([mm.Vec3(0, 0, 0)])
    context._system = system
    return context, integrator


@pytest.mark.parametrize("storage", PRECISIONS)
def test_float_arithmetic_decays_a_shear_wave_at_the_lattice_rate(storage):
    """With the platform's Precision 'single' the sweep computes in float: a shear wave along z still decays
    at the linear-BGK eigenvalue, to the float rounding the CPU platform's float sweep shows (its bound, 3e-5)."""
    tau, nz = 0.8, 32
    fluid = box((1, 1, nz), tau, storage)
    context, integrator = opencl_context(fluid, "single")
    assert "single-precision arithmetic" in fluid.getKernelVariant(context)
    rate, a2, u = shear_wave_along_z(fluid, context, integrator, nz, tau)
    assert abs(rate / lattice_shear_rate([0, 0, 2 * np.pi / nz], tau) - 1) < 3e-5
    assert np.max(np.abs(u[:, 0] - a2 * np.sin(2 * np.pi / nz * node_coordinates(nz)))) < 1e-6 * a2


def test_variant_names_the_device_and_the_arithmetic():
    fluid = box((6, 5, 4), 0.9)
    fluid.setWalls(0, mm.Vec3(0, -0.01, 0), mm.Vec3(0, 0.01, 0))
    context, _ = opencl_context(fluid, "mixed")
    variant = fluid.getKernelVariant(context)
    for part in ("OpenCL platform", "OpenCL on", "double-precision arithmetic", "walls on x"):
        assert part in variant


def fixed_spheres(platform_name, storage, properties):
    """Two fixed spheres, one cut by the wall at x = 0, in a 24 x 20 x 20 Couette cell (quadratic, tau = 0.8),
    60 steps from rest: (velocity field, density field, State forces, sphere torques, stresslets)."""
    fluid = box((24, 20, 20), 0.8, storage)
    fluid.setWalls(0, mm.Vec3(0, -0.02, 0), mm.Vec3(0, 0.02, 0))
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(24, 0, 0), mm.Vec3(0, 20, 0), mm.Vec3(0, 0, 20))
    system.addForce(fluid)
    centres = [mm.Vec3(1.7, 9.7, 10.2), mm.Vec3(15.6, 10.4, 9.1)]
    for radius in (2.5, 3.2):
        fluid.addSphere(system.addParticle(0.0), radius)
    integrator = openmmlb.FibreIntegrator(1.0)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName(platform_name), properties)
    context.setPositions(centres)
    integrator.step(60)
    forces = context.getState(getForces=True).getForces(asNumpy=True)._value
    torques = np.array([[t.x, t.y, t.z] for t in fluid.getSphereTorques(context)])
    return (fluid.getVelocityField(context), fluid.getDensityField(context), forces, torques,
            fluid.getParticleStresslets(context), fluid.getKernelVariant(context))


@pytest.mark.parametrize("storage", PRECISIONS)
def test_fixed_spheres_match_the_reference_platform(storage):
    """Fixed spheres: the solid map on the device, the links built from it and summed there (one cut by a wall),
    the hydrodynamic forces into OpenMM's force accumulation. The fluid to the bit (double arithmetic), the
    device's count of links the host's; the State's forces to the fixed-point rounding of OpenMM's
    accumulation, 2^-32 kJ/mol/nm."""
    expected = fixed_spheres("Reference", storage, {})
    found = fixed_spheres("OpenCL", storage, {"Precision": "double"})
    assert "2 spheres" in found[5]
    links = [int(re.search(r"\((\d+) links", variant).group(1)) for variant in (found[5], expected[5])]
    assert links[0] == links[1] > 300
    for a, b in zip(found[:2], expected[:2]):
        assert np.array_equal(a, b)
    assert np.abs(expected[2]).max() > 0.1  # the sheared fluid drags the spheres
    assert np.abs(found[2] - expected[2]).max() < 1e-9
    assert np.array_equal(found[3], expected[3]) and np.array_equal(found[4], expected[4])


def free_sphere(platform_name, storage, properties, centre=(14.1, 8.2, 11.3)):
    """A free sphere of D = 5 in a periodic 28 x 22 x 22 box with a body force and a sheared start, 120 steps (it
    moves 0.5-0.9 nm and spins, so its links are rebuilt and nodes covered and uncovered): (positions, velocities,
    spins, velocity field, sphere torques, stresslets). No OpenMM force acts, so nothing passes through OpenMM's
    fixed-point accumulation."""
    system, fluid, integrator = openmmlb.fluidBox((28, 22, 22), tau=0.9, precision=storage)
    fluid.setBodyAcceleration(mm.Vec3(2e-5, 1e-4, -3e-5))
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    builder.addSphere(centre, 5.0, 1.0)
    assert system.getNumForces() == 1
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName(platform_name), properties)
    context.setPositions(builder.getPositions())
    x = node_coordinates(28)[:, None, None] * np.ones((1, 22, 22))
    u = np.zeros((28, 22, 22, 3))
    u[..., 1] = 0.04 * np.sin(2 * np.pi * x / 28)
    u[..., 2] = 0.01 * np.cos(2 * np.pi * x / 28)
    fluid.setVelocityField(context, u)
    integrator.step(120)
    state = context.getState(getPositions=True, getVelocities=True)
    spins = np.array([[w.x, w.y, w.z] for w in integrator.getAngularVelocities()])
    torques = np.array([[t.x, t.y, t.z] for t in fluid.getSphereTorques(context)])
    return (state.getPositions(asNumpy=True)._value, state.getVelocities(asNumpy=True)._value, spins,
            fluid.getVelocityField(context), torques, fluid.getParticleStresslets(context))


@pytest.mark.parametrize("centre", [(14.1, 8.2, 11.3), (27.4, 21.5, 0.8)], ids=["inside", "across-the-corner"])
@pytest.mark.parametrize("storage", PRECISIONS)
def test_a_free_sphere_follows_the_reference_platform_to_the_bit(storage, centre):
    """The moving sphere's links built on the device from its map at every move (in the core's order, with the
    drag's exact sums) and summed there (eq. 14 and eq. 13 from the moving surface, one work item per sphere in
    the links' order), eq. 15 at the nodes it covers and uncovers (one per node), the map's proposal in the
    core; also across the periodic boundaries of all three axes: with double arithmetic every number is the
    Reference's."""
    expected = free_sphere("Reference", storage, {}, centre)
    found = free_sphere("OpenCL", storage, {"Precision": "double"}, centre)
    assert np.abs(expected[0][0] - centre).max() > 0.4 and np.abs(expected[2]).max() > 1e-3
    for a, b in zip(found, expected):
        assert np.array_equal(a, b)


@pytest.mark.parametrize("precision, bound", [("mixed", 1e-12), ("single", 1e-5)])
def test_a_free_sphere_follows_the_reference_platform_in_mixed_and_single_precision(precision, bound):
    """OpenMM keeps the particles rounded in mixed and single precision; the step's own copies stay exact from one
    step to the next, so every step finds the sphere where the last one put it and moves it with eq. 15's
    impulses (reading the rounded values back made each step a new placement: the velocity 1.4% off, the
    stresslets zero). Measured: mixed 1e-15 of the largest value (its start positions are stored in about 48
    bits), single 1e-7 (5e-7 for the field, the float sweep's rounding); the torques are compared to 1e-3 of the
    largest, being small sums of large terms."""
    expected = free_sphere("Reference", Double, {})
    found = free_sphere("OpenCL", Double, {"Precision": precision})
    for k, (a, b) in enumerate(zip(found, expected)):
        assert np.abs(a - b).max() <= (1e-3 if k == 4 else bound) * np.abs(b).max()


def moving_bodies(platform_name, properties, rigid):
    """A 5-sphere fibre (rigid or flexible, E = 37.5) and a free sphere of D = 5 in a 30 x 24 x 24 Couette cell
    on its profile, 150 steps: (positions, velocities, spins, velocity field)."""
    system, fluid, integrator = openmmlb.fluidBox((30, 24, 24), tau=1.0, wall_speed=0.05)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    builder.addFibre(5, 4.0, start=(7, 12.3, 11.7), direction=(1, 0.2, 0.1), density=1.0, young_modulus=37.5, rigid=rigid)
    builder.addSphere((22.1, 8.2, 15.3), 5.0, 1.0)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName(platform_name), properties)
    context.setPositions(builder.getPositions())
    fluid.setVelocityField(context, openmmlb.couetteProfile(fluid, 0.05))
    integrator.step(150)
    state = context.getState(getPositions=True, getVelocities=True)
    spins = np.array([[w.x, w.y, w.z] for w in integrator.getAngularVelocities()])
    return (state.getPositions(asNumpy=True)._value, state.getVelocities(asNumpy=True)._value, spins,
            fluid.getVelocityField(context))


@pytest.mark.parametrize("precision, bound", [("double", 2e-8), ("mixed", 1e-4), ("single", 1e-4)])
@pytest.mark.parametrize("rigid", [True, False], ids=["rigid", "flexible"])
def test_fibres_and_free_spheres_follow_the_reference_platform(rigid, precision, bound):
    """Moving bodies: the core's fibre and sphere update on the host from copies of OpenMM's arrays, the
    bending and repulsion forces from OpenMM's OpenCL kernels. Those accumulate forces in 64-bit fixed point
    (2^-32 kJ/mol/nm), so the run leaves the Reference platform's bits: measured in double precision 2e-10
    (positions) to 2e-9 (velocities) of the largest value after 150 steps, bound 2e-8, while a wrong term of the
    coupling or the fibre step shows at 1e-3. In mixed and single precision OpenMM's forces are computed in
    float (and in single the fluid too): measured up to 4e-5 (the flexible fibre's spins), bound 1e-4. (Before
    the step's copies stayed exact from step to step, single precision stopped here with touching spheres
    'overlapping' after rounding, and mixed was 5-50% off.)"""
    expected = moving_bodies("Reference", {}, rigid)
    found = moving_bodies("OpenCL", {"Precision": precision}, rigid)
    for a, b in zip(found, expected):
        assert np.abs(a - b).max() <= bound * np.abs(b).max()
    assert np.abs(expected[1]).max() > 1e-3  # the bodies move


def test_without_a_platform_named_the_cpu_platform_runs():
    """OpenMM would take the OpenCL platform (it ranks it faster); openmm-lb takes the CPU one, which runs every scene."""
    system = fluid_system(box((4, 4, 4), 0.9))
    context = mm.Context(system, openmmlb.FibreIntegrator(1.0))
    assert context.getPlatform().getName() == "CPU"


def test_a_context_over_several_devices_is_refused():
    system = fluid_system(box((4, 4, 4), 0.9))
    with pytest.raises(mm.OpenMMException, match=r"spans 2 OpenCL devices.*one DeviceIndex"):
        mm.Context(system, openmmlb.FibreIntegrator(1.0), mm.Platform.getPlatformByName("OpenCL"), {"DeviceIndex": "0,0"})

