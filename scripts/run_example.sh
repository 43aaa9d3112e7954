#!/usr/bin/env bash
# Set everything up in .venv and run the main example: a rigid fibre tumbling in a Couette cell,
# its period against Jeffery's at the paper's resolution (D = 8: about 40 s on 2 cores, after the build).
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m venv .venv
.venv/bin/pip install -q ".[examples]"
.venv/bin/python examples/rigid_fibre_jeffery.py "$@"
