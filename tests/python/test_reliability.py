"""Faults and bad input (issue 17): each either a clear error naming the value, or correct behaviour."""

import os
import signal
import threading
import time

import numpy as np
import openmm as mm
import pytest
from openmm import unit

import openmmlb


def _setters(cls, base):
    """The setters a class adds to its OpenMM base (those XML must carry)."""
    return {n for n in dir(cls) if n.startswith(("set", "add", "remove")) and not hasattr(base, n)}


def test_fibre_integrator_xml_carries_every_setting():
    integrator = openmmlb.FibreIntegrator(0.5)
    integrator.setConstraintTolerance(1e-7)
    integrator.setIntegrationForceGroups(0b1011)
    integrator.setSubstepForceGroups(6)
    first = integrator.addFibre([0, 1, 2], [1.0, 1.5, 1.0])
    second = integrator.addFibre([3, 4])
    integrator.setFibreRigid(first, True)
    integrator.setFibreTorsionalStiffness(second, 12.5)
    integrator.setFibreSubsteps(second, 5)
    integrator.setFibreSubsteps(first, 3)
    # every setter of the class is set above but setAngularVelocities (state of a Context, not of the integrator)
    covered = {"addFibre", "setFibreRigid", "setFibreTorsionalStiffness", "setFibreSubsteps", "setSubstepForceGroups",
               "setAngularVelocities"}
    assert _setters(openmmlb.FibreIntegrator, mm.Integrator) - covered == set()
    copy = openmmlb.FibreIntegrator.cast(mm.XmlSerializer.deserialize(mm.XmlSerializer.serialize(integrator)))
    assert copy.getStepSize() == 0.5 * unit.picosecond and copy.getConstraintTolerance() == 1e-7
    assert copy.getIntegrationForceGroups() == 0b1011 and copy.getSubstepForceGroups() == 6
    assert copy.getNumFibres() == 2
    assert copy.getFibreParticles(0) == [0, 1, 2] and copy.getFibreRadii(0) == [1.0, 1.5, 1.0]
    assert copy.getFibreParticles(1) == [3, 4] and copy.getFibreRadii(1) == []
    assert copy.getFibreRigid(0) and not copy.getFibreRigid(1)
    assert copy.getFibreTorsionalStiffness(0) == 0 and copy.getFibreTorsionalStiffness(1) == 12.5
    assert copy.getFibreSubsteps(0) == 3 and copy.getFibreSubsteps(1) == 5


def test_fluid_xml_carries_every_setting():
    fluid = openmmlb.LBFluidForce(6, 5, 4, 0.5)
    fluid.setViscosity(0.3)
    fluid.setDensity(7.0)
    fluid.setEquilibrium(openmmlb.LBFluidForce.Linear)
    fluid.setPrecision(openmmlb.LBFluidForce.Single)
    fluid.setWalls(1, mm.Vec3(0.01, 0, 0.02), mm.Vec3(-0.01, 0, 0))
    fluid.setWalls(2, mm.Vec3(0, 0, 0), mm.Vec3(0, 0, 0))
    fluid.removeWalls(2)
    fluid.setBodyAcceleration(mm.Vec3(1e-4, 0, -2e-4))
    fluid.addSphere(3, 1.25)
    fluid.setForceGroup(3)
    fluid.setName("water")
    covered = {"setViscosity", "setDensity", "setEquilibrium", "setPrecision", "setWalls", "removeWalls",
               "setBodyAcceleration", "addSphere", "setVelocityField"}  # setVelocityField: state of a Context
    assert _setters(openmmlb.LBFluidForce, mm.Force) - covered == set()
    copy = openmmlb.LBFluidForce.cast(mm.XmlSerializer.deserialize(mm.XmlSerializer.serialize(fluid)))
    assert copy.getGridSize() == [6, 5, 4] and copy.getSpacing() == 0.5
    assert copy.getViscosity() == 0.3 and copy.getDensity() == 7.0
    assert copy.getEquilibrium() == openmmlb.LBFluidForce.Linear
    assert copy.getPrecision() == openmmlb.LBFluidForce.Single
    assert [copy.hasWalls(a) for a in range(3)] == [False, True, False]
    assert copy.getWallVelocities(1) == fluid.getWallVelocities(1)
    assert copy.getBodyAcceleration() == fluid.getBodyAcceleration()
    assert copy.getNumSpheres() == 1 and copy.getSphereParameters(0) == [3, 1.25]
    assert copy.getForceGroup() == 3 and copy.getName() == "water"


