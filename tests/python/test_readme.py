"""The Python scripts in README.md run as printed."""

import os
import re
import subprocess
import sys

README = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "README.md")


def test_readme_scripts_run(tmp_path):
    with open(README) as handle:
        blocks = re.findall(r"```python\n(.*?)```", handle.read(), re.S)
    assert len(blocks) >= 2
    for i, block in enumerate(blocks):
        script = tmp_path / ("readme_%d.py" % i)
        script.write_text(block)
        result = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=600, cwd=tmp_path)
        assert result.returncode == 0, "README script %d failed:\n%s%s" % (i, result.stdout, result.stderr)
