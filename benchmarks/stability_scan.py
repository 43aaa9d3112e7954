"""Where the sphere-fluid coupling goes unstable: a free sphere in Couette flow, scanned over the
sphere-to-fluid density ratio for several diameters (physics.md section 4.2, test s2 in shear).

    python benchmarks/stability_scan.py [--diameters 4 6 8] [--ratios 0.05 0.1 0.2 0.5 1] [--steps 1500]

FibreIntegrator takes the part of the hydrodynamic force that is linear in the sphere's own
velocity implicitly; with a plain explicit update physics.md measured the onset at
rho_s/rho_f = 1.0 (D = 4), 1.3 (D = 6) and 0.6 (D = 8). A run counts as stable when it finishes
without the fluid's instability error and the spin stays within 0.3..0.7 of the shear rate.
"""

import argparse

import numpy as np
import openmm as mm

import openmmlb


def run(diameter, ratio, steps, offset):
    box = int(round(5 * diameter))
    U = 0.02
    shear = 2 * U / box
    system, fluid, integrator = openmmlb.fluid_box((box, box, box), tau=1.0, equilibrium=openmmlb.LBFluidForce.Linear,
                                                   wall_speed=U)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    builder.add_sphere(np.full(3, box / 2) + offset, diameter, ratio)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName("Reference"))
    context.setPositions(builder.get_positions())
    fluid.setVelocityField(context, openmmlb.couette_profile(fluid, U))
    try:
        integrator.step(steps)
    except mm.OpenMMException as error:
        return "unstable (%s)" % str(error).split(":")[1].strip()[:40], None
    spin = integrator.getAngularVelocities()[0].z / shear
    return ("stable" if 0.3 < spin < 0.7 else "spin off"), spin


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--diameters", nargs="+", type=float, default=[4, 6, 8])
    parser.add_argument("--ratios", nargs="+", type=float, default=[0.05, 0.1, 0.2, 0.5, 1.0])
    parser.add_argument("--steps", type=int, default=1500)
    args = parser.parse_args()
    offset = np.array([0.23, -0.31, 0.17])  # an asymmetric sub-lattice placement
    print(f"{'D':>4} {'rho_s/rho_f':>11}  result          Omega_z/lambda")
    for diameter in args.diameters:
        for ratio in args.ratios:
            result, spin = run(diameter, ratio, args.steps, offset)
            print(f"{diameter:4.0f} {ratio:11.3g}  {result:<15} {'' if spin is None else f'{spin:.4f}'}", flush=True)


if __name__ == "__main__":
    main()
