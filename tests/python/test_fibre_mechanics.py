"""Fibre mechanics against independent numbers: torsion waves on a chain (normal modes of coupled
rotors, leap-frog's dispersion), energy conservation with torsion on a bent chain, held forces over
substeps (momentum F t), unequal spheres (bond lengths, no-slip, momenta), checkpoints, and the
wall repulsion of eq. 18 at both walls."""

import numpy as np
import openmm as mm
import pytest

import openmmlb

BOX = (mm.Vec3(100, 0, 0), mm.Vec3(0, 100, 0), mm.Vec3(0, 0, 100))


def dry_chain(platform, radii, h, torsion=0.0, positions=None):
    """A dry fibre (no fluid, no forces) of touching spheres of density 1 along x; (context, integrator, system)."""
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(*BOX)
    for a in radii:
        system.addParticle(np.pi * (2 * a) ** 3 / 6)
    integrator = openmmlb.FibreIntegrator(h)
    fibre = integrator.addFibre(list(range(len(radii))), list(radii))
    if torsion:
        integrator.setFibreTorsionalStiffness(fibre, torsion)
    integrator.setFibreSubsteps(fibre, 1)
    if positions is None:
        x = np.concatenate([[0.0], np.cumsum(np.add(radii[:-1], radii[1:]))])
        positions = [mm.Vec3(xi, 0, 0) for xi in x]
    context = mm.Context(system, integrator, platform)
    context.setPositions(positions)
    context._keep = system
    return context, integrator, system


def dry_bent_fibre(platform, h, n=5, diameter=2.0, rest_angle=0.6, young=1.0, shear=1.0, substeps=1, seed=1, extra=None):
    """A dry planar arc of n spheres (FibreBuilder: bending at its rest shape, torsion k_t = G pi a^3/4,
    plus the force extra if given) with random spins; (context, integrator, system, fibre)."""
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(*BOX)
    integrator = openmmlb.FibreIntegrator(h)
    builder = openmmlb.FibreBuilder(system, integrator, None, repulsion_strength=1.0)
    fibre = builder.addFibre(n, diameter, (0, 0, 0), (1, 0, 0), 1.0, young, shear_modulus=shear,
                              rest_angle=rest_angle, bend_toward=(0, 1, 0))
    integrator.setFibreSubsteps(fibre.index, substeps)
    if extra is not None:
        system.addForce(extra)
    context = mm.Context(system, integrator, platform)
    context.setPositions(builder.getPositions())
    rng = np.random.default_rng(seed)
    integrator.setAngularVelocities([mm.Vec3(*rng.normal(0, 0.05, 3)) for _ in range(n)])
    context._keep = (system, builder)
    return context, integrator, system, fibre


def spins(integrator):
    return np.array([[w.x, w.y, w.z] for w in integrator.getAngularVelocities()])


def test_torsion_waves_on_a_straight_chain_are_the_normal_modes_of_coupled_rotors(platform):
    # N equal rotors I coupled by N - 1 springs k_t (free ends) have the modes
    # Omega_k ~ cos(n pi (k + 1/2)/N), omega_n = 2 sqrt(k_t/I) sin(n pi/(2N)), n = 1..N-1; leap-frog at
    # step h oscillates at W with sin(W h/2) = omega h/2, so the twists obey
    # phi(t+h) + phi(t-h) = 2 cos(W h) phi(t) exactly. Spins about the chain axis only: no slip at the
    # contacts, so the constraints carry nothing. Measured: W matches to 4e-16 and the other modes stay
    # below 1e-15 of the amplitude (round-off); leap-frog's W differs from omega by 0.4% to 2.3% here.
    N, a, h, kt = 5, 1.0, 0.5, 1.0
    inertia = 0.4 * (np.pi * (2 * a) ** 3 / 6) * a ** 2  # (2/5) m a^2
    k = np.arange(N)
    for n in range(1, N):
        context, integrator, _ = dry_chain(platform, [a] * N, h, torsion=kt)
        shape = np.cos(n * np.pi * (k + 0.5) / N)
        integrator.setAngularVelocities([mm.Vec3(1e-3 * s, 0, 0) for s in shape])
        twists = []
        for _ in range(120):
            integrator.step(1)
            twists.append(list(integrator.getFibreTwists(0)))
        twists = np.array(twists)
        mode = np.diff(shape) / np.linalg.norm(np.diff(shape))  # the twist shape of mode n
        c = twists @ mode
        cos_wh = np.sum((c[2:] + c[:-2]) * c[1:-1]) / (2 * np.sum(c[1:-1] ** 2))
        omega = 2 * np.sqrt(kt / inertia) * np.sin(n * np.pi / (2 * N))
        assert np.arccos(cos_wh) / h == pytest.approx(2 * np.arcsin(omega * h / 2) / h, rel=1e-13)
        assert np.abs(twists - np.outer(c, mode)).max() < 1e-13 * np.abs(c).max()
        assert np.abs(c).max() > 1e-5  # it did oscillate (amplitude ~ 1e-3 |dOmega|/W)


