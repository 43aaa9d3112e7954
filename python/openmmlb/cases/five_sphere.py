"""Cases e1, e2 and e3 (Qi 2007, section 3.2): a fibre of 5 touching spheres tumbling in a Couette
cell 1.5 L x 2.1 L x 2.1 L (L = 5 D) at finite Reynolds number, R = lambda L^2/nu, with the quadratic
equilibrium, run with the flexible method (E = 37.5, no torsion) and as one rigid body.

- e1: D = 8, R = 16 (tau = 1, U_w = 0.05); the paper: T lambda = 35.16 (flexible), 33.5 (rigid).
- e2: R = 26.67 (tau = 0.8, U_w = 0.05); the paper gives no number: T(26.67) > T(16).
- e3: the box-size check at D = 12, R = 16; the paper: no significant difference from e1.

--diameter D scales the cell and keeps R and tau (U_w = lambda H/2 with lambda = R nu/L^2). The
period is measured by the paper's definition, from the end sphere's displacement relative to the
centre sphere, over the full periods after the first half period.
"""

import dataclasses

from . import _common
from ..units import viscosityFromTau
from ..scenes import couetteCellSize

NAMES = ("e1", "e2", "e3")


@dataclasses.dataclass
class Params:
    diameter: float = 8.0
    reynolds: float = 16.0
    tau: float = 1.0
    young_modulus: float = 37.5
    kinds: tuple = ("rigid", "flexible")
    periods: float = 3.5         # expected full periods (T lambda = 35) to run; the first half period is discarded
    angle: float = 95.0          # initial angle from the gradient axis, degrees


def defaults(name):
    return {"e1": Params(), "e2": Params(reynolds=26.67, tau=0.8), "e3": Params(diameter=12.0)}[name]


PAPER = {"e1": {"period_flexible": 35.16, "period_rigid": 33.5}, "e2": {}, "e3": {"period_flexible": 35.16, "period_rigid": 33.5}}


def scene(p, rigid):
    L = 5 * p.diameter
    H, W = couetteCellSize(5, p.diameter)
    nu = viscosityFromTau(p.tau)
    shear = p.reynolds * nu / L ** 2
    return _common.TumblingScene(spheres=5, diameter=p.diameter, H=H, W=W, tau=p.tau, wall_speed=shear * H / 2,
                                 quadratic=True, young_modulus=p.young_modulus, shear_modulus=0.0, rigid=rigid,
                                 angle=p.angle)


def points(name, p):
    for kind in p.kinds:
        if kind not in ("rigid", "flexible"):
            raise ValueError("%s: kinds = %r: each kind is 'rigid' or 'flexible'" % (name, p.kinds))
    return [(kind, kind) for kind in p.kinds]


def run_point(name, p, kind, platform_name, threads, out, quiet=False):
    platform, properties = _common.platform_and_properties(platform_name, threads)
    return _common.run_tumbling(scene(p, kind == "rigid"), p.periods, 35.0, out, platform, properties,
                                "%s %s" % (name, kind), quiet=quiet)


def summarize(name, p, results, platform_name):
    measured = {}
    notes = ["the flexible/rigid gap is this model's result (gear modes of the rolling spheres), not a target"]
    for kind in p.kinds:
        result = results[kind]
        for key in ("period", "r_e", "steps", "substeps", "orbit", "l_min", "R"):
            if key in result:
                measured["%s_%s" % (key, kind)] = result[key]
        if "period_error" in result:
            notes.append("%s: %s" % (kind, result["period_error"]))
    if "period_rigid" in measured and "period_flexible" in measured:
        measured["gap"] = measured["period_flexible"] / measured["period_rigid"] - 1
    return dict(case=name, params=dataclasses.asdict(p), measured=measured, paper=PAPER[name], platform=platform_name,
                wall_s=sum(r["wall_s"] for r in results.values()), notes=notes)
