"""Resolved spheres in the fluid against independent numbers: the solid map, rotation in shear
(lambda/2), drag in a periodic array (Hasimoto), momentum conservation, stability, errors."""

import numpy as np
import openmm as mm
import pytest
from scipy.optimize import brentq

import openmmlb
from conftest import node_coordinates, tau_to_viscosity


def sphere_scene(box, platform, diameter, density, position, walls=None, tau=1.0, fixed=False):
    """A cube of fluid (Stokes, lattice units), optionally a Couette cell, with one sphere."""
    system, fluid, integrator = openmmlb.fluid_box((box, box, box), tau=tau, equilibrium=openmmlb.LBFluidForce.Linear,
                                                   wall_speed=walls)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    builder.add_sphere(position, diameter, density, fixed=fixed)
    context = mm.Context(system, integrator, platform)
    context.setPositions(builder.get_positions())
    context._keep = (system, builder)
    return fluid, integrator, context


def test_solid_nodes_are_those_strictly_inside(platform):
    centre = np.array([7.3, 8.1, 6.6])
    fluid, integrator, context = sphere_scene(16, platform, 7.0, 1.0, centre)
    x = node_coordinates(16)
    X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
    inside = (X - centre[0]) ** 2 + (Y - centre[1]) ** 2 + (Z - centre[2]) ** 2 < 3.5 ** 2
    solid = fluid.getSolidField(context)
    assert np.array_equal(solid >= 0, inside)
    assert np.all(fluid.getDensityField(context)[inside] == 0)
    # The fluid carries no mass inside the sphere.
    assert fluid.getTotalMass(context) == pytest.approx(16 ** 3 - inside.sum(), rel=1e-13)
    # A sphere in fluid at rest feels nothing (the reference pressure cancels on every link).
    integrator.step(5)
    force = context.getState(getForces=True).getForces(asNumpy=True)._value[0]
    assert np.abs(force).max() < 1e-13


def test_a_node_inside_two_spheres_belongs_to_the_one_it_is_deeper_in(platform):
    system, fluid, integrator = openmmlb.fluid_box((16, 16, 16), tau=1.0)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    centres = np.array([[6.2, 8.1, 7.9], [10.4, 8.3, 8.2]])  # overlapping: 4.2 apart, radii 3 and 2.5
    builder.add_sphere(centres[0], 6.0, 1.0)
    builder.add_sphere(centres[1], 5.0, 1.0)
    context = mm.Context(system, integrator, platform)
    context.setPositions(builder.get_positions())
    x = node_coordinates(16)
    X = np.stack(np.meshgrid(x, x, x, indexing="ij"), axis=-1)
    depth = np.stack([np.linalg.norm(X - c, axis=-1) - r for c, r in zip(centres, (3.0, 2.5))])
    expected = np.where(depth.min(axis=0) < 0, depth.argmin(axis=0), -1)
    solid = fluid.getSolidField(context)
    assert np.array_equal(solid, expected)
    assert ((depth[0] < 0) & (depth[1] < 0)).sum() > 0  # there are shared nodes


def test_sphere_cut_by_a_wall_has_no_nodes_beyond_it(platform):
    # A sphere whose centre is 1.8 nm from the wall at x = 0: its solid nodes are those inside it
    # and inside the box; links that cross the wall bounce back from the wall alone.
    centre = np.array([1.8, 8.2, 7.6])
    system, fluid, integrator = openmmlb.fluid_box((16, 16, 16), tau=1.0, wall_speed=0.01)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    builder.add_sphere(centre, 6.0, 1.0, fixed=True)
    context = mm.Context(system, integrator, platform)
    context.setPositions(builder.get_positions())
    x = node_coordinates(16)
    X = np.stack(np.meshgrid(x, x, x, indexing="ij"), axis=-1)
    assert np.array_equal(fluid.getSolidField(context) >= 0, np.linalg.norm(X - centre, axis=-1) < 3.0)
    integrator.step(200)
    force = context.getState(getForces=True).getForces(asNumpy=True)._value[0]
    assert np.isfinite(force).all()
    assert force[1] < 0  # the fluid near the wall at x = 0 moves with it, at -0.01 along y, and drags the sphere


