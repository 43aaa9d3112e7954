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
import conftest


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
    integrator.setRecoveryInterval(7)
    # every setter of the class is set above but setAngularVelocities (state of a Context, not of the integrator)
    covered = {"addFibre", "setFibreRigid", "setFibreTorsionalStiffness", "setFibreSubsteps", "setSubstepForceGroups",
               "setRecoveryInterval", "setAngularVelocities"}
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
    assert copy.getRecoveryInterval() == 7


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
    return conftest.sphere_box(platform, centres, radii, masses, walls=walls, n=n, properties=properties)


NAN, INF = float("nan"), float("inf")


@pytest.mark.device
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


@pytest.mark.device
def test_a_velocity_that_is_not_finite_is_refused(platform):
    fluid, integrator, context = sphere_box(platform, [(8, 8, 8)], [2.0], [5.0])
    context.setVelocities([mm.Vec3(0, NAN, 0)])
    with pytest.raises(mm.OpenMMException, match=r"sphere 0 \(particle 0\) has velocity \(0, nan, 0\) nm/ps, which is not finite"):
        integrator.step(1)


@pytest.mark.parametrize("value", ["0", "-1", "abc", "", "999999", "2.5"])
def test_bad_threads_property_is_refused(value):
    cpu = mm.Platform.getPlatformByName("CPU")
    limit = openmmlb.maxThreads()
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


def test_get_state_during_a_step_in_another_thread_leaves_the_run_alone(platform):
    # getState(getForces/getEnergy) evaluates the bending forces into the force array the step is using;
    # measured before it waited for the step: positions off by 9e-11 (Reference) and 6e-7 nm (CPU) after 100 steps
    from test_stiff_fibres import couette_fibre
    final = []
    for watched in (False, True):
        fluid, integrator, context = couette_fibre(platform, 37.5, 37.5 / 2.6)
        stepper = threading.Thread(target=integrator.step, args=(100,))
        stepper.start()
        reads = 0
        while watched and stepper.is_alive():
            state = context.getState(getPositions=True, getVelocities=True, getForces=True, getEnergy=True)
            assert np.isfinite(state.getForces(asNumpy=True)._value).all()
            reads += 1
        stepper.join()
        assert reads > 0 or not watched
        final.append(context.getState(getPositions=True, getVelocities=True))
    assert np.array_equal(final[0].getPositions(asNumpy=True)._value, final[1].getPositions(asNumpy=True)._value)
    assert np.array_equal(final[0].getVelocities(asNumpy=True)._value, final[1].getVelocities(asNumpy=True)._value)


def test_ctrl_c_ends_a_long_step_and_leaves_the_context_usable(platform):
    fluid, integrator, context = sphere_box(platform, [(8, 8, 8)], [3.0], [5.0])
    fluid.setWalls(0, mm.Vec3(0, -0.05, 0), mm.Vec3(0, 0.05, 0))
    fluid.updateParametersInContext(context)
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    # Python's own handler, even where the shell started the tests with SIGINT ignored (a background job
    # without job control), which would otherwise leave this step running for hours
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    start = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            integrator.step(10**8)  # hours
    finally:
        signal.signal(signal.SIGINT, previous)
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


@pytest.mark.device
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


def _pushed_sphere(platform, push=200.0, interval=None):
    """A sphere 0.3 nm from a no-slip wall, pushed into it by a global parameter's force (kJ/mol/nm)."""
    fluid = openmmlb.LBFluidForce(16, 16, 16, 1.0)
    fluid.setViscosity(1 / 6)
    fluid.setWalls(0, mm.Vec3(0, 0.02, 0), mm.Vec3(0, 0, 0))
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(16, 0, 0), mm.Vec3(0, 16, 0), mm.Vec3(0, 0, 16))
    system.addForce(fluid)
    fluid.addSphere(system.addParticle(50.0), 2.0)
    force = mm.CustomExternalForce("push*x")
    force.addGlobalParameter("push", push)
    force.addParticle(0, [])
    system.addForce(force)
    integrator = openmmlb.FibreIntegrator(1.0)
    if interval is not None:
        integrator.setRecoveryInterval(interval)
    context = mm.Context(system, integrator, platform)
    context.setPositions([mm.Vec3(2.3, 8, 8)])
    context._keep = system
    return fluid, integrator, context


