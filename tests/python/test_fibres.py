"""Fibres through the Python API: the builder's forces (bending as the gradient of its energy, the
repulsion of eq. 18), rest shapes, a light fibre against Jeffery's orbit, the builder's choice of
forces, errors and trajectory output readable by mdtraj. The integrator's physics (constraints,
conservation laws, rigid bodies, torsion, the paper's tumbling periods) is tested in C++
(tests/TestFibreIntegrator.h) on every platform."""

import math

import numpy as np
import openmm as mm
import pytest
from openmm import app, unit

import openmmlb
import fixtures


def dry_scene(platform, n, diameter=8.0, young=37.5, shear=None, rigid=False, dt=1.0, box=400.0, rest_angle=0.0):
    """A fibre without fluid, far from everything (curving toward +y when it has a rest angle)."""
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(box, 0, 0), mm.Vec3(0, box, 0), mm.Vec3(0, 0, box))
    integrator = openmmlb.FibreIntegrator(dt)
    builder = openmmlb.FibreBuilder(system, integrator, repulsion_strength=1.0)
    fibre = builder.addFibre(n, diameter, (box / 2, box / 2, box / 2), (1, 0, 0), 1.0, young, shear_modulus=shear,
                              rigid=rigid, rest_angle=rest_angle, bend_toward=(0, 1, 0) if rest_angle else None)
    context = mm.Context(system, integrator, platform)
    context.setPositions(builder.getPositions())
    context._keep = (system, builder)
    return system, integrator, context, fibre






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