def test_free_sphere_in_couette_rotates_at_half_the_shear_rate(platform):
    # Case b1: D = 8 at the centre of a 40^3 Couette cell, Stokes, rho_s = rho_f, symmetric placement.
    box, U = 40, 0.02
    shear = 2 * U / box
    fluid, integrator, context = sphere_scene(box, platform, 8.0, 1.0, (20, 20, 20), walls=U)
    fluid.setVelocityField(context, openmmlb.couette_profile(fluid, U))
    integrator.step(1000)
    spin = integrator.getAngularVelocities()[0]
    assert spin.z / shear == pytest.approx(0.5, rel=0.01)
    assert abs(spin.x) < 1e-12 and abs(spin.y) < 1e-12
    # b2: no lateral drift of the centre by symmetry
    v = context.getState(getVelocities=True).getVelocities(asNumpy=True)._value[0]
    assert np.abs(v).max() < 1e-3 * shear * 8.0


def hasimoto_radius(force, viscosity, velocity, box):
    """The a_h of F = 6 pi eta a_h U / H(a_h/L), H(x) = 1 - 2.837x + 4.19x^3 - 27.4x^6 (Hasimoto 1959)."""
    def H(x):
        return 1 - 2.837 * x + 4.19 * x ** 3 - 27.4 * x ** 6
    return brentq(lambda a: a / H(a / box) - force / (6 * np.pi * viscosity * velocity), 0.5, box / 4)


def test_fixed_sphere_drag_matches_hasimoto(platform):
    # Case c1: a fixed sphere D = 8 in a periodic 32^3 box; a uniform body force drives the fluid.
    box, g, a = 32, 1e-6, 4.0
    nu = tau_to_viscosity(1.0)
    fluid, integrator, context = sphere_scene(box, platform, 2 * a, 1.0, (16, 16, 16), fixed=True)
    fluid.setBodyAcceleration(mm.Vec3(g, 0, 0))
    fluid.updateParametersInContext(context)
    integrator.step(1500)  # several viscous times L^2/(4 pi^2 nu): the drag is quasi-steady
    state = context.getState(getForces=True, getPositions=True)
    force = state.getForces(asNumpy=True)._value[0, 0]
    fluid_nodes = fluid.getSolidField(context) < 0
    mean_velocity = fluid.getVelocityField(context)[..., 0][fluid_nodes].mean()
    a_h = hasimoto_radius(force, nu, mean_velocity, box)
    assert abs(a_h - a) <= 0.2
    # The obstacle neither moved nor turned.
    assert np.array_equal(state.getPositions(asNumpy=True)._value[0], [16, 16, 16])
    assert integrator.getAngularVelocities()[0] == mm.Vec3(0, 0, 0)


def test_momentum_of_fluid_and_moving_fibre_is_conserved(platform):
    # Case g1: periodic box, no walls, a flexible 5-sphere fibre launched with U and Omega.
    system, fluid, integrator = openmmlb.fluid_box((32, 32, 32), tau=0.8)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    builder.add_fibre(5, 4.0, (7.3, 15.2, 16.4), (1, 0.2, 0.1), 3.0, 37.5)
    context = mm.Context(system, integrator, platform)
    context.setPositions(builder.get_positions())
    context.setVelocities([mm.Vec3(0.05, -0.02, 0.01)] * 5)
    integrator.setAngularVelocities([mm.Vec3(0.0, 0.0, 0.002)] * 5)
    masses = np.array([system.getParticleMass(i)._value for i in range(5)])

    def total():
        v = context.getState(getVelocities=True).getVelocities(asNumpy=True)._value
        p = fluid.getTotalMomentum(context)
        return np.array([p.x, p.y, p.z]) + masses @ v

    p0 = total()
    mass0 = fluid.getTotalMass(context)
    for block in range(4):
        integrator.step(25)
        assert np.abs(total() - p0).max() <= 1e-12 * np.abs(p0).max() * 25 * (block + 1)
    moved = context.getState(getPositions=True).getPositions(asNumpy=True)._value[0] - np.array([7.3, 15.2, 16.4])
    assert np.linalg.norm(moved) > 1.0  # it did cross nodes (covering and uncovering happened)
    # The fluid mass changes by the nodes covered and uncovered (reported, not asserted as conserved).
    assert abs(fluid.getTotalMass(context) - mass0) < 0.01 * mass0


