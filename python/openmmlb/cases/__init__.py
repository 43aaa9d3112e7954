"""The paper's cases as runnable commands (Qi 2007 and the checks around it), one module each:

    couette          a1: the Couette cell, exact profile
    shear_wave       a3: the viscosity from a decaying shear wave
    sphere_in_shear  b1: a free sphere spins at lambda/2
    sphere_array     c1: the hydrodynamic radius of a sphere in a periodic array (Hasimoto)
    d1, d3           the r = 9 fibre at "R = 0", D = 8 and its D = 4 twin: T lambda = 49.8
    e1, e2, e3       the 5-sphere fibre at R = 16 and 26.7, and the box check at D = 12
    f1               the flexibility series (period and orbit classes against E)
    f2               the Reynolds-number series (period against R)

Each module has a Params dataclass whose defaults are the paper's values (and, where the paper is
silent, the choices in docs/cases.md), and run(name, params, platform, threads, out) returning a
summary with the measured values next to the paper's. From the command line:

    python -m openmmlb.cases e1 [--diameter 4] [--platform CPU] [--threads 2] [--out out/e1] [--set periods=2.5]
"""

import dataclasses

from . import couette, five_sphere, flexibility_series, r9_fibre, reynolds_series, shear_wave, sphere_array, sphere_in_shear

MODULES = (couette, shear_wave, sphere_in_shear, sphere_array, r9_fibre, five_sphere, flexibility_series, reynolds_series)
CASES = {name: module for module in MODULES for name in module.NAMES}


def parameters(name, diameter=None, **overrides):
    """The Params of a case: the paper's defaults, scaled to another diameter if given, with overrides."""
    module = CASES[name]
    p = module.defaults(name)
    if diameter is not None:
        p = module.scaled(p, diameter) if hasattr(module, "scaled") else dataclasses.replace(p, diameter=diameter)
    return dataclasses.replace(p, **overrides)


def run(name, params=None, platform="CPU", threads=None, out=None, quiet=False):
    """Run a case; returns its summary (and writes summary.json/.txt and its files into out)."""
    from ._common import write_summary
    module = CASES[name]
    params = params or module.defaults(name)
    out = out or "out/%s" % name
    summary = module.run(name, params, platform, threads, out, quiet=quiet)
    summary["threads"] = threads
    write_summary(out, summary)
    return summary
