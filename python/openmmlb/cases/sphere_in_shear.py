"""Case b1: a free, neutrally buoyant sphere of diameter D at the centre of a Couette cell 5 D wide
(Stokes flow, tau = 1, walls at -/+0.02 dx/dt), started on the Couette profile; its spin against
lambda/2, the spin of a torque-free sphere in simple shear. --set offset=... places it off the
lattice's symmetry (the staircase surface then changes as it drifts)."""

import dataclasses

from . import _common
from ..scenes import sphereInShear

NAMES = ("sphere_in_shear",)


@dataclasses.dataclass
class Params:
    diameter: float = 8.0
    density_ratio: float = 1.0
    steps: int = 20000
    offset: tuple = (0.0, 0.0, 0.0)


def defaults(name):
    return Params()


PAPER = {"sphere_in_shear": {"spin_over_shear": 0.5}}


def run(name, p, platform_name, threads, out, quiet=False):
    platform, properties = _common.platform_and_properties(platform_name, threads)
    progress = _common.Progress(p.steps, name, quiet=True)
    history = []
    spin, drift = sphereInShear(platform, p.diameter, p.density_ratio, offset=p.offset, steps=p.steps,
                                  properties=properties, history=history)
    _draw(out, p, history, spin)
    return dict(case=name, params=dataclasses.asdict(p), measured=dict(spin_over_shear=spin, drift=drift),
                paper=PAPER[name], platform=platform_name, wall_s=progress.elapsed())


def _draw(out, p, history, spin):
    plt = _common.pyplot()
    steps, spins = zip(*history)
    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.plot(steps, spins, "o-", ms=3, label="\u03a9_z/\u03bb")
    ax.axhline(0.5, color="k", ls="--", lw=0.8, label="torque-free sphere: 1/2")
    ax.axvspan(steps[len(steps) // 2 - 1], steps[-1], color="0.9", label="averaged: %.4f" % spin)
    ax.set_xlabel("step")
    ax.set_ylabel("spin / shear rate")
    ax.set_title("free sphere in shear, D = %g, \u03c1_s/\u03c1_f = %g" % (p.diameter, p.density_ratio))
    ax.legend(fontsize=8)
    _common.save_figure(fig, out, "spin.png")