def bent_chain_energy_spread(platform, h, T=40.0):
    """For a dry bent, spinning fibre over T: (max - min)/mean of E = kinetic + bending + repulsion +
    (k_t/2) sum phi^2 (the kinetic part from the mean of the half-step velocities), and the worst
    |phi_j(t+h) - phi_j(t) - h (Omega_j+1 - Omega_j).e_j| relative to the largest increment, e_j the
    bond's mid-step direction (R_j+1 - R_j at t and t+h, summed and normalised)."""
    context, integrator, system, fibre = dry_bent_fibre(platform, h)
    m = system.getParticleMass(0)._value
    inertia = 0.4 * m * fibre.radius ** 2
    kt = fibre.torsional_stiffness
    integrator.step(1)  # the first step projects the random spins onto the constraints
    energies, twist, worst, change = [], 0.0, 0.0, 0.0
    for _ in range(int(round(T / h / 4))):
        before = context.getState(getPositions=True, getVelocities=True, getEnergy=True)
        w1, phi = spins(integrator), np.array(integrator.getFibreTwists(0))
        integrator.step(1)
        after = context.getState(getPositions=True, getVelocities=True)
        w2, phi2 = spins(integrator), np.array(integrator.getFibreTwists(0))
        v = 0.5 * (before.getVelocities(asNumpy=True)._value + after.getVelocities(asNumpy=True)._value)
        w = 0.5 * (w1 + w2)
        kinetic = 0.5 * m * np.sum(v * v) + 0.5 * inertia * np.sum(w * w)
        energies.append(kinetic + before.getPotentialEnergy()._value + 0.5 * kt * np.sum(phi ** 2))
        twist = max(twist, 0.5 * kt * np.sum(phi ** 2) / energies[-1])
        e = np.diff(before.getPositions(asNumpy=True)._value, axis=0) + np.diff(after.getPositions(asNumpy=True)._value, axis=0)
        e /= np.linalg.norm(e, axis=1)[:, None]
        increment = h * np.sum(np.diff(w2, axis=0) * e, axis=1)
        # at once: a twist measured about another axis makes the fibre run away before the end
        assert np.abs(phi2 - phi - increment).max() < 1e-13 * np.abs(increment).max()
        worst = max(worst, np.abs(phi2 - phi - increment).max())
        change = max(change, np.abs(increment).max())
        integrator.step(3)
    assert twist > 0.2  # torsion holds a good part of the energy at times
    energies = np.array(energies)
    return (energies.max() - energies.min()) / energies.mean(), worst / change


