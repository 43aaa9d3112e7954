"""Fibres: bending forces, constraints, dry conservation laws, torsion, rigid bodies, tumbling,
the builder's choice of forces, and trajectory output readable by mdtraj."""

import math

import numpy as np
import openmm as mm
import pytest
from openmm import app, unit

import openmmlb
from openmmlb import analysis


def dry_scene(platform, n, diameter=8.0, young=37.5, shear=None, rigid=False, dt=1.0, box=400.0, rest_angle=0.0):
    """A fibre without fluid, far from everything (curving toward +y when it has a rest angle)."""
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(box, 0, 0), mm.Vec3(0, box, 0), mm.Vec3(0, 0, box))
    integrator = openmmlb.FibreIntegrator(dt)
    builder = openmmlb.FibreBuilder(system, integrator, repulsion_strength=1.0)
    fibre = builder.add_fibre(n, diameter, (box / 2, box / 2, box / 2), (1, 0, 0), 1.0, young, shear_modulus=shear,
                              rigid=rigid, rest_angle=rest_angle, bend_toward=(0, 1, 0) if rest_angle else None)
    context = mm.Context(system, integrator, platform)
    context.setPositions(builder.get_positions())
    context._keep = (system, builder)
    return system, integrator, context, fibre


def arc(n, diameter, curvature_angle, origin=(200.0, 200.0, 200.0)):
    """Centres of a chain bent by the same angle at every joint, bonds exactly D long."""
    points = [np.array(origin, dtype=float)]
    for i in range(1, n):
        angle = curvature_angle * (i - (n - 1) / 2)
        points.append(points[-1] + diameter * np.array([math.cos(angle), math.sin(angle), 0.0]))
    return np.array(points)


def state_arrays(context, integrator):
    state = context.getState(getPositions=True, getVelocities=True, getEnergy=True)
    x = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
    v = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
    w = np.array([[a.x, a.y, a.z] for a in integrator.getAngularVelocities()])
    return x, v, w, state.getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole)


def joint_angles(x):
    """The angle between consecutive bonds at each interior sphere."""
    bonds = np.diff(x, axis=0)
    bonds /= np.linalg.norm(bonds, axis=1)[:, None]
    return np.arccos(np.clip(np.sum(bonds[:-1] * bonds[1:], axis=1), -1, 1))


# (theta, theta0): near and at straight without a rest angle, and on both sides of a rest angle of 0.5.
@pytest.mark.parametrize("theta, theta0", [(0.0, 0.0), (1e-7, 0.0), (1e-6, 0.0), (1e-3, 0.0), (0.3, 0.0), (1.2, 0.0),
                                           (2.5, 0.0), (0.0, 0.5), (1e-3, 0.5), (0.3, 0.5), (0.5, 0.5), (1.2, 0.5),
                                           (2.5, 0.5)])
def test_bending_force_is_the_gradient_of_the_energy(platform, theta, theta0):
    system, integrator, context, fibre = dry_scene(platform, 3, rest_angle=theta0)
    assert fibre.rest_angles == [theta0]
    names = {system.getForce(i).getName() for i in range(system.getNumForces())}
    assert ("FibreBendingRest" in names) == (theta0 != 0) and ("FibreBending" in names) == (theta0 == 0)
    for i in range(system.getNumForces()):
        system.getForce(i).setForceGroup(1 if system.getForce(i).getName().startswith("FibreBending") else 0)
    context.reinitialize()
    x = np.array([[192.0, 200, 200], [200, 200, 200], [200 + 8 * math.cos(theta), 200 + 8 * math.sin(theta), 200.0]])

    def energy_forces(positions):
        context.setPositions([mm.Vec3(*p) for p in positions])
        state = context.getState(getEnergy=True, getForces=True, groups={1})
        return state.getPotentialEnergy()._value, state.getForces(asNumpy=True)._value

    energy, forces = energy_forces(x)
    # E = (EI/2D)(theta - theta0)^2, theta the angle between the bonds
    assert energy == pytest.approx(0.5 * fibre.bending_constant * (theta - theta0) ** 2, rel=1e-7, abs=1e-20)
    assert not np.isnan(forces).any()
    if theta == 0.0 or theta == theta0:
        assert np.abs(forces).max() <= 1e-9 * fibre.bending_constant  # straight (by symmetry) and at rest
    h = 1e-5
    numeric = np.zeros_like(x)
    for i in range(3):
        for d in range(3):
            for sign in (1, -1):
                y = x.copy()
                y[i, d] += sign * h
                numeric[i, d] -= sign * energy_forces(y)[0] / (2 * h)
    scale = max(np.abs(forces).max(), fibre.bending_constant * h)
    assert np.abs(forces - numeric).max() <= 1e-5 * scale


