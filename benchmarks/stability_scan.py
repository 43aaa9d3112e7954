"""Where the coupling goes unstable (physics.md section 4.2, test s2), scanned over the
body-to-fluid density ratio for several diameters:

- shear: a free sphere in Couette flow; stable when the run ends without an instability error and
  the spin is within 0.3..0.7 of the shear rate;
- release: a free sphere released at U = 0.01, Omega = 1e-3 in a quiescent periodic box (5 D);
  stable when the run ends and the speed has decayed;
- fibre: a flexible 5-sphere fibre (E = 37.5) in Couette flow; stable when the run ends.

    python benchmarks/stability_scan.py [--cases shear release fibre] [--diameters 4 6 8]
                                        [--ratios 0.05 0.1 0.2 0.5 1] [--steps 1500]

FibreIntegrator takes the part of the hydrodynamic force that is linear in the sphere's own
velocity implicitly; with a plain explicit update physics.md measured the onset in shear at
rho_s/rho_f = 1.0 (D = 4), 1.3 (D = 6) and 0.6 (D = 8).
"""

import argparse

import numpy as np
import openmm as mm

import openmmlb


def run(case, diameter, ratio, steps, offset):
    box = int(round(5 * diameter))
    U = 0.02
    walls = None if case == "release" else U
    system, fluid, integrator = openmmlb.fluid_box((box, box, box), tau=1.0, equilibrium=openmmlb.LBFluidForce.Linear,
                                                   wall_speed=walls)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    centre = np.full(3, box / 2) + offset
    if case == "fibre":
        axis = np.array([np.cos(1.2), np.sin(1.2), 0.0])
        fibre_box = int(round(8 * diameter))
        system, fluid, integrator = openmmlb.fluid_box((fibre_box, fibre_box, fibre_box), tau=1.0,
                                                       equilibrium=openmmlb.LBFluidForce.Linear, wall_speed=U)
        builder = openmmlb.FibreBuilder(system, integrator, fluid)
        centre = np.full(3, fibre_box / 2) + offset
        builder.add_fibre(5, diameter, centre - 2 * diameter * axis, axis, ratio, 37.5)
    else:
        builder.add_sphere(centre, diameter, ratio)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName("Reference"))
    context.setPositions(builder.get_positions())
    if walls is not None:
        fluid.setVelocityField(context, openmmlb.couette_profile(fluid, U))
    else:
        context.setVelocities([mm.Vec3(0.01, 0, 0)])
        integrator.setAngularVelocities([mm.Vec3(0, 0, 1e-3)])
    try:
        integrator.step(steps)
    except mm.OpenMMException as error:
        return "unstable (%s)" % str(error).split(":")[1].strip()[:40], None
    if case == "shear":
        spin = integrator.getAngularVelocities()[0].z / (2 * U / box)
        return ("stable" if 0.3 < spin < 0.7 else "spin off"), spin
    if case == "release":
        speed = context.getState(getVelocities=True).getVelocities()[0].x
        return ("stable" if abs(speed) < 0.01 else "not decayed"), speed / 0.01
    return "stable", None


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", nargs="+", default=["shear", "release", "fibre"])
    parser.add_argument("--diameters", nargs="+", type=float, default=[4, 6, 8])
    parser.add_argument("--ratios", nargs="+", type=float, default=[0.05, 0.1, 0.2, 0.5, 1.0])
    parser.add_argument("--steps", type=int, default=1500)
    args = parser.parse_args()
    offset = np.array([0.23, -0.31, 0.17])  # an asymmetric sub-lattice placement
    print(f"{'case':>8} {'D':>4} {'rho_s/rho_f':>11}  result          value (shear: Omega_z/lambda, release: U/U0)")
    for case in args.cases:
        for diameter in args.diameters:
            for ratio in args.ratios:
                result, value = run(case, diameter, ratio, args.steps, offset)
                print(f"{case:>8} {diameter:4.0f} {ratio:11.3g}  {result:<15} {'' if value is None else f'{value:.4f}'}", flush=True)


if __name__ == "__main__":
    main()
