"""Case f2 (Qi 2007, section 3.2, Figs 7-8): the flexible 9-sphere fibre (the paper's E = 0.1 at
D = 8) at Reynolds numbers R = lambda L^2/nu = 10, 20, 30, 40 and 57.6, and at "R = 0" (the linear
equilibrium at the R = 10 parameters). The paper: the period rises with R, T(57.6) much larger than
T(0); it gives no numbers.

The paper does not say whether lambda or nu changed along the series; here eta lambda is fixed, so
that the bending ratio stays (lambda = sqrt(R eta lambda)/L, nu = eta lambda/lambda). The default
runs at D = 4 (L = 36, eta lambda = 3.2e-4, E = 0.2: the bending ratio of the paper's E = 0.1).
"""

import dataclasses
import math

from . import _common
from ..units import relaxationTime
from ..scenes import couetteCellSize

NAMES = ("f2",)


@dataclasses.dataclass
class Params:
    diameter: float = 4.0
    young_modulus: float = 0.2
    eta_lambda: float = 3.2e-4
    reynolds: tuple = (0.0, 10.0, 20.0, 30.0, 40.0, 57.6)  # 0: the linear equilibrium at the R = 10 parameters
    periods: float = 3.5
    angle: float = 45.0
    bow: float = 0.0  # degrees per joint of a C-shaped start (f1's seed); 0: straight, as in the f2 runs of docs/paper.md


def defaults(name):
    return Params()


def scaled(p, diameter):
    factor = 8.0 / diameter  # E D and eta lambda D fixed
    return dataclasses.replace(p, diameter=diameter, young_modulus=0.1 * factor, eta_lambda=1.6e-4 * factor)


PAPER = {"f2": {"trend": "T lambda rises with R"}}


def points(name, p):
    return [("R%g" % R, R) for R in p.reynolds]


def run_point(name, p, R, platform_name, threads, out, quiet=False):
    platform, properties = _common.platform_and_properties(platform_name, threads)
    L = 9 * p.diameter
    H, W = couetteCellSize(9, p.diameter)
    effective = R if R > 0 else 10.0
    shear = math.sqrt(effective * p.eta_lambda) / L
    nu = p.eta_lambda / shear
    tau = relaxationTime(nu)
    scene = _common.TumblingScene(spheres=9, diameter=p.diameter, H=H, W=W, tau=tau, wall_speed=shear * H / 2,
                                  quadratic=R > 0, young_modulus=p.young_modulus, shear_modulus=p.young_modulus / 2.6,
                                  rigid=False, angle=p.angle, bow=p.bow)
    result = _common.run_tumbling(scene, p.periods, 45.0, out, platform, properties, "%s R = %g" % (name, R), quiet=quiet)
    return dict(result, tau=tau, wall_speed=shear * H / 2)


def summarize(name, p, results, platform_name):
    measured = {}
    for R in p.reynolds:
        result = results["R%g" % R]
        measured["R=%g" % R] = {k: result[k] for k in ("period", "orbit", "l_min", "tau", "wall_speed") if k in result}
    periods = [measured["R=%g" % R].get("period") for R in p.reynolds]
    known = [t for t in periods if t is not None]
    measured["period_rises_with_R"] = all(a <= b for a, b in zip(known[:-1], known[1:])) if len(known) > 1 else None
    return dict(case=name, params=dataclasses.asdict(p), measured=measured, paper=PAPER[name], platform=platform_name,
                wall_s=sum(r["wall_s"] for r in results.values()), notes=["R = 0 is the linear equilibrium at the R = 10 parameters"])