def test_curved_fibre_is_built_at_rest_and_relaxes_back_in_fluid(platform):
    # Rest angles 0.3, 0, 0.5 (two forces): the builder places the spheres at rest (bonds D, joint
    # angles theta0, in the plane of direction and bend_toward, no elastic force); bent away from
    # that shape in a quiescent fluid, the fibre comes back to it.
    D, rest = 4.0, [0.3, 0.0, 0.5]
    system, fluid, integrator = openmmlb.fluid_box((36, 28, 20), tau=1.0)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    fibre = builder.add_fibre(5, D, (9.3, 8.1, 10.2), (1, 0.2, 0), 1.0, 3.75, rest_angle=rest, bend_toward=(0, 1, 0))
    assert fibre.rest_angles == rest
    x = np.array(builder.get_positions().value_in_unit(unit.nanometer))
    assert np.allclose(np.linalg.norm(np.diff(x, axis=0), axis=1), D, rtol=1e-12)
    assert np.allclose(joint_angles(x), rest, atol=1e-9)
    assert np.abs(x[:, 2] - 10.2).max() < 1e-12
    assert np.cross(x[1] - x[0], x[2] - x[1])[2] > 0  # it turns toward +y
    quantity = openmmlb.FibreBuilder(mm.System(), openmmlb.FibreIntegrator(1.0), repulsion_strength=1.0).add_fibre(
        3, D, (0, 0, 0), (1, 0, 0), 1.0, 3.75, rest_angle=30 * unit.degree, bend_toward=(0, 1, 0))
    assert quantity.rest_angles == [pytest.approx(math.pi / 6)]
    context = mm.Context(system, integrator, platform)
    context.setPositions(x)
    bending = [i for i in range(system.getNumForces()) if system.getForce(i).getName().startswith("FibreBending")]
    assert len(bending) == 2
    for i in bending:
        system.getForce(i).setForceGroup(1)
    context.reinitialize()
    context.setPositions(x)
    assert np.abs(context.getState(getForces=True, groups={1}).getForces(asNumpy=True)._value).max() < 1e-9
    straight = openmmlb.fibres._rest_shape(x[0], (x[1] - x[0]) / D, D, [0.1, 0.0, 0.1], (0, 1, 0))
    context.setPositions(straight)
    integrator.step(1500)
    relaxed = context.getState(getPositions=True).getPositions(asNumpy=True)._value
    assert np.abs(joint_angles(relaxed) - rest).max() < 0.01 * max(rest)


def test_straight_fibre_stays_straight_in_quiescent_fluid(platform):
    system, fluid, integrator = openmmlb.fluid_box((40, 24, 24), tau=0.8)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    builder.add_fibre(5, 6.0, (7.3, 11.6, 12.2), (1, 0.1, 0.05), 1.0, 3.75)  # off the lattice's symmetry
    context = mm.Context(system, integrator, platform)
    start = np.array(builder.get_positions().value_in_unit(unit.nanometer))
    context.setPositions(builder.get_positions())
    integrator.step(200)
    x = context.getState(getPositions=True).getPositions(asNumpy=True)._value
    # No force acts (fluid at rest and uniform): round-off only (the CPU platform's forces are single precision).
    assert np.abs(x - start).max() < 1e-9 * 6.0
    axis = (x[-1] - x[0]) / np.linalg.norm(x[-1] - x[0])
    offsets = (x - x[0]) - np.outer((x - x[0]) @ axis, axis)
    assert np.abs(offsets).max() < 1e-10 * 6.0


def contact_slip(x0, x1, v, w, radii):
    """|V_j - V_j+1| at each contact, with the mid-step bond direction (the integrator's definition)."""
    slips = []
    for j in range(len(x0) - 1):
        e = (x0[j + 1] - x0[j]) + (x1[j + 1] - x1[j])
        e /= np.linalg.norm(e)
        left = v[j] + np.cross(w[j], radii[j] * e)
        right = v[j + 1] + np.cross(w[j + 1], -radii[j + 1] * e)
        slips.append(np.linalg.norm(left - right))
    return np.array(slips)