def test_torsion_on_a_bent_chain_conserves_energy_and_twists_about_each_bond(platform):
    # The torque of eq. 6 on sphere j+1, -k_t phi_j e_j (and the opposite on j), does work
    # -k_t phi_j (Omega_j+1 - Omega_j).e_j = -d/dt (k_t/2) phi_j^2 when each twist grows with the relative
    # spin about its own bond (docs/method.md, Fibres); the constraints do none. So kinetic (translation +
    # (1/2) I Omega^2, I = (2/5) m a^2) + bending + (k_t/2) sum phi^2 is conserved up to leap-frog's
    # O(h^2) error. A bent arc (0.6 rad per joint, held by bending at its rest shape) tells each bond's
    # axis apart: the first bond's axis is off by 60% of the increment here.
    # Measured: spread 0.023 at h = 0.5 ps (omega h = 0.68), 0.0058 at h = 0.25 (ratio 3.98); the twist
    # increments match h dOmega.e_j to 2e-16 of the largest (round-off; bound 1e-13 with room).
    coarse, kinematics_coarse = bent_chain_energy_spread(platform, 0.5)
    fine, kinematics_fine = bent_chain_energy_spread(platform, 0.25)
    assert max(kinematics_coarse, kinematics_fine) < 1e-13
    assert coarse < 0.07  # 3x measured
    assert fine < coarse / 3  # second order: 3.98 measured


def test_held_force_gives_momentum_f_t_with_substeps(platform):
    # A constant external force on each sphere (a group outside setSubstepForceGroups, held over the
    # LB step) on a dry bent fibre with k substeps: the bending, repulsion and constraint forces are
    # internal (they sum to zero), so the momentum from rest is sum(F) t exactly, to round-off, at any k
    # (forces held in the first substep only would give sum(F) t/k). Measured: 1e-16 of sum |F| t.
    rng = np.random.default_rng(4)
    F = rng.normal(0, 0.3, (4, 3))
    for k in (3, 5):
        push = mm.CustomExternalForce("-fx*x - fy*y - fz*z")
        for name in ("fx", "fy", "fz"):
            push.addPerParticleParameter(name)
        for i in range(4):
            push.addParticle(i, list(F[i]))
        push.setForceGroup(3)
        context, integrator, system, fibre = dry_bent_fibre(platform, 1.0, n=4, rest_angle=0.4, young=5.0, substeps=k,
                                                            extra=push)
        integrator.setAngularVelocities([mm.Vec3(0, 0, 0)] * 4)
        assert integrator.getSubsteps() == k
        steps = 20
        integrator.step(steps)
        v = context.getState(getVelocities=True).getVelocities(asNumpy=True)._value
        momentum = np.sum(system.getParticleMass(0)._value * v, axis=0)
        assert np.allclose(momentum, F.sum(axis=0) * steps, rtol=0, atol=1e-12 * np.abs(F).sum() * steps)
        # and the bending did act: the fibre was pushed out of its rest shape (not a rigid push)
        x = context.getState(getPositions=True).getPositions(asNumpy=True)._value
        bonds = np.diff(x, axis=0)
        bonds /= np.linalg.norm(bonds, axis=1)[:, None]
        assert np.abs(np.arccos(np.sum(bonds[1:] * bonds[:-1], axis=1)) - 0.4).max() > 1e-3


