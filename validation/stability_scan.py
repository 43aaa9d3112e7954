"""Where the coupling of light bodies to the fluid breaks down, scanned over the body-to-fluid density
ratio for several diameters. Each cell is "pass" only when the run ends without an error and its
physics is right (Stokes flow, tau = 1, lattice units):

- shear: a free sphere in a Couette cell 5 D wide spins at Omega/lambda within 1% of 1/2 (placed
  symmetrically on the lattice) or within 5% (placed off the lattice's symmetry, where the
  staircase surface changes as it drifts across nodes), averaged over the second half of the run;
- release: a free sphere released at U0 = 0.01, Omega0 = 1e-3 in a quiescent periodic box 5 D wide
  ends (after 2000 max(1, rho_s/rho_f) steps) within 1e-4 U0 of the common velocity P/M and below
  1e-4 Omega0, with the total momentum conserved to 1e-13 (of M U0);
- fibre: a flexible 5-sphere fibre (E = 37.5) in a Couette cell 8 D wide keeps its bonds to 1e-10 D
  and turns by Jeffery's angle (Cox's r_e) within 5%.

    python validation/stability_scan.py [--cases shear release fibre] [--diameters 4 6 8]
                                        [--ratios 0.001 0.01 0.1 1 10] [--platform Reference]

FibreIntegrator takes the part of the hydrodynamic force that is linear in the body's own velocity
implicitly; with a plain explicit update the sphere in shear went unstable below rho_s/rho_f = 1.0
(D = 4), 1.3 (D = 6) and 0.6 (D = 8). The fast subset of this scan is in tests/python/test_spheres.py
(light spheres) and tests/python/test_fibres.py (light fibre).
"""

import argparse
import os
import sys

import openmm as mm

import openmmlb

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "python"))
import fixtures  # noqa: E402 (the scenes the tests share)

OFF_LATTICE = (0.23, -0.31, 0.17)


def run(case, platform, diameter, ratio):
    """(verdict, value) for one cell of the scan."""
    try:
        if case == "shear":
            spin, drift = openmmlb.scenes.sphereInShear(platform, diameter, ratio)
            off, _ = openmmlb.scenes.sphereInShear(platform, diameter, ratio, offset=OFF_LATTICE)
            ok = abs(spin / 0.5 - 1) <= 0.01 and drift < 1e-6 and abs(off / 0.5 - 1) <= 0.05
            return ok, f"Omega/lambda {spin:.4f} (symmetric), {off:.4f} (off-lattice)"
        if case == "release":
            # heavier spheres take longer to come to rest: 2000 steps per unit of the density ratio
            slip, spin, momentum = fixtures.released_sphere(platform, diameter, ratio, offset=OFF_LATTICE,
                                                          steps=int(2000 * max(1.0, ratio)))
            ok = slip < 1e-4 and spin < 1e-4 and momentum < 1e-13
            return ok, f"|U-U_c|/U0 {slip:.1e}, |Omega|/Omega0 {spin:.1e}, momentum {momentum:.1e}"
        result = fixtures.fibre_in_shear(platform, diameter, ratio)
        ratio_turned = result["turned"] / result["jeffery"]
        ok = result["bond_error"] < 1e-10 and abs(ratio_turned - 1) <= 0.05
        return ok, f"bond error {result['bond_error']:.1e}, turned/Jeffery {ratio_turned:.4f}"
    except mm.OpenMMException as error:
        return False, "stopped: " + str(error)[:90]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", nargs="+", default=["shear", "release", "fibre"])
    parser.add_argument("--diameters", nargs="+", type=float, default=[4, 6, 8])
    parser.add_argument("--ratios", nargs="+", type=float, default=[0.001, 0.01, 0.1, 1.0, 10.0])
    parser.add_argument("--platform", default="Reference")
    args = parser.parse_args()
    platform = mm.Platform.getPlatformByName(args.platform)
    print(f"{'case':>8} {'D':>4} {'rho_s/rho_f':>11}  verdict  measured")
    for case in args.cases:
        for diameter in args.diameters:
            for ratio in args.ratios:
                ok, value = run(case, platform, diameter, ratio)
                print(f"{case:>8} {diameter:4.0f} {ratio:11.3g}  {'pass' if ok else 'FAIL':<7}  {value}", flush=True)


if __name__ == "__main__":
    main()