def test_bending_fibre_in_fluid_keeps_its_bonds_and_contacts(platform):
    # An arc relaxing in fluid for 1000 steps: bonds within 1e-10 D, contacts slip < 1e-8 of the sphere speed.
    D, n = 6.0, 5
    system, fluid, integrator = openmmlb.fluid_box((40, 40, 24), tau=1.0)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    builder.add_fibre(n, D, (0, 0, 0), (1, 0, 0), 1.0, 3.75)
    context = mm.Context(system, integrator, platform)
    context.setPositions([mm.Vec3(*p) for p in arc(n, D, 0.15, origin=(8.2, 17.3, 12.1))])
    worst_bond = worst_slip = 0.0
    moved = False
    for step in range(1000):
        x0 = context.getState(getPositions=True).getPositions(asNumpy=True)._value
        integrator.step(1)
        x1, v, w, _ = state_arrays(context, integrator)
        worst_bond = max(worst_bond, np.abs(np.linalg.norm(np.diff(x1, axis=0), axis=1) - D).max() / D)
        speed = np.abs(v).max() + 0.5 * D * np.abs(w).max()
        worst_slip = max(worst_slip, contact_slip(x0, x1, v, w, [D / 2] * n).max() / speed)
        moved = moved or speed > 1e-4
    assert moved
    assert worst_bond < 1e-10
    assert worst_slip < 1e-8
    # It relaxed towards straight.
    ends = x1[-1] - x1[0]
    assert np.linalg.norm(ends) > np.linalg.norm(arc(n, D, 0.15)[-1] - arc(n, D, 0.15)[0])


def run_dry_flexible(platform, dt, total_time=400.0):
    """Energy (synchronised at full steps) and angular momentum of a bent, spinning dry fibre."""
    D, n = 8.0, 5
    system, integrator, context, fibre = dry_scene(platform, n, dt=dt)
    context.setPositions([mm.Vec3(*p) for p in arc(n, D, 0.05)])
    rng = np.random.default_rng(7)
    context.setVelocities([mm.Vec3(*u) for u in rng.normal(0, 0.002, (n, 3))])
    integrator.setAngularVelocities([mm.Vec3(*u) for u in rng.normal(0, 0.0005, (n, 3))])
    m = system.getParticleMass(0)._value
    inertia = 0.4 * m * (D / 2) ** 2
    integrator.step(1)  # the first step projects the random velocities onto the constraints
    energies, momenta = [], []
    for _ in range(int(total_time / dt / 10)):
        x, v1, w1, potential = state_arrays(context, integrator)
        integrator.step(1)
        _, v2, w2, _ = state_arrays(context, integrator)
        v, w = 0.5 * (v1 + v2), 0.5 * (w1 + w2)  # velocities at the full step
        energies.append(0.5 * m * (v ** 2).sum() + 0.5 * inertia * (w ** 2).sum() + potential)
        momenta.append((m * np.cross(x, v1)).sum(axis=0) + inertia * w1.sum(axis=0))
        integrator.step(9)
    return np.array(energies), np.array(momenta)


def test_dry_flexible_fibre_conserves_energy_and_angular_momentum_as_leap_frog_allows(platform):
    e1, l1 = run_dry_flexible(platform, 1.0)
    e2, l2 = run_dry_flexible(platform, 0.5)
    spread1 = np.ptp(e1) / e1.mean()
    spread2 = np.ptp(e2) / e2.mean()
    assert spread1 < 0.02
    assert spread2 < spread1 / 3  # second order: halving the step quarters the energy error
    for l in (l1, l2):
        assert np.abs(l - l[0]).max() <= 1e-9 * np.abs(l[0]).max()


@pytest.mark.parametrize("omega, rest_angle", [((0.0, 0.0, 0.003), 0.0), ((0.001, 0.0, 0.003), 0.0), ((0.0, 0.0, 0.003), 0.4)],
                         ids=["tumbling", "precessing", "curved"])
