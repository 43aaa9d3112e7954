"""Resolved spheres in the fluid against independent numbers: the solid map, rotation in shear
(lambda/2), drag in a periodic array (Hasimoto), momentum conservation, stability, errors."""

import re

import numpy as np
import openmm as mm
import pytest

import openmmlb
from conftest import node_coordinates, tau_to_viscosity
import fixtures


def sphere_scene(box, platform, diameter, density, position, walls=None, tau=1.0, fixed=False):
    """A cube of fluid (Stokes, lattice units), optionally a Couette cell, with one sphere."""
    system, fluid, integrator = openmmlb.fluidBox((box, box, box), tau=tau, equilibrium=openmmlb.LBFluidForce.Linear,
                                                   wall_speed=walls)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    builder.addSphere(position, diameter, density, fixed=fixed)
    context = mm.Context(system, integrator, platform)
    context.setPositions(builder.getPositions())
    context._keep = (system, builder)
    return fluid, integrator, context


@pytest.mark.device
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


@pytest.mark.device
def test_a_node_inside_two_spheres_belongs_to_the_one_it_is_deeper_in(platform):
    system, fluid, integrator = openmmlb.fluidBox((16, 16, 16), tau=1.0)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    # Overlapping: 4.2 apart, radii 3 and 2.5. Free spheres may not start so (test_bad_input.py) but can
    # be pushed into each other during a run; fixed ones (a compound obstacle) may.
    centres = np.array([[6.2, 8.1, 7.9], [10.4, 8.3, 8.2]])
    builder.addSphere(centres[0], 6.0, 1.0, fixed=True)
    builder.addSphere(centres[1], 5.0, 1.0, fixed=True)
    context = mm.Context(system, integrator, platform)
    context.setPositions(builder.getPositions())
    x = node_coordinates(16)
    X = np.stack(np.meshgrid(x, x, x, indexing="ij"), axis=-1)
    depth = np.stack([np.linalg.norm(X - c, axis=-1) - r for c, r in zip(centres, (3.0, 2.5))])
    expected = np.where(depth.min(axis=0) < 0, depth.argmin(axis=0), -1)
    solid = fluid.getSolidField(context)
    assert np.array_equal(solid, expected)
    assert ((depth[0] < 0) & (depth[1] < 0)).sum() > 0  # there are shared nodes


def cut_sphere_wrench(platform, wall_speed, centre=(1.8, 8.0, 8.0), radius=3.0, steps=2000):
    """A fixed sphere cut by the wall at x = 0 in a 16^3 Couette cell (Stokes, tau = 1), started on
    the Couette profile: (hydrodynamic force, torque, relative mass change, solid map) after the steps."""
    system, fluid, integrator = openmmlb.fluidBox((16, 16, 16), tau=1.0, wall_speed=wall_speed,
                                                   equilibrium=openmmlb.LBFluidForce.Linear)
    system.addParticle(0.0)  # a massless particle: a fixed obstacle, and no wall repulsion on it
    fluid.addSphere(0, radius)
    context = mm.Context(system, integrator, platform)
    context.setPositions([mm.Vec3(*centre)])
    fluid.setVelocityField(context, openmmlb.couetteProfile(fluid, wall_speed))
    solid = fluid.getSolidField(context)
    mass0 = fluid.getTotalMass(context)
    integrator.step(steps)
    force = context.getState(getForces=True).getForces(asNumpy=True)._value[0]
    t = fluid.getSphereTorques(context)[0]
    return force, np.array([t.x, t.y, t.z]), fluid.getTotalMass(context) / mass0 - 1, solid


@pytest.mark.device
def test_sphere_cut_by_a_wall_has_no_nodes_beyond_it(platform):
    # A sphere of radius 3 whose centre is 1.8 nm from the wall at x = 0: its solid nodes are those
    # inside it and inside the box; links that cross the wall bounce back from the wall alone.
    centre = np.array([1.8, 8.0, 8.0])
    F1, T1, dm1, solid = cut_sphere_wrench(platform, 0.01, centre)
    x = node_coordinates(16)
    X = np.stack(np.meshgrid(x, x, x, indexing="ij"), axis=-1)
    assert np.array_equal(solid >= 0, np.linalg.norm(X - centre, axis=-1) < 3.0)
    F2, T2, dm2, _ = cut_sphere_wrench(platform, 0.005, centre)
    # Every link of every fluid node bounces from exactly one surface and the walls move tangentially,
    # so the fluid keeps its mass (measured 1.1e-13 over 2000 steps).
    assert abs(dm1) < 1e-12 and abs(dm2) < 1e-12
    # The fluid near the wall at x = 0 moves with it, along -y, and drags the sphere.
    assert F1[1] < 0 and T1[2] < 0
    # Mirror symmetry z -> -z: no force along z, no torque about x or y (measured 1e-15 of F_y).
    for value in (F1[2], T1[0], T1[1], F2[2], T2[0], T2[1]):
        assert abs(value) < 1e-12 * abs(F1[1])
    # Stokes flow: the lattice equations are linear in the flow (linear equilibrium, moving walls with the
    # reference density), so the drag and the torque are linear in the wall speed, and the mirror
    # y -> -y combined with flow reversal leaves no normal force at all (measured 3e-15 of F_y).
    assert F1[1] / F2[1] == pytest.approx(2.0, rel=1e-9)
    assert T1[2] / T2[2] == pytest.approx(2.0, rel=1e-9)
    assert abs(F1[0]) < 1e-12 * abs(F1[1]) and abs(F2[0]) < 1e-12 * abs(F2[1])