@pytest.mark.parametrize("interval", [1, 3, 100])
def test_a_failed_step_leaves_the_context_as_it_was_before_it(platform, interval):
    message = conftest.assert_failed_step_is_undone(lambda: _pushed_sphere(platform, interval=interval), 100)
    assert "reached the no-slip wall at x = 0 nm" in message
    # and the Context goes on once the push is gone
    fluid, integrator, context = _pushed_sphere(platform, interval=interval)
    with pytest.raises(mm.OpenMMException):
        integrator.step(100)
    failed = context.getStepCount()
    context.setParameter("push", 0.0)
    integrator.step(5)
    assert context.getStepCount() == failed + 5
    assert np.isfinite(fluid.getVelocityField(context)).all()


def test_a_failed_step_without_recovery_says_the_context_holds_the_failed_step(platform):
    fluid, integrator, context = _pushed_sphere(platform, interval=0)
    with pytest.raises(mm.OpenMMException, match=r"The Context holds what the failed step left \(recovery is off, "
                                                 r"setRecoveryInterval\(0\)\); load a checkpoint to go on"):
        integrator.step(100)
    with pytest.raises(mm.OpenMMException, match=r"FibreIntegrator::setRecoveryInterval: steps = -1 is not allowed"):
        integrator.setRecoveryInterval(-1)


def _pushed_by_a_particle_parameter(platform, steps):
    fluid, integrator, context = _pushed_sphere(platform, push=0.0, interval=100)
    force = mm.CustomExternalForce("k*x")
    force.addPerParticleParameter("k")
    force.addParticle(0, [10.0])
    context._keep.addForce(force)
    context.reinitialize(preserveState=True)
    integrator.step(steps)
    force.setParticleParameters(0, 0, [200.0])
    force.updateParametersInContext(context)
    return fluid, integrator, context


def test_a_failed_step_after_a_force_changed_its_parameters_is_undone_too(platform):
    # the change comes after the recovery checkpoint; the failed step must be undone with the new
    # parameters, not by repeating the steps since the checkpoint with the old ones
    message = conftest.assert_failed_step_is_undone(lambda: _pushed_by_a_particle_parameter(platform, 3), 100)
    assert "reached the no-slip wall" in message


def test_single_precision_keeps_the_momentum_of_fluid_and_a_moving_sphere(platform):
    # The CPU platform's float collision once drifted 9.4e-6 per 1000 steps here: 3 w_q c.m with the rounded
    # weights gives a node (1 + 9.5e-9) of its momentum every step, and the bulk holds the net momentum.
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


@pytest.mark.parametrize("equilibrium, acceleration, walls, threads", [
    ("Quadratic", (0, 0, 0), False, 1), ("Linear", (2e-5, -1e-5, 0), False, 2), ("Quadratic", (1e-5, 0, 0), True, 2)])
def test_cpu_single_precision_with_spheres_is_reference_bit_for_bit(equilibrium, acceleration, walls, threads):
    # with spheres the CPU collides single-precision populations in double and rounds once, as Reference does
    n = (12, 14, 19)  # 19 along z: vectors with lanes left over and rows that wrap
    fields, positions = [], []
    for name, properties in (("Reference", {}), ("CPU", {"Threads": str(threads)})):
        fluid = openmmlb.LBFluidForce(*n, 1.0)
        fluid.setViscosity(0.1)
        fluid.setPrecision(openmmlb.LBFluidForce.Single)
        fluid.setEquilibrium(getattr(openmmlb.LBFluidForce, equilibrium))
        fluid.setBodyAcceleration(mm.Vec3(*acceleration))
        if walls:
            fluid.setWalls(1, mm.Vec3(0, 0, 0), mm.Vec3(0.01, 0, 0))
        system = mm.System()
        system.setDefaultPeriodicBoxVectors(mm.Vec3(n[0], 0, 0), mm.Vec3(0, n[1], 0), mm.Vec3(0, 0, n[2]))
        system.addForce(fluid)
        for a in (2.5, 2.0):
            fluid.addSphere(system.addParticle(4 / 3 * np.pi * a**3), a)
        integrator = openmmlb.FibreIntegrator(1.0)
        context = mm.Context(system, integrator, mm.Platform.getPlatformByName(name), properties)
        context.setPositions([mm.Vec3(3.3, 4.7, 5.1), mm.Vec3(8.6, 9.2, 13.4)])
        context.setVelocities([mm.Vec3(0.03, -0.02, 0.01), mm.Vec3(-0.01, 0.02, 0.03)])
        integrator.step(201)
        fields.append(np.asarray(fluid.getVelocityField(context)))
        positions.append(context.getState(getPositions=True).getPositions(asNumpy=True)._value)
        assert "collisions in double" in fluid.getKernelVariant(context) or name == "Reference"
    assert np.array_equal(fields[0], fields[1]) and np.array_equal(positions[0], positions[1])