def test_dry_rigid_fibre_rotates_as_one_body(platform, omega, rest_angle):
    # The curved body is planar, so its normal z is a principal axis and it tumbles steadily too.
    D, n = 8.0, 5
    system, integrator, context, fibre = dry_scene(platform, n, rigid=True, rest_angle=rest_angle)
    start = np.array([[200.0 + D * i, 200.0, 200.0] for i in range(n)])
    if rest_angle:
        start = arc(n, D, rest_angle)
        assert np.allclose(joint_angles(start), rest_angle)
    context.setPositions([mm.Vec3(*p) for p in start])
    # A torque-free rigid body: tumbling about z (a principal axis), or also spinning about its
    # axis, so that the angular velocity precesses about the fixed angular momentum.
    omega = np.array(omega)
    centre = start.mean(axis=0)
    context.setVelocities([mm.Vec3(*(np.array([0.001, 0.002, 0]) + np.cross(omega, p - centre))) for p in start])
    integrator.setAngularVelocities([mm.Vec3(*omega)] * n)
    m = system.getParticleMass(0)._value
    inertia = 0.4 * m * (D / 2) ** 2
    precessing = omega[0] != 0

    def invariants():
        x, v, w, _ = state_arrays(context, integrator)
        c = x.mean(axis=0)
        L = (m * np.cross(x - c, v - v.mean(axis=0))).sum(axis=0) + inertia * w.sum(axis=0)
        E = 0.5 * m * (v ** 2).sum() + 0.5 * inertia * (w ** 2).sum()
        distances = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
        return L, E, distances, w

    L0, E0, d0, _ = invariants()
    for _ in range(10):
        integrator.step(100)
        L, E, d, w = invariants()
        # Read off the state, L and E carry an O(|Omega| dt) error when Omega precesses; the
        # integrator's own angular momentum is conserved exactly.
        # measured: L 4.7e-4 and E 2.2e-7 (precessing), L and E 2e-14 (steady tumbling)
        assert np.abs(L - L0).max() <= (1e-3 if precessing else 1e-12) * np.abs(L0).max()
        assert abs(E - E0) <= (1e-6 if precessing else 1e-12) * E0
        assert np.abs(d - d0).max() <= 1e-9 * D  # no internal deformation
        assert np.abs(w - w[0]).max() == 0.0  # every sphere turns with the body
    x = context.getState(getPositions=True).getPositions(asNumpy=True)._value
    assert abs(math.degrees(math.atan2(*(x[-1] - x[0])[[1, 0]]))) > 20  # it did turn


def test_torsion_oscillates_at_the_rotor_frequency(platform):
    # Two spheres, relative spin about their bond: phi'' = -k_t (1/I1 + 1/I2) phi.
    D = 8.0
    system, integrator, context, fibre = dry_scene(platform, 2, shear=37.5 / 2.6, dt=0.05)
    m = system.getParticleMass(0)._value
    inertia = 0.4 * m * (D / 2) ** 2
    k_t = fibre.torsional_stiffness
    assert k_t == pytest.approx(37.5 / 2.6 * math.pi * (D / 2) ** 3 / 4)
    omega_t = math.sqrt(2 * k_t / inertia)
    integrator.setAngularVelocities([mm.Vec3(0.001, 0, 0), mm.Vec3(-0.001, 0, 0)])
    twists = []
    for _ in range(800):
        integrator.step(1)
        twists.append(integrator.getFibreTwists(0)[0])
    twists = np.array(twists)
    t = 0.05 * (np.arange(800) + 1)
    crossings = t[1:][np.diff(np.sign(twists)) != 0]
    period = 2 * np.mean(np.diff(crossings))
    assert period == pytest.approx(2 * math.pi / omega_t, rel=2e-3)
    assert np.abs(twists).max() == pytest.approx(0.002 / omega_t, rel=1e-2)


