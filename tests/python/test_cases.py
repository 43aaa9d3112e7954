"""The paper's cases (openmmlb.cases) at small sizes, against independent numbers, and the command
line end to end. The full-size runs and their results are in docs/paper.md."""

import dataclasses
import json
import math
import os
import subprocess
import sys

import pytest

import openmmlb
from openmmlb import analysis, cases


def test_every_case_has_paper_defaults_and_a_runner():
    assert sorted(cases.CASES) == sorted(["couette", "shear_wave", "sphere_in_shear", "sphere_array", "d1", "d3", "e1", "e2",
                                          "e3", "f1", "f2", "viscosity_spheres", "viscosity_fibres"])
    # the studies' references: Einstein (1906), Batchelor & Green (1972), slender-body theory's coefficient
    assert cases.viscosity.EINSTEIN == 2.5 and cases.viscosity.BATCHELOR_GREEN == 5.2
    assert cases.viscosity.slender_body_coefficient(1.0, 36.0, 9.0) == pytest.approx(math.pi * 36 ** 3 / (6 * math.log(18)))
    # the paper's numbers, not ones this code printed
    d1, d3 = cases.parameters("d1"), cases.parameters("d3")
    assert (d1.diameter, d1.shear, d1.young_modulus) == (8.0, 1e-3, 3.75)
    assert (d3.diameter, d3.shear) == (4.0, 2e-3)
    e1, e2, e3 = cases.parameters("e1"), cases.parameters("e2"), cases.parameters("e3")
    assert (e1.diameter, e1.reynolds, e1.tau, e1.young_modulus) == (8.0, 16.0, 1.0, 37.5)
    assert (e2.reynolds, e2.tau) == (26.67, 0.8) and e3.diameter == 12.0
    assert cases.five_sphere.PAPER["e1"] == {"period_flexible": 35.16, "period_rigid": 33.5}
    assert cases.r9_fibre.PAPER["d1"]["period"] == 49.8
    # scaling keeps the bending ratio of the paper's moduli: E D and lambda D fixed
    f1 = cases.parameters("f1", diameter=8.0)
    assert f1.moduli == pytest.approx((3.75, 1.25, 0.25, 0.1, 0.025)) and f1.shear == pytest.approx(1e-3)
    assert cases.parameters("f1").moduli == pytest.approx((7.5, 2.5, 0.5, 0.2, 0.05))
    # f1 starts bowed (docs/cases.md), f2 straight like its runs in docs/paper.md; both with G = E/2.6
    assert cases.parameters("f1").bow == 0.5 and cases.parameters("f2").bow == 0.0
    assert cases.parameters("f1").shear_ratio == pytest.approx(1 / 2.6)


def test_e1_scene_has_the_papers_reynolds_number():
    for name in ("e1", "e2", "e3"):
        p = cases.parameters(name)
        scene = cases.five_sphere.scene(p, rigid=True)
        L = 5 * p.diameter
        assert (scene.H, scene.W) == (round(1.5 * L), round(2.1 * L))
        shear = 2 * scene.wall_speed / scene.H
        assert shear * L * L / openmmlb.units.viscosityFromTau(p.tau) == pytest.approx(p.reynolds)
    assert cases.five_sphere.scene(cases.parameters("e1"), True).wall_speed == pytest.approx(0.05)