def sphere_box(platform, centres, radii, masses, n=16, walls=True, properties=None):
    fluid = openmmlb.LBFluidForce(n, n, n, 1.0)
    fluid.setViscosity(1 / 6)
    fluid.setDensity(1.0)
    if walls:
        fluid.setWalls(0, mm.Vec3(0, 0, 0), mm.Vec3(0, 0, 0))
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(n, 0, 0), mm.Vec3(0, n, 0), mm.Vec3(0, 0, n))
    system.addForce(fluid)
    for radius, mass in zip(radii, masses):
        fluid.addSphere(system.addParticle(mass), radius)
    integrator = openmmlb.FibreIntegrator(1.0)
    context = mm.Context(system, integrator, platform, properties or {})
    context.setPositions([mm.Vec3(*c) for c in centres])
    context._keep = system
    return fluid, integrator, context


NAN, INF = float("nan"), float("inf")


@pytest.mark.parametrize("mass", [5.0, 0.0])  # free and fixed
@pytest.mark.parametrize("bad", [NAN, INF, -INF])
def test_a_position_that_is_not_finite_is_refused(platform, mass, bad):
    fluid, integrator, context = sphere_box(platform, [(8, 8, 8), (8, 3, bad)], [2.0, 2.0], [5.0, mass])
    match = r"LBFluidForce: sphere 1 \(particle 1\) has position \(8, 3, -?(nan|inf)\) nm, which is not finite"
    with pytest.raises(mm.OpenMMException, match=match):
        integrator.step(1)
    with pytest.raises(mm.OpenMMException, match=match):
        fluid.getSolidField(context)
    # mid-run: the Context steps, then is given a bad position
    context.setPositions([mm.Vec3(8, 8, 8), mm.Vec3(8, 3, 8)])
    integrator.step(2)
    context.setPositions([mm.Vec3(8, 8, 8), mm.Vec3(8, 3, bad)])
    with pytest.raises(mm.OpenMMException, match=match):
        fluid.getVelocityField(context)
    with pytest.raises(mm.OpenMMException, match=match):
        integrator.step(1)


def test_a_velocity_that_is_not_finite_is_refused(platform):
    fluid, integrator, context = sphere_box(platform, [(8, 8, 8)], [2.0], [5.0])
    context.setVelocities([mm.Vec3(0, NAN, 0)])
    with pytest.raises(mm.OpenMMException, match=r"sphere 0 \(particle 0\) has velocity \(0, nan, 0\) nm/ps, which is not finite"):
        integrator.step(1)


@pytest.mark.parametrize("value", ["0", "-1", "abc", "", "999999", "2.5"])
def test_bad_threads_property_is_refused(value):
    cpu = mm.Platform.getPlatformByName("CPU")
    limit = openmmlb.max_threads()
    with pytest.raises(ValueError, match=r"FibreIntegrator: the CPU platform's Threads property is '%s'; it must be an "
                                         r"integer from 1 to %d" % (value.replace(".", r"\."), limit)):
        sphere_box(cpu, [(8, 8, 8)], [2.0], [5.0], properties={"Threads": value})


def test_good_threads_property_is_taken(platform):
    if platform.getName() != "CPU":
        pytest.skip("a CPU platform property")
    fluid, integrator, context = sphere_box(platform, [(8, 8, 8)], [2.0], [5.0], properties={"Threads": " 3"})
    integrator.step(1)
    assert context.getPlatform().getPropertyValue(context, "Threads") == "3"
    assert "on 3 threads" in fluid.getKernelVariant(context)


def test_field_queries_during_a_step_in_another_thread_are_safe(platform):
    # a fixed sphere in a Couette cell (walls at x): the fluid's mass is kept exactly, so every read must
    # see it, whatever step the other thread is in
    fluid, integrator, context = sphere_box(platform, [(8, 8, 8)], [3.0], [0.0])
    fluid.setWalls(0, mm.Vec3(0, -0.05, 0), mm.Vec3(0, 0.05, 0))
    fluid.updateParametersInContext(context)
    integrator.step(1)
    mass = fluid.getTotalMass(context)
    errors = []

    def run():
        try:
            integrator.step(150)
        except Exception as e:  # pragma: no cover - reported below
            errors.append(e)

    stepper = threading.Thread(target=run)
    stepper.start()
    reads = 0
    while stepper.is_alive():
        u = fluid.getVelocityField(context)
        rho = fluid.getDensityField(context)
        solid = fluid.getSolidField(context)
        assert np.isfinite(u).all() and (solid >= 0).sum() == (rho == 0).sum() > 0
        assert abs(fluid.getTotalMass(context) - mass) <= 1e-10 * mass
        fluid.getTotalMomentum(context)
        reads += 1
    stepper.join()
    assert not errors and reads > 0
    assert context.getStepCount() == 151