def test_rigid_and_stiff_flexible_fibres_tumble_like_the_paper(platform):
    # Case e1 (Qi 2007, section 3.2) at D = 4, R = 16 (tau = 0.8, U_w = 0.06, quadratic equilibrium).
    # Independent bounds:
    # - rigid: Jeffery's period with Cox's r_e = 1.24 r/sqrt(ln r) is T lambda = 31.99 in unbounded
    #   flow, and the walls at 1.5 L can only slow the fibre; the paper's rigid-particle method gives
    #   33.5, and +5% of it allows for D = 4 against the paper's D = 8: [31.99, 35.2] (measured 33.35);
    # - flexible, E = 37.5: the paper's 35.16 +-5% (measured 35.53);
    # - gap: the paper finds the flexible chain 5.0% slower than the rigid body; with an allowance of
    #   half that for the resolution and for details of Qi's code the paper does not give, the gap
    #   must lie in [2.5%, 7.5%] (measured 6.5%; 6.4-6.8% at D = 4-8 and tau = 1: its spheres
    #   counter-rotate without slipping, gear modes). A flexible fibre that turns as fast as the
    #   rigid one fails.
    rigid, R = openmmlb.tumbling_period(platform, diameter=4.0, tau=0.8, wall_speed=0.06, rigid=True)
    flexible, _ = openmmlb.tumbling_period(platform, diameter=4.0, tau=0.8, wall_speed=0.06, rigid=False)
    jeffery = analysis.jeffery_period(analysis.cox_aspect_ratio(5))
    assert jeffery == pytest.approx(31.99, abs=0.01)
    assert R == pytest.approx(16.0)
    assert jeffery <= rigid <= 1.05 * 33.5
    assert 0.95 * 35.16 <= flexible <= 1.05 * 35.16
    assert 0.025 <= flexible / rigid - 1 <= 0.075


@pytest.mark.parametrize("ratio", [0.01, 1.0])
def test_light_fibre_turns_with_the_flow(platform, ratio):
    # A flexible 5-sphere fibre (D = 4, E = 37.5) in a Couette cell 8 D wide, from 69 degrees: its bonds
    # stay exact and it turns by Jeffery's angle with Cox's r_e, at rho_s/rho_f = 1 and 0.01 alike
    # (measured: bond error 2e-13, turned/Jeffery = 0.9961 and 0.9959).
    result = openmmlb.scenes.fibre_in_shear(platform, 4.0, ratio)
    assert result["bond_error"] < 1e-10
    assert result["turned"] / result["jeffery"] == pytest.approx(1.0, abs=0.02)


def test_builder_adds_only_what_the_scene_needs():
    def names(system):
        return sorted(system.getForce(i).getName() for i in range(system.getNumForces()))

    def scene(walls):
        system, fluid, integrator = openmmlb.fluid_box((60, 40, 40), tau=1.0, wall_speed=0.01 if walls else None)
        return system, integrator, openmmlb.FibreBuilder(system, integrator, fluid)

    system, integrator, builder = scene(walls=False)
    fibre = builder.add_fibre(5, 4.0, (10, 20, 20), (1, 0, 0), 1.0, 37.5, rigid=True)
    assert names(system) == ["LBFluidForce"]  # one straight rigid fibre far from walls: nothing else
    assert integrator.getFibreRigid(fibre.index)

    system, integrator, builder = scene(walls=False)
    fibre = builder.add_fibre(5, 4.0, (10, 20, 20), (1, 0, 0), 1.0, 37.5)
    assert names(system) == ["FibreBending", "FibreRepulsion", "LBFluidForce"]
    assert integrator.getFibreTorsionalStiffness(fibre.index) == 0.0  # no shear modulus: no torsion
    bending = [system.getForce(i) for i in range(system.getNumForces()) if system.getForce(i).getName() == "FibreBending"][0]
    assert bending.getNumBonds() == 3
    assert fibre.bending_constant == pytest.approx(37.5 * math.pi * 2.0 ** 4 / 4 / 4.0)

    system, integrator, builder = scene(walls=True)
    fibre = builder.add_fibre(2, 4.0, (10, 20, 20), (1, 0, 0), 1.0, 37.5, shear_modulus=10.0)
    assert names(system) == ["FibreWallRepulsionX", "LBFluidForce"]  # 2 spheres: no bending, no pair can meet
    assert integrator.getFibreTorsionalStiffness(fibre.index) == pytest.approx(10.0 * math.pi * 2.0 ** 3 / 4)
    builder.add_fibre(3, 4.0, (40, 20, 20), (0, 1, 0), 1.0, 37.5, rigid=True)
    assert names(system) == ["FibreRepulsion", "FibreWallRepulsionX", "LBFluidForce"]  # two bodies can meet


