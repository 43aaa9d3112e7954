"""Bad input gets a clear error that names the value and what is allowed: geometry (checked when the
spheres are first placed), memory, units, the builder's arguments; and help() shows what the C++ doc
comments say."""

import math

import numpy as np
import openmm as mm
import pytest
from openmm import unit

import openmmlb
from conftest import sphere_box


@pytest.mark.device
@pytest.mark.parametrize("centre, radius, mass, message", [
    ((1.0, 10, 10), 3.0, 10.0, r"sphere 0 \(particle 0, radius 3 nm\) at x = 1 nm crosses the walls at x = 0 and 20 nm; "
                               r"a free sphere's centre must lie in \[3, 17\] nm"),
    ((19.5, 10, 10), 2.0, 10.0, r"at x = 19.5 nm crosses the walls"),
    ((-2.5, 10, 10), 2.0, 0.0, r"at x = -2.5 nm lies beyond the walls at x = 0 and 20 nm; .* a fixed one must reach into the box"),
])
def test_spheres_crossing_or_beyond_a_wall_are_refused(platform, centre, radius, mass, message):
    fluid, integrator, context = sphere_box(platform, [centre], [radius], [mass])
    with pytest.raises(mm.OpenMMException, match="LBFluidForce: .*" + message):
        integrator.step(1)


@pytest.mark.device
def test_a_fixed_sphere_may_be_cut_by_a_wall(platform):
    fluid, integrator, context = sphere_box(platform, [(1.0, 10, 10)], [3.0], [0.0])
    integrator.step(1)
    assert (fluid.getSolidField(context) == 0).sum() > 0


@pytest.mark.device
def test_a_sphere_too_small_to_cover_a_node_is_refused(platform):
    with pytest.raises(mm.OpenMMException, match=r"sphere 0 \(particle 0\) has radius 0.8 nm = 0.8 lattice spacings; "
                                                 r"a sphere must be larger than sqrt\(3\)/2 dx = 0.866025 nm"):
        sphere_box(platform, [(10, 10, 10)], [0.8])
    # just above the limit it covers a node wherever it is, here at a cube's centre between eight nodes
    fluid, integrator, context = sphere_box(platform, [(10.0, 10.0, 10.0)], [0.87])
    integrator.step(1)
    assert (fluid.getSolidField(context) == 0).sum() == 8


@pytest.mark.device
def test_a_fixed_sphere_covering_no_node_is_refused(platform):
    # cut by the wall so deeply that no node of the box lies inside it
    fluid, integrator, context = sphere_box(platform, [(-1.2, 10.5, 10.5)], [1.5], [0.0])
    with pytest.raises(mm.OpenMMException, match=r"sphere 0 \(particle 0, radius 1.5 nm\) covers no node of the lattice"):
        integrator.step(1)


@pytest.mark.device
def test_overlapping_spheres_are_refused_touching_ones_are_not(platform):
    fluid, integrator, context = sphere_box(platform, [(6, 10, 10), (9, 10, 10)], [2.0, 2.0], walls=False)
    with pytest.raises(mm.OpenMMException, match=r"spheres 0 and 1 \(particles 0 and 1\) overlap at the start: their centres "
                                                 r"are 3 nm apart, less than the sum of their radii 4 nm"):
        integrator.step(1)
    # across the periodic boundary (minimum image) as well
    fluid, integrator, context = sphere_box(platform, [(1, 10, 10), (18, 10, 10)], [2.0, 2.0], walls=False)
    with pytest.raises(mm.OpenMMException, match=r"overlap at the start: their centres are 3 nm apart"):
        integrator.step(1)
    fluid, integrator, context = sphere_box(platform, [(6, 10, 10), (10, 10, 10)], [2.0, 2.0], walls=False)
    integrator.step(1)


@pytest.mark.device
def test_a_box_changed_after_the_context_is_an_error(platform):
    fluid, integrator, context = sphere_box(platform, [(10, 10, 10)], [2.0])
    integrator.step(1)
    context.setPeriodicBoxVectors(mm.Vec3(30, 0, 0), mm.Vec3(0, 20, 0), mm.Vec3(0, 0, 20))
    with pytest.raises(mm.OpenMMException, match=r"the periodic box is now \(30, 20, 20\) nm, but the fluid's grid is "
                                                 r"20 x 20 x 20 nodes of 1 nm = \(20, 20, 20\) nm"):
        integrator.step(1)


@pytest.mark.device
def test_a_grid_larger_than_the_memory_is_refused_before_allocating(platform):
    n = 4000
    fluid = openmmlb.LBFluidForce(n, n, n, 1.0)
    system = mm.System()
    system.addParticle(0.0)
    system.setDefaultPeriodicBoxVectors(mm.Vec3(n, 0, 0), mm.Vec3(0, n, 0), mm.Vec3(0, 0, n))
    system.addForce(fluid)
    with pytest.raises(mm.OpenMMException, match=r"the 4000 x 4000 x 4000 grid needs 7680 GB \(120 bytes per node: 15 "
                                                 r"double-precision populations\), but this machine has [0-9.]+ GB available"):
        mm.Context(system, openmmlb.FibreIntegrator(1.0), platform)


# ---- units -------------------------------------------------------------------------------------

