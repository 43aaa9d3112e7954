"""Which force and mean velocity Hasimoto's series needs, measured: a fixed sphere (case c1) of
radius a in periodic cubes of several sizes L, run to a steady drag, its hydrodynamic radius a_h from
F = 6 pi eta a_h U/H(a_h/L) three ways: Hasimoto's (F the driving force per cell rho g L^3, U the
superficial velocity; docs/method.md), F the drag on the sphere (rho g per fluid node) with the
superficial U, and that drag with U the mean over the fluid nodes. a_h belongs to the sphere, so
with the right F and U it must not change with L.

    python validation/hasimoto_box_scan.py [--radius 4] [--boxes 20 24 28 32 40] [--threads 2]

writes results/hasimoto_box_scan.json (or --json) and prints a table.
"""

import argparse
import json
import math
import os
import time

import openmm as mm

from openmmlb.analysis import hydrodynamicRadius
from openmmlb.cases.sphere_array import steady_drag
from openmmlb.units import viscosityFromTau

HERE = os.path.dirname(os.path.abspath(__file__))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--radius", type=float, default=4.0)
    parser.add_argument("--boxes", type=int, nargs="+", default=[20, 24, 28, 32, 40])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--json", default=os.path.join(os.path.dirname(HERE), "results", "hasimoto_box_scan.json"))
    args = parser.parse_args()
    platform = mm.Platform.getPlatformByName("CPU")
    properties = {"Threads": str(args.threads)}
    a, nu = args.radius, viscosityFromTau(1.0)
    rows = []
    print("| L | phi | a_h (Hasimoto's F and U) | a_h (drag, superficial U) | a_h (drag, fluid-node mean) | wall s |")
    print("|---|---|---|---|---|---|")
    for box in args.boxes:
        start = time.perf_counter()
        a_h, force, blocks, context, fluid, integrator = steady_drag(platform, box, a, properties=properties)
        wall = time.perf_counter() - start
        fluid_nodes = fluid.getSolidField(context) < 0
        u = fluid.getVelocityField(context)[..., 0][fluid_nodes]
        a_h_drag = hydrodynamicRadius(force, nu, u.sum() / box ** 3, box)
        a_h_fluid = hydrodynamicRadius(force, nu, u.mean(), box)
        phi = 4 * math.pi * a ** 3 / 3 / box ** 3
        rows.append(dict(L=box, phi=phi, a_h=a_h, a_h_drag_superficial=a_h_drag, a_h_drag_fluid_mean=a_h_fluid,
                         force=force, blocks=blocks, solid_fraction=1 - fluid_nodes.mean(), wall_s=wall))
        print("| %d | %.4f | %.4f | %.4f | %.4f | %.0f |" % (box, phi, a_h, a_h_drag, a_h_fluid, wall), flush=True)
        del context, integrator
    with open(args.json, "w") as handle:
        json.dump(dict(radius=a, tau=1.0, threads=args.threads, rows=rows), handle, indent=1)
    print("wrote", args.json)


if __name__ == "__main__":
    main()