@pytest.mark.parametrize("rho, dx, dt", [(1.0, 1.0, 1.0), (3.0, 2.0, 0.5)])
def test_repulsion_follows_eq_18(rho, dx, dt):
    # K defaults to one lattice force unit, rho dx^4/dt^2 (1 kJ/mol/nm, and 3*16/0.25 = 192)
    system, fluid, integrator = openmmlb.fluid_box((60, 40, 40), spacing=dx, step=dt, tau=1.0, density=rho,
                                                   wall_speed=0.0)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    D = 4.0 * dx
    c = 20.0 * dx
    builder.add_sphere((c, c, c), D, 1.0)
    builder.add_sphere((c + 5 * dx, c, c), D, 1.0)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName("Reference"))
    K, H = rho * dx ** 4 / dt ** 2, 10.0
    assert builder.repulsion_strength == pytest.approx(K, rel=1e-15)
    for r in (3.0 * dx, 3.9 * dx, 4.0 * dx, 4.4 * dx, 5.5 * dx):
        context.setPositions([mm.Vec3(c, c, c), mm.Vec3(c + r, c, c)])
        forces = context.getState(getForces=True).getForces(asNumpy=True)._value
        expected = K * math.exp(-H * (r - D) / D) if r >= D else K
        assert forces[1, 0] == pytest.approx(expected, rel=1e-9)  # pushes sphere 1 away, along e_ij
        assert forces[0, 0] == pytest.approx(-expected, rel=1e-9)
    # the wall term: the same law with D = 2a and the gap to the wall plane
    context.setPositions([mm.Vec3(2.5 * dx, c, c), mm.Vec3(2 * c, c, c)])
    force = context.getState(getForces=True).getForces(asNumpy=True)._value[0, 0]
    assert force == pytest.approx(K * math.exp(-H * 0.5 / 4.0), rel=1e-9)


def test_topology_and_trajectory_open_in_mdtraj(platform, tmp_path):
    md = pytest.importorskip("mdtraj")
    system, fluid, integrator = openmmlb.fluid_box((30, 24, 24), tau=1.0)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    builder.add_fibre(4, 4.0, (5, 12, 12), (1, 0, 0), 1.0, 37.5, rigid=True)
    builder.add_fibre(3, 4.0, (12, 5, 6), (0, 1, 0), 1.0, 37.5)
    topology = builder.topology
    simulation = app.Simulation(topology, system, integrator, platform)
    simulation.context.setPositions(builder.get_positions())
    pdb = tmp_path / "fibres.pdb"
    dcd = tmp_path / "fibres.dcd"
    with open(pdb, "w") as handle:
        app.PDBFile.writeFile(topology, builder.get_positions(), handle)
    simulation.reporters.append(app.DCDReporter(str(dcd), 5))
    simulation.step(20)
    trajectory = md.load(str(dcd), top=str(pdb))
    assert trajectory.n_frames == 4 and trajectory.n_atoms == 7 and trajectory.topology.n_chains == 2
    assert trajectory.topology.n_bonds == 3 + 2
    final = simulation.context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
    assert np.allclose(trajectory.xyz[-1], final, atol=2e-3)  # DCD stores single precision


@pytest.mark.parametrize("rest_angle, bend_toward, message", [
    (0.3, None, r"rest_angle is not 0, so give bend_toward"),
    (0.3, (2, 0, 0), r"bend_toward = \(2, 0, 0\) is parallel to direction"),
    ([0.3, 0.2], (0, 1, 0), r"rest_angle has 2 values; a fibre of 5 spheres has 3 interior joints"),
    (2.2, (0, 1, 0), r"rest_angle = 2.2 rad is outside \[0, 2 pi/3 = 2.0944\]"),
    (-0.1, (0, 1, 0), r"rest_angle = -0.1 rad is outside"),
    (1.5, (0, 1, 0), r"spheres 0 and 4 overlap \(centres 0.828"),  # the sum of 4 bonds of 4 nm turning by 1.5 rad
])
def test_rest_angle_errors(rest_angle, bend_toward, message):
    system = mm.System()
    builder = openmmlb.FibreBuilder(system, openmmlb.FibreIntegrator(1.0), repulsion_strength=1.0)
    with pytest.raises(ValueError, match=message):
        builder.add_fibre(5, 4.0, (0, 0, 0), (1, 0, 0), 1.0, 3.75, rest_angle=rest_angle, bend_toward=bend_toward)
    assert system.getNumParticles() == 0 and system.getNumForces() == 0