def test_bowed_start_is_an_arc_strained_against_a_straight_rest_shape():
    # The f1 seed: every joint bent by the bow, bonds exactly D, the centre of mass on the cell's
    # centre, the chord along the requested angle, and the bending energy that of 7 joints at the bow
    # against a straight rest shape, E_b = (kb/2) theta^2 per joint (eq. 2; kb = EI/D).
    from openmmlb.cases import _common
    import numpy as np
    import openmm as mm

    centre, bow = np.array([13.0, 15.5, 15.5]), 2.0
    chain = _common.bowed_chain(9, 3.0, centre, 30.0, bow)
    bonds = np.diff(chain, axis=0)
    assert np.linalg.norm(bonds, axis=1) == pytest.approx([3.0] * 8, abs=1e-12)
    turns = [math.degrees(math.acos(np.dot(a, b) / 9.0)) for a, b in zip(bonds[:-1], bonds[1:])]
    assert turns == pytest.approx([bow] * 7, abs=1e-9)
    assert np.all(np.cross(bonds[:-1], bonds[1:])[:, 2] > 0)  # every joint turns the same way: a C, no zigzag
    # the middle sphere off the end-to-end line by the arc's sagitta: radius D/(2 sin(bow/2)), 8 bonds
    radius, half = 3.0 / (2 * math.sin(math.radians(bow) / 2)), 4 * math.radians(bow)
    chord = (chain[-1] - chain[0]) / np.linalg.norm(chain[-1] - chain[0])
    offset = chain[4] - chain[0] - np.dot(chain[4] - chain[0], chord) * chord
    assert np.linalg.norm(offset) == pytest.approx(radius * (1 - math.cos(half)), rel=1e-9)
    assert chain.mean(axis=0) == pytest.approx(centre, abs=1e-12) and np.all(chain[:, 2] == 15.5)
    chord = chain[-1] - chain[0]
    assert math.degrees(math.atan2(chord[1], chord[0])) == pytest.approx(30.0, abs=1e-9)
    scene = _common.TumblingScene(spheres=9, diameter=3.0, H=26, W=31, tau=1.0, wall_speed=0.0, quadratic=False,
                                  young_modulus=0.2, shear_modulus=0.0, rigid=False, angle=30.0, bow=bow)
    system, fluid, integrator, builder, fibre, context = _common.build_tumbling(scene, mm.Platform.getPlatformByName("CPU"), {})
    state = context.getState(getPositions=True, getEnergy=True, groups=1 << builder.bending_force_group)
    positions = state.getPositions(asNumpy=True)._value[fibre.particles]
    assert np.abs(positions - chain).max() < 1e-12
    expected = 7 * 0.5 * fibre.bending_constant * math.radians(bow) ** 2
    assert state.getPotentialEnergy()._value == pytest.approx(expected, rel=1e-6)
    assert fibre.rest_angles == [0.0] * 7
    with pytest.raises(ValueError, match=r"bow = 45 degrees is outside \[0, 10\]"):
        _common.bowed_chain(9, 3.0, centre, 30.0, 45)
    rigid = dataclasses.replace(scene, rigid=True)
    with pytest.raises(ValueError, match=r"bow = 2.0 degrees with rigid = True"):
        _common.build_tumbling(rigid, mm.Platform.getPlatformByName("CPU"), {})


def test_small_rigid_fibre_tumbles_on_jefferys_orbit(tmp_path):
    # e1's rigid fibre at D = 3 (a 22 x 32 x 32 cell) and R = 8: Jeffery-Cox (31.99) is a lower
    # bound (the walls at 1.5 L slow it), and the paper's 33.5 at D = 8 is met within 15% (measured
    # 34.82; at D = 2 the staircase spheres are too coarse: 29.7).
    p = cases.parameters("e1", diameter=3.0, reynolds=8.0, kinds=("rigid",))
    summary = cases.run("e1", p, "CPU", out=str(tmp_path / "e1"), quiet=True)
    period = summary["measured"]["period_rigid"]
    assert 31.99 <= period <= 1.15 * 33.5
    assert summary["measured"]["orbit_rigid"] == "rigid"
    for name in ("summary.json", "summary.txt", "rigid/fibre.csv", "rigid/trajectory.pdb", "rigid/trajectory.dcd",
                 "rigid/flow.vti", "rigid/tumbling.png"):
        assert os.path.getsize(tmp_path / "e1" / name) > 0, name
    # the trajectory opens in mdtraj and gives the same period
    md = pytest.importorskip("mdtraj")
    trajectory = md.load(str(tmp_path / "e1" / "rigid" / "trajectory.dcd"), top=str(tmp_path / "e1" / "rigid" / "trajectory.pdb"))
    assert trajectory.n_atoms == 5 and trajectory.n_frames > 100