def test_unequal_spheres_keep_their_bonds_and_roll_without_slip(platform):
    # A dry chain of spheres of radii 1.0, 1.6, 0.8, 1.3 tumbling with random spins and velocities:
    # each bond stays r_i + r_i+1 long (tolerance 1e-10 of it), the contact points move together
    # tangentially (U_j + Omega_j x r_j e = U_j+1 - Omega_j+1 x r_j+1 e at the mid-step direction e,
    # to 1e-10 of the fastest surface speed), linear momentum is kept exactly and angular momentum
    # sum m x(t) x v(t - h/2) + I Omega (the contact impulses act at one point, so they carry none) to
    # the bond tolerance. The bounds are the constraint tolerance (1e-10, the integrator's default),
    # which the solver may use; measured: bonds 2e-14, slip 4e-12 of the speed, momentum 6e-16, L 2e-15.
    radii = np.array([1.0, 1.6, 0.8, 1.3])
    bend = [0.0, 0.5, -0.3]  # a non-planar zig-zag
    x = [np.zeros(3)]
    for j in range(3):
        e = np.array([np.cos(bend[j]), np.sin(bend[j]) * np.cos(j), np.sin(bend[j]) * np.sin(j)])
        x.append(x[-1] + (radii[j] + radii[j + 1]) * e / np.linalg.norm(e))
    context, integrator, system = dry_chain(platform, list(radii), 1.0, positions=[mm.Vec3(*p) for p in x])
    rng = np.random.default_rng(7)
    context.setVelocities([mm.Vec3(*v) for v in rng.normal(0, 0.02, (4, 3))])
    integrator.setAngularVelocities([mm.Vec3(*w) for w in rng.normal(0, 0.05, (4, 3))])
    m = np.pi * (2 * radii) ** 3 / 6
    inertia = 0.4 * m * radii ** 2
    integrator.step(1)  # projects the random velocities onto the constraints

    def state():
        s = context.getState(getPositions=True, getVelocities=True)
        return s.getPositions(asNumpy=True)._value, s.getVelocities(asNumpy=True)._value, spins(integrator)

    x0, v0, w0 = state()
    spin0 = w0
    P0 = (m[:, None] * v0).sum(0)
    L0 = (m[:, None] * np.cross(x0, v0)).sum(0) + (inertia[:, None] * w0).sum(0)
    speed = np.max(np.linalg.norm(v0, axis=1) + radii * np.linalg.norm(w0, axis=1))
    for _ in range(60):
        integrator.step(1)
        x1, v1, w1 = state()
        d = np.diff(x1, axis=0)
        assert np.abs(np.linalg.norm(d, axis=1) / (radii[:-1] + radii[1:]) - 1).max() < 1e-10
        e = d + np.diff(x0, axis=0)
        e /= np.linalg.norm(e, axis=1)[:, None]  # mid-step directions
        slip = (v1[:-1] + np.cross(w1[:-1], radii[:-1, None] * e)) - (v1[1:] - np.cross(w1[1:], radii[1:, None] * e))
        slip -= np.sum(slip * e, axis=1)[:, None] * e
        assert np.abs(slip).max() < 1e-10 * speed
        assert np.abs((m[:, None] * v1).sum(0) - P0).max() < 1e-14 * np.abs(m[:, None] * v0).sum()
        L = (m[:, None] * np.cross(x1, v1)).sum(0) + (inertia[:, None] * w1).sum(0)
        assert np.abs(L - L0).max() < 1e-10 * np.abs(L0).max()
        x0 = x1
    assert np.linalg.norm(w1 - spin0) > 1e-3  # the contacts did act: the spins changed


def continuations(context, integrator, fluid, checkpoint, steps, more=lambda: []):
    """The state after `steps` more steps (positions, velocities, spins, velocity field, then more()), from
    where the Context is and again from checkpoint."""
    def run():
        integrator.step(steps)
        s = context.getState(getPositions=True, getVelocities=True)
        return [s.getPositions(asNumpy=True)._value, s.getVelocities(asNumpy=True)._value, spins(integrator),
                fluid.getVelocityField(context)] + more()

    first = run()
    context.loadCheckpoint(checkpoint)
    return first, run()


def test_checkpoint_of_a_flexible_fibre_with_substeps_and_torsion_is_bit_identical(platform):
    # A flexible, twisting fibre with 3 substeps in a Couette cell: loading a checkpoint and stepping
    # again gives the same positions, velocities, spins, twists and fluid to the last bit.
    U = 0.02
    system, fluid, integrator = openmmlb.fluidBox((16, 16, 24), tau=1.0, equilibrium=openmmlb.LBFluidForce.Linear,
                                                   wall_speed=U)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    fibre = builder.addFibre(4, 3.0, (7.6, 8.1, 6.3), (0.6, 0.2, 1.0), 1.0, 2.0, shear_modulus=1.0)
    integrator.setFibreSubsteps(fibre.index, 3)
    context = mm.Context(system, integrator, platform)
    context.setPositions(builder.getPositions())
    fluid.setVelocityField(context, openmmlb.couetteProfile(fluid, U))
    integrator.setAngularVelocities([mm.Vec3(0, 0, 0.01 * (-1) ** i) for i in range(4)])
    integrator.step(15)
    checkpoint = context.createCheckpoint()

    first, second = continuations(context, integrator, fluid, checkpoint, 15, lambda: [
        np.array(integrator.getFibreTwists(fibre.index)), fluid.getDensityField(context)])
    assert integrator.getSubsteps() == 3
    assert np.abs(first[4]).max() > 1e-4  # it twisted
    for a, b in zip(first, second):
        assert np.array_equal(a, b)


