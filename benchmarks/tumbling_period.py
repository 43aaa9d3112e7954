"""Case e1 of the validation list (Qi 2007, section 3.2): the tumbling period of a 5-sphere fibre
in a Couette cell 1.5 L x 2.1 L x 2.1 L, as a rigid body and as a flexible fibre with E = 37.5.

    python benchmarks/tumbling_period.py [--diameter 8] [--tau 1.0] [--wall-speed 0.05]
                                         [--equilibrium quadratic] [--kind rigid flexible]

The paper's case is D = 8, tau = 1, U_w = 0.05 (lambda = 1/600, R = lambda L^2/nu = 16), quadratic
equilibrium: T lambda = 33.5 (rigid-particle method) and 35.16 (flexible). The period is twice the
steps between the end-to-end vector passing 110 and 290 degrees from the gradient axis (the
orientation repeats every half period). D = 8 takes about 20 minutes per kind on one core.
"""

import argparse
import math
import time

import numpy as np
import openmm as mm

import openmmlb


def period(diameter, tau, wall_speed, equilibrium, rigid, platform):
    L = 5 * diameter
    H, W = int(round(1.5 * L)), int(round(2.1 * L))
    system, fluid, integrator = openmmlb.fluid_box((H, W, W), tau=tau, equilibrium=equilibrium, wall_speed=wall_speed)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    axis = np.array([math.cos(math.radians(95)), math.sin(math.radians(95)), 0.0])
    builder.add_fibre(5, diameter, np.array([H / 2, W / 2, W / 2]) - 2 * diameter * axis, axis, 1.0, 37.5, rigid=rigid)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName(platform))
    context.setPositions(builder.get_positions())
    fluid.setVelocityField(context, openmmlb.couette_profile(fluid, wall_speed))
    shear = 2 * wall_speed / H
    crossings, previous, step = {}, None, 0
    while 290 not in crossings:
        integrator.step(10)
        step += 10
        x = context.getState(getPositions=True).getPositions(asNumpy=True)._value
        angle = math.degrees(math.atan2(x[-1, 1] - x[0, 1], x[-1, 0] - x[0, 0])) % 360
        for target in (110, 290):
            if previous is not None and previous < target <= angle and target not in crossings:
                crossings[target] = step - 10 * (angle - target) / (angle - previous)
        previous = angle
        if step > 40 / shear:
            raise RuntimeError("no half period within %d steps" % step)
    nu = (tau - 0.5) / 3
    return 2 * (crossings[290] - crossings[110]) * shear, shear * L * L / nu


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--diameter", type=float, default=8.0)
    parser.add_argument("--tau", type=float, default=1.0)
    parser.add_argument("--wall-speed", type=float, default=0.05)
    parser.add_argument("--equilibrium", choices=["quadratic", "linear"], default="quadratic")
    parser.add_argument("--kind", nargs="+", choices=["rigid", "flexible"], default=["rigid", "flexible"])
    parser.add_argument("--platform", default="Reference")
    args = parser.parse_args()
    equilibrium = openmmlb.LBFluidForce.Quadratic if args.equilibrium == "quadratic" else openmmlb.LBFluidForce.Linear
    results = {}
    for kind in args.kind:
        t0 = time.perf_counter()
        results[kind], R = period(args.diameter, args.tau, args.wall_speed, equilibrium, kind == "rigid", args.platform)
        print(f"{kind:>9}: T lambda = {results[kind]:.2f}  (D = {args.diameter:g}, R = {R:.1f}, "
              f"{args.equilibrium}, {time.perf_counter() - t0:.0f} s)", flush=True)
    if len(results) == 2:
        print(f"flexible/rigid - 1 = {results['flexible'] / results['rigid'] - 1:.3f} (paper, D = 8, R = 16: 0.050)")


if __name__ == "__main__":
    main()