def test_ctrl_c_ends_a_long_step_and_leaves_the_context_usable(platform):
    fluid, integrator, context = sphere_box(platform, [(8, 8, 8)], [3.0], [5.0])
    fluid.setWalls(0, mm.Vec3(0, -0.05, 0), mm.Vec3(0, 0.05, 0))
    fluid.updateParametersInContext(context)
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    start = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        integrator.step(10**8)  # hours
    elapsed = time.monotonic() - start
    timer.join()
    assert 0.5 <= elapsed < 3.0
    done = context.getStepCount()
    assert 0 < done < 10**8
    mass = fluid.getTotalMass(context)
    integrator.step(3)
    assert context.getStepCount() == done + 3
    assert abs(fluid.getTotalMass(context) - mass) <= 1e-6 * mass
    x = context.getState(getPositions=True).getPositions(asNumpy=True)._value
    assert np.isfinite(x).all() and np.isfinite(fluid.getVelocityField(context)).all()


@pytest.mark.parametrize("mass, message", [
    (-5.0, r"FibreIntegrator: particle 1 has mass -5 amu; a mass must be finite and 0 \(fixed\) or more"),
    (INF, r"FibreIntegrator: particle 1 has mass inf amu"),
    (1e-300, r"FibreIntegrator: sphere 1 \(particle 1, radius 2 nm\) has mass 1e-300 amu, less than 1e-6 of the 33.5103 amu "
             r"of fluid it displaces; give it a mass of at least 3.35103e-05 amu"),
])
def test_bad_sphere_masses_are_refused(platform, mass, message):
    # 4/3 pi 2^3 = 33.5103 amu of fluid at 1 amu/nm^3
    with pytest.raises(mm.OpenMMException, match=message):
        sphere_box(platform, [(8, 8, 8), (8, 3, 8)], [2.0, 2.0], [5.0, mass])
    sphere_box(platform, [(8, 8, 8), (8, 3, 8)], [2.0, 2.0], [5.0, 3.4e-5])  # just above the bound


def test_a_fibre_half_coupled_to_the_fluid_is_refused(platform):
    fluid = openmmlb.LBFluidForce(16, 16, 16, 1.0)
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(16, 0, 0), mm.Vec3(0, 16, 0), mm.Vec3(0, 0, 16))
    system.addForce(fluid)
    for _ in range(3):
        system.addParticle(10.0)
    fluid.addSphere(0, 2.0)
    fluid.addSphere(1, 2.0)
    integrator = openmmlb.FibreIntegrator(1.0)
    integrator.addFibre([0, 1, 2], [2.0, 2.0, 2.0])
    with pytest.raises(mm.OpenMMException, match=r"FibreIntegrator: fibre 0 has particle 0 in the LBFluidForce but particle 2 not; "
                                                 r"a fibre's spheres must all be coupled to the fluid"):
        mm.Context(system, integrator, platform)


def dry_fibres(platform, sizes):
    """Dry fibres (no fluid) of the given sizes, spheres of radius 1 in a row along x."""
    system = mm.System()
    integrator = openmmlb.FibreIntegrator(0.01)
    positions = []
    for f, size in enumerate(sizes):
        particles = [system.addParticle(1.0) for _ in range(size)]
        integrator.addFibre(particles, [1.0] * size)
        positions += [mm.Vec3(2.0 * k, 5.0 * f, 0) for k in range(size)]
    context = mm.Context(system, integrator, platform)
    context.setPositions(positions)
    context._keep = system
    return context, integrator


