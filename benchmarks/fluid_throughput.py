"""Whole-step throughput of the fluid in million lattice updates per second (MLUPS), next to the
machine's memory bandwidth measured in the same run, and what the coupling to spheres and fibres costs.

    python benchmarks/fluid_throughput.py [--threads 1 2] [--precisions double single] [--size 128]
                                          [--platform CPU] [--repeats 5] [--parts fluid coupling]
                                          [--isa avx512 avx2 x86-64] [--lbmpy PYTHON] [--json results.json]

fluid:    a periodic box of size^3 nodes (linear equilibrium, no body force: the leanest variant;
          and the quadratic one), timed over whole FibreIntegrator steps, on 1 and 2 threads, in
          double and single precision. The in-place streaming of one lattice moves 240 bytes per
          node and step in double (read and write 15 populations of 8 bytes) and 120 in single, so
          the roofline is bandwidth/240 B (or /120 B), with the bandwidth of an in-place update
          a[i] = s a[i] + t over 1 GiB measured just before, on as many threads: the fastest of one
          stream, one stream with a software prefetch, and 15 streams side by side as the sweep has
          them (bandwidth.c; one stream alone reads 40% low on some hosts, whose one-core hardware
          prefetch keeps too few lines in flight).
          --isa runs the fluid part with each named build of the CPU sweep (OPENMMLB_CPU_ISA; default:
          the widest this host runs), so an AVX-512 host also measures its AVX2 build.
          With --platform OpenCL the bandwidth is the device's (device_bandwidth.cpp, one in-place
          kernel over 1 GiB, timed by OpenCL's events) and --device-precision sets the arithmetic.
suspension: a 128^3 Couette cell (--suspension-size) with 100 flexible 5-sphere fibres of D = 4 placed
          at random (addRandomFibres) against the same cell with the fluid only (not run by default).
coupling: the fluid-only step of the e1 Couette cell (60 x 84 x 84) against the same cell with one
          5-sphere fibre of D = 8 (rigid, and flexible with E = 37.5), and a 96^3 Couette cell with
          20 flexible 5-sphere fibres of D = 4; the overhead is the ratio of step times minus 1, the
          scenes of a comparison timed in turn; the last two columns are the same in the process's CPU
          time per step (all threads), which the host's other tenants move less than the wall clock.

Machines are shared and noisy: every figure is the median of several repeats, and ratios (to the
roofline, between thread counts, with and without fibres) are taken between measurements made next
to each other.
"""

import argparse
import ctypes
import json
import math
import os
import platform as _platform
import resource
import statistics
import subprocess
import tempfile
import time

import numpy as np
import openmm as mm

import openmmlb

HERE = os.path.dirname(os.path.abspath(__file__))


def cpu_model():
    with open("/proc/cpuinfo") as info:
        for line in info:
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return "unknown CPU"


def instruction_sets():
    """The vector instruction sets the host has, as lscpu's flags name them."""
    with open("/proc/cpuinfo") as info:
        flags = next((line.split(":", 1)[1].split() for line in info if line.startswith("flags")), [])
    have = [name for name, flag in (("AVX-512", "avx512f"), ("AVX2", "avx2"), ("FMA", "fma")) if flag in flags]
    return " ".join(have) or "SSE2 only"


PATTERNS = ("one stream", "one stream, prefetched", "15 streams, prefetched")


def bandwidth_probe():
    """The in-place bandwidth function of bandwidth.c, compiled for this machine."""
    library = os.path.join(tempfile.mkdtemp(), "bandwidth.so")
    subprocess.run(["cc", "-O3", "-march=native", "-shared", "-fPIC", "-pthread", os.path.join(HERE, "bandwidth.c"),
                    "-o", library], check=True)
    probe = ctypes.CDLL(library).inPlaceBandwidthOf
    probe.restype = ctypes.c_double
    probe.argtypes = [ctypes.c_int, ctypes.c_long, ctypes.c_int, ctypes.c_int]
    return probe


def device_bandwidth_probe():
    """The OpenCL device's in-place bandwidth (device_bandwidth.cpp, compiled here): a function of no
    arguments returning GB/s, the median of 10 kernels over 1 GiB of doubles."""
    program = os.path.join(tempfile.mkdtemp(), "device_bandwidth")
    subprocess.run(["g++", "-O2", os.path.join(HERE, "device_bandwidth.cpp"), "-o", program, "-lOpenCL"], check=True)

    def probe():
        out = subprocess.run([program, "1024", "10"], capture_output=True, text=True, check=True)
        return json.loads(out.stdout.strip().splitlines()[-1])["bandwidth_GBs"]
    return probe


