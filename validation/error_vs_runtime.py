"""Error against run time: how accurate each validation case is for the wall-clock time it costs.

Each study runs one case over its resolution N on the Reference platform, the CPU platform in
double and the CPU platform in single precision, and measures its error against an independent
number (lattice units, dx = dt = rho_f = 1):

- shear_wave: the viscosity from a decaying shear wave of wavelength N nodes (an N x 4 x 4 box),
  against nu = (tau - 1/2)/3, at tau = 0.8 (and 0.6, 1.2 on CPU double);
- couette: a Couette cell N nodes wide started from rest, at t = 0.05 N^2/nu, against the series
  solution of the diffusion equation (max |u - u_exact|/U_w);
- sphere_spin: a free sphere of diameter N at the centre of a Couette cell 5 N wide, its spin
  against lambda/2, placed on the lattice's symmetry and at random sub-node offsets (mean and
  scatter of those);
- hasimoto: a fixed sphere of diameter N in a periodic cube 3 N wide run to a steady drag, its
  hydrodynamic radius a_h (through Hasimoto's series) against the nominal radius N/2;
- fibre_period: the rigid 5-sphere fibre of case e1 (R = 16, tau = 1) at sphere diameter N, its
  Jeffery period against the fitted limit N -> infinity.

For each study and platform: the fitted order of convergence (error ~ N^-p), the cost exponent
(time ~ N^q), and the resolution (and time) needed for 1%, 3% and 10% error on CPU double.

    python validation/error_vs_runtime.py [--studies ...] [--threads 2] [--redo] [--quick]

Results accumulate in results/error_vs_runtime.json (a study already there is kept
unless --redo); writes results/error_vs_runtime.md and results/error_vs_runtime.png.
"""

import argparse
import json
import math
import os
import tempfile
import time

import numpy as np
import openmm as mm

import openmmlb
from openmmlb import analysis
from openmmlb.cases import _common, five_sphere, shear_wave, sphere_array
from openmmlb.core import LBFluidForce
from openmmlb.scenes import fluidBox, sphereInShear

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
RESULTS = os.path.join(os.path.dirname(HERE), "results", "error_vs_runtime.json")
DOCS = os.path.join(ROOT, "results")  # the report and its figure, which docs/validation.md links to

VARIANTS = {"Reference": ("Reference", None), "CPU double": ("CPU", LBFluidForce.Double),
            "CPU single": ("CPU", LBFluidForce.Single)}
TARGETS = (0.01, 0.03, 0.10)


def platform_of(variant, threads):
    name, precision = VARIANTS[variant]
    properties = {"Threads": str(threads)} if name == "CPU" else {}
    return mm.Platform.getPlatformByName(name), properties, precision


def timed(function, *args, **kwargs):
    start = time.perf_counter()
    value = function(*args, **kwargs)
    return value, time.perf_counter() - start


# ---- the studies: each returns rows {line, variant, N, error, wall_s, ...} ----------------------

def shear_wave_study(variants, threads, quick):
    rows = []
    sizes = (8, 16, 32, 64) if quick else (8, 16, 32, 64, 128, 256)
    for variant in variants:
        platform, properties, precision = platform_of(variant, threads)
        for tau in ((0.8,) if variant != "CPU double" or quick else (0.6, 0.8, 1.2)):
            for n in sizes:
                p = shear_wave.Params(n=n, tau=tau)
                (measured, exact, steps), wall = timed(shear_wave.measure, p, platform, properties, precision)
                rows.append(dict(line="shear wave, tau = %g" % tau, variant=variant, N=n, error=abs(measured / exact - 1),
                                 signed=measured / exact - 1, wall_s=wall, steps=steps))
    return rows