def test_free_sphere_in_couette_rotates_at_half_the_shear_rate(platform):
    # Case b1: D = 8 at the centre of a 40^3 Couette cell, Stokes, rho_s = rho_f, symmetric placement.
    box, U = 40, 0.02
    shear = 2 * U / box
    fluid, integrator, context = sphere_scene(box, platform, 8.0, 1.0, (20, 20, 20), walls=U)
    fluid.setVelocityField(context, openmmlb.couetteProfile(fluid, U))
    integrator.step(1000)
    spin = integrator.getAngularVelocities()[0]
    assert spin.z / shear == pytest.approx(0.5, rel=0.01)
    assert abs(spin.x) < 1e-12 and abs(spin.y) < 1e-12
    # b2: no lateral drift of the centre by symmetry
    v = context.getState(getVelocities=True).getVelocities(asNumpy=True)._value[0]
    assert np.abs(v).max() < 1e-3 * shear * 8.0


@pytest.mark.device
def test_fields_and_kinetic_energy_see_the_spheres_rigid_motion(platform):
    # Inside a sphere the velocity field is its rigid motion U + Omega x (x - R) and the density 0;
    # the State's kinetic energy is (1/2) m U^2 + (1/2) I Omega^2 with I = (2/5) m a^2. Between steps
    # the solid map (and R) are where the sphere was at the start of the last step: the next step
    # moves the map first, with the covering impulses, so that momentum balances at every step's end.
    D, density = 6.0, 2.0
    centre = np.array([8.3, 7.6, 8.9])
    fluid, integrator, context = sphere_scene(16, platform, D, density, centre)
    U, omega = np.array([0.004, -0.003, 0.002]), np.array([1e-3, 2e-3, -1.5e-3])
    context.setVelocities([mm.Vec3(*U)])
    integrator.setAngularVelocities([mm.Vec3(*omega)])
    m = density * np.pi * D ** 3 / 6
    x = node_coordinates(16)
    X = np.stack(np.meshgrid(x, x, x, indexing="ij"), axis=-1)
    for steps in (0, 3):
        integrator.step(max(steps - 1, 0))
        R = context.getState(getPositions=True).getPositions(asNumpy=True)._value[0]
        integrator.step(min(steps, 1))
        state = context.getState(getVelocities=True, getEnergy=True)
        U = state.getVelocities(asNumpy=True)._value[0]
        omega = np.array([[w.x, w.y, w.z] for w in integrator.getAngularVelocities()])[0]
        inside = fluid.getSolidField(context) == 0
        assert np.array_equal(inside, np.linalg.norm(X - R, axis=-1) < D / 2)
        u = fluid.getVelocityField(context)
        assert np.allclose(u[inside], U + np.cross(omega, X[inside] - R), rtol=0, atol=1e-15)
        assert np.all(fluid.getDensityField(context)[inside] == 0)
        if steps == 0:  # no force yet, so the full-step velocity is the half-step one
            kinetic = 0.5 * m * U.dot(U) + 0.5 * 0.4 * m * (D / 2) ** 2 * omega.dot(omega)
            assert state.getKineticEnergy()._value == pytest.approx(kinetic, rel=1e-14)


def steady_array_drag(platform, box, a=4.0):
    """Case c1 (openmmlb.cases.sphere_array): (a_h, force, blocks) of a fixed sphere in a periodic
    array, run to a steady drag; the obstacle must neither move nor turn."""
    from openmmlb.cases.sphere_array import steady_drag

    a_h, force, blocks, context, fluid, integrator = steady_drag(platform, box, a)
    state = context.getState(getPositions=True)
    assert np.array_equal(state.getPositions(asNumpy=True)._value[0], [box / 2] * 3)
    assert integrator.getAngularVelocities()[0] == mm.Vec3(0, 0, 0)
    return a_h, force, blocks