def bandwidth(probe, threads, repeats=3):
    """GB/s (bytes read + written) of in-place updates over 1 GiB: for each access pattern the median of
    repeats, and the fastest pattern, which is the roofline. Returns (GB/s, {pattern: GB/s}). With the
    OpenCL platform (probe from device_bandwidth_probe), the device's one pattern."""
    if getattr(probe, "device", False):
        value = probe()
        return value, {"device, in place": value}
    each = {name: statistics.median(probe(k, 1 << 30, threads, 1) for _ in range(repeats)) for k, name in enumerate(PATTERNS)}
    return max(each.values()), each


def timed(integrator, nodes, repeats, min_seconds=1.0):
    """Median MLUPS of whole steps, with enough steps per repeat to last min_seconds."""
    integrator.step(2)  # warm up
    t0 = time.perf_counter()
    integrator.step(2)
    steps = max(2, 2 * int(min_seconds / max(time.perf_counter() - t0, 1e-6)))
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        integrator.step(steps)
        rates.append(nodes * steps / (time.perf_counter() - t0) / 1e6)
    return statistics.median(rates), rates


DEVICE_PRECISION = "double"  # the OpenCL platform's Precision property (--device-precision)


def context_for(system, integrator, platform, threads):
    properties = {"Threads": str(threads)} if platform.getName() == "CPU" else {}
    if platform.getName() == "OpenCL":
        properties = {"Precision": DEVICE_PRECISION}
    return mm.Context(system, integrator, platform, properties)


def periodic_box(n, equilibrium, precision):
    system, fluid, integrator = openmmlb.fluidBox((n, n, n), tau=0.8, equilibrium=equilibrium)
    fluid.setPrecision(precision)
    system.addParticle(0.0)  # OpenMM needs a particle
    return system, fluid, integrator, [mm.Vec3(0, 0, 0)]


def couette_scene(shape, fibres):
    """A Couette cell (tau = 1, walls at -/+0.05, quadratic) with the given fibres: (n, D, centre, direction, rigid)."""
    system, fluid, integrator = openmmlb.fluidBox(shape, tau=1.0, wall_speed=0.05)
    if not fibres:
        system.addParticle(0.0)
        return system, fluid, integrator, [mm.Vec3(0, 0, 0)]
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    for n, D, centre, direction, rigid in fibres:
        direction = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
        builder.addFibre(n, D, np.asarray(centre) - 0.5 * (n - 1) * D * direction, direction, 1.0, 37.5, rigid=rigid)
    return system, fluid, integrator, builder.getPositions()


def suspension_scene(shape, count):
    """A Couette cell (as couette_scene) with `count` flexible 5-sphere fibres of D = 4 placed at random
    (FibreBuilder.addRandomFibres, isotropic, seed 1); count 0: the fluid only."""
    system, fluid, integrator = openmmlb.fluidBox(shape, tau=1.0, wall_speed=0.05)
    if count == 0:
        system.addParticle(0.0)
        return system, fluid, integrator, [mm.Vec3(0, 0, 0)]
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    builder.addRandomFibres(count, 5, 4.0, 1.0, 37.5, seed=1)
    return system, fluid, integrator, builder.getPositions()


def make_scene(build, platform, threads, couette=None):
    system, fluid, integrator, positions = build()
    context = context_for(system, integrator, platform, threads)
    context.setPositions(positions)
    if couette is not None:
        fluid.setVelocityField(context, openmmlb.couetteProfile(fluid, couette))
    integrator.step(2)  # warm up
    return dict(context=context, integrator=integrator, fluid=fluid, keep=system, nodes=fluid.getNumNodes(),
                variant=fluid.getKernelVariant(context))


def run_scene(build, platform, threads, repeats, couette=None):
    scene = make_scene(build, platform, threads, couette)
    median, rates = timed(scene["integrator"], scene["nodes"], repeats)
    return median, rates, scene["variant"]