def couette_exact(x, t, H, U, nu, terms=4000):
    """u_y(x, t) between walls at x = 0 and H moving at -U and +U along y, the fluid at rest at t = 0:
    U (2x/H - 1) + sum over even n of 4U/(n pi) sin(n pi x/H) exp(-nu (n pi/H)^2 t)."""
    u = U * (2 * x / H - 1)
    for n in range(2, terms, 2):
        k = n * math.pi / H
        u = u + 4 * U / (n * math.pi) * np.sin(k * x) * math.exp(-nu * k * k * t)
    return u


def couette_run(H, tau, U, platform, properties, precision):
    system, fluid, integrator = fluidBox((H, 4, 4), tau=tau, wall_speed=U, equilibrium=LBFluidForce.Linear,
                                          precision=precision)
    system.addParticle(0.0)
    context = mm.Context(system, integrator, platform, properties)
    context.setPositions([mm.Vec3(0, 0, 0)])
    nu = openmmlb.units.viscosityFromTau(tau)
    steps = int(round(0.05 * H * H / nu))
    integrator.step(steps)
    u = fluid.getVelocityField(context)[:, 0, 0, 1]
    exact = couette_exact(np.arange(H) + 0.5, steps, H, U, nu)
    return float(np.abs(u - exact).max() / U), steps


def couette_study(variants, threads, quick):
    rows = []
    for variant in variants:
        platform, properties, precision = platform_of(variant, threads)
        for H in ((8, 16, 32) if quick else (8, 16, 32, 64, 128, 256)):
            (error, steps), wall = timed(couette_run, H, 1.0, 0.01, platform, properties, precision)
            rows.append(dict(line="Couette start-up", variant=variant, N=H, error=error, wall_s=wall, steps=steps))
    return rows


def sphere_spin_study(variants, threads, quick):
    rows = []
    rng = np.random.default_rng(2026)
    diameters = (4, 6) if quick else (4, 6, 8, 12, 16)
    offsets = {D: [tuple(rng.uniform(-0.5, 0.5, 3)) for _ in range(3 if D <= 12 else 0)] for D in diameters}
    for variant in variants:
        platform, properties, precision = platform_of(variant, threads)
        for D in diameters:
            if (variant == "Reference" and D > 8) or (variant == "CPU single" and D > 12):
                continue  # hours on one core; single's spin equals double's to 1e-6 at D <= 12
            steps = 75 * D * D  # half the viscous time (5 D)^2/nu of the cell
            placements = [(0.0, 0.0, 0.0)] + (offsets[D] if variant == "CPU double" else [])
            for k, offset in enumerate(placements):
                (spin, drift), wall = timed(sphereInShear, platform, D, 1.0, offset=offset, steps=steps,
                                            properties=properties, precision=precision)
                rows.append(dict(line="sphere spin, %s" % ("on the lattice's symmetry" if k == 0 else "random offsets"),
                                 variant=variant, N=D, error=abs(spin / 0.5 - 1), signed=spin / 0.5 - 1, wall_s=wall,
                                 steps=steps, offset=list(offset)))
    return rows


def hasimoto_study(variants, threads, quick):
    rows = []
    for variant in variants:
        platform, properties, precision = platform_of(variant, threads)
        for D in ((4, 6) if quick else (4, 6, 8, 12, 16)):
            if variant == "Reference" and D > 8:
                continue
            a = D / 2
            result, wall = timed(sphere_array.steady_drag, platform, int(3 * D), a, properties=properties, precision=precision)
            a_h, force, blocks = result[:3]
            rows.append(dict(line="hydrodynamic radius (Hasimoto)", variant=variant, N=D, error=abs(a_h / a - 1),
                             signed=a_h / a - 1, wall_s=wall, a_h=a_h, blocks=blocks))
    return rows