def test_checkpoint_of_a_rigid_fibre_is_bit_identical(platform):
    # A rigid fibre's angular momentum about its centre of mass is state (re-derived from its spheres'
    # velocities it would drift). OpenMM tells the integrator of new positions and velocities right after
    # it loads a checkpoint; that must keep the checkpoint's L (it had re-derived it: 2.6e-7 of the
    # positions after 30 steps). A change from outside still derives it anew.
    system, fluid, integrator = openmmlb.fluidBox((30, 24, 24), tau=1.0, wall_speed=0.05)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    builder.addFibre(5, 4.0, start=(7, 12.3, 11.7), direction=(1, 0.2, 0.1), density=1.0, young_modulus=37.5, rigid=True)
    context = mm.Context(system, integrator, platform)
    context.setPositions(builder.getPositions())
    fluid.setVelocityField(context, openmmlb.couetteProfile(fluid, 0.05))
    integrator.step(40)
    checkpoint = context.createCheckpoint()

    first, second = continuations(context, integrator, fluid, checkpoint, 30)
    for a, b in zip(first, second):
        assert np.array_equal(a, b)
    assert np.abs(spins(integrator)).max() > 1e-3  # it turns
    # the same velocities set from outside after a step: L derived from them, a different run
    context.loadCheckpoint(checkpoint)
    integrator.step(1)
    context.setVelocities(context.getState(getVelocities=True).getVelocities())
    integrator.step(29)
    rederived = context.getState(getPositions=True).getPositions(asNumpy=True)._value
    assert 0 < np.abs(rederived - first[0]).max() < 1e-4 * np.abs(first[0]).max()


@pytest.mark.parametrize("gap", [0.3, 0.05, -0.1])
def test_wall_repulsion_follows_eq_18_at_both_walls(platform, gap):
    # Eq. 18 against a wall: F = K exp(-H g/D) for the surface gap g >= 0 and K for g < 0, pointing away
    # from the wall (walls at x = 0 and x = nx dx); D = 4, K = rho dx^4/dt^2 = 1, H = 10. The same
    # magnitude at both walls by symmetry, nothing along y, z. The far wall pushes back with its own
    # term, exp(-H g'/D) with g' = nx - D - g its gap (4e-13 of the near one at g = 0.3). Measured:
    # within 1e-14 relative, y and z exactly 0.
    nx, D = 16, 4.0
    system, fluid, integrator = openmmlb.fluidBox((nx, 12, 12), tau=1.0, equilibrium=openmmlb.LBFluidForce.Linear,
                                                   wall_speed=0.0)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    builder.addSphere((8, 6, 6), D, 1.0)
    groups = {system.getForce(i).getForceGroup() for i in range(system.getNumForces())
              if system.getForce(i).getName() == "FibreWallRepulsionX"}
    context = mm.Context(system, integrator, platform)
    K, H = 1.0, 10.0
    far = nx - D - gap
    expected = K * (np.exp(-H * max(gap, 0.0) / D) - np.exp(-H * far / D))
    for x, sign in ((D / 2 + gap, 1.0), (nx - D / 2 - gap, -1.0)):
        context.setPositions([mm.Vec3(x, 6.3, 5.7)])
        f = context.getState(getForces=True, groups=groups).getForces(asNumpy=True)._value[0]
        assert f == pytest.approx([sign * expected, 0, 0], rel=1e-14, abs=0)  # round-off of exp
