"""The trajectory analysis against synthetic Jeffery orbits and shapes whose answers are known, and the
reporters and files read back: the fibre CSV, the VTK flow field, the PDB with sphere radii."""

import math

import numpy as np
import openmm as mm
import pytest
from openmm import app, unit

import openmmlb
from openmmlb import analysis


def jeffery_fibre(r_e, shear, times, n=5, D=4.0, phi0=0.3):
    """Sphere centres of a straight fibre turning on Jeffery's orbit (angle phi from the gradient axis x)."""
    phi = np.array([analysis.jefferyAngle(phi0, shear * t, r_e) for t in times])
    axis = np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], axis=1)
    offsets = (np.arange(n) - (n - 1) / 2) * D
    return 50.0 + axis[:, None, :] * offsets[None, :, None]


def test_period_and_orientation_of_a_synthetic_jeffery_orbit():
    r_e, shear = 4.887, 1e-3
    T = analysis.jefferyPeriod(r_e) / shear
    times = np.arange(0, 3.2 * T, 20.0)
    x = jeffery_fibre(r_e, shear, times)
    period, count = analysis.periodFromDisplacement(times, x, discard=0.2)
    assert count >= 2
    assert period == pytest.approx(T, rel=1e-4)
    phi = analysis.flowGradientAngle(x)
    assert np.all(np.diff(phi) > 0)  # unwrapped, turning toward the flow
    # the orientation's distribution is Jeffery's for the right r_e and not for another
    whole = times < 3 * T
    assert analysis.orientationCdfDeviation(x[whole], r_e) < 0.01
    assert analysis.orientationCdfDeviation(x[whole], 2 * r_e) > 0.05
    with pytest.raises(ValueError, match="zero crossings"):
        analysis.periodFromDisplacement(times[times < 1.2 * T], x[times < 1.2 * T])


def chain(angles, D=4.0):
    """A planar chain whose joints turn by these angles (rad, signed)."""
    x, phi = [np.zeros(3)], 0.0
    for i in range(len(angles) + 1):
        x.append(x[-1] + D * np.array([math.cos(phi), math.sin(phi), 0.0]))
        if i < len(angles):
            phi += angles[i]
    return np.array(x)


def test_orbit_classes_of_known_shapes():
    straight = chain([0.0] * 7)
    gently = chain([0.12] * 7)  # l = 0.963
    c_shape = chain([0.3] * 7)  # l = 0.780, one sense of curvature
    s_shape = chain([0.6, 0.6, 0.6, 0.0, -0.6, -0.6, -0.6])  # l = 0.788
    coil = chain([0.7] * 7)
    assert analysis.endToEndRatio(straight[None], 4.0)[0] == pytest.approx(1.0)
    assert list(analysis.curvatureSigns(s_shape)) in ([1, 1, 1, 0, -1, -1, -1], [-1, -1, -1, 0, 1, 1, 1])
    # a run: straight, then bent, then straight again (or not)
    assert analysis.orbitClass(np.stack([straight, straight]), 4.0)[0] == "rigid"
    springy, l_min = analysis.orbitClass(np.stack([straight, gently, straight]), 4.0)
    assert springy == "springy" and l_min == pytest.approx(analysis.endToEndRatio(gently[None], 4.0)[0])
    assert analysis.orbitClass(np.stack([straight, c_shape, straight]), 4.0)[0] == "springy"
    assert analysis.orbitClass(np.stack([straight, c_shape, c_shape]), 4.0)[0] == "complex"  # never straightens
    assert 0.5 < analysis.endToEndRatio(s_shape[None], 4.0)[0] < 0.9
    assert analysis.orbitClass(np.stack([straight, s_shape, straight]), 4.0)[0] == "snake or S-turn"
    assert analysis.orbitClass(np.stack([straight, coil, coil]), 4.0)[0] == "complex"