def fibre_period_study(variants, threads, quick):
    rows = []
    folder = tempfile.mkdtemp(prefix="evr_fibre_")
    for variant in variants:
        platform, properties, precision = platform_of(variant, threads)
        for D in ((3, 4) if quick else (3, 4, 5, 6, 8)):
            if (variant == "Reference" and D > 3) or (variant == "CPU single" and D > 6):
                continue
            p = five_sphere.Params(diameter=float(D))
            scene = five_sphere.scene(p, rigid=True)
            scene.precision = precision
            result, wall = timed(_common.run_tumbling, scene, p.periods, 35.0, os.path.join(folder, "%s%d" % (variant[:3], D)),
                                 platform, properties, "D = %d" % D, quiet=True, figures=False)
            if "period" not in result:
                raise RuntimeError("fibre_period: no period at D = %d (%s)" % (D, result.get("period_error")))
            rows.append(dict(line="rigid fibre period (e1)", variant=variant, N=D, period=result["period"], wall_s=wall,
                             steps=result["steps"]))
    # the error against the limit D -> infinity fitted to CPU double's periods
    double = sorted((r["N"], r["period"]) for r in rows if r["variant"] == "CPU double")
    N, T = np.array(double).T
    limit, c, order = analysis.extrapolate(N, T) if len(N) >= 4 else analysis.extrapolate(N, T, order=1)
    for r in rows:
        r["limit"], r["error"], r["signed"] = limit, abs(r["period"] / limit - 1), r["period"] / limit - 1
    return rows


STUDIES = {"shear_wave": shear_wave_study, "couette": couette_study, "sphere_spin": sphere_spin_study,
           "hasimoto": hasimoto_study, "fibre_period": fibre_period_study}


# ---- fits, table and figure ------------------------------------------------------------------

def line_fit(rows):
    """(order p, error prefactor, cost exponent q, time prefactor) over the rows of one line and
    variant: error ~ C N^-p, time ~ C_t N^q; the error is averaged over placements at each N."""
    by_N = {}
    for r in rows:
        by_N.setdefault(r["N"], []).append(r)
    N = np.array(sorted(by_N), dtype=float)
    error = np.array([np.mean([r["error"] for r in by_N[n]]) for n in N])
    wall = np.array([np.median([r["wall_s"] for r in by_N[n]]) for n in N])
    fit = dict(N=N.tolist(), error=error.tolist(), wall_s=wall.tolist(),
               scatter=[float(np.std([r["error"] for r in by_N[n]])) for n in N])
    if len(N) >= 2 and np.all(error > 0):
        slope, C = analysis.powerLaw(N, error)
        fit.update(order=-slope, error_prefactor=C)
    big = N >= N.max() / 4  # the cost exponent from the larger sizes, where the per-step overhead is small
    if big.sum() >= 2:
        q, Ct = analysis.powerLaw(N[big], wall[big])
        fit.update(cost_exponent=q, time_prefactor=Ct)
    return fit


def needed(fit, target):
    """(N, seconds) for an error target from the fits, or a string when measured already below it
    at the coarsest N, or when the error does not fall."""
    if "order" not in fit or fit["order"] <= 0.2:
        return "error does not fall with N"
    N = (target / fit["error_prefactor"]) ** (-1 / fit["order"])
    if N < fit["N"][0] and fit["error"][0] <= target:
        return "below at N = %g (%.2g)" % (fit["N"][0], fit["error"][0])
    seconds = fit["time_prefactor"] * N ** fit["cost_exponent"] if "cost_exponent" in fit else float("nan")
    return "N = %.3g, %s" % (N, duration(seconds))


def duration(seconds):
    if seconds < 120:
        return "%.2g s" % seconds
    if seconds < 7200:
        return "%.3g min" % (seconds / 60)
    return "%.3g h" % (seconds / 3600)


def groups(results):
    out = {}
    for study, rows in results["studies"].items():
        for r in rows:
            out.setdefault((study, r["line"], r["variant"]), []).append(r)
    return out