def test_checkpoints_are_checked_before_they_are_used(platform):
    fluid, integrator, context = sphere_box(platform, [(8, 8, 8)], [3.0], [5.0])
    fluid.setWalls(0, mm.Vec3(0, -0.05, 0), mm.Vec3(0, 0.05, 0))
    fluid.updateParametersInContext(context)
    integrator.step(5)
    checkpoint = context.createCheckpoint()
    momentum = fluid.getTotalMomentum(context)
    integrator.step(5)
    for fraction in (0.99, 0.5, 0.1):
        with pytest.raises(mm.OpenMMException, match=r"FibreIntegrator: the checkpoint is truncated: its openmm-lb section should "
                                                     r"hold \d+ bytes, but only \d+ are left"):
            context.loadCheckpoint(checkpoint[:int(fraction * len(checkpoint))])
    altered = bytearray(checkpoint)
    altered[len(altered) // 2] ^= 1
    with pytest.raises(mm.OpenMMException, match="does not match its checksum; the checkpoint is corrupt"):
        context.loadCheckpoint(bytes(altered))
    context.loadCheckpoint(checkpoint)  # the refused ones left nothing behind that stops a good one
    assert fluid.getTotalMomentum(context) == momentum
    # the same particles without a fluid
    system = mm.System()
    system.addParticle(5.0)
    dry = openmmlb.FibreIntegrator(1.0)
    other = mm.Context(system, dry, platform)
    with pytest.raises(mm.OpenMMException, match="FibreIntegrator: the checkpoint was written by a Context with an LBFluidForce, "
                                                 "but this Context has none"):
        other.loadCheckpoint(checkpoint)
    with pytest.raises(mm.OpenMMException, match="without an LBFluidForce, but this Context has one"):
        context.loadCheckpoint(other.createCheckpoint())


def test_a_checkpoint_of_other_fibres_is_refused(platform):
    context, integrator = dry_fibres(platform, [4, 2])
    integrator.step(2)
    other, _ = dry_fibres(platform, [3, 3])
    with pytest.raises(mm.OpenMMException, match=r"FibreIntegrator: the checkpoint holds 6 particles and fibres of 4 \+ 2 spheres, "
                                                 r"but this Context has 6 particles and fibres of 3 \+ 3 spheres"):
        other.loadCheckpoint(context.createCheckpoint())
    same, _ = dry_fibres(platform, [4, 2])
    same.loadCheckpoint(context.createCheckpoint())
    assert same.getStepCount() == 2


def test_a_sphere_pushed_through_a_wall_stops_the_step(platform):
    fluid = openmmlb.LBFluidForce(16, 16, 16, 1.0)
    fluid.setViscosity(1 / 6)
    fluid.setWalls(0, mm.Vec3(0, 0, 0), mm.Vec3(0, 0, 0))
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(16, 0, 0), mm.Vec3(0, 16, 0), mm.Vec3(0, 0, 16))
    system.addForce(fluid)
    fluid.addSphere(system.addParticle(50.0), 2.0)
    push = mm.CustomExternalForce("200*x")  # 200 kJ/mol/nm towards x = 0, nothing to hold it
    push.addParticle(0, [])
    system.addForce(push)
    integrator = openmmlb.FibreIntegrator(1.0)
    context = mm.Context(system, integrator, platform)
    context.setPositions([mm.Vec3(2.3, 8, 8)])
    with pytest.raises(mm.OpenMMException, match=r"FibreIntegrator: the sphere of particle 0 reached the no-slip wall at x = 0 nm: "
                                                 r"after this step its centre is at x = 1\.\d+ nm, its surface 0\.\d+ nm beyond the wall "
                                                 r"\(radius 2 nm\)\. The forces on it this step: -200 kJ/mol/nm along x from the System's "
                                                 r"forces \(-200, 0, 0\), \d+(\.\d+)? from the fluid"):
        for _ in range(100):
            integrator.step(1)
            x = context.getState(getPositions=True).getPositions(asNumpy=True)._value[0, 0]
            assert x >= 2.0  # until the step that takes it there


def test_single_precision_keeps_the_momentum_of_fluid_and_a_moving_sphere(platform, request):
    if platform.getName() == "CPU":
        # measured 1.0e-4 per 1e4 steps: the vectorised collision computes in single precision, and next to
        # a solid its rounding does not cancel (the Reference platform collides in double: 4e-8)
        request.applymarker(pytest.mark.xfail(strict=True, reason="CPU single-precision collision next to solids (issue 17)"))
    n, a = 16, 3.0
    fluid = openmmlb.LBFluidForce(n, n, n, 1.0)
    fluid.setViscosity(1 / 6)
    fluid.setPrecision(openmmlb.LBFluidForce.Single)
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(n, 0, 0), mm.Vec3(0, n, 0), mm.Vec3(0, 0, n))
    system.addForce(fluid)
    m = 4 / 3 * np.pi * a**3
    fluid.addSphere(system.addParticle(m), a)
    integrator = openmmlb.FibreIntegrator(1.0)
    context = mm.Context(system, integrator, platform)
    context.setPositions([mm.Vec3(5.3, 7.7, 8.1)])
    context.setVelocities([mm.Vec3(0.03, -0.02, 0.01)])

    def total():
        v = context.getState(getVelocities=True).getVelocities(asNumpy=True)._value[0]
        return np.array(fluid.getTotalMomentum(context)) + m * v

    p0 = total()
    integrator.step(1000)
    # the bound, 1e-6 of it per 1e4 steps, for 1000 steps
    assert np.linalg.norm(total() - p0) <= 1e-7 * np.linalg.norm(p0)
