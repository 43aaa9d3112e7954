#!/usr/bin/env bash
# Set everything up in .venv and run all tests: the C++ tests (ctest) and the Python tests (pytest).
# Needs only python3 (3.10+), pip, a C++17 compiler and cmake.
set -euo pipefail
cd "$(dirname "$0")/.."
# The OpenCL platform's kernels: built against OpenCL's headers and loader, tested on PoCL (OpenCL on the CPU),
# all from Debian's packages, installed here when missing (as root, or with sudo without a password); without
# them the build leaves the OpenCL kernels out and their tests skip.
if command -v dpkg > /dev/null && command -v apt-get > /dev/null; then
  missing=""
  for package in pocl-opencl-icd opencl-c-headers opencl-clhpp-headers ocl-icd-opencl-dev; do
    dpkg-query -W -f='${Status}' "$package" 2> /dev/null | grep -q "install ok installed" || missing="$missing $package"
  done
  if [ -n "$missing" ]; then
    as_root=""
    [ "$(id -u)" -ne 0 ] && as_root="sudo -n"
    { $as_root apt-get install -y -q $missing || { $as_root apt-get update -q && $as_root apt-get install -y -q $missing; }; } > /dev/null 2>&1 \
      || echo "note: could not install$missing; the OpenCL platform is not built or tested" >&2
  fi
fi
# PoCL's one-thread device: the tests' small grids step 2x faster on it than on its threaded one (whose
# wake-ups cost more than their sweeps), and ctest and pytest already share the cores.
export POCL_DEVICES="${POCL_DEVICES:-basic}"
python3 -m venv .venv
.venv/bin/pip install -q "openmm==8.6.1" "swig==4.5.1" "scikit-build-core>=0.10" ninja numpy pytest matplotlib mdtraj scipy "dask[distributed]"
# OpenMM's CUDA library, so that the CUDA plugin is built and linked where the CUDA toolkit is (CI has no GPU;
# without the CUDA runtime wheels, which only a GPU needs: users install openmm-cuda-12 with them).
.venv/bin/pip install -q --no-deps "openmm-cuda-12==8.6.1"
# Build and install the package; the same build folder holds the C++ test programs.
.venv/bin/pip install -q --no-build-isolation -Cbuild-dir=build/tests -Ccmake.define.OPENMMLB_BUILD_TESTS=ON ".[test,cluster]"
# The C++ tests run beside the Python tests (the longest C++ test, the Reference integrator's, would
# otherwise hold one core alone for five minutes); their output follows pytest's.
ctest --test-dir build/tests --output-on-failure -j2 > build/tests/ctest.log 2>&1 &
ctest_job=$!
pytest_status=0
.venv/bin/python -m pytest -q tests/python || pytest_status=$?
ctest_status=0
wait $ctest_job || ctest_status=$?
cat build/tests/ctest.log
if [ $ctest_status -ne 0 ] || [ $pytest_status -ne 0 ]; then
  echo "tests failed: ctest status $ctest_status, pytest status $pytest_status" >&2
  exit 1
fi
