"""Case e1 of the validation list (Qi 2007, section 3.2): the tumbling period of a 5-sphere fibre
in a Couette cell 1.5 L x 2.1 L x 2.1 L, as a rigid body and as a flexible fibre with E = 37.5.

    python validation/tumbling_period.py [--diameter 8] [--tau 1.0] [--wall-speed 0.05]
                                         [--equilibrium quadratic] [--kind rigid flexible]
                                         [--young-modulus 37.5] [--half-periods 1]

The paper's case is D = 8, tau = 1, U_w = 0.05 (lambda = 1/600, R = lambda L^2/nu = 16), quadratic
equilibrium: T lambda = 33.5 (rigid-particle method) and 35.16 (flexible). The period is twice the
steps between successive zero crossings of the end sphere's displacement from the centre sphere
along the gradient axis (analysis.periodFromDisplacement's definition; every half period).
"""

import argparse
import time

import openmm as mm

import openmmlb


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--diameter", type=float, default=8.0)
    parser.add_argument("--tau", type=float, default=1.0)
    parser.add_argument("--wall-speed", type=float, default=0.05)
    parser.add_argument("--equilibrium", choices=["quadratic", "linear"], default="quadratic")
    parser.add_argument("--kind", nargs="+", choices=["rigid", "flexible"], default=["rigid", "flexible"])
    parser.add_argument("--young-modulus", type=float, default=37.5, help="E of the flexible fibre (lattice units)")
    parser.add_argument("--half-periods", type=int, default=1,
                        help="measure this many successive half periods (shows that the first is not a start-up transient)")
    parser.add_argument("--platform", default="CPU")
    parser.add_argument("--threads", type=int, default=None, help="CPU platform threads (default: all cores)")
    args = parser.parse_args()
    equilibrium = openmmlb.LBFluidForce.Quadratic if args.equilibrium == "quadratic" else openmmlb.LBFluidForce.Linear
    results = {}
    for kind in args.kind:
        t0 = time.perf_counter()
        periods, R, steps = openmmlb.tumblingHalfPeriods(mm.Platform.getPlatformByName(args.platform), args.half_periods,
                                                           args.diameter, args.tau, args.wall_speed, equilibrium,
                                                           rigid=(kind == "rigid"), young_modulus=args.young_modulus,
                                                           threads=args.threads, return_steps=True)
        results[kind] = periods[0]
        seconds = time.perf_counter() - t0
        print(f"{kind:>9}: T lambda = {results[kind]:.3f}  (D = {args.diameter:g}, R = {R:.1f}, {args.equilibrium}, "
              f"{steps} steps in {seconds:.0f} s on {args.platform}, {steps / seconds:.0f} steps/s)", flush=True)
        if len(periods) > 1:
            print(f"{'':>9}  successive half periods: {' '.join(f'{p:.3f}' for p in periods)}")
    if len(results) == 2:
        print(f"flexible/rigid - 1 = {results['flexible'] / results['rigid'] - 1:.3f} (paper, D = 8, R = 16: 0.050)")


if __name__ == "__main__":
    main()
