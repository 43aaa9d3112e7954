"""The cost of stiff fibres' substeps: a 5-sphere fibre (D = 4, rho_s = rho_f, G = E/2.6) in a
Couette cell 24 x 32 x 32 (tau = 1, U_w = 0.05, quadratic equilibrium; the scene of
TestFibreIntegrator's testStiffFibresTakeSubsteps) for 4000 steps, flexible at E = 37.5, 1e3 and
1e4 (automatic substeps) against the same chain as one rigid body. The runs are interleaved and
repeated; medians and their ratios to the rigid run are reported (machines are noisy).

    python benchmarks/substep_cost.py [--threads 1] [--repeats 3] [--steps 4000] [--box 24 32 32]

writes results/substep_cost.json.
"""

import argparse
import json
import math
import os
import time

import numpy as np
import openmm as mm

import openmmlb
from openmmlb import FibreBuilder, LBFluidForce
from openmmlb.scenes import couetteProfile, fluidBox

HERE = os.path.dirname(os.path.abspath(__file__))


def run(kind, E, steps, box, threads):
    H, W, Z = box
    system, fluid, integrator = fluidBox((H, W, Z), tau=1.0, wall_speed=0.05, equilibrium=LBFluidForce.Quadratic)
    builder = FibreBuilder(system, integrator, fluid)
    D = 4.0
    axis = np.array([math.cos(math.radians(80)), math.sin(math.radians(80)), 0.0])
    centre = np.array([H / 2, W / 2, Z / 2])
    builder.addFibre(5, D, centre - 2 * D * axis, axis, 1.0, E, shear_modulus=E / 2.6, rigid=(kind == "rigid"))
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName("CPU"), {"Threads": str(threads)})
    context.setPositions(builder.getPositions())
    fluid.setVelocityField(context, couetteProfile(fluid, 0.05))
    integrator.step(10)  # the first step builds the link lists
    start = time.perf_counter()
    integrator.step(steps)
    return time.perf_counter() - start, integrator.getSubsteps()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--steps", type=int, default=4000)
    parser.add_argument("--box", type=int, nargs=3, default=[24, 32, 32])
    parser.add_argument("--json", default=os.path.join(os.path.dirname(HERE), "results", "substep_cost.json"))
    args = parser.parse_args()
    cases = [("rigid", 37.5), ("flexible", 37.5), ("flexible", 1e3), ("flexible", 1e4)]
    times = {c: [] for c in cases}
    substeps = {}
    for _ in range(args.repeats):
        for c in cases:
            seconds, k = run(c[0], c[1], args.steps, args.box, args.threads)
            times[c].append(seconds)
            substeps[c] = k
    rigid = float(np.median(times[cases[0]]))
    rows = []
    print("%d steps, box %s, %d thread(s), median of %d" % (args.steps, "x".join(map(str, args.box)), args.threads, args.repeats))
    for c in cases:
        median = float(np.median(times[c]))
        rows.append(dict(kind=c[0], E=c[1], substeps=substeps[c], seconds=median, per_step_us=1e6 * median / args.steps,
                         ratio_to_rigid=median / rigid, all_seconds=times[c]))
        print("  %-8s E = %-7g substeps %-3d %7.2f s  %6.0f us/step  x%.2f" % (c[0], c[1], substeps[c], median,
                                                                          1e6 * median / args.steps, median / rigid))
    os.makedirs(os.path.dirname(args.json), exist_ok=True)
    with open(args.json, "w") as f:
        json.dump(dict(steps=args.steps, box=args.box, threads=args.threads, repeats=args.repeats,
                       openmmlb=openmmlb.__version__, rows=rows), f, indent=1)


if __name__ == "__main__":
    main()
