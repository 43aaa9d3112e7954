#!/usr/bin/env bash
# Set everything up in .venv and run all tests: the C++ tests (ctest) and the Python tests (pytest).
# Needs only python3 (3.10+), pip, a C++17 compiler and cmake.
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m venv .venv
.venv/bin/pip install -q "openmm==8.6.1" "swig==4.5.1" "scikit-build-core>=0.10" ninja numpy pytest matplotlib mdtraj scipy
# Build and install the package; the same build folder holds the C++ test programs.
.venv/bin/pip install -q --no-build-isolation -Cbuild-dir=build/tests -Ccmake.define.OPENMMLB_BUILD_TESTS=ON ".[test]"
ctest --test-dir build/tests --output-on-failure -j2
.venv/bin/python -m pytest -q tests/python