def sheared_fibre(platform):
    system, fluid, integrator = openmmlb.fluidBox((24, 16, 16), tau=1.0, wall_speed=0.05)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    fibre = builder.addFibre(5, 3.0, (6, 8, 8), (1, 0.3, 0), 1.0, 37.5, shear_modulus=37.5 / 2.6)
    simulation = app.Simulation(builder.topology, system, integrator, platform)
    simulation.context.setPositions(builder.getPositions())
    fluid.setVelocityField(simulation.context, openmmlb.couetteProfile(fluid, 0.05))
    return simulation, fluid, builder, fibre


def test_fibre_reporter_writes_what_the_state_says(platform, tmp_path):
    simulation, fluid, builder, fibre = sheared_fibre(platform)
    simulation.reporters.append(openmmlb.FibreReporter(str(tmp_path / "fibres.csv"), 50, builder))
    simulation.step(200)
    rows = np.genfromtxt(tmp_path / "fibres.csv", delimiter=",", names=True)
    assert list(rows["time_ps"]) == [50, 100, 150, 200]
    x = simulation.context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)[fibre.particles]
    ends = x[-1] - x[0]
    assert rows["angle_deg"][-1] == pytest.approx(math.degrees(math.atan2(ends[1], ends[0])), abs=1e-5)
    assert rows["end_to_end_ratio"][-1] == pytest.approx(np.linalg.norm(ends) / 12.0, abs=1e-7)
    assert rows["twist_rad"][-1] == pytest.approx(sum(simulation.integrator.getFibreTwists(0)), abs=1e-6)
    assert np.all(np.diff(rows["angle_deg"]) > 0)  # it turns with the shear


def test_flow_field_reporter_writes_vtk_image_data(platform, tmp_path):
    simulation, fluid, builder, fibre = sheared_fibre(platform)
    simulation.reporters.append(openmmlb.FlowFieldReporter(str(tmp_path / "flow"), 100, fluid))
    simulation.step(200)
    arrays, spacing = openmmlb.readVti(str(tmp_path / "flow_000200.vti"))
    assert spacing == 1.0
    assert np.array_equal(arrays["velocity"], fluid.getVelocityField(simulation.context))
    assert np.array_equal(arrays["density"], fluid.getDensityField(simulation.context))
    assert np.array_equal(arrays["solid"], fluid.getSolidField(simulation.context))
    # the structure ParaView needs: an ImageData of the grid's extent, and a collection of the files
    import xml.etree.ElementTree as ET
    image = ET.parse(tmp_path / "flow_000200.vti").getroot().find("ImageData")
    assert image.get("WholeExtent") == "0 23 0 15 0 15" and image.get("Origin") == "0.5 0.5 0.5"
    files = [d.get("file") for d in ET.parse(tmp_path / "flow.pvd").getroot().iter("DataSet")]
    assert files == ["flow_000100.vti", "flow_000200.vti"]


def test_pdb_carries_the_sphere_radii(platform, tmp_path):
    simulation, fluid, builder, fibre = sheared_fibre(platform)
    openmmlb.writePdb(str(tmp_path / "fibre.pdb"), builder)
    atoms = [line for line in open(tmp_path / "fibre.pdb") if line.startswith(("ATOM", "HETATM"))]
    assert len(atoms) == 5
    assert all(float(line[60:66]) == pytest.approx(15.0) for line in atoms)  # radius 1.5 nm in angstrom
    pdb = app.PDBFile(str(tmp_path / "fibre.pdb"))
    assert pdb.topology.getNumAtoms() == 5


def test_convergence_fits_recover_known_orders():
    from openmmlb.analysis import extrapolate, powerLaw

    N = np.array([4.0, 6.0, 8.0, 12.0, 16.0])
    p, C = powerLaw(N, 0.3 * N ** -2.0)
    assert p == pytest.approx(-2.0, abs=1e-12) and C == pytest.approx(0.3, rel=1e-12)
    # a limit approached at first order, with and without the order given
    values = 33.0 + 5.0 / N
    assert extrapolate(N, values, order=1)[0] == pytest.approx(33.0, rel=1e-12)
    limit, c, order = extrapolate(N, values)
    assert (limit, c, order) == pytest.approx((33.0, 5.0, 1.0), rel=1e-6)
    with pytest.raises(ValueError, match="at least three"):
        extrapolate(N[:2], values[:2])