def cpu_seconds():
    """CPU time of this process so far, all its threads (what another tenant's load on the host takes
    from the wall clock does not count here)."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def interleaved(scenes, repeats, seconds=1.0):
    """Median MLUPS of each scene, timed in turn (one repeat of each, then the next round), so that
    the machine's changing load falls on all of them alike; with the rates, each scene's median CPU
    time per step (ms)."""
    steps = []
    for scene in scenes:
        t0 = time.perf_counter()
        scene["integrator"].step(2)
        steps.append(max(2, 2 * int(seconds / max(time.perf_counter() - t0, 1e-6))))
    rates = [[] for _ in scenes]
    cpu = [[] for _ in scenes]
    for _ in range(repeats):
        for scene, n, r, c in zip(scenes, steps, rates, cpu):
            t0, c0 = time.perf_counter(), cpu_seconds()
            scene["integrator"].step(n)
            r.append(scene["nodes"] * n / (time.perf_counter() - t0) / 1e6)
            c.append(1e3 * (cpu_seconds() - c0) / n)
    return [(statistics.median(r), r, statistics.median(c)) for r, c in zip(rates, cpu)]


def fluid_part(args, platform, probe, results):
    for isa in args.isa or [None]:
        if isa is None:
            os.environ.pop("OPENMMLB_CPU_ISA", None)
        else:
            os.environ["OPENMMLB_CPU_ISA"] = isa
        fluid_part_of(args, platform, probe, results, isa)
    os.environ.pop("OPENMMLB_CPU_ISA", None)


def lbmpy_peer(args, isa, precision, equilibrium, threads):
    """lbmpy's kernel for the same box (lbmpy_peer.py, in the interpreter --lbmpy names), MLUPS; None without it."""
    if not args.lbmpy:
        return None
    vector = isa or ("avx512" if "AVX-512" in instruction_sets() else "avx2")
    if vector not in ("avx512", "avx2"):
        return None
    out = subprocess.run([args.lbmpy, os.path.join(HERE, "lbmpy_peer.py"), "--size", str(args.size), "--isa", vector,
                          "--precision", precision, "--equilibrium", equilibrium, "--threads", str(threads),
                          "--repeats", str(args.repeats)], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])["mlups"]


def fluid_part_of(args, platform, probe, results, isa):
    print(f"sweep build: {isa or 'the widest this host runs'}")
    print(f"{'threads':>7} {'precision':>9} {'equilibrium':>11} {'grid':>9} {'MLUPS':>8} {'min..max':>15} "
          f"{'bandwidth':>10} {'roofline':>9} {'of roofline':>11}")
    for threads in args.threads:
        for name in args.precisions:
            precision = openmmlb.LBFluidForce.Double if name == "double" else openmmlb.LBFluidForce.Single
            bytes_per_node = 240 if name == "double" else 120
            for equilibrium, label in ((openmmlb.LBFluidForce.Linear, "linear"), (openmmlb.LBFluidForce.Quadratic, "quadratic")):
                bw, patterns = bandwidth(probe, threads)
                median, rates, variant = run_scene(lambda: periodic_box(args.size, equilibrium, precision), platform, threads,
                                                   args.repeats)
                roofline = bw * 1e3 / bytes_per_node
                peer = lbmpy_peer(args, isa, name, label, threads)
                print(f"{threads:>7} {name:>9} {label:>11} {args.size:>4}^3 {median:>8.1f} {min(rates):>7.1f}..{max(rates):<7.1f} "
                      f"{bw:>6.1f} GB/s {roofline:>9.1f} {median / roofline:>11.1%}"
                      + (f"   lbmpy {peer:.1f} MLUPS, ours {median / peer:.2f}x" if peer else ""), flush=True)
                results.append(dict(part="fluid", isa=isa, threads=threads, precision=name, equilibrium=label, grid=args.size,
                                    mlups=median, mlups_repeats=rates, bandwidth_GBs=bw, bandwidth_patterns_GBs=patterns, roofline_mlups=roofline,
                                    fraction=median / roofline, variant=variant, lbmpy_mlups=peer))
                if label == "linear" and threads == args.threads[0]:
                    print(f"        variant: {variant}", flush=True)