def test_sphere_moving_with_the_fluid_feels_no_mean_force(platform):
    # Case g2 (Galilean check): fluid and sphere both at U = 0.02 along x, quadratic equilibrium.
    # Over 100 steps (two node crossings) the force averages to zero up to covering noise.
    system, fluid, integrator = openmmlb.fluid_box((24, 24, 24), tau=0.8)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    builder.add_sphere((10.3, 12.1, 11.7), 8.0, 1.0)
    context = mm.Context(system, integrator, platform)
    context.setPositions(builder.get_positions())
    U = np.array([0.02, 0.0, 0.0])
    fluid.setVelocityField(context, np.broadcast_to(U, (24, 24, 24, 3)))
    context.setVelocities([mm.Vec3(*U)])
    forces = []
    for _ in range(100):
        integrator.step(1)
        forces.append(context.getState(getForces=True).getForces(asNumpy=True)._value[0])
    stokes = 6 * np.pi * tau_to_viscosity(0.8) * 4.0 * 0.02  # 6 pi eta a U, rho = 1
    assert np.abs(np.mean(forces, axis=0)).max() <= 1e-3 * stokes
    v = context.getState(getVelocities=True).getVelocities(asNumpy=True)._value[0]
    assert np.abs(v - U).max() < 1e-3 * 0.02


@pytest.mark.parametrize("diameter", [4.0, 6.0])
def test_light_small_spheres_are_stable_at_equal_density(platform, diameter):
    # physics.md 4.2: an explicit update diverges here (D = 6 at rho_s = rho_f); the implicit drag does not.
    box = int(5 * diameter)
    U = 0.02
    shear = 2 * U / box
    fluid, integrator, context = sphere_scene(box, platform, diameter, 1.0, np.full(3, box / 2) + [0.23, -0.31, 0.17], walls=U)
    fluid.setVelocityField(context, openmmlb.couette_profile(fluid, U))
    integrator.step(1200)
    spin = integrator.getAngularVelocities()[0].z / shear
    assert 0.4 < spin < 0.55  # near 1/2; coarse staircase spheres off-centre on the lattice turn a few % slower


def test_a_sphere_that_moves_more_than_a_node_per_step_is_an_error(platform):
    fluid, integrator, context = sphere_scene(16, platform, 4.0, 1000.0, (8, 8, 8))
    context.setVelocities([mm.Vec3(1.5, 0, 0)])
    with pytest.raises(mm.OpenMMException, match=r"moved 1.4\d* nm in one step, more than the lattice spacing"):
        integrator.step(1)


def test_checkpoint_with_spheres_and_spin_is_bit_identical(platform):
    box, U = 16, 0.02
    fluid, integrator, context = sphere_scene(box, platform, 5.0, 0.7, (7.7, 8.2, 8.4), walls=U)
    fluid.setVelocityField(context, openmmlb.couette_profile(fluid, U))
    context.setVelocities([mm.Vec3(0.01, 0.02, 0)])
    integrator.step(20)
    checkpoint = context.createCheckpoint()
    integrator.step(30)
    first = (fluid.getVelocityField(context), integrator.getAngularVelocities(),
             context.getState(getPositions=True).getPositions())
    context.loadCheckpoint(checkpoint)
    integrator.step(30)
    second = (fluid.getVelocityField(context), integrator.getAngularVelocities(),
              context.getState(getPositions=True).getPositions())
    assert np.array_equal(first[0], second[0])
    assert first[1] == second[1] and first[2] == second[2]


def test_sphere_input_errors(platform):
    fluid = openmmlb.LBFluidForce(8, 8, 8, 1.0)
    with pytest.raises(mm.OpenMMException, match=r"addSphere: radius = -1"):
        fluid.addSphere(0, -1.0)
    fluid.addSphere(3, 2.0)
    with pytest.raises(mm.OpenMMException, match=r"already a sphere"):
        fluid.addSphere(3, 1.0)
    def one_particle_system(force):
        system = mm.System()
        system.addParticle(1.0)
        system.setDefaultPeriodicBoxVectors(mm.Vec3(8, 0, 0), mm.Vec3(0, 8, 0), mm.Vec3(0, 0, 8))
        system.addForce(force)
        return system

    fluid.setViscosity(0.1)
    system = one_particle_system(fluid)
    with pytest.raises(mm.OpenMMException, match=r"sphere 0 is particle 3, but the System has 1 particles"):
        mm.Context(system, openmmlb.FibreIntegrator(1.0), platform)
    big = openmmlb.LBFluidForce(8, 8, 8, 1.0)
    big.setViscosity(0.1)
    big.addSphere(0, 3.5)
    system2 = one_particle_system(big)
    with pytest.raises(mm.OpenMMException, match=r"diameter 7 nm.*only 8 nodes"):
        mm.Context(system2, openmmlb.FibreIntegrator(1.0), platform)
