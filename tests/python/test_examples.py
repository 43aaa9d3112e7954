"""The examples run end to end (short versions): fluid set-up, PDB/DCD output, mdtraj reading."""

import os
import subprocess
import sys

import pytest

EXAMPLES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "examples")


def run_example(name, *arguments):
    result = subprocess.run([sys.executable, os.path.join(EXAMPLES, name), *arguments],
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout


def test_couette_example(tmp_path):
    output = run_example("couette.py", "--output", str(tmp_path / "couette.png"), "--tolerance", "1e-3")
    assert "steady after" in output
    assert (tmp_path / "couette.png").stat().st_size > 1000


def test_sphere_in_shear_example(tmp_path):
    pytest.importorskip("mdtraj")
    output = run_example("sphere_in_shear.py", "--output", str(tmp_path / "sphere"), "--steps", "250", "--platform", "Reference")
    assert "mdtraj read 2 frames" in output


def test_rigid_fibre_jeffery_example(tmp_path):
    pytest.importorskip("mdtraj")
    output = run_example("rigid_fibre_jeffery.py", "--output", str(tmp_path / "fibre"), "--steps", "200",
                         "--interval", "50", "--platform", "Reference")
    assert "read 4 frames of 5 spheres with mdtraj" in output
    assert "Cox's equivalent aspect ratio r_e = 1.24 r/sqrt(ln r) = 4.887" in output