def coupling_part(args, platform, results):
    e1 = (60, 84, 84)
    centre = (30, 42, 42)
    axis = (math.cos(math.radians(95)), math.sin(math.radians(95)), 0)
    rng = np.random.default_rng(5)
    slots = [(16 + 32 * i, 16 + 32 * j, 16 + 32 * k) for i in range(3) for j in range(3) for k in range(3)][:20]
    many = [(5, 4.0, slot, rng.normal(size=3), False) for slot in slots]
    groups = [[("e1 cell 60x84x84, fluid only", e1, []), ("  + rigid fibre D = 8", e1, [(5, 8.0, centre, axis, True)]),
               ("  + flexible fibre D = 8", e1, [(5, 8.0, centre, axis, False)])],
              [("cell 96^3, fluid only", (96, 96, 96), []), ("  + 20 flexible fibres D = 4", (96, 96, 96), many)]]
    for threads in args.threads:
        for group in groups:
            overheads("coupling", [(label, lambda shape=shape, fibres=fibres: couette_scene(shape, fibres), shape)
                                   for label, shape, fibres in group], platform, threads, args.repeats, results)


def overheads(part, group, platform, threads, repeats, results):
    """Time the scenes of a group, (label, build, shape) each, in turn; the first is the baseline the
    others' overhead (ratio of step times minus 1) is taken against."""
    scenes = [make_scene(build, platform, threads, couette=0.05) for _, build, _ in group]
    measured = interleaved(scenes, repeats)
    base, _, baseCpu = measured[0]
    for index, ((label, _, shape), scene, (median, rates, cpuMs)) in enumerate(zip(group, scenes, measured)):
        overhead = base / median - 1 if index else None
        overheadCpu = cpuMs / baseCpu - 1 if index else None
        print(f"{threads:>7} {label:>34} {median:>8.1f} {min(rates):>7.1f}..{max(rates):<7.1f} "
              f"{'' if overhead is None else f'{overhead:.1%}':>9} {cpuMs:>10.2f} "
              f"{'' if overheadCpu is None else f'{overheadCpu:.1%}':>9}", flush=True)
        results.append(dict(part=part, threads=threads, scene=label.strip(), grid=list(shape), mlups=median,
                            mlups_repeats=rates, overhead=overhead, cpu_ms_per_step=cpuMs,
                            overhead_cpu=overheadCpu, variant=scene["variant"]))


def suspension_part(args, platform, results):
    n = args.suspension_size
    shape = (n, n, n)
    group = [(f"Couette {n}^3, fluid only", lambda: suspension_scene(shape, 0), shape),
             ("  + 100 flexible fibres D = 4", lambda: suspension_scene(shape, 100), shape)]
    for threads in args.threads:
        overheads("suspension", group, platform, threads, args.repeats, results)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--platform", default="CPU")
    parser.add_argument("--threads", nargs="+", type=int, default=[1, 2])
    parser.add_argument("--precisions", nargs="+", choices=["double", "single"], default=["double", "single"])
    parser.add_argument("--size", type=int, default=128)
    parser.add_argument("--suspension-size", type=int, default=128, help="the suspension part's cubic Couette cell")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--parts", nargs="+", choices=["fluid", "coupling", "suspension"], default=["fluid", "coupling"])
    parser.add_argument("--isa", nargs="+", choices=["avx512", "avx2", "x86-64"], help="builds of the CPU sweep to run")
    parser.add_argument("--lbmpy", help="a Python with lbmpy 2.0: time its kernel on the same box next to each fluid measurement")
    parser.add_argument("--device-precision", choices=["double", "mixed", "single"], default="double",
                        help="the OpenCL platform's Precision property (its arithmetic; the storage is --precisions)")
    parser.add_argument("--json", help="write the results here")
    args = parser.parse_args()
    global DEVICE_PRECISION
    DEVICE_PRECISION = args.device_precision
    platform = mm.Platform.getPlatformByName(args.platform)
    if args.platform == "OpenCL":
        probe = device_bandwidth_probe()
        probe.device = True
    else:
        probe = bandwidth_probe()
    print(f"machine: {cpu_model()} ({_platform.machine()}, {os.cpu_count()} cores, {instruction_sets()}); "
          f"platform {args.platform}" + (f" (Precision {args.device_precision})" if args.platform == "OpenCL" else "")
          + f"; openmm-lb {openmmlb.__version__}")
    results = []
    if "fluid" in args.parts:
        fluid_part(args, platform, probe, results)
    for part, run in (("coupling", coupling_part), ("suspension", suspension_part)):
        if part in args.parts:
            print(f"{'threads':>7} {'scene':>34} {'MLUPS':>8} {'min..max':>15} {'overhead':>9} {'CPU ms/step':>10} "
                  f"{'(overhead)':>9}")
            run(args, platform, results)
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(results, handle, indent=1)


if __name__ == "__main__":
    main()
