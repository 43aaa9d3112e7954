#!/usr/bin/env bash
# The check to run on a machine with a GPU (about 5 minutes after the build): the OpenCL platform's tests
# on the device, then its figures: the device's in-place bandwidth (device_bandwidth.cpp, in the same run)
# and the 256^3 fluid in double and single storage (fluid_throughput.py --platform OpenCL), and the Python
# tests on CUDA where OpenMM has that platform; then the bodies (part of their passes still on the host, so
# these measure the host as well): the e1 grid with one fibre and 20 fibres in 96^3 (--parts coupling), 100
# flexible fibres in the SIZE^3 cell (--parts suspension), and case e1 at D = 8, rigid then flexible (goal:
# 15 s a run, the time it prints; each cut at 60 s with the setup).
#   bash benchmarks/gpu_check.sh            # results in $OUT (default results/gpu_check), a summary on stdout
#   SIZE=64 bash benchmarks/gpu_check.sh    # a smaller box (a dry run on PoCL)
# Needs .venv with openmmlb installed and build/tests built (bash scripts/run_tests.sh makes both) and the
# OpenCL loader's headers. The device machine reaches no network: carry .venv and build/tests to it.
set -uo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-results/gpu_check}
SIZE=${SIZE:-256}
mkdir -p "$OUT"
PY=.venv/bin/python
status=0
step() { echo "== $*"; }

step "devices"
(nvidia-smi -L || true; clinfo -l || true) 2>&1 | tee "$OUT/devices.txt"
lscpu | grep -E "Model name|Flags" | cut -c1-200 > "$OUT/host.txt"

step "C++ tests on the device (OpenCL, and CUDA where OpenMM has it: the fluid's and the fibres' bodies)"
for t in TestOpenCLLBFluidForce TestOpenCLFibreIntegrator TestCudaLBFluidForce TestCudaFibreIntegrator; do
  if [ -x build/tests/tests/$t ]; then
    timeout 300 build/tests/tests/$t > "$OUT/ctest_$t.log" 2>&1
    code=$?
    [ $code -ne 0 ] && [ $code -ne 77 ] && status=1
    echo "$t: exit $code$([ $code -eq 124 ] && echo ' (timed out after 300 s)')$([ $code -eq 77 ] && echo ' (skipped: no CUDA platform)')"
    grep -v WARNING "$OUT/ctest_$t.log" | tail -2
  else
    echo "build/tests/tests/$t is missing (built where its platform's headers are found: bash scripts/run_tests.sh)"
    case $t in TestOpenCL*) status=1 ;; esac
  fi
done

step "OpenCL and CUDA Python tests (CUDA where OpenMM has it: openmm-cuda-12 with its runtime wheels)"
$PY -c "import openmmlb; print('openmm-lb kernels on:', openmmlb.platformNames())"
timeout 300 $PY -m pytest -q -k "OpenCL or CUDA or cuda" tests/python > "$OUT/pytest_device.log" 2>&1 || status=1
tail -1 "$OUT/pytest_device.log"

step "device bandwidth (in place, 1 GiB of doubles)"
g++ -O2 -o "$OUT/device_bandwidth" benchmarks/device_bandwidth.cpp -lOpenCL && \
  timeout 120 "$OUT/device_bandwidth" 1024 10 | tee "$OUT/bandwidth.json" || status=1

step "${SIZE}^3 fluid on the OpenCL platform, double and single storage (arithmetic: double, then single)"
for arithmetic in double single; do
  timeout 300 $PY benchmarks/fluid_throughput.py --platform OpenCL --device-precision $arithmetic --parts fluid --threads 1 \
    --size $SIZE --precisions double single --repeats 3 --json "$OUT/fluid_${SIZE}_$arithmetic.json" 2>&1 | grep -v WARNING \
    | tee "$OUT/fluid_${SIZE}_$arithmetic.txt" || status=1
done
echo "the roofline of each row: bandwidth_GBs in $OUT/bandwidth.json over 240 B (double) or 120 B (single) per node"

step "bodies on the OpenCL platform (Precision double): the e1 grid with one fibre, 20 fibres in 96^3, 100 fibres in ${SIZE}^3"
timeout 240 $PY benchmarks/fluid_throughput.py --platform OpenCL --device-precision double --parts coupling suspension \
  --suspension-size $SIZE --threads 1 --repeats 3 --json "$OUT/bodies_${SIZE}.json" 2>&1 | grep -v WARNING \
  | tee "$OUT/bodies_${SIZE}.txt" || status=1

step "case e1 at D = 8 on the OpenCL platform, its default Precision single (goal: 15 s a run; cut at 60 s)"
for kind in rigid flexible; do
  t0=$(date +%s.%N)
  timeout 60 $PY validation/tumbling_period.py --half-periods 6 --platform OpenCL --kind $kind > "$OUT/e1_$kind.txt" 2>&1; code=$?
  awk -v a="$t0" -v b="$(date +%s.%N)" -v k="$kind" 'BEGIN { printf "e1 %s: %.1f s\n", k, b - a }'
  if [ $code -eq 124 ]; then echo "e1 $kind: not done in 60 s (goal missed)"; else grep -v WARNING "$OUT/e1_$kind.txt" | tail -2; fi
done
exit $status