# ---- messages, reporters, packaging -------------------------------------------------------------

def two_spheres(platform, walls=None):
    system, fluid, integrator = openmmlb.fluidBox((16, 16, 16), tau=1.0, wall_speed=walls)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    builder.addSphere((5, 8, 8), 4.0, 1.0)
    builder.addSphere((11, 8, 8), 4.0, 1.0)
    context = mm.Context(system, integrator, platform)
    context._keep = (system, builder)
    return context, integrator, builder


def test_a_query_or_step_before_set_positions_says_so(platform):
    context, integrator, builder = two_spheres(platform)
    fluid = openmmlb.LBFluidForce.cast(context.getSystem().getForce(0))
    for query in (fluid.getSolidField, fluid.getVelocityField):  # these build the solid map
        with pytest.raises(mm.OpenMMException, match=r"LBFluidForce: every particle is at \(0, 0, 0\): the positions were not "
                                                     r"set; call context.setPositions\(\)"):
            query(context)
    # the step's own check (OpenMM's force pass, which would say "Particle positions have not been
    # set", is skipped when the integrator evaluates every force itself)
    with pytest.raises(mm.OpenMMException, match=r"every particle is at \(0, 0, 0\): the positions were not set; call "
                                                 r"context.setPositions\(\).*The Context is as it was before this step"):
        integrator.step(1)
    context.setPositions(builder.getPositions())
    integrator.step(1)  # and then it runs
    assert (fluid.getSolidField(context) >= 0).sum() > 0


def test_a_fluid_only_system_needs_a_particle_and_says_so(platform):
    system, fluid, integrator = openmmlb.fluidBox((8, 8, 8), tau=1.0)
    with pytest.raises(ValueError, match=r"LBFluidForce: the System holds the fluid but no particle.*system.addParticle\(0\)"):
        mm.Context(system, integrator, platform)
    system.addParticle(0.0)
    mm.Context(system, integrator, platform)


def test_platforms_without_kernels_are_named(monkeypatch):
    others = [mm.Platform.getPlatform(i) for i in range(mm.Platform.getNumPlatforms())
              if mm.Platform.getPlatform(i).getName() not in ("Reference", "CPU")]
    if not others:
        pytest.skip("OpenMM has no platform here beyond Reference and CPU")
    # where openmm-lb's kernels for it are loaded (OpenCL), pretend they are not
    monkeypatch.setattr(openmmlb, "platformNames", lambda: ["Reference", "CPU"])
    system, fluid, integrator = openmmlb.fluidBox((8, 8, 8), tau=1.0)
    system.addParticle(0.0)
    with pytest.raises(mm.OpenMMException, match=r"openmm-lb has kernels for the Reference, CPU platforms here, not %s"
                       % others[0].getName()):
        mm.Context(system, integrator, others[0])


def test_relaxation_time_is_eq_12():
    fluid = openmmlb.LBFluidForce(8, 8, 8, 2.0)
    fluid.setViscosity(0.3)
    # tau = 1/2 + 3 nu dt/dx^2
    assert fluid.getRelaxationTime(0.5) == pytest.approx(0.5 + 3 * 0.3 * 0.5 / 4, rel=1e-15)
    assert fluid.getRelaxationTime(500 * unit.femtosecond) == pytest.approx(0.5 + 3 * 0.3 * 0.5 / 4, rel=1e-15)
    with pytest.raises(mm.OpenMMException, match=r"tau = 1/2 \+ 3 nu dt/dx\^2 = 0.5001.*at least 0.51"):
        fluid.getRelaxationTime(1e-4 * 4 / (3 * 0.3))  # tau = 0.5001
    with pytest.raises(mm.OpenMMException, match=r"getRelaxationTime: stepSize = -1 ps is not allowed"):
        fluid.getRelaxationTime(-1.0)