def test_fluid_setters_take_quantities():
    fluid = openmmlb.LBFluidForce(8, 8, 8, 5 * unit.angstrom)
    assert fluid.getSpacing() == pytest.approx(0.5)
    fluid.setDensity(1 * unit.gram / unit.centimeter ** 3)  # water: 1e-21 g/nm^3 times Avogadro's number
    assert fluid.getDensity() == pytest.approx(602.214076)
    fluid.setViscosity(1e-6 * unit.meter ** 2 / unit.second)  # water's kinematic viscosity
    assert fluid.getViscosity() == pytest.approx(1.0)
    fluid.setWalls(0, mm.Vec3(0, -2, 0) * unit.angstrom / unit.picosecond, (0, 100 * unit.meter / unit.second, 0))
    low, high = fluid.getWallVelocities(0)
    assert low[1] == pytest.approx(-0.2) and high[1] == pytest.approx(0.1)
    fluid.setBodyAcceleration(mm.Vec3(1e9, 0, 0) * unit.meter / unit.second ** 2)
    assert fluid.getBodyAcceleration()[0] == pytest.approx(1e-6)
    fluid.addSphere(0, 20 * unit.angstrom)
    assert fluid.getSphereParameters(0)[1] == pytest.approx(2.0)
    integrator = openmmlb.FibreIntegrator(20 * unit.femtosecond)
    assert integrator.getStepSize().value_in_unit(unit.picosecond) == pytest.approx(0.02)
    integrator.addFibre([1, 2], [1 * unit.nanometer, 10 * unit.angstrom])
    assert integrator.getFibreRadii(0) == pytest.approx([1.0, 1.0])
    integrator.setFibreTorsionalStiffness(0, 3 * unit.kilojoule_per_mole / unit.radian)
    assert integrator.getFibreTorsionalStiffness(0) == 3


@pytest.mark.parametrize("call, message", [
    (lambda f: f.setViscosity(1 * unit.amu), r"setViscosity: viscosity = 1 Da: the unit dalton is not one of kinematic viscosity"),
    (lambda f: f.setViscosity(1e-3 * unit.pascal * unit.second), r"not one of kinematic viscosity \(a dynamic viscosity divided by the density\)"),
    (lambda f: f.setDensity(1 * unit.nanometer), r"setDensity: density = 1 nm: the unit nanometer is not one of mass density"),
    (lambda f: f.setWalls(0, mm.Vec3(0, 1, 0) * unit.nanometer, mm.Vec3(0, 0, 0)), r"setWalls: lowVelocity .* not one of velocity"),
    (lambda f: f.addSphere(0, 2 * unit.picosecond), r"addSphere: radius = 2 ps: the unit picosecond is not one of length"),
])
def test_a_quantity_of_the_wrong_dimension_is_a_type_error(call, message):
    with pytest.raises(TypeError, match=message):
        call(openmmlb.LBFluidForce(8, 8, 8, 1.0))


def test_builder_takes_quantities_and_checks_its_arguments():
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(100, 0, 0), mm.Vec3(0, 100, 0), mm.Vec3(0, 0, 100))
    integrator = openmmlb.FibreIntegrator(1.0)
    builder = openmmlb.FibreBuilder(system, integrator, repulsion_strength=1 * unit.kilojoule_per_mole / unit.nanometer)
    fibre = builder.addFibre(3, 40 * unit.angstrom, [50, 50, 50] * unit.nanometer, (1, 0, 0),
                              1 * unit.gram / unit.centimeter ** 3, 1 * unit.gigapascal, shear_modulus=0.4 * unit.gigapascal)
    # mass = rho pi D^3/6 with rho = 602.2 amu/nm^3, D = 4 nm; kb = E pi a^4/(4 D) with E = 602.2 kJ/mol/nm^3
    assert system.getParticleMass(0).value_in_unit(unit.dalton) == pytest.approx(602.214076 * math.pi * 64 / 6)
    assert fibre.bending_constant == pytest.approx(602.214076 * math.pi * 16 / 4 / 4)
    assert fibre.torsional_stiffness == pytest.approx(0.4 * 602.214076 * math.pi * 8 / 4)
    positions = builder.getPositions().value_in_unit(unit.nanometer)
    assert positions[2][0] == pytest.approx(58.0)
    for kwargs, error, message in [
            (dict(n_spheres=4.5), ValueError, r"n_spheres = 4.5 is not allowed: a fibre needs a whole number of spheres"),
            (dict(direction=(1, 0)), ValueError, r"direction = \(1, 0\) has 2 components; give three"),
            (dict(start=5.0), ValueError, r"start = 5.0: give three coordinates"),
            (dict(density=1 * unit.nanometer), TypeError, r"addFibre: density = 1 nm: the unit nanometer is not one of mass density"),
            (dict(young_modulus=1 * unit.newton), TypeError, r"young_modulus .* not one of pressure")]:
        arguments = dict(n_spheres=3, diameter=4.0, start=(10, 10, 10), direction=(1, 0, 0), density=1.0, young_modulus=37.5)
        arguments.update(kwargs)
        with pytest.raises(error, match=message):
            builder.addFibre(**arguments)


def test_help_shows_the_cpp_documentation():
    assert "measured in nm^2/ps" in openmmlb.LBFluidForce.setViscosity.__doc__
    assert "default 0.893 nm^2/ps" in openmmlb.LBFluidForce.setViscosity.__doc__
    assert "default 602.2 amu/nm^3" in openmmlb.LBFluidForce.setDensity.__doc__
    assert "0 (automatic) or the number of substeps" in openmmlb.FibreIntegrator.setFibreSubsteps.__doc__
    assert "openmm.unit Quantity" in openmmlb.LBFluidForce.__doc__
