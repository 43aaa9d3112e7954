#!/usr/bin/env bash
# Set everything up in .venv and run the main example: a Couette cell from rest to steady state.
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m venv .venv
.venv/bin/pip install -q ".[examples]"
.venv/bin/python examples/couette.py "$@"
