"""A rigid 5-sphere fibre tumbling in a Couette cell at R = 0: its period against Jeffery's.

A fibre of 5 touching spheres of diameter D (8 nm by default, the paper's resolution: length
L = 40 nm, aspect ratio r = 5) sits at the centre of a Couette cell 1.5 L x 2.1 L x 2.1 L (walls at
x = 0 and 1.5 L moving at -/+0.05 nm/ps along y; --diameter 4 is a quick run), in paper-style
lattice units (dx = 1 nm, dt = 1 ps, rho = 1 amu/nm^3, tau = 1) with the linear equilibrium
(Stokes, R = 0). It tumbles in Jeffery orbits; the orientation repeats every
half period, so the time between two passages through the gradient direction is T/2. Jeffery's
period for a spheroid is T = 2 pi (r_e + 1/r_e)/lambda; Cox's equivalent aspect ratio of a
cylinder is r_e = 1.24 r/sqrt(ln r). The trajectory is written as PDB + DCD and read back with
mdtraj, which gives the orientations.

    python examples/rigid_fibre_jeffery.py [--output out/jeffery] [--diameter 8] [--platform CPU]

The run lasts until the fibre has passed the gradient direction twice (about 0.75 of a period).
"""

import argparse
import math
import os
import time

import numpy as np
import openmm as mm
from openmm import app

import openmmlb
from openmmlb import analysis


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", default=os.path.join("out", "jeffery"), help="prefix of the PDB and DCD files")
    parser.add_argument("--diameter", type=float, default=8.0, help="sphere diameter D in lattice spacings (8: the paper's resolution)")
    parser.add_argument("--platform", default="CPU")
    parser.add_argument("--interval", type=int, default=20, help="steps between DCD frames")
    args = parser.parse_args()

    D, n = args.diameter, 5
    L = n * D
    Uw = 0.05
    tau = 1.0
    nu = openmmlb.units.viscosityFromTau(tau)
    system, fluid, integrator, shear = openmmlb.scenes.couetteCell(n, D, Uw, tau=tau, equilibrium=openmmlb.LBFluidForce.Linear)
    H, W = openmmlb.scenes.couetteCellSize(n, D)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    start = math.radians(95)  # just past the flow direction y, measured from the gradient axis x
    axis = np.array([math.cos(start), math.sin(start), 0.0])
    centre = np.array([H / 2, W / 2, W / 2])
    builder.addFibre(n, D, centre - (n - 1) / 2 * D * axis, axis, density=1.0, young_modulus=37.5, rigid=True)

    simulation = app.Simulation(builder.topology, system, integrator, mm.Platform.getPlatformByName(args.platform))
    simulation.context.setPositions(builder.getPositions())
    fluid.setVelocityField(simulation.context, openmmlb.couetteProfile(fluid, Uw))  # start on the Couette profile

    os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
    pdb, dcd = args.output + ".pdb", args.output + ".dcd"
    with open(pdb, "w") as handle:
        app.PDBFile.writeFile(builder.topology, builder.getPositions(), handle)
    simulation.reporters.append(app.DCDReporter(dcd, args.interval))
    print(f"rigid fibre N = {n}, D = {D} nm in a {H} x {W} x {W} Couette cell, shear rate {shear:.3e} 1/ps, "
          f"R = lambda L^2/nu = {shear * L * L / nu:.1f} nominal (linear equilibrium: R = 0)")
    # From 95 degrees the gradient direction (180) is a quarter period away and the next passage (360)
    # half a period later: run until the end-to-end vector has turned past 365 degrees.
    jeffery = analysis.jefferyPeriod(analysis.coxAspectRatio(n))
    t0 = time.perf_counter()
    done, turned, previous = 0, 95.0, 95.0
    while turned < 365.0:
        if done * shear > 2 * jeffery:
            raise RuntimeError("the fibre did not pass the gradient direction twice in 2 Jeffery periods")
        simulation.step(500)
        done += 500
        x = simulation.context.getState(getPositions=True).getPositions(asNumpy=True)._value
        angle = math.degrees(math.atan2(x[-1, 1] - x[0, 1], x[-1, 0] - x[0, 0]))
        turned += (angle - previous + 180) % 360 - 180
        previous = angle
        if done % 2000 == 0:
            print(f"  step {done:6d}  orientation {turned:6.1f} deg  ({(time.perf_counter() - t0):6.1f} s, "
                  f"{H * W * W * done / (time.perf_counter() - t0) / 1e6:.2f} MLUPS)", flush=True)

    import mdtraj

    trajectory = mdtraj.load(dcd, top=pdb)
    ends = trajectory.xyz[:, -1, :] - trajectory.xyz[:, 0, :]
    angle = np.unwrap(2 * np.arctan2(ends[:, 1], ends[:, 0])) / 2  # orientation, mod pi
    steps = args.interval * (np.arange(trajectory.n_frames) + 1)
    print(f"read {trajectory.n_frames} frames of {trajectory.n_atoms} spheres with mdtraj from {dcd}")
    # passages through the gradient direction x: orientation angle = k pi
    passages = []
    for k in range(1, 10):
        target = k * math.pi
        above = np.nonzero(angle >= target)[0]
        if len(above) == 0 or above[0] == 0:
            break
        i = above[0]
        passages.append(steps[i - 1] + (target - angle[i - 1]) / (angle[i] - angle[i - 1]) * args.interval)
    cox = analysis.coxAspectRatio(n)
    print(f"Cox's equivalent aspect ratio r_e = 1.24 r/sqrt(ln r) = {cox:.3f}: Jeffery period T lambda = {jeffery:.2f}")
    if len(passages) < 2:
        raise RuntimeError("the trajectory holds fewer than two passages through the gradient direction")
    period = 2 * (passages[1] - passages[0])
    measured = period * shear
    r_e = analysis.aspectRatioFromPeriod(measured)
    print(f"measured   period T lambda = {measured:.2f} (T = {period:.0f} steps), equivalent aspect ratio r_e = {r_e:.3f}")
    print(f"ratio measured/Jeffery-Cox = {measured / jeffery:.3f} (Cox's r_e estimates a slender cylinder in unbounded "
          f"flow; the paper's 5-sphere fibre gives 33.5 at R = 16, D = 8)")


if __name__ == "__main__":
    main()