def test_the_python_nu_tau_conversion_is_the_forces():
    # units.relaxationTime and viscosityFromTau against LBFluidForce.getRelaxationTime (C++)
    for spacing, step, nu in ((1.0, 1.0, 1 / 6), (2.0, 0.5, 0.3), (0.25, 0.01, 0.7)):
        fluid = openmmlb.LBFluidForce(8, 8, 8, spacing)
        fluid.setViscosity(nu)
        tau = fluid.getRelaxationTime(step)
        assert openmmlb.units.relaxationTime(nu, spacing, step) == pytest.approx(tau, rel=1e-14)
        assert openmmlb.units.viscosityFromTau(tau, spacing, step) == pytest.approx(nu, rel=1e-14)
    assert openmmlb.units.viscosityFromTau(1.0) == pytest.approx(1 / 6, rel=1e-15)


def test_a_scene_in_the_stability_maps_wrong_region_warns(platform, recwarn):
    # Quadratic equilibrium, walls at 0.1 dx/dt, tau = 0.52: U dx/nu = 0.1/(0.02/3) = 15 > 3 (the map's
    # spurious steady flows); at tau = 1 and 0.05 it is 0.3: no warning.
    for tau, speed, warns in ((0.52, 0.1, True), (1.0, 0.05, False)):
        system, fluid, integrator = openmmlb.fluidBox((8, 8, 8), tau=tau, wall_speed=speed)
        system.addParticle(0.0)
        recwarn.clear()
        mm.Context(system, integrator, platform)
        messages = [str(w.message) for w in recwarn if issubclass(w.category, RuntimeWarning)]
        assert bool(messages) == warns, messages
        if warns:
            assert "grid Reynolds number U dx/nu = 15" in messages[0] and "tau = 0.52" in messages[0]


def test_xml_state_is_refused_for_a_fluid(platform, tmp_path):
    from openmm import app
    context, integrator, builder = two_spheres(platform)
    simulation = app.Simulation(builder.topology, context.getSystem(), openmmlb.FibreIntegrator(1.0), platform)
    simulation.context.setPositions(builder.getPositions())
    for call in (lambda: simulation.saveState(str(tmp_path / "s.xml")), lambda: simulation.loadState(str(tmp_path / "s.xml"))):
        with pytest.raises(mm.OpenMMException, match=r"LBFluidForce: Simulation.(save|load)State uses OpenMM's XML State.*saveCheckpoint"):
            call()
    simulation.saveCheckpoint(str(tmp_path / "s.chk"))  # what to use instead
    simulation.loadCheckpoint(str(tmp_path / "s.chk"))


@pytest.mark.parametrize("interval", [0, -5, 2.5, "10"])
def test_reporter_intervals_are_checked(tmp_path, interval):
    fluid = openmmlb.LBFluidForce(4, 4, 4, 1.0)
    for make in (lambda: openmmlb.FibreReporter(str(tmp_path / "f.csv"), interval, []),
                 lambda: openmmlb.FlowFieldReporter(str(tmp_path / "flow"), interval, fluid)):
        with pytest.raises(ValueError, match=r"reportInterval = %s is not allowed: it must be a whole number of steps, 1 or more"
                           % repr(interval).replace(".", r"\.")):
            make()


def sheared_fibre_simulation(platform, angle_deg):
    from openmm import app
    system, fluid, integrator = openmmlb.fluidBox((16, 24, 16), tau=1.0, wall_speed=0.01)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    axis = (np.cos(np.radians(angle_deg)), np.sin(np.radians(angle_deg)), 0.0)
    builder.addFibre(3, 3.0, np.array([8, 12, 8]) - 3.0 * np.array(axis), axis, 1.0, 37.5)
    simulation = app.Simulation(builder.topology, system, integrator, platform)
    simulation.context.setPositions(builder.getPositions())
    return simulation, builder, fluid


