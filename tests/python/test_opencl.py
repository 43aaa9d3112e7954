"""The OpenCL platform's own tests (where an OpenCL runtime is installed: PoCL in CI): its float arithmetic,
the scenes it refuses, and which platform openmm-lb takes when none is named. The fluid's physics tests
(marked fluid_only) run on it as on the other platforms."""

import numpy as np
import openmm as mm
import pytest

import openmmlb
from conftest import fluid_system, node_coordinates, tau_to_viscosity
from test_fluid_3d import PRECISIONS, box, lattice_shear_rate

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
    tau, A, nz = 0.8, 1e-3, 32
    fluid = box((1, 1, nz), tau, storage)
    context, integrator = opencl_context(fluid, "single")
    assert "single-precision arithmetic" in fluid.getKernelVariant(context)
    k, z = 2 * np.pi / nz, node_coordinates(nz)
    u0 = np.zeros((1, 1, nz, 3))
    u0[0, 0, :, 0] = A * np.sin(k * z)
    fluid.setVelocityField(context, u0)
    steps = int(0.25 / (tau_to_viscosity(tau) * k * k))

    def amplitude():
        return 2.0 / nz * np.sum(fluid.getVelocityField(context)[0, 0, :, 0] * np.sin(k * z))

    integrator.step(steps)
    a1 = amplitude()
    integrator.step(2 * steps)
    a2 = amplitude()
    rate = np.log(a1 / a2) / (2 * steps)
    assert abs(rate / lattice_shear_rate([0, 0, k], tau) - 1) < 3e-5
    u = fluid.getVelocityField(context)[0, 0]
    assert np.max(np.abs(u[:, 0] - a2 * np.sin(k * z))) < 1e-6 * a2


def test_variant_names_the_device_and_the_arithmetic():
    fluid = box((6, 5, 4), 0.9)
    fluid.setWalls(0, mm.Vec3(0, -0.01, 0), mm.Vec3(0, 0.01, 0))
    context, _ = opencl_context(fluid, "mixed")
    variant = fluid.getKernelVariant(context)
    for part in ("OpenCL platform", "OpenCL on", "double-precision arithmetic", "walls on x"):
        assert part in variant


def test_spheres_and_moving_particles_are_refused_by_name():
    system = fluid_system(box((8, 8, 8), 0.9))
    openmmlb.LBFluidForce.cast(system.getForce(0)).addSphere(0, 1.5)
    with pytest.raises(mm.OpenMMException, match=r"1 spheres.*OpenCL platform.*CPU or Reference"):
        mm.Context(system, openmmlb.FibreIntegrator(1.0), mm.Platform.getPlatformByName("OpenCL"))
    system = fluid_system(box((8, 8, 8), 0.9))
    system.addParticle(3.0)
    with pytest.raises(mm.OpenMMException, match=r"particle 1 has mass 3.*OpenCL platform"):
        mm.Context(system, openmmlb.FibreIntegrator(1.0), mm.Platform.getPlatformByName("OpenCL"))


def test_without_a_platform_named_the_cpu_platform_runs():
    """OpenMM would take the OpenCL platform (it ranks it faster); openmm-lb takes the CPU one, which runs every scene."""
    system = fluid_system(box((4, 4, 4), 0.9))
    context = mm.Context(system, openmmlb.FibreIntegrator(1.0))
    assert context.getPlatform().getName() == "CPU"