def test_fixed_sphere_drag_matches_hasimoto(platform):
    # Case c1: a = 4 (D = 8) in periodic boxes L = 24 and 28, tau = 1, run to a steady drag; F the
    # force per cell and U the superficial velocity, as Hasimoto's series has them (docs/method.md).
    # a_h belongs to the sphere, so the series must take the box out of it: the two boxes agree within
    # 0.002 (measured 1e-4; with the drag itself for F they differ by 0.015, with the drag and the
    # fluid-node mean by 0.029). Measured a_h = 4.0164 and 4.0165 (a staircase sphere at tau = 1 is
    # 0.4% larger than its nominal radius). (Boxes 24 and 28, not larger: on the Reference platform
    # 28 and 32 took 5 minutes of the suite.)
    a = 4.0
    radii = {box: steady_array_drag(platform, box, a)[0] for box in (24, 28)}
    for box, a_h in radii.items():
        assert abs(a_h - a) <= 0.03, (box, a_h)
    assert abs(radii[24] - radii[28]) <= 0.002


@pytest.mark.device
def test_sphere_moving_with_the_fluid_feels_no_mean_force(platform):
    # Case g2 (Galilean check): fluid and sphere both at U = 0.02 along x, quadratic equilibrium.
    # Over 100 steps (two node crossings) the force averages to zero up to covering noise.
    system, fluid, integrator = openmmlb.fluidBox((24, 24, 24), tau=0.8)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    builder.addSphere((10.3, 12.1, 11.7), 8.0, 1.0)
    context = mm.Context(system, integrator, platform)
    context.setPositions(builder.getPositions())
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


# Light spheres: an explicit update of the coupling diverges at rho_s/rho_f below about 1 (D = 4, 6);
# the implicit drag does not, and the steady spin does not depend on the density.
@pytest.mark.parametrize("ratio", [0.01, 0.1])
@pytest.mark.parametrize("diameter", [4.0, 6.0])
def test_light_spheres_spin_at_half_the_shear_rate(platform, diameter, ratio):
    # Symmetric placement in a Couette cell 5 D wide: measured Omega/lambda = 0.4982 (D = 4) and
    # 0.4979 (D = 6) at every density ratio; the walls and the staircase surface account for the 0.4%.
    spin, drift = openmmlb.scenes.sphereInShear(platform, diameter, ratio)
    assert spin == pytest.approx(0.5, rel=0.01)
    assert drift < 1e-6  # the symmetric sphere stays put


@pytest.mark.device
@pytest.mark.parametrize("ratio", [0.01, 0.1])
@pytest.mark.parametrize("diameter", [4.0, 6.0])
def test_light_released_spheres_come_to_rest_with_the_fluid(platform, diameter, ratio):
    # Released at U0 = 0.01, Omega0 = 1e-3 off the lattice's symmetry in a quiescent periodic box: after
    # 1000 steps (about 60 box diffusion times at D = 4, 30 at D = 6) the sphere moves with the fluid
    # (the common velocity P/M of the conserved total momentum) and has stopped turning.
    # Measured: |U - U_c|/U0 <= 3.6e-6, |Omega|/Omega0 <= 2.3e-5, momentum drift <= 6e-15 (of M U0).
    slip, spin, momentum = fixtures.released_sphere(platform, diameter, ratio, offset=(0.23, -0.31, 0.17))
    assert slip < 1e-4
    assert spin < 1e-4
    assert momentum < 1e-13


@pytest.mark.device
def test_a_sphere_that_moves_more_than_a_node_per_step_is_an_error(platform):
    fluid, integrator, context = sphere_scene(16, platform, 4.0, 1000.0, (8, 8, 8))
    context.setVelocities([mm.Vec3(1.5, 0, 0)])
    with pytest.raises(mm.OpenMMException, match=r"particle 0 moved .* nm in one step, more than the lattice spacing 1 nm") as error:
        integrator.step(1)
    # launched at 1.5 nm/ps for one 1 ps step, and only slowed by the fluid's drag: 1 < distance <= 1.5
    moved = float(re.search(r"moved ([0-9.e+-]+) nm", str(error.value)).group(1))
    assert 1.0 < moved <= 1.5


@pytest.mark.device
def test_checkpoint_with_spheres_and_spin_is_bit_identical(platform):
    box, U = 16, 0.02
    fluid, integrator, context = sphere_scene(box, platform, 5.0, 0.7, (7.7, 8.2, 8.4), walls=U)
    fluid.setVelocityField(context, openmmlb.couetteProfile(fluid, U))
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


@pytest.mark.device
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
