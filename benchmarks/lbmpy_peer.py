"""The peer: lbmpy's generated D3Q15 BGK kernel on the same box, timed like fluid_throughput.py times ours.

    <python with lbmpy> benchmarks/lbmpy_peer.py --size 128 --isa avx512 --precision double
                        --equilibrium quadratic --threads 1 [--repeats 5]

Run with an interpreter that has lbmpy 2.0 (AGPL; not a dependency of openmm-lb, never imported by
it): e.g. `python -m venv /tmp/lbmpy && /tmp/lbmpy/bin/pip install lbmpy==2.0`. fluid_throughput.py
--lbmpy /tmp/lbmpy/bin/python runs it next to each of its own measurements. The kernel: SRT (BGK),
zero-centred populations, compressible equilibrium of order 2 (quadratic) or 1 (linear), two lattices
(source and destination, structure of arrays), vectorised with the named instruction set, OpenMP on
the given threads. Timed: the kernel alone, without the ghost-layer exchange that makes the box
periodic (pystencils does that in numpy, which would not be a fair peer), so the peer's figure is an
upper bound for its whole step. Prints one line: MLUPS median and the repeats.
"""

import argparse
import json
import os
import statistics
import time


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=128)
    parser.add_argument("--isa", choices=["avx512", "avx2"], default="avx512")
    parser.add_argument("--precision", choices=["double", "single"], default="double")
    parser.add_argument("--equilibrium", choices=["linear", "quadratic"], default="quadratic")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    os.environ["OMP_NUM_THREADS"] = str(args.threads)
    import pystencils as ps
    from lbmpy import LBMConfig, LBMOptimisation, LBStencil, Method, Stencil, create_lb_function

    n = args.size
    dtype = "float64" if args.precision == "double" else "float32"
    dh = ps.create_data_handling(domain_size=(n, n, n), periodicity=True, default_target=ps.Target.CPU, default_layout="fzyx")
    src = dh.add_array("src", values_per_cell=15, dtype=dtype)
    dst = dh.add_array_like("dst", "src")
    dh.fill("src", 0.0)
    dh.fill("dst", 0.0)
    method = LBMConfig(stencil=LBStencil(Stencil.D3Q15), method=Method.SRT, relaxation_rate=1 / 0.8, compressible=True,
                       zero_centered=True, equilibrium_order=2 if args.equilibrium == "quadratic" else 1)
    config = ps.CreateKernelConfig(target={"avx512": ps.Target.X86_AVX512, "avx2": ps.Target.X86_AVX}[args.isa], default_dtype=dtype)
    config.cpu.vectorize.enable = True
    config.cpu.vectorize.assume_inner_stride_one = True
    config.cpu.openmp.enable = args.threads > 1
    kernel = create_lb_function(lbm_config=method, lbm_optimisation=LBMOptimisation(symbolic_field=src, symbolic_temporary_field=dst),
                                config=config)

    def steps(k):
        for _ in range(k):
            dh.run_kernel(kernel)
            dh.swap("src", "dst")

    steps(3)
    t0 = time.perf_counter()
    steps(2)
    k = max(2, int(2 * 1.0 / max(time.perf_counter() - t0, 1e-6)))
    rates = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        steps(k)
        rates.append(n ** 3 * k / (time.perf_counter() - t0) / 1e6)
    print(json.dumps({"mlups": statistics.median(rates), "repeats": rates}))


if __name__ == "__main__":
    main()
