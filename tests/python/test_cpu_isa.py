"""The CPU sweep's builds for each instruction set (AVX-512, AVX2, x86-64 SSE2), chosen at run time:
every build the host runs matches the Reference platform to the last bit in double precision, on 1
and 2 threads, and the builds match each other in single precision."""

import numpy as np
import openmm as mm
import pytest

import openmmlb

ISAS = ["avx512", "avx2", "x86-64"]
DESCRIPTIONS = {"avx512": "AVX-512", "avx2": "AVX2", "x86-64": "x86-64 SSE2"}


def _host_runs(isa, monkeypatch):
    monkeypatch.setenv("OPENMMLB_CPU_ISA", isa)
    try:
        _run("CPU", openmmlb.LBFluidForce.Double, openmmlb.LBFluidForce.Linear, False, (4, 4, 8), steps=1)
        return True
    except mm.OpenMMException as e:
        assert "this CPU does not have it" in str(e)
        return False


def _run(platform, precision, equilibrium, spheres, n, threads=1, steps=101):
    """A sheared, forced box with a shear wave, and two moving spheres or none; the velocity field after `steps`."""
    fluid = openmmlb.LBFluidForce(*n, 1.0)
    fluid.setViscosity(0.1)
    fluid.setPrecision(precision)
    fluid.setEquilibrium(equilibrium)
    fluid.setBodyAcceleration(mm.Vec3(1e-5, 0, 2e-6))
    fluid.setWalls(0, mm.Vec3(0, 0.01, 0), mm.Vec3(0, -0.01, 0))
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(n[0], 0, 0), mm.Vec3(0, n[1], 0), mm.Vec3(0, 0, n[2]))
    system.addForce(fluid)
    positions = []
    if spheres:
        for a, centre in ((2.5, (4.3, 4.7, 5.1)), (2.0, (8.6, 9.2, 13.4))):
            fluid.addSphere(system.addParticle(4 / 3 * np.pi * a**3), a)
            positions.append(mm.Vec3(*centre))
    else:
        system.addParticle(0.0)
        positions.append(mm.Vec3(0, 0, 0))
    integrator = openmmlb.FibreIntegrator(1.0)
    properties = {"Threads": str(threads)} if platform == "CPU" else {}
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName(platform), properties)
    context.setPositions(positions)
    if spheres:
        context.setVelocities([mm.Vec3(0.02, -0.01, 0.01), mm.Vec3(-0.01, 0.02, 0.015)])
    X = np.indices(n)
    u = np.zeros(n + (3,))
    u[..., 1] = 0.01 * np.sin(2 * np.pi * X[2] / n[2])
    u[..., 2] = 0.01 * np.cos(2 * np.pi * X[1] / n[1])
    fluid.setVelocityField(context, u)
    integrator.step(steps)
    return np.asarray(fluid.getVelocityField(context)), fluid.getKernelVariant(context)


EQUILIBRIA = [openmmlb.LBFluidForce.Linear, openmmlb.LBFluidForce.Quadratic]


@pytest.mark.parametrize("isa", ISAS)
@pytest.mark.parametrize("equilibrium", EQUILIBRIA, ids=["linear", "quadratic"])
@pytest.mark.parametrize("spheres", [False, True], ids=["fluid", "spheres"])
def test_every_build_matches_reference_in_double_precision(isa, equilibrium, spheres, monkeypatch):
    if not _host_runs(isa, monkeypatch):
        pytest.skip("this CPU does not run %s" % isa)
    # nz = 19: vectors with lanes left over and rows that wrap; 32: the aligned path of every width
    for n in ((12, 14, 19), (14, 12, 32)):
        found, variant = _run("CPU", openmmlb.LBFluidForce.Double, equilibrium, spheres, n)
        monkeypatch.delenv("OPENMMLB_CPU_ISA")
        expected, _ = _run("Reference", openmmlb.LBFluidForce.Double, equilibrium, spheres, n)
        monkeypatch.setenv("OPENMMLB_CPU_ISA", isa)
        assert "(%s, " % DESCRIPTIONS[isa] in variant
        assert np.array_equal(found, expected)


@pytest.mark.parametrize("isa", ISAS)
def test_every_build_gives_the_same_on_1_and_2_threads(isa, monkeypatch):
    if not _host_runs(isa, monkeypatch):
        pytest.skip("this CPU does not run %s" % isa)
    n = (16, 16, 64)  # large enough for the threaded sweep
    for precision in (openmmlb.LBFluidForce.Double, openmmlb.LBFluidForce.Single):
        one, _ = _run("CPU", precision, openmmlb.LBFluidForce.Quadratic, True, n, threads=1, steps=41)
        two, variant = _run("CPU", precision, openmmlb.LBFluidForce.Quadratic, True, n, threads=2, steps=41)
        assert "on 2 threads" in variant and np.array_equal(one, two)