def test_reporters_append_across_a_restart(platform, tmp_path):
    csv, prefix = str(tmp_path / "fibres.csv"), str(tmp_path / "flow")
    # A fibre at -170 degrees whose history (another run's rows) had unwrapped its angle to 190.
    simulation, builder, fluid = sheared_fibre_simulation(platform, -170.0)
    with open(csv, "w") as f:
        f.write(",".join(openmmlb.FibreReporter.COLUMNS) + "\n0,0,190.0,1.0,0,0,0\n")
    reporter = openmmlb.FibreReporter(csv, 5, builder, append=True)
    simulation.reporters.append(reporter)
    simulation.reporters.append(openmmlb.FlowFieldReporter(prefix, 5, fluid))
    simulation.step(10)
    checkpoint = simulation.context.createCheckpoint()
    simulation.step(10)
    simulation.reporters.clear()
    with open(csv) as f:
        lines = f.read().splitlines()
    assert lines[0] == ",".join(openmmlb.FibreReporter.COLUMNS) and lines[1].startswith("0,0,190.0")  # kept
    angles = [float(line.split(",")[2]) for line in lines[1:]]
    assert len(angles) == 5 and max(abs(a - 190) for a in angles) < 5  # continued from 190, not -170
    # Restart from the checkpoint at step 10: the .pvd keeps steps 5 and 10 and the new 15 and 20.
    simulation.context.loadCheckpoint(checkpoint)
    simulation.currentStep = 10
    simulation.reporters.append(openmmlb.FlowFieldReporter(prefix, 5, fluid, append=True))
    simulation.step(10)
    import xml.etree.ElementTree as ET
    files = [d.get("file") for d in ET.parse(prefix + ".pvd").getroot().iter("DataSet")]
    assert files == ["flow_000005.vti", "flow_000010.vti", "flow_000015.vti", "flow_000020.vti"]


def test_the_package_depends_on_what_it_imports():
    # Every third-party module imported anywhere in python/openmmlb is a dependency of the package
    # (pip install . alone runs the cases and the analysis).
    import ast
    import re
    import sys
    root = os.path.join(os.path.dirname(__file__), "..", "..")
    package = os.path.join(root, "python", "openmmlb")
    imported = set()
    for folder, _, files in os.walk(package):
        for name in files:
            if name.endswith(".py"):
                with open(os.path.join(folder, name)) as f:
                    for node in ast.walk(ast.parse(f.read())):
                        if isinstance(node, ast.Import):
                            imported.update(a.name.split(".")[0] for a in node.names)
                        elif isinstance(node, ast.ImportFrom) and node.level == 0:
                            imported.add(node.module.split(".")[0])
    third_party = {m for m in imported if m not in sys.stdlib_module_names and m != "openmmlb"}
    with open(os.path.join(root, "pyproject.toml")) as f:
        declared = re.search(r"^dependencies = \[(.*?)\]", f.read(), re.M | re.S).group(1)
    names = {re.split(r"[<>=!~ \[]", d.strip().strip('"'))[0] for d in declared.split(",") if d.strip()}
    # Dask is the cluster extra's: only --workers and --scheduler import it (test_sweeps.py checks that
    # the cases run without it and that those flags then name the extra)
    assert third_party - {"distributed"} <= names, third_party - names
    assert {"matplotlib", "scipy"} <= third_party  # the check sees the imports it is about


def test_the_pair_repulsion_follows_update_parameters_in_context(platform):
    # the integrator evaluates the pair repulsion itself from the Force's parameters; switching the
    # spheres off with updateParametersInContext after a step must act as K = 0 does
    def run(mode):
        system, fluid, integrator = openmmlb.fluidBox((24, 24, 24), tau=1.0)
        builder = openmmlb.FibreBuilder(system, integrator, fluid)
        builder.addSphere((10, 12, 12), 6.0, 1.0)
        builder.addSphere((16.6, 12, 12), 6.0, 1.0)  # 0.6 nm apart: the repulsion pushes them
        context = mm.Context(system, integrator, platform)
        context.setPositions(builder.getPositions())
        integrator.step(2)
        if mode == "off by update":
            force = next(system.getForce(i) for i in range(system.getNumForces()) if system.getForce(i).getName() == "FibreRepulsion")
            for p in range(2):
                radius, _ = force.getParticleParameters(p)
                force.setParticleParameters(p, [radius, 0.0])
            force.updateParametersInContext(context)
        elif mode == "K = 0":
            context.setParameter("lb_repulsion_K", 0.0)
        integrator.step(30)
        return context.getState(getPositions=True).getPositions(asNumpy=True)._value

    on, updated, zero = run("on"), run("off by update"), run("K = 0")
    assert np.array_equal(updated, zero)
    assert np.abs(on - zero).max() > 1e-3