def test_fibre_errors(platform):
    integrator = openmmlb.FibreIntegrator(1.0)
    with pytest.raises(mm.OpenMMException, match=r"at least 2 spheres; 1 given"):
        integrator.addFibre([0])
    integrator.addFibre([0, 1], [2.0, 2.0])
    with pytest.raises(mm.OpenMMException, match=r"particle 1 is already in a fibre"):
        integrator.addFibre([1, 2], [2.0, 2.0])
    system = mm.System()
    for _ in range(2):
        system.addParticle(1.0)
    system.setDefaultPeriodicBoxVectors(mm.Vec3(50, 0, 0), mm.Vec3(0, 50, 0), mm.Vec3(0, 0, 50))
    context = mm.Context(system, integrator, platform)
    context.setPositions([mm.Vec3(10, 10, 10), mm.Vec3(15, 10, 10)])
    with pytest.raises(mm.OpenMMException, match=r"bond 0 .* is 5 nm long, but the spheres' radii add up to 4 nm"):
        integrator.step(1)
    with pytest.raises(mm.OpenMMException, match=r"fixed once a Context exists"):
        integrator.addFibre([0, 1])
    lonely = openmmlb.FibreIntegrator(1.0)
    lonely.addFibre([0, 1])
    with pytest.raises(mm.OpenMMException, match=r"has no radius"):
        mm.Context(system, lonely, platform)


def test_integrator_with_fibres_round_trips_through_xml():
    integrator = openmmlb.FibreIntegrator(0.5)
    index = integrator.addFibre([3, 4, 5], [1.0, 1.5, 1.0])
    integrator.setFibreRigid(index, True)
    second = integrator.addFibre([6, 7])
    integrator.setFibreTorsionalStiffness(second, 12.5)
    copy = openmmlb.FibreIntegrator.cast(mm.XmlSerializer.deserialize(mm.XmlSerializer.serialize(integrator)))
    assert copy.getNumFibres() == 2
    assert copy.getFibreParticles(0) == [3, 4, 5] and copy.getFibreRadii(0) == [1.0, 1.5, 1.0]
    assert copy.getFibreRigid(0) and not copy.getFibreRigid(1)
    assert copy.getFibreParticles(1) == [6, 7] and copy.getFibreRadii(1) == []
    assert copy.getFibreTorsionalStiffness(1) == 12.5


def perturbed_chain(n, diameter, amplitude, seed=3, origin=200.0):
    """A straight chain along x with random transverse kinks of the given size; bonds exactly D."""
    rng = np.random.default_rng(seed)
    x = np.array([[origin + i * diameter, origin, origin] for i in range(n)])
    x[:, 1:] += rng.normal(0, amplitude, (n, 2))
    chain = [x[0]]
    for i in range(1, n):
        d = x[i] - x[i - 1]
        chain.append(chain[-1] + diameter * d / np.linalg.norm(d))
    return np.array(chain)


def test_long_fibre_keeps_constraints(platform):
    # N = 50: the block-tridiagonal solve keeps bonds and contacts exact on a long, kinked chain.
    D, n = 4.0, 50
    system, integrator, context, fibre = dry_scene(platform, n, diameter=D, young=5.0, shear=5.0 / 2.6)
    context.setPositions([mm.Vec3(*p) for p in perturbed_chain(n, D, 0.05 * D)])
    for _ in range(100):
        x0 = context.getState(getPositions=True).getPositions(asNumpy=True)._value
        integrator.step(1)
        x1, v, w, _ = state_arrays(context, integrator)
    assert np.abs(np.linalg.norm(np.diff(x1, axis=0), axis=1) - D).max() < 1e-10 * D
    speed = np.abs(v).max() + 0.5 * D * np.abs(w).max()
    assert speed > 0
    assert contact_slip(x0, x1, v, w, [D / 2] * n).max() < 1e-8 * speed


def test_too_stiff_fibre_stops_with_a_message(platform):
    # physics.md 4.1: at D = 4 the torsion mode of E = 250, G = E/2.6 has omega dt far above 2.
    D, n = 4.0, 9
    system, integrator, context, fibre = dry_scene(platform, n, diameter=D, young=250.0, shear=250.0 / 2.6)
    context.setPositions([mm.Vec3(*p) for p in perturbed_chain(n, D, 0.01 * D)])
    with pytest.raises(mm.OpenMMException, match=r"did not converge.*leap-frog needs omega dt < 2"):
        integrator.step(3000)