def test_couette_and_shear_wave_cases(tmp_path):
    couette = cases.run("couette", cases.parameters("couette", H=16), "Reference", out=str(tmp_path / "a1"), quiet=True)
    assert couette["measured"]["profile_error"] < 1e-9
    wave = cases.run("shear_wave", cases.parameters("shear_wave", n=32), "CPU", out=str(tmp_path / "a3"), quiet=True)
    assert abs(wave["measured"]["viscosity_error"]) < 0.005


def test_command_line_end_to_end(tmp_path):
    out = tmp_path / "couette"
    result = subprocess.run([sys.executable, "-m", "openmmlb.cases", "couette", "--platform", "Reference", "--out", str(out),
                             "--set", "H=12", "tau=0.8", "--quiet"], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    summary = json.load(open(out / "summary.json"))
    assert summary["case"] == "couette" and summary["params"]["H"] == 12 and summary["params"]["tau"] == 0.8
    assert summary["measured"]["profile_error"] < 1e-9
    assert "profile_error" in result.stdout and os.path.getsize(out / "profile.png") > 0
    bad = subprocess.run([sys.executable, "-m", "openmmlb.cases", "couette", "--set", "colour=red"], capture_output=True,
                         text=True, timeout=120)
    assert bad.returncode != 0 and "couette has no parameter 'colour'" in bad.stderr


def test_sphere_cases_against_stokes_and_hasimoto(tmp_path):
    # b1 at D = 4 (a 20^3 cell): the torque-free spin lambda/2 within 1% (measured 0.4982); c1 with
    # a = 2 in L = 12 and 16: a_h between 0.9 and 1 times the radius of the sphere with the volume
    # of the staircase's 32 solid nodes, (3 * 32/(4 pi))^(1/3) = 1.9695 (measured 0.934 of it, 1.839
    # and 1.840; the ratio is 0.990 at a = 4 and 0.999 at a = 6, where the staircase is finer), the
    # two boxes agreeing within 0.3% through Hasimoto's box correction (measured 0.04%; with the drag
    # for his force and the fluid-node mean it was 1.2%)
    spin = cases.run("sphere_in_shear", cases.parameters("sphere_in_shear", diameter=4.0, steps=1200), "CPU",
                     out=str(tmp_path / "b1"), quiet=True)
    assert spin["measured"]["spin_over_shear"] == pytest.approx(0.5, rel=0.01)
    assert os.path.getsize(tmp_path / "b1" / "spin.png") > 0
    array = cases.run("sphere_array", cases.parameters("sphere_array", radius=2.0, boxes=(12, 16)), "CPU",
                      out=str(tmp_path / "c1"), quiet=True)
    for L in (12, 16):
        volume_radius = (3 * 32 / (4 * math.pi)) ** (1 / 3)
        assert 0.9 * volume_radius <= array["measured"]["a_h_L%d" % L] <= volume_radius
        assert os.path.getsize(tmp_path / "c1" / ("flow_L%d.png" % L)) > 0
    assert array["measured"]["a_h_L16"] == pytest.approx(array["measured"]["a_h_L12"], rel=0.003)
    wave = cases.run("shear_wave", cases.parameters("shear_wave", n=16), "CPU", out=str(tmp_path / "a3"), quiet=True)
    assert os.path.getsize(tmp_path / "a3" / "decay.png") > 0


def test_list_prints_each_parameter_with_its_default():
    for name in ("e1", "couette"):
        listed = subprocess.run([sys.executable, "-m", "openmmlb.cases", name, "--list"], capture_output=True, text=True,
                                timeout=120)
        assert listed.returncode == 0, listed.stderr
        defaults = cases.parameters(name)
        for field in dataclasses.fields(defaults):
            assert "  %s = %r\n" % (field.name, getattr(defaults, field.name)) in listed.stdout
        assert "wrote" not in listed.stdout  # nothing ran
    changed = subprocess.run([sys.executable, "-m", "openmmlb.cases", "couette", "--list", "--set", "tau=0.8"],
                             capture_output=True, text=True, timeout=120)
    assert "  tau = 0.8  (default %r)" % cases.parameters("couette").tau in changed.stdout