@pytest.mark.device
def test_curved_fibre_is_built_at_rest_and_relaxes_back_in_fluid(platform):
    # Rest angles 0.3, 0, 0.5 (two forces): the builder places the spheres at rest (bonds D, joint
    # angles theta0, in the plane of direction and bend_toward, no elastic force); bent away from
    # that shape in a quiescent fluid, the fibre comes back to it.
    D, rest = 4.0, [0.3, 0.0, 0.5]
    system, fluid, integrator = openmmlb.fluidBox((36, 28, 20), tau=1.0)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    fibre = builder.addFibre(5, D, (9.3, 8.1, 10.2), (1, 0.2, 0), 1.0, 3.75, rest_angle=rest, bend_toward=(0, 1, 0))
    assert fibre.rest_angles == rest
    x = np.array(builder.getPositions().value_in_unit(unit.nanometer))
    assert np.allclose(np.linalg.norm(np.diff(x, axis=0), axis=1), D, rtol=1e-12)
    assert np.allclose(joint_angles(x), rest, atol=1e-9)
    assert np.abs(x[:, 2] - 10.2).max() < 1e-12
    assert np.cross(x[1] - x[0], x[2] - x[1])[2] > 0  # it turns toward +y
    quantity = openmmlb.FibreBuilder(mm.System(), openmmlb.FibreIntegrator(1.0), repulsion_strength=1.0).addFibre(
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


@pytest.mark.parametrize("ratio", [0.01, 1.0])
def test_light_fibre_turns_with_the_flow(platform, ratio):
    # A flexible 5-sphere fibre (D = 4, E = 37.5) in a Couette cell 8 D wide, from 69 degrees: its bonds
    # stay exact and it turns by Jeffery's angle with Cox's r_e, at rho_s/rho_f = 1 and 0.01 alike
    # (measured: bond error 2e-13, turned/Jeffery = 0.9961 and 0.9959).
    result = fixtures.fibre_in_shear(platform, 4.0, ratio)
    assert result["bond_error"] < 1e-10
    assert result["turned"] / result["jeffery"] == pytest.approx(1.0, abs=0.02)


def test_builder_adds_only_what_the_scene_needs():
    def names(system):
        return sorted(system.getForce(i).getName() for i in range(system.getNumForces()))

    def scene(walls):
        system, fluid, integrator = openmmlb.fluidBox((60, 40, 40), tau=1.0, wall_speed=0.01 if walls else None)
        return system, integrator, openmmlb.FibreBuilder(system, integrator, fluid)

    system, integrator, builder = scene(walls=False)
    fibre = builder.addFibre(5, 4.0, (10, 20, 20), (1, 0, 0), 1.0, 37.5, rigid=True)
    assert names(system) == ["LBFluidForce"]  # one straight rigid fibre far from walls: nothing else
    assert integrator.getFibreRigid(fibre.index)

    system, integrator, builder = scene(walls=False)
    fibre = builder.addFibre(5, 4.0, (10, 20, 20), (1, 0, 0), 1.0, 37.5)
    assert names(system) == ["FibreBending", "FibreRepulsion", "LBFluidForce"]  # it can fold onto itself
    assert integrator.getFibreTorsionalStiffness(fibre.index) == 0.0  # no shear modulus: no torsion
    bending = [system.getForce(i) for i in range(system.getNumForces()) if system.getForce(i).getName() == "FibreBending"][0]
    assert bending.getNumBonds() == 3
    assert fibre.bending_constant == pytest.approx(37.5 * math.pi * 2.0 ** 4 / 4 / 4.0)

    system, integrator, builder = scene(walls=True)
    fibre = builder.addFibre(2, 4.0, (10, 20, 20), (1, 0, 0), 1.0, 37.5, shear_modulus=10.0)
    assert names(system) == ["FibreWallRepulsionX", "LBFluidForce"]  # 2 spheres: no bending, no pair can meet
    assert integrator.getFibreTorsionalStiffness(fibre.index) == pytest.approx(10.0 * math.pi * 2.0 ** 3 / 4)
    builder.addFibre(3, 4.0, (40, 20, 20), (0, 1, 0), 1.0, 37.5, rigid=True)
    assert names(system) == ["FibreRepulsion", "FibreWallRepulsionX", "LBFluidForce"]  # two bodies can meet


@pytest.mark.parametrize("rho, dx, dt", [(1.0, 1.0, 1.0), (3.0, 2.0, 0.5)])
def test_repulsion_follows_eq_18(rho, dx, dt):
    # K defaults to one lattice force unit, rho dx^4/dt^2 (1 kJ/mol/nm, and 3*16/0.25 = 192)
    system, fluid, integrator = openmmlb.fluidBox((60, 40, 40), spacing=dx, step=dt, tau=1.0, density=rho,
                                                   wall_speed=0.0)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    D = 4.0 * dx
    c = 20.0 * dx
    builder.addSphere((c, c, c), D, 1.0)
    builder.addSphere((c + 5 * dx, c, c), D, 1.0)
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


def test_one_fibre_repels_itself_through_bonds_two_bodies_through_a_pair_search():
    # eq. 18 between the non-neighbouring spheres of a folded 5-sphere fibre: a single fibre's self-repulsion
    # is a CustomBondForce over those pairs (evaluated in place, without OpenMM's pair search); a second
    # body brings the CustomNonbondedForce, which gives the first fibre the same forces (within its cutoff
    # of 2.4 D; the bonds have none)
    D, K, H = 4.0, 1.0, 10.0
    folded = np.array([[0, 0, 0], [4, 0, 0], [4 + 4 * math.cos(2.1), 4 * math.sin(2.1), 0],
                       [2.2, 6.5, 0.3], [6.0, 7.4, 1.5]]) + 100.0

    def expected_forces(cutoff):
        f = np.zeros((5, 3))
        for i in range(5):
            for j in range(i + 2, 5):
                d = folded[j] - folded[i]
                r = np.linalg.norm(d)
                if r < cutoff:
                    magnitude = K * math.exp(-H * (r - D) / D) if r >= D else K
                    f[j] += magnitude * d / r
                    f[i] -= magnitude * d / r
        return f

    def repulsion_forces(system, positions):
        force = [system.getForce(i) for i in range(system.getNumForces()) if system.getForce(i).getName() == "FibreRepulsion"]
        assert len(force) == 1
        force[0].setForceGroup(5)
        context = mm.Context(system, openmmlb.FibreIntegrator(1.0), mm.Platform.getPlatformByName("Reference"))
        context.setPositions(positions)
        return force[0], context.getState(getForces=True, groups={5}).getForces(asNumpy=True)._value

    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(400, 0, 0), mm.Vec3(0, 400, 0), mm.Vec3(0, 0, 400))
    builder = openmmlb.FibreBuilder(system, openmmlb.FibreIntegrator(1.0), repulsion_strength=K)
    builder.addFibre(5, D, (100, 100, 100), (1, 0, 0), 1.0, 37.5)
    force, f = repulsion_forces(system, folded)
    assert isinstance(force, mm.CustomBondForce) and force.getNumBonds() == 6
    reference = expected_forces(np.inf)
    assert np.abs(reference).max() > 0.5 * K  # spheres 0 and 2 overlap
    assert np.allclose(f, reference, rtol=1e-12, atol=1e-15)

    builder.addFibre(3, D, (300, 300, 300), (0, 1, 0), 1.0, 37.5, rigid=True)
    positions = np.vstack([folded, builder.getPositions()._value[5:]])
    force, f = repulsion_forces(system, positions)
    assert isinstance(force, mm.CustomNonbondedForce)
    assert np.allclose(f[:5], expected_forces(2.4 * D), rtol=1e-12, atol=1e-15)
    assert np.allclose(f[:5], reference, rtol=0, atol=1e-4 * K)  # the cutoff drops only exp(-14) and less


def test_topology_and_trajectory_open_in_mdtraj(platform, tmp_path):
    md = pytest.importorskip("mdtraj")
    system, fluid, integrator = openmmlb.fluidBox((30, 24, 24), tau=1.0)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    builder.addFibre(4, 4.0, (5, 12, 12), (1, 0, 0), 1.0, 37.5, rigid=True)
    builder.addFibre(3, 4.0, (12, 5, 6), (0, 1, 0), 1.0, 37.5)
    topology = builder.topology
    simulation = app.Simulation(topology, system, integrator, platform)
    simulation.context.setPositions(builder.getPositions())
    pdb = tmp_path / "fibres.pdb"
    dcd = tmp_path / "fibres.dcd"
    with open(pdb, "w") as handle:
        app.PDBFile.writeFile(topology, builder.getPositions(), handle)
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
        builder.addFibre(5, 4.0, (0, 0, 0), (1, 0, 0), 1.0, 3.75, rest_angle=rest_angle, bend_toward=bend_toward)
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