def write_report(results):
    fits = {key: line_fit(rows) for key, rows in groups(results).items()}
    machine = results.get("machine", "")
    lines = ["# Error against run time", "",
             "Written by `python validation/error_vs_runtime.py` (%s; CPU with %d threads; wall-clock time of the whole "
             "run, Context creation included). Each case is measured against an independent number; the method and "
             "the cases are described in docs/method.md and docs/cases.md." % (machine, results["threads"]), "",
             "![error against run time](error_vs_runtime.png)", "",
             "## Fitted order and cost", "",
             "error ~ N^-p over the resolution N (wavelength, cell width or sphere diameter in nodes), time ~ N^q over "
             "the larger sizes; the error then falls with time as t^(-p/q).", "",
             "| case | platform | N | p (order) | q (cost) | p/q |", "|---|---|---|---|---|---|"]
    for (study, line, variant), fit in sorted(fits.items(), key=lambda kv: (list(STUDIES).index(kv[0][0]), kv[0][1], kv[0][2])):
        p, q = fit.get("order"), fit.get("cost_exponent")
        lines.append("| %s | %s | %s | %s | %s | %s |" % (
            line, variant, "%g-%g" % (fit["N"][0], fit["N"][-1]), "%.2f" % p if p is not None else "-",
            "%.2f" % q if q is not None else "-", "%.2f" % (p / q) if p is not None and q else "-"))
    lines += ["", "## Resolution and time for a given error (CPU double, from the fits)", "",
              "| case | 10% | 3% | 1% |", "|---|---|---|---|"]
    for (study, line, variant), fit in sorted(fits.items(), key=lambda kv: (list(STUDIES).index(kv[0][0]), kv[0][1])):
        if variant == "CPU double":
            lines.append("| %s | %s |" % (line, " | ".join(needed(fit, t) for t in reversed(TARGETS))))
    lines += ["", "## Measurements", ""]
    for (study, line, variant), fit in sorted(fits.items(), key=lambda kv: (list(STUDIES).index(kv[0][0]), kv[0][1], kv[0][2])):
        cells = ["N = %g: %.3g%s in %s" % (n, e, " (+-%.2g)" % s if s > 0 else "", duration(w))
                 for n, e, s, w in zip(fit["N"], fit["error"], fit["scatter"], fit["wall_s"])]
        lines.append("- %s, %s: %s" % (line, variant, "; ".join(cells)))
    rows = results["studies"].get("fibre_period")
    if rows:
        lines += ["", "The fibre's limit: T lambda(D -> infinity) = %.3f, fitted as T_inf + c D^-p to the CPU double "
                  "periods (%s)." % (rows[0]["limit"], ", ".join("D = %d: %.3f" % (r["N"], r["period"]) for r in rows
                                                               if r["variant"] == "CPU double"))]
    lines += ["", "## What the lines show", ""]
    spin = [r for r in results["studies"].get("sphere_spin", []) if r["variant"] == "CPU double" and r["offset"] == [0.0, 0.0, 0.0]]
    if spin:
        lines.append("- Sphere spin on the lattice's symmetry: %s at D = %s, no trend with D. A floor that does not shrink "
                     "with D is not the lattice's: most likely the cell's walls, 2.5 D from the sphere's centre (a wider "
                     "cell would tell); the random placements' mean falls at second order towards it, "
                     "their scatter is the staircase surface changing as the sphere drifts." % (
                         ", ".join("%.2f%%" % (100 * r["error"]) for r in spin), ", ".join("%d" % r["N"] for r in spin)))
    has = [r for r in results["studies"].get("hasimoto", []) if r["variant"] == "CPU double"]
    if has:
        lines.append("- Hydrodynamic radius: a_h with Hasimoto's force and mean velocity (the force per cell and the "
                     "superficial velocity, docs/method.md), which take the box out of it: `validation/hasimoto_box_scan.py` "
                     "finds a_h the same in every box from L = 5 a to 10 a. So what is left, %s at D = %s, is the staircase "
                     "sphere's own size against its nominal radius. It is not monotone in D (it depends on where the "
                     "surface cuts the lattice), so this line's order and its row in the resolution table are "
                     "indicative only." % (
                         ", ".join("%+.2f%%" % (100 * r["signed"]) for r in has), ", ".join("%d" % r["N"] for r in has)))
    if rows:
        fine = max(r["N"] for r in rows if r["variant"] == "CPU double")
        worst = max(r["error"] for r in rows if r["variant"] == "CPU double" and r["N"] == fine)
        lines.append("- Rigid fibre: the period does not converge monotonically over D = 3-%d; the fitted limit %.2f is "
                     "uncertain by the finest point's %.1f%% distance from it, so this line's order and its row in the "
                     "resolution table are indicative only; D = 12 (about 50 minutes per run on 2 cores) would settle "
                     "it. For D >= 5 the periods lie within %.1f%% of the paper's 33.5 at D = 8." % (
                         fine, rows[0]["limit"], 100 * worst,
                         100 * max(abs(r["period"] / 33.5 - 1) for r in rows if r["variant"] == "CPU double" and r["N"] >= 5)))
    lines += ["", "Notes: the sphere spin's error with random offsets is the mean over the placements, its scatter their "
              "standard deviation; an error that stops falling marks a floor (single precision's round-off, or the "
              "second-order error of the staircase surface at the sphere's own size). Reference runs only the "
              "smaller sizes (it is the readable specification, about 14 times slower per core)."]
    text = "\n".join(lines) + "\n"
    with open(os.path.join(DOCS, "error_vs_runtime.md"), "w") as f:
        f.write(text)
    draw(fits)
    return text


