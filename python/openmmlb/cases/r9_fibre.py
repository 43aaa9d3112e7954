"""Cases d1 and d3 (Qi 2007, section 3.1): a fibre of 9 touching spheres (aspect ratio r = 9) in a
Couette cell 1.5 L x 2.1 L x 2.1 L at "R = 0" (the linear equilibrium), tau = 1, started at 45
degrees in the flow-gradient plane, E giving a bending ratio of about 2 (nearly rigid), with
torsion G = E/2.6.

- d1: D = 8 (108 x 152 x 152), lambda = 1e-3; the paper: T lambda = 49.8 (r_e = 7.8), and the
  angular distribution of Jeffery's orbit (d2): max |C - C_Jeffery| <= 0.05.
- d3: its cheaper twin at D = 4 (54 x 76 x 76), lambda = 2e-3, E = 7.7 (the same bending ratio).

--diameter D scales the cell; lambda = 8e-3/D keeps lambda D (the nominal R = lambda L^2/nu grows
with D, as between d3 and d1), and E = 30/D keeps the bending ratio.
"""

import dataclasses

from . import _common
from ..scenes import couetteCellSize

NAMES = ("d1", "d3")


@dataclasses.dataclass
class Params:
    diameter: float = 8.0
    shear: float = 1e-3
    young_modulus: float = 3.75
    tau: float = 1.0
    periods: float = 3.5
    angle: float = 45.0
    rigid: bool = False          # the same chain as one rigid body (the flexible model's gear modes slow it)


def defaults(name):
    return {"d1": Params(), "d3": Params(diameter=4.0, shear=2e-3, young_modulus=7.7)}[name]


def scaled(p, diameter):
    return dataclasses.replace(p, diameter=diameter, shear=8e-3 / diameter, young_modulus=30.0 / diameter)


PAPER = {"d1": {"period": 49.8, "r_e": 7.8, "cdf_deviation_max": 0.05}, "d3": {"period": 49.8}}


def run(name, p, platform_name, threads, out, quiet=False):
    platform, properties = _common.platform_and_properties(platform_name, threads)
    H, W = couetteCellSize(9, p.diameter)
    scene = _common.TumblingScene(spheres=9, diameter=p.diameter, H=H, W=W, tau=p.tau, wall_speed=p.shear * H / 2,
                                  quadratic=False, young_modulus=p.young_modulus, shear_modulus=p.young_modulus / 2.6,
                                  rigid=p.rigid, angle=p.angle)
    result = _common.run_tumbling(scene, p.periods, 50.0, out, platform, properties, name, quiet=quiet)
    measured = {k: result[k] for k in ("period", "r_e", "cdf_deviation", "orbit", "l_min", "steps", "substeps") if k in result}
    notes = ["Jeffery with Cox's r_e = 7.53: T lambda = 48.1"]
    if "period_error" in result:
        notes.append(result["period_error"])
    return dict(case=name, params=dataclasses.asdict(p), measured=measured, paper=PAPER[name], platform=platform_name,
                wall_s=result["wall_s"], notes=notes)
