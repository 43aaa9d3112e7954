"""Whole-step throughput of the fluid, in million lattice updates per second (MLUPS), next to the
machine's memory bandwidth measured in the same run.

    python benchmarks/fluid_throughput.py [--platforms Reference CPU] [--sizes 32 64] [--repeats 5]

Each case is a cube with Couette walls on x (quadratic equilibrium, tau = 0.8), timed over whole
FibreIntegrator steps; the fibre cases put a rigid or a flexible 5-sphere fibre (D = 4) into the
30 x 42 x 42 Couette cell of the main example, to show what the coupling costs. Machines are shared and noisy: medians of several repeats are reported,
and the ratio of effective bandwidth (at the minimal traffic of a D3Q15 update) to the measured
copy bandwidth says how close a kernel is to the memory limit.
"""

import argparse
import json
import platform as _platform
import statistics
import time

import numpy as np
import openmm as mm

import openmmlb

# Minimal memory traffic of one D3Q15 update in double precision: read 15 and write 15 doubles.
BYTES_PER_UPDATE = 2 * 15 * 8


def copy_bandwidth(megabytes=512, repeats=5):
    """Median copy bandwidth in GB/s (bytes read + written), numpy.copyto on one core."""
    a = np.ones(megabytes * 2 ** 20 // 8)
    b = np.empty_like(a)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        np.copyto(b, a)
        times.append(time.perf_counter() - t0)
    return 2 * a.nbytes / statistics.median(times) / 1e9


def scene(kind, n):
    """(system, fluid, integrator, positions) for a plain cube or a fibre in a Couette cell."""
    if kind == "fluid":
        shape = (n, n, n)
    else:
        shape = (30, 42, 42)
    system, fluid, integrator = openmmlb.fluid_box(shape, tau=0.8, density=1.0, wall_speed=0.02)
    if kind == "fluid":
        system.addParticle(0.0)  # OpenMM needs a particle
        return system, integrator, [mm.Vec3(0, 0, 0)], shape
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    builder.add_fibre(5, 4.0, (7, 21, 21), (1, 0.3, 0), 1.0, 37.5, rigid=(kind == "rigid fibre"))
    return system, integrator, builder.get_positions(), shape


def fluid_mlups(platform_name, kind, n, repeats, min_seconds=1.0):
    system, integrator, positions, shape = scene(kind, n)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName(platform_name))
    context.setPositions(positions)
    nodes = shape[0] * shape[1] * shape[2]
    integrator.step(2)  # warm up
    t0 = time.perf_counter()
    integrator.step(1)
    steps = max(1, int(min_seconds / max(time.perf_counter() - t0, 1e-6)))
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        integrator.step(steps)
        rates.append(nodes * steps / (time.perf_counter() - t0) / 1e6)
    return statistics.median(rates), rates, steps, shape


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--platforms", nargs="+", default=["Reference", "CPU"])
    parser.add_argument("--sizes", nargs="+", type=int, default=[32, 64])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--scenes", nargs="+", default=["fluid", "rigid fibre", "flexible fibre"])
    args = parser.parse_args()
    bandwidth = copy_bandwidth()
    print(f"machine: {_platform.machine()}, copy bandwidth (median of 5) {bandwidth:.1f} GB/s")
    print(f"{'platform':>10} {'scene':>15} {'grid':>10} {'steps':>6} {'MLUPS (median)':>15} {'min..max':>14} "
          f"{'eff. GB/s':>10} {'of copy bw':>10}")
    results = []
    for name in args.platforms:
        for kind in args.scenes:
            for n in (args.sizes if kind == "fluid" else [None]):
                median, rates, steps, shape = fluid_mlups(name, kind, n, args.repeats)
                effective = median * 1e6 * BYTES_PER_UPDATE / 1e9
                grid = "x".join(str(v) for v in shape)
                print(f"{name:>10} {kind:>15} {grid:>10} {steps:>6} {median:>15.2f} {min(rates):>6.2f}..{max(rates):<6.2f} "
                      f"{effective:>10.2f} {effective / bandwidth:>10.1%}")
                results.append(dict(platform=name, scene=kind, grid=shape, steps=steps, mlups_median=median, mlups=rates,
                                    copy_bandwidth_GBs=bandwidth, effective_GBs=effective))
    print(json.dumps(results))


if __name__ == "__main__":
    main()
