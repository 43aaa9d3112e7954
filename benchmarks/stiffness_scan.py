"""Where a stiff fibre goes unstable with one fibre step per LB step (--substeps 1, the default):
a straight 9-sphere fibre without fluid, bent by a 0.01 D random transverse perturbation, scanned
over Young's modulus E (with G = E/2.6 for torsion, or without torsion).

    python benchmarks/stiffness_scan.py [--diameters 4 8] [--moduli 10 20 40 90 170 250] [--steps 3000] [--substeps 1]

Leap-frog is stable while omega h < 2; for the stiffest (zig-zag) bending mode of a chain of
translating spheres omega_b^2 = 1.5 E/(rho_s D^2), for torsion omega_t^2 = 7.5 G/(rho_s D^2), so the
estimates are E < (8/3) rho_s D^2 (bending) and E < 1.39 rho_s D^2 (torsion, G = E/2.6); the
rolling constraint adds rotational inertia and raises them. A run counts as unstable when the
perturbation grows beyond 0.1 D or the constraint solve fails.
"""

import argparse

import numpy as np
import openmm as mm

import openmmlb


def run(diameter, modulus, torsion, steps, substeps=1, seed=3):
    box = 40 * diameter
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(box, 0, 0), mm.Vec3(0, box, 0), mm.Vec3(0, 0, box))
    integrator = openmmlb.FibreIntegrator(1.0)
    builder = openmmlb.FibreBuilder(system, integrator, repulsion_strength=1.0)
    n = 9
    builder.add_fibre(n, diameter, (box / 2, box / 2, box / 2), (1, 0, 0), 1.0, modulus,
                      shear_modulus=modulus / 2.6 if torsion else None)
    integrator.setFibreSubsteps(0, substeps)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName("Reference"))
    rng = np.random.default_rng(seed)
    x = np.array([[box / 2 + i * diameter, box / 2, box / 2] for i in range(n)])
    x[:, 1:] += rng.normal(0, 0.01 * diameter, (n, 2))
    # keep the bonds exactly D long: rebuild the chain from the perturbed directions
    chain = [x[0]]
    for i in range(1, n):
        d = x[i] - x[i - 1]
        chain.append(chain[-1] + diameter * d / np.linalg.norm(d))
    chain = np.array(chain)
    context.setPositions([mm.Vec3(*p) for p in chain])
    start_offset = np.abs(chain[:, 1:] - box / 2).max()
    try:
        for _ in range(steps // 100):
            integrator.step(100)
            p = context.getState(getPositions=True).getPositions(asNumpy=True)._value
            centred = p - p.mean(axis=0)
            axis = np.linalg.svd(centred)[2][0]
            offset = np.abs(centred - np.outer(centred @ axis, axis)).max()
            if offset > 0.1 * diameter:
                return "unstable", offset / start_offset
    except mm.OpenMMException:  # the integrator stopped the runaway mode
        return "unstable (solver)", None
    return "stable", offset / start_offset


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--diameters", nargs="+", type=float, default=[4, 8])
    parser.add_argument("--moduli", nargs="+", type=float, default=[10, 20, 40, 90, 170, 250])
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--substeps", type=int, default=1, help="fibre substeps per LB step (0: automatic)")
    args = parser.parse_args()
    print(f"{'D':>4} {'E':>7} {'torsion':>8}  result              offset/start   estimates: bending E < {8 / 3:.2f} D^2, torsion E < 1.39 D^2")
    for diameter in args.diameters:
        for torsion in (False, True):
            for modulus in args.moduli:
                result, growth = run(diameter, modulus, torsion, args.steps, args.substeps)
                print(f"{diameter:4.0f} {modulus:7.1f} {str(torsion):>8}  {result:<19} {'' if growth is None else f'{growth:.3g}'}", flush=True)


if __name__ == "__main__":
    main()
