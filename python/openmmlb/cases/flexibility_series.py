"""Case f1 (Qi 2007, section 3.1, Figs 3-4): the 9-sphere fibre of d1 made more and more flexible
at "R = 0": the paper's E = 3.75, 1.25, 0.25, 0.1 and 0.025 at D = 8, lambda = 1e-3 (bending ratios
about 2, 0.65, 0.13, 0.052, 0.013). The paper: the period falls as E falls, and the orbits go from
rigid through springy (bending near 45 degrees, straight along the flow) to snake and S-turns (0.1)
and complex ones that never straighten (0.025).

The default runs at D = 4, lambda = 2e-3 (the cell of d3), where the same bending ratios need twice
the moduli: E = 7.5, 2.5, 0.5, 0.2, 0.05. G = E/2.6.

The fibre starts slightly bowed (0.5 degrees at every joint, in the flow-gradient plane, its rest
shape straight): a straight fibre centred in the cell keeps the scene's symmetry under a half turn
about the cell's centre, which rules out the C-shaped buckling mode for the whole run (docs/cases.md).
"""

import dataclasses

from . import _common
from ..scenes import couetteCellSize

NAMES = ("f1",)


@dataclasses.dataclass
class Params:
    diameter: float = 4.0
    shear: float = 2e-3
    moduli: tuple = (7.5, 2.5, 0.5, 0.2, 0.05)
    tau: float = 1.0
    periods: float = 3.5
    angle: float = 45.0
    shear_ratio: float = 1 / 2.6  # G/E; 0: no torsion
    bow: float = 0.5  # degrees per joint of a C-shaped start (the rest shape is straight); 0: straight


def defaults(name):
    return Params()


def scaled(p, diameter):
    # lambda D and E D fixed: the bending ratio E/(eta lambda) of each modulus stays the paper's
    factor = 8.0 / diameter
    return dataclasses.replace(p, diameter=diameter, shear=1e-3 * factor, moduli=tuple(E * factor for E in PAPER_MODULI))


PAPER_MODULI = (3.75, 1.25, 0.25, 0.1, 0.025)  # at D = 8, lambda = 1e-3
PERIOD_SCATTER = 0.005


def period_falls(periods):
    """Whether the periods (stiffest first; None where none was measured) fall, or stay within the
    scatter a fibre that stays straight shows with its place on the lattice at D = 4 (0.5%: 55.52
    held still on the cell's centre, 54.8-55.2 per period once it drifts); None below two periods."""
    known = [t for t in periods if t is not None]
    return all(b <= a * (1 + PERIOD_SCATTER) for a, b in zip(known[:-1], known[1:])) if len(known) > 1 else None


PAPER = {"f1": {"trend": "T lambda falls as E falls; orbits rigid, springy, snake/S-turn, complex"}}


def points(name, p):
    if not p.shear_ratio >= 0:
        raise ValueError("f1: shear_ratio = %r must be >= 0 (G/E; 0: no torsion)" % (p.shear_ratio,))
    return [("E%g" % E, E) for E in p.moduli]


def run_point(name, p, E, platform_name, threads, out, quiet=False):
    platform, properties = _common.platform_and_properties(platform_name, threads)
    H, W = couetteCellSize(9, p.diameter)
    scene = _common.TumblingScene(spheres=9, diameter=p.diameter, H=H, W=W, tau=p.tau, wall_speed=p.shear * H / 2,
                                  quadratic=False, young_modulus=E, shear_modulus=E * p.shear_ratio, rigid=False, angle=p.angle,
                                  bow=p.bow)
    return _common.run_tumbling(scene, p.periods, 45.0, out, platform, properties, "%s E = %g" % (name, E), quiet=quiet)


def summarize(name, p, results, platform_name):
    measured = {}
    for E in p.moduli:
        result = results["E%g" % E]
        measured["E=%g" % E] = {k: result[k] for k in ("period", "orbit", "l_min", "substeps") if k in result}
    measured["period_falls_with_E"] = period_falls([measured["E=%g" % E].get("period") for E in p.moduli])
    return dict(case=name, params=dataclasses.asdict(p), measured=measured, paper=PAPER[name], platform=platform_name,
                wall_s=sum(r["wall_s"] for r in results.values()),
                notes=["periods in units of 1/lambda; a fibre whose orbit never repeats has none"])


def draw(out, p, summary):
    _draw_series(out, p.moduli, summary["measured"])


def _draw_series(out, moduli, measured):
    plt = _common.pyplot()
    E = [m for m in moduli if "period" in measured["E=%g" % m]]
    if not E:
        return
    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.semilogx(E, [measured["E=%g" % m]["period"] for m in E], "o-")
    for m in E:
        ax.annotate(measured["E=%g" % m]["orbit"], (m, measured["E=%g" % m]["period"]), fontsize=7,
                    textcoords="offset points", xytext=(4, 4))
    ax.set_xlabel("Young's modulus E (lattice units)")
    ax.set_ylabel("T \u03bb")
    ax.set_title("f1: the period against the stiffness")
    _common.save_figure(fig, out, "series.png")
