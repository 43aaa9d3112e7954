#!/usr/bin/env bash
# The CPU sweep of two git revisions (or the work tree, "."), one instruction set, timed side by side in
# one process (sweep_ab.cpp): how a change to platforms/cpu/sweep/CpuSweep.cpp or D3Q15.h is measured.
#   bash benchmarks/sweep_ab.sh REV_A REV_B [avx2|avx512|x86-64] [N QUADRATIC SINGLE ROUNDS]
#   bash benchmarks/sweep_ab.sh HEAD~1 . avx2 128 1 0 7
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"; root="$(dirname "$here")"
a="$1"; b="$2"; isa="${3:-avx2}"; shift $(( $# >= 3 ? 3 : $# ))
case "$isa" in
  avx512) flags="-march=x86-64-v4 -mprefer-vector-width=512 -DOPENMMLB_VECTOR_BYTES=64" ;;
  avx2) flags="-march=x86-64-v3 -DOPENMMLB_VECTOR_BYTES=32" ;;
  x86-64) flags="-march=x86-64 -DOPENMMLB_VECTOR_BYTES=16" ;;
  *) echo "unknown instruction set $isa" >&2; exit 2 ;;
esac
work="$(mktemp -d)"
# the tables' names, declared for each build (CpuSweep.h declares the library's own three)
printf '#include "CpuSweep.h"\nnamespace OpenMMLB {\nvoid sweepKernelsA(SweepKernels<double>&, SweepKernels<float>&);\nvoid sweepKernelsB(SweepKernels<double>&, SweepKernels<float>&);\n}\n' > "$work/tables.h"
openmm_include="$("$root/.venv/bin/python" -c 'import openmm, os; print(os.path.join(os.path.dirname(openmm.__file__), "..", "OpenMM.libs", "include"))')"
for side in A B; do
  rev=$a; [ $side = B ] && rev=$b
  mkdir -p "$work/$side"
  if [ "$rev" = "." ]; then cp -r "$root/core" "$root/platforms" "$root/openmmapi" "$work/$side/"
  else git -C "$root" archive "$rev" core platforms openmmapi | tar -x -C "$work/$side"; fi
  g++ -O3 -DNDEBUG -fopenmp-simd -ffp-contract=off -std=gnu++17 $flags -DOPENMMLB_SWEEP_TABLE=sweepKernels$side \
      -I"$work/$side/platforms/cpu/include" -I"$work/$side/core/include" -I"$work/$side/openmmapi/include" -I"$openmm_include" \
      -include "$work/tables.h" -c "$work/$side/platforms/cpu/sweep/CpuSweep.cpp" -o "$work/$side.o" -Wno-psabi &
done
wait
g++ -O2 -std=gnu++17 -I"$root/platforms/cpu/include" -I"$root/core/include" -I"$openmm_include" "$here/sweep_ab.cpp" "$work/A.o" "$work/B.o" -o "$work/sweep_ab"
[ $# -eq 0 ] && set -- 128 1 0 7
"$work/sweep_ab" "$@"
