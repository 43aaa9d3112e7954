"""The paper's cases as runnable commands (Qi 2007 and the checks around it), one module each:

    couette          a1: the Couette cell, exact profile
    shear_wave       a3: the viscosity from a decaying shear wave
    sphere_in_shear  b1: a free sphere spins at lambda/2
    sphere_array     c1: the hydrodynamic radius of a sphere in a periodic array (Hasimoto)
    d1, d3           the r = 9 fibre at "R = 0", D = 8 and its D = 4 twin: T lambda = 49.8
    e1, e2, e3       the 5-sphere fibre at R = 16 and 26.7, and the box check at D = 12
    f1               the flexibility series (period and orbit classes against E)
    f2               the Reynolds-number series (period against R)
    viscosity_spheres  the relative viscosity of a sphere suspension against Einstein, Batchelor & Green
    viscosity_fibres   r = 9 fibres' particle stress against slender-body theory

Each module has a Params dataclass whose defaults are the paper's values (and, where the paper is
silent, the choices in docs/cases.md), and run(name, params, platform, threads, out) returning a
summary with the measured values next to the paper's, or, for a series, points(name, params),
run_point(...) and summarize(...) (openmmlb/cases/_sweep.py). From the command line:

    python -m openmmlb.cases e1 [--diameter 4] [--platform CPU] [--threads 2] [--out out/e1] [--set periods=2.5]

The series (e1-e3's kinds, f1, f2, the viscosity studies) run their points in this process one after
another, or as tasks on Dask (pip install "openmmlb[cluster]"): --workers N on a local cluster started
for the run, --scheduler ADDRESS on a running one (docs/sweeps.md). The summary is the same either way.
"""

import dataclasses

from . import (couette, five_sphere, flexibility_series, r9_fibre, reynolds_series, shear_wave, sphere_array, sphere_in_shear,
               viscosity)

MODULES = (couette, shear_wave, sphere_in_shear, sphere_array, r9_fibre, five_sphere, flexibility_series, reynolds_series,
           viscosity)
CASES = {name: module for module in MODULES for name in module.NAMES}


def parameters(name, diameter=None, **overrides):
    """The Params of a case: the paper's defaults, scaled to another diameter if given, with overrides."""
    module = CASES[name]
    p = module.defaults(name)
    if diameter is not None:
        p = module.scaled(p, diameter) if hasattr(module, "scaled") else dataclasses.replace(p, diameter=diameter)
    return dataclasses.replace(p, **overrides)


def series():
    """The names of the cases made of points (the ones --workers and --scheduler spread)."""
    return sorted(name for name, module in CASES.items() if hasattr(module, "points"))


def run(name, params=None, platform="CPU", threads=None, out=None, quiet=False, workers=None, scheduler=None):
    """Run a case; returns its summary (and writes summary.json/.txt and its files into out). A series
    runs its points here one after another, or on Dask: `workers` worker processes of a local cluster
    started for the run, or the cluster at `scheduler` (an address such as tcp://host:8786)."""
    from ._common import write_summary
    from ._sweep import run_points
    module = CASES[name]
    params = params or module.defaults(name)
    out = out or "out/%s" % name
    if hasattr(module, "points"):
        results = run_points(module, name, params, platform, threads, out, quiet=quiet, workers=workers, scheduler=scheduler)
        summary = module.summarize(name, params, results, platform)
        if hasattr(module, "draw"):
            module.draw(out, params, summary)  # the series' figure, from the summary
    elif workers is not None or scheduler is not None:
        raise ValueError("%s is one run, not a series: --workers and --scheduler spread the points of a series (%s)"
                         % (name, ", ".join(series())))
    else:
        summary = module.run(name, params, platform, threads, out, quiet=quiet)
    summary["threads"] = threads
    write_summary(out, summary)
    return summary
