"""The examples run end to end and print the physics they claim, checked against independent numbers."""

import os
import re
import subprocess
import sys

import pytest

EXAMPLES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "examples")


def run_example(name, *arguments):
    result = subprocess.run([sys.executable, os.path.join(EXAMPLES, name), *arguments],
                            capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout


def number(pattern, text):
    match = re.search(pattern, text)
    assert match, "output lacks %r:\n%s" % (pattern, text)
    return float(match.group(1))


def test_couette_example(tmp_path):
    # From rest to the analytic line u_y = (2U/H)(x - H/2), which half-way bounce-back reproduces exactly.
    output = run_example("couette.py", "--output", str(tmp_path / "couette.png"), "--tolerance", "1e-6")
    assert number(r"max deviation ([0-9.e+-]+) U", output) < 1e-6
    assert (tmp_path / "couette.png").stat().st_size > 1000


def test_sphere_in_shear_example(tmp_path):
    pytest.importorskip("mdtraj")
    # A torque-free sphere in simple shear spins at half the shear rate (measured 0.4983 after 1500 steps;
    # the walls at 5 D and the staircase surface account for the 0.3%).
    output = run_example("sphere_in_shear.py", "--output", str(tmp_path / "sphere"))
    assert number(r"Omega_z/lambda = ([0-9.]+); unbounded Stokes flow", output) == pytest.approx(0.5, rel=0.01)
    assert number(r"the centre moved ([0-9.e+-]+) nm", output) < 1e-3  # symmetry: it stays put
    assert "mdtraj read 15 frames" in output


def test_rigid_fibre_jeffery_example(tmp_path):
    pytest.importorskip("mdtraj")
    # Jeffery's period with Cox's r_e = 1.24 r/sqrt(ln r) = 4.887 is T lambda = 31.99 for a slender
    # cylinder in unbounded flow. The walls 1.5 L apart slow the tumbling, so it is a lower bound; the
    # paper's rigid chain (case e1, D = 8) takes 33.5, and +5% of it allows for D = 4, as in
    # tests/TestFibreIntegrator.h (measured 33.53 at D = 4).
    output = run_example("rigid_fibre_jeffery.py", "--output", str(tmp_path / "fibre"), "--diameter", "4")
    jeffery = number(r"Jeffery period T lambda = ([0-9.]+)", output)
    assert jeffery == pytest.approx(31.99, abs=0.01)
    measured = number(r"measured   period T lambda = ([0-9.]+)", output)
    assert jeffery <= measured <= 1.05 * 33.5
    assert re.search(r"read \d+ frames of 5 spheres with mdtraj", output)
