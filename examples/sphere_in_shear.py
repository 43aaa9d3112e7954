"""A free sphere at the centre of a Couette cell turns at half the shear rate (Stokes flow).

A sphere of diameter 8 nm and the fluid's density sits at the centre of a 40 nm cube whose walls at
x = 0 and 40 nm move at -/+0.02 nm/ps along y (shear rate lambda = 1e-3 1/ps), in paper-style
lattice units with the linear equilibrium. A torque-free sphere in simple shear spins at
Omega = lambda/2 (the vorticity's half); the walls at H = 5 D slow it slightly. The trajectory goes
to PDB + DCD and is read back with mdtraj.

    python examples/sphere_in_shear.py [--output out/sphere] [--steps 1500] [--platform CPU]
"""

import argparse
import os

import numpy as np
import openmm as mm
from openmm import app

import openmmlb


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", default=os.path.join("out", "sphere"))
    parser.add_argument("--steps", type=int, default=1500)
    parser.add_argument("--platform", default="CPU")
    args = parser.parse_args()

    box, D, U = 40, 8.0, 0.02
    shear = 2 * U / box
    system, fluid, integrator = openmmlb.fluidBox((box, box, box), tau=1.0, equilibrium=openmmlb.LBFluidForce.Linear,
                                                   wall_speed=U)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    builder.addSphere((box / 2, box / 2, box / 2), D, density=1.0)

    simulation = app.Simulation(builder.topology, system, integrator, mm.Platform.getPlatformByName(args.platform))
    simulation.context.setPositions(builder.getPositions())
    fluid.setVelocityField(simulation.context, openmmlb.couetteProfile(fluid, U))
    os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
    pdb, dcd = args.output + ".pdb", args.output + ".dcd"
    with open(pdb, "w") as handle:
        app.PDBFile.writeFile(builder.topology, builder.getPositions(), handle)
    simulation.reporters.append(app.DCDReporter(dcd, 100))
    print(f"sphere D = {D} nm in a {box}^3 Couette cell, lambda = {shear:g} 1/ps")
    print(f"{'step':>6} {'Omega_z/lambda':>15}")
    for done in range(250, args.steps + 1, 250):
        simulation.step(250)
        print(f"{done:6d} {integrator.getAngularVelocities()[0].z / shear:15.5f}", flush=True)
    import mdtraj

    trajectory = mdtraj.load(dcd, top=pdb)
    drift = np.abs(trajectory.xyz[-1, 0] - trajectory.xyz[0, 0]).max()  # mdtraj works in nm
    print(f"mdtraj read {trajectory.n_frames} frames; the centre moved {drift:.2e} nm (symmetry: 0)")
    print(f"Omega_z/lambda = {integrator.getAngularVelocities()[0].z / shear:.4f}; unbounded Stokes flow: 0.5")


if __name__ == "__main__":
    main()
