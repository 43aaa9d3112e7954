"""The Python scripts in README.md run as printed and print the physics the README says they do."""

import math
import os
import re
import subprocess
import sys

import numpy as np

README = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "README.md")


def readme_outputs(tmp_path):
    with open(README) as handle:
        blocks = re.findall(r"```python\n(.*?)```", handle.read(), re.S)
    assert len(blocks) == 2
    outputs = []
    for i, block in enumerate(blocks):
        script = tmp_path / ("readme_%d.py" % i)
        script.write_text(block)
        result = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=600, cwd=tmp_path)
        assert result.returncode == 0, "README script %d failed:\n%s%s" % (i, result.stdout, result.stderr)
        outputs.append(result.stdout)
    return outputs


def test_readme_scripts_print_their_physics(tmp_path):
    couette, fibre = readme_outputs(tmp_path)
    # The first script: 8000 steps of a 60-node Couette cell from rest, walls at -/+0.05 nm/ps, tau = 1.
    # The slowest start-up mode e-folds in H^2/(4 pi^2 nu) = 547 steps, so the profile printed (to 8
    # decimals) is the analytic line u_y = (2U/H)(x - H/2) up to about 2e-8 nm/ps.
    profile = np.array([float(v) for v in couette.replace("[", " ").replace("]", " ").split()])
    H, U = 60, 0.05
    x = np.arange(H) + 0.5
    assert len(profile) == H
    assert np.abs(profile - 2 * U / H * (x - H / 2)).max() < 1e-6 * U
    # The second: a flexible fibre starting along the gradient axis turns like Jeffery's orbit with
    # Cox's r_e (tan phi = r_e tan(lambda t r_e/(r_e^2 + 1))): measured 74.98 against 75.07 degrees.
    turned = float(re.search(r"turned to ([0-9.]+) degrees", fibre).group(1))
    r_e = 1.24 * 5 / math.sqrt(math.log(5))
    jeffery = math.degrees(math.atan(r_e * math.tan(3.333 * r_e / (r_e * r_e + 1))))
    assert abs(turned - jeffery) < 1.0