def draw(fits):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8.5, 6))
    colours = {}
    styles = {"Reference": ("s", ":"), "CPU double": ("o", "-"), "CPU single": ("^", "--")}
    for (study, line, variant), fit in sorted(fits.items()):
        colour = colours.setdefault(line, "C%d" % len(colours))
        marker, style = styles[variant]
        ax.loglog(fit["wall_s"], np.maximum(fit["error"], 1e-9), marker=marker, ls=style, color=colour, ms=4,
                  label=line if variant == "CPU double" else None)
    for variant, (marker, style) in styles.items():
        ax.plot([], [], marker=marker, ls=style, color="k", label=variant)
    ax.set_xlabel("wall-clock time of the run (s)")
    ax.set_ylabel("relative error")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    ax.set_title("error against run time (each point one resolution)")
    fig.tight_layout()
    fig.savefig(os.path.join(DOCS, "error_vs_runtime.png"), dpi=110)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--studies", nargs="+", choices=list(STUDIES), default=list(STUDIES))
    parser.add_argument("--variants", nargs="+", choices=list(VARIANTS), default=list(VARIANTS))
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--redo", action="store_true", help="run the studies again even if their results are stored")
    parser.add_argument("--quick", action="store_true", help="the smallest sizes only (a smoke test; writes nothing)")
    args = parser.parse_args()
    results = {"studies": {}}
    if os.path.exists(RESULTS) and not args.quick:
        results = json.load(open(RESULTS))
    results["threads"] = args.threads
    results["machine"] = "%d-core %s, openmm %s, openmm-lb %s" % (os.cpu_count(), os.uname().machine, mm.__version__,
                                                                  openmmlb.__version__)
    for study in args.studies:
        if study in results["studies"] and not args.redo and not args.quick:
            continue
        start = time.perf_counter()
        rows = STUDIES[study](args.variants, args.threads, args.quick)
        print("%s: %d runs in %.0f s" % (study, len(rows), time.perf_counter() - start), flush=True)
        for r in rows:
            print("  %-40s %-11s N = %-4g error %.3g  %.2f s" % (r["line"], r["variant"], r["N"], r["error"], r["wall_s"]))
        results["studies"][study] = rows
        if not args.quick:
            os.makedirs(os.path.dirname(RESULTS), exist_ok=True)
            with open(RESULTS, "w") as f:
                json.dump(results, f, indent=1)
    if args.quick:
        for key, rows in groups(results).items():
            print(key, line_fit(rows))
    else:
        print(write_report(results))


if __name__ == "__main__":
    main()