@pytest.mark.parametrize("equilibrium", EQUILIBRIA, ids=["linear", "quadratic"])
def test_the_builds_agree_in_single_precision(equilibrium, monkeypatch):
    runs = {}
    for isa in ISAS:
        if _host_runs(isa, monkeypatch):
            runs[isa] = _run("CPU", openmmlb.LBFluidForce.Single, equilibrium, False, (12, 14, 19))[0]
    assert "x86-64" in runs
    for isa, field in runs.items():
        assert np.array_equal(field, runs["x86-64"]), isa


def test_the_widest_build_is_the_default(monkeypatch):
    supported = [isa for isa in ISAS if _host_runs(isa, monkeypatch)]
    monkeypatch.delenv("OPENMMLB_CPU_ISA")
    _, variant = _run("CPU", openmmlb.LBFluidForce.Double, openmmlb.LBFluidForce.Linear, False, (4, 4, 8), steps=1)
    assert "(%s, " % DESCRIPTIONS[supported[0]] in variant


def test_an_unknown_build_is_refused(monkeypatch):
    monkeypatch.setenv("OPENMMLB_CPU_ISA", "avx10")
    with pytest.raises(mm.OpenMMException, match=r"LBFluidForce: OPENMMLB_CPU_ISA = 'avx10' is not an instruction set the CPU "
                                                 r"sweep is built for; use one of avx512, avx2, x86-64 \(this CPU runs .*x86-64\)"):
        _run("CPU", openmmlb.LBFluidForce.Double, openmmlb.LBFluidForce.Linear, False, (4, 4, 8), steps=1)


@pytest.mark.parametrize("threads", ["1", "2"])
def test_the_first_unstable_node_is_named_however_the_threads_share_the_rows(threads):
    """Two nodes driven past Mach 1 in one sweep, in the rows each of two threads sweeps first (which take the
    rest of each other's rows when done): the message names the first in node order, (3, 5, 7), on 1 and 2
    threads. (Which thread sweeps which rows is the scheduler's; that a sweep keeps the first node whatever
    order its rows come in is TestCpuLBFluidForce's testFirstUnstableNodeAcrossCalls.)"""
    n = (32, 24, 24)  # large enough for the threaded sweep
    fluid = openmmlb.LBFluidForce(*n, 1.0)
    fluid.setViscosity(0.1)
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(n[0], 0, 0), mm.Vec3(0, n[1], 0), mm.Vec3(0, 0, n[2]))
    system.addForce(fluid)
    system.addParticle(0.0)
    integrator = openmmlb.FibreIntegrator(1.0)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName("CPU"), {"Threads": threads})
    context.setPositions([mm.Vec3(0, 0, 0)])
    u = np.zeros(n + (3,))
    u[27, 20, 3] = (0.0, 3.0, 0.0)  # the second thread's rows
    u[3, 5, 7] = (2.5, 0.0, 0.0)    # the first thread's
    fluid.setVelocityField(context, u)
    with pytest.raises(mm.OpenMMException, match=r"node \(3, 5, 7\)"):
        integrator.step(1)


def test_a_failed_step_is_undone_from_a_snapshot_copied_on_two_threads():
    """The recovery snapshot's populations are copied on the threads, a block of the in-memory checkpoint each
    (48 x 40 x 40 in double: nine blocks): the fluid driven unstable is restored to the bit, as the same run
    stepped to just before the failed step."""
    import conftest

    def scene():
        fluid = openmmlb.LBFluidForce(48, 40, 40, 1.0)
        fluid.setViscosity(conftest.tau_to_viscosity(0.52))
        fluid.setBodyAcceleration(mm.Vec3(0.02, 0, 0))
        system = conftest.fluid_system(fluid)
        integrator = openmmlb.FibreIntegrator(1.0)
        integrator.setRecoveryInterval(7)  # snapshots along the way, the last one a few steps before the failure
        context = mm.Context(system, integrator, mm.Platform.getPlatformByName("CPU"), {"Threads": "2"})
        context.setPositions([mm.Vec3(0, 0, 0)])
        context._system = system
        return fluid, integrator, context
    assert "the fluid went unstable" in conftest.assert_failed_step_is_undone(scene, 100)
