"""The stability map: where the method runs and where it stops, and with what message.

Each cell is a short run; it is "stable" when it ends without an error and its physics is right
(the criteria below), "wrong" when it runs but fails them, or "stopped: <message>". Nothing may give
NaN silently. Families (lattice units dx = dt = rho_f = 1):

- stiffness: a straight 9-sphere fibre without fluid, bent by a 0.01 D random kink, over Young's
  modulus E with G = E/2.6 or without torsion, at D = 4, 6, 8, with one substep per LB step and with
  the automatic count; stable when the kink stays below 0.1 D for 3000 steps;
- density: spheres in shear (Omega/lambda within 1% of 1/2), released spheres (at rest with the
  fluid, momentum kept) and flexible fibres in shear (bonds to 1e-10 D, turning by Jeffery's angle
  within 5%) at D = 4, 6, 8 and rho_s/rho_f = 0.01 ... 10 (validation/stability_scan.py's criteria);
- fluid: a Couette cell 32 nodes wide started at rest plus a 1% random perturbation, over tau and
  the wall speed, both equilibria; stable when after 4 viscous times the profile is linear within
  1% of the wall speed;
- contact: a free sphere (D = 4) pushed into a wall, and two pushed into each other, by a constant
  force F against the repulsion of eq. 18 (K = 1); stable when it settles, reported with the
  smallest gap;
- flexible: very flexible fibres (E = 0.025, 9 spheres, D = 4) in shear for 4000 steps: bonds to
  1e-10 D;
- long: a bent 50-sphere chain relaxing in quiescent fluid (bonds to 1e-10 D, straighter at the
  end); and the fibre step's cost for N = 10 to 400 spheres without fluid, per sphere.

    python validation/stability_map.py [--families ...] [--quick] [--platform CPU]

writes results/stability_map.csv, .png and .md (the table of docs/stability_map.md).
"""

import argparse
import csv
import math
import os
import time

import numpy as np
import openmm as mm

import openmmlb
from openmmlb import scenes

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(os.path.dirname(HERE), "results")


def stopped(error):
    return "stopped", "stopped: " + str(error).split(";")[0][:110]


# ---- families --------------------------------------------------------------------------------

def kinked_fibre(platform, diameter, modulus, torsion, substeps, steps=3000, n=9, seed=3):
    box = 40 * diameter
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(box, 0, 0), mm.Vec3(0, box, 0), mm.Vec3(0, 0, box))
    integrator = openmmlb.FibreIntegrator(1.0)
    builder = openmmlb.FibreBuilder(system, integrator, repulsion_strength=1.0)
    builder.addFibre(n, diameter, (box / 2, box / 2, box / 2), (1, 0, 0), 1.0, modulus,
                      shear_modulus=modulus / 2.6 if torsion else None)
    integrator.setFibreSubsteps(0, substeps)
    context = mm.Context(system, integrator, platform)
    rng = np.random.default_rng(seed)
    x = np.array([[box / 2 + i * diameter, box / 2, box / 2] for i in range(n)])
    x[:, 1:] += rng.normal(0, 0.01 * diameter, (n, 2))
    chain = [x[0]]
    for i in range(1, n):
        d = x[i] - x[i - 1]
        chain.append(chain[-1] + diameter * d / np.linalg.norm(d))
    context.setPositions([mm.Vec3(*p) for p in chain])
    try:
        for _ in range(steps // 100):
            integrator.step(100)
            p = context.getState(getPositions=True).getPositions(asNumpy=True)._value
            centred = p - p.mean(axis=0)
            axis = np.linalg.svd(centred)[2][0]
            offset = np.abs(centred - np.outer(centred @ axis, axis)).max()
            if offset > 0.1 * diameter:
                return "wrong", "kink grew to %.2g D (k = %d)" % (offset / diameter, integrator.getSubsteps())
    except mm.OpenMMException as error:
        return stopped(error)
    return "stable", "k = %d, kink %.2g D" % (integrator.getSubsteps(), offset / diameter)


def stiffness(platform, quick):
    moduli = [10, 40, 170, 1e3, 1e4] if not quick else [40, 1e3]
    for D in ([4, 6, 8] if not quick else [4]):
        for torsion in (False, True):
            for substeps in (1, 0):
                for E in moduli:
                    verdict, value = kinked_fibre(platform, D, E, torsion, substeps, steps=3000 if not quick else 600)
                    yield dict(family="stiffness", D=D, torsion="G = E/2.6" if torsion else "none",
                               substeps="automatic" if substeps == 0 else "1", E=E, verdict=verdict, value=value)


def density(platform, quick):
    import stability_scan  # the criteria of the scan
    ratios = [0.01, 0.1, 1.0, 10.0] if not quick else [0.01, 1.0]
    for case in ("shear", "release", "fibre"):
        for D in ([4, 6, 8] if not quick else [4]):
            for ratio in ratios:
                ok, value = stability_scan.run(case, platform, D, ratio)
                verdict = "stable" if ok else ("stopped" if value.startswith("stopped") else "wrong")
                yield dict(family="density", case=case, D=D, ratio=ratio, verdict=verdict, value=value)


def couette(platform, tau, U, quadratic, H=32, seed=5):
    system, fluid, integrator = scenes.fluidBox((H, 4, 4), tau=tau, wall_speed=U,
                                                 equilibrium=openmmlb.LBFluidForce.Quadratic if quadratic else openmmlb.LBFluidForce.Linear)
    system.addParticle(0.0)
    try:
        context = mm.Context(system, integrator, platform)
        context.setPositions([mm.Vec3(0, 0, 0)])
        rng = np.random.default_rng(seed)
        fluid.setVelocityField(context, rng.normal(0, 0.01 * U, (H, 4, 4, 3)))
        nu = openmmlb.units.viscosityFromTau(tau)
        integrator.step(int(4 * H * H / (math.pi ** 2 * nu)))
    except mm.OpenMMException as error:
        return stopped(error)
    u = fluid.getVelocityField(context)
    x = np.arange(H) + 0.5
    error = np.abs(u[:, :, :, 1] - (2 * U / H * (x - H / 2))[:, None, None]).max() / U
    return ("stable" if error < 0.01 else "wrong"), "profile error %.2g U" % error


def fluid_map(platform, quick):
    taus = [0.51, 0.52, 0.55, 0.6, 0.8, 1.0, 1.5, 2.0] if not quick else [0.51, 1.0]
    speeds = [0.02, 0.05, 0.1, 0.15, 0.2] if not quick else [0.05, 0.2]
    for quadratic in (True, False):
        for tau in taus:
            for U in speeds:
                verdict, value = couette(platform, tau, U, quadratic)
                yield dict(family="fluid", equilibrium="quadratic" if quadratic else "linear", tau=tau, U=U,
                           verdict=verdict, value=value)


def pushed(platform, force, pair, D=4.0, steps=3000):
    n = 24
    system, fluid, integrator = scenes.fluidBox((n, n, n), tau=1.0, equilibrium=openmmlb.LBFluidForce.Linear)
    if not pair:
        fluid.setWalls(0, mm.Vec3(0, 0, 0), mm.Vec3(0, 0, 0))
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    if pair:
        a = builder.addSphere((n / 2 - D / 2 - 1.0, n / 2, n / 2), D, 1.0)
        b = builder.addSphere((n / 2 + D / 2 + 1.0, n / 2, n / 2), D, 1.0)
        push = mm.CustomExternalForce("-F*x*s")
        push.addGlobalParameter("F", force)
        push.addPerParticleParameter("s")
        push.addParticle(a, [1.0])
        push.addParticle(b, [-1.0])
    else:
        a = builder.addSphere((D / 2 + 2.0, n / 2, n / 2), D, 1.0)
        push = mm.CustomExternalForce("F*x")  # toward x = 0
        push.addGlobalParameter("F", force)
        push.addParticle(a, [])
    system.addForce(push)
    context = mm.Context(system, integrator, platform)
    context.setPositions(builder.getPositions())
    gap = 1e9
    try:
        for _ in range(steps // 100):
            integrator.step(100)
            x = context.getState(getPositions=True).getPositions(asNumpy=True)._value
            if pair:
                r = x[1] - x[0]
                r -= n * np.round(r / n)  # periodic
                gap = min(gap, np.linalg.norm(r) - D)
            else:
                gap = min(gap, x[0][0] - D / 2)
    except mm.OpenMMException as error:
        return stopped(error)
    if gap < 0:
        return "wrong", "overlapped: smallest gap %.2g D (F beyond the repulsion's largest force K = 1)" % (gap / D)
    return "stable", "smallest gap %.3g D" % (gap / D)


def contact(platform, quick):
    for pair in (False, True):
        for force in ([0.01, 0.1, 0.5, 1.0, 2.0] if not quick else [0.1, 2.0]):
            verdict, value = pushed(platform, force, pair, steps=3000 if not quick else 600)
            yield dict(family="contact", case="two spheres" if pair else "sphere and wall", F=force, verdict=verdict, value=value)


def flexible(platform, quick):
    D, n, U = 4.0, 9, 0.05
    H, W = 48, 48
    for ratio in ([1.0, 0.1] if not quick else [1.0]):
        system, fluid, integrator = scenes.fluidBox((H, W, W), tau=1.0, wall_speed=U)
        builder = openmmlb.FibreBuilder(system, integrator, fluid)
        axis = np.array([math.cos(1.2), math.sin(1.2), 0])
        fibre = builder.addFibre(n, D, np.array([H / 2, W / 2, W / 2]) - axis * D * (n - 1) / 2, axis, ratio, 0.025)
        context = mm.Context(system, integrator, platform)
        context.setPositions(builder.getPositions())
        fluid.setVelocityField(context, scenes.couetteProfile(fluid, U))
        worst = 0
        try:
            for _ in range(40 if not quick else 10):
                integrator.step(100)
                x = context.getState(getPositions=True).getPositions(asNumpy=True)._value[fibre.particles]
                worst = max(worst, np.abs(np.linalg.norm(np.diff(x, axis=0), axis=1) - D).max() / D)
            bend = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", *(lambda b: (b[:-1], b[1:]))(
                np.diff(x, axis=0) / D)), -1, 1))).max()
            verdict = "stable" if worst < 1e-10 else "wrong"
            value = "bond error %.1g, largest joint angle %.0f deg" % (worst, bend)
        except mm.OpenMMException as error:
            verdict, value = stopped(error)
        yield dict(family="flexible", ratio=ratio, E=0.025, verdict=verdict, value=value)


def long_fibres(platform, quick):
    D, n = 4.0, 50
    L = int(n * D * 0.8) + 24
    system, fluid, integrator = scenes.fluidBox((L, 40, 24), tau=1.0)
    builder = openmmlb.FibreBuilder(system, integrator, fluid)
    builder.addFibre(n, D, (12, 20, 12), (1, 0, 0), 1.0, 37.5, shear_modulus=37.5 / 2.6,
                      rest_angle=0.0)
    context = mm.Context(system, integrator, platform)
    # a gentle arc: each joint turned by 0.02 rad in the x-y plane
    phi, x = 0.0, [np.array([12.0, 12.0, 12.0])]
    for i in range(1, n):
        x.append(x[-1] + D * np.array([math.cos(phi), math.sin(phi), 0]))
        phi += 0.02
    context.setPositions([mm.Vec3(*p) for p in x])
    span0 = np.linalg.norm(x[-1] - x[0])
    try:
        integrator.step(2000 if not quick else 300)
        p = context.getState(getPositions=True).getPositions(asNumpy=True)._value
        bonds = np.abs(np.linalg.norm(np.diff(p, axis=0), axis=1) - D).max() / D
        span = np.linalg.norm(p[-1] - p[0])
        verdict = "stable" if bonds < 1e-10 and span > span0 else "wrong"
        yield dict(family="long", N=n, verdict=verdict,
                   value="bond error %.1g, end-to-end %.1f -> %.1f nm (straightening)" % (bonds, span0, span))
    except mm.OpenMMException as error:
        verdict, value = stopped(error)
        yield dict(family="long", N=n, verdict=verdict, value=value)
    # the fibre step's cost without fluid, per sphere
    for N in ([10, 25, 50, 100, 200, 400] if not quick else [10, 100]):
        box = 2 * N * D + 100
        system = mm.System()
        system.setDefaultPeriodicBoxVectors(mm.Vec3(box, 0, 0), mm.Vec3(0, box, 0), mm.Vec3(0, 0, box))
        integrator = openmmlb.FibreIntegrator(1.0)
        builder = openmmlb.FibreBuilder(system, integrator, repulsion_strength=1.0)
        builder.addFibre(N, D, (50, box / 2, box / 2), (1, 0, 0), 1.0, 37.5, shear_modulus=37.5 / 2.6)
        for i in reversed(range(system.getNumForces())):  # the fibre's own dynamics only, not OpenMM's pair search
            if system.getForce(i).getName() == "FibreRepulsion":
                system.removeForce(i)
        context = mm.Context(system, integrator, platform)
        context.setPositions(builder.getPositions())
        integrator.step(10)
        steps = max(20, 20000 // N)
        t0 = time.perf_counter()
        integrator.step(steps)
        per = (time.perf_counter() - t0) / steps
        yield dict(family="cost", N=N, verdict="stable", value="%.1f us per step, %.2f us per sphere (k = %d)"
                   % (per * 1e6, per * 1e6 / N, integrator.getSubsteps()), us_per_sphere=per * 1e6 / N)


FAMILIES = {"stiffness": stiffness, "density": density, "fluid": fluid_map, "contact": contact, "flexible": flexible,
            "long": long_fibres}


# ---- output ------------------------------------------------------------------------------------

def markdown(rows):
    out = []
    stiff = [r for r in rows if r["family"] == "stiffness"]
    if stiff:
        moduli = sorted({r["E"] for r in stiff})
        out.append("Stiff fibres without fluid (9 spheres, a 0.01 D kink, 3000 steps): stable or not, by E")
        out.append("")
        out.append("| D | torsion | substeps | " + " | ".join("E = %g" % E for E in moduli) + " |")
        out.append("|---|---|---|" + "---|" * len(moduli))
        keys = sorted({(r["D"], r["torsion"], r["substeps"]) for r in stiff})
        for key in keys:
            cells = {r["E"]: r for r in stiff if (r["D"], r["torsion"], r["substeps"]) == key}
            out.append("| %g | %s | %s | " % key + " | ".join(_cell(cells.get(E)) for E in moduli) + " |")
        out.append("")
    dens = [r for r in rows if r["family"] == "density"]
    if dens:
        ratios = sorted({r["ratio"] for r in dens})
        out.append("Light and heavy bodies (criteria in the script's header): by rho_s/rho_f")
        out.append("")
        out.append("| case | D | " + " | ".join("%g" % q for q in ratios) + " |")
        out.append("|---|---|" + "---|" * len(ratios))
        for key in sorted({(r["case"], r["D"]) for r in dens}):
            cells = {r["ratio"]: r for r in dens if (r["case"], r["D"]) == key}
            out.append("| %s | %g | " % key + " | ".join(_cell(cells.get(q)) for q in ratios) + " |")
        out.append("")
    fl = [r for r in rows if r["family"] == "fluid"]
    if fl:
        speeds = sorted({r["U"] for r in fl})
        out.append("The fluid: a Couette cell from rest plus 1% noise, by wall speed U (lattice units; Mach = U sqrt(3))")
        out.append("")
        out.append("| equilibrium | tau | " + " | ".join("U = %g" % U for U in speeds) + " |")
        out.append("|---|---|" + "---|" * len(speeds))
        for key in sorted({(r["equilibrium"], r["tau"]) for r in fl}, key=lambda k: (k[0] != "quadratic", k[1])):
            cells = {r["U"]: r for r in fl if (r["equilibrium"], r["tau"]) == key}
            out.append("| %s | %g | " % key + " | ".join(_cell(cells.get(U)) for U in speeds) + " |")
        out.append("")
    rest = [r for r in rows if r["family"] in ("contact", "flexible", "long", "cost")]
    if rest:
        out.append("| family | case | result |")
        out.append("|---|---|---|")
        for r in rest:
            case = {"contact": lambda r: "%s, F = %g" % (r["case"], r["F"]),
                    "flexible": lambda r: "E = 0.025, 9 spheres, rho_s/rho_f = %g, in shear" % r["ratio"],
                    "long": lambda r: "bent %d-sphere chain relaxing in fluid" % r["N"],
                    "cost": lambda r: "fibre step without fluid, N = %d" % r["N"]}[r["family"]](r)
            out.append("| %s | %s | %s: %s |" % (r["family"], case, r["verdict"], r["value"]))
        out.append("")
    return "\n".join(out)


def _cell(row):
    if row is None:
        return ""
    if row["verdict"] == "stable":
        return "stable"
    value = row["value"]
    if row["verdict"] == "stopped":
        for key, short in (("FibreIntegrator", "the fibre went unstable"), ("fluid went unstable", "the fluid went unstable"),
                           ("moved", "a sphere moved more than dx in a step")):
            if key in value:
                return "stopped: " + short
        return "stopped: " + value.replace("stopped: ", "")[:50]
    return "wrong: " + value


def picture(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    colours = {"stable": "#4caf50", "wrong": "#ff9800", "stopped": "#e53935"}
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    stiff = [r for r in rows if r["family"] == "stiffness"]
    ax = axes[0]
    labels = []
    for j, key in enumerate(sorted({(r["D"], r["torsion"], r["substeps"]) for r in stiff})):
        labels.append("D %g, %s, k %s" % key)
        for r in stiff:
            if (r["D"], r["torsion"], r["substeps"]) == key:
                ax.scatter(math.log10(r["E"]), j, s=120, c=colours[r["verdict"]], marker="s")
    ax.set_yticks(range(len(labels)), labels, fontsize=7)
    ax.set_xlabel("log10 E (lattice units)")
    ax.set_title("stiff dry fibres")
    fl = [r for r in rows if r["family"] == "fluid"]
    ax = axes[1]
    for r in fl:
        dx = -0.004 if r["equilibrium"] == "quadratic" else 0.004
        ax.scatter(r["U"] + dx, r["tau"] - 0.5, s=90, c=colours[r["verdict"]], marker="o" if r["equilibrium"] == "quadratic" else "^")
    ax.set_xlabel("wall speed U (dx/dt)  (o quadratic, ^ linear)")
    ax.set_ylabel("tau - 1/2")
    ax.set_yscale("log")
    ax.set_title("fluid: Couette from rest")
    dens = [r for r in rows if r["family"] == "density"]
    ax = axes[2]
    labels = []
    for j, key in enumerate(sorted({(r["case"], r["D"]) for r in dens})):
        labels.append("%s D %g" % key)
        for r in dens:
            if (r["case"], r["D"]) == key:
                ax.scatter(math.log10(r["ratio"]), j, s=120, c=colours[r["verdict"]], marker="s")
    ax.set_yticks(range(len(labels)), labels, fontsize=7)
    ax.set_xlabel("log10 rho_s/rho_f")
    ax.set_title("light and heavy bodies")
    for name, colour in colours.items():
        axes[2].scatter([], [], c=colour, marker="s", label=name)
    axes[2].legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def _number(text):
    try:
        return int(text)
    except ValueError:
        try:
            return float(text)
        except ValueError:
            return text


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--families", nargs="+", default=list(FAMILIES))
    parser.add_argument("--quick", action="store_true", help="a few cells of each family")
    parser.add_argument("--platform", default="CPU")
    parser.add_argument("--output", default=os.path.join(RESULTS, "stability_map"))
    parser.add_argument("--from-csv", action="store_true", help="redraw the table and picture from OUTPUT.csv")
    args = parser.parse_args()
    if args.from_csv:
        with open(args.output + ".csv") as f:
            rows = [{k: (v if k == "substeps" else _number(v)) for k, v in row.items() if v != ""} for row in csv.DictReader(f)]
        with open(args.output + ".md", "w") as f:
            f.write(markdown(rows))
        picture(rows, args.output + ".png")
        return
    import sys
    sys.path.insert(0, HERE)
    platform = mm.Platform.getPlatformByName(args.platform)
    rows = []
    for family in args.families:
        for row in FAMILIES[family](platform, args.quick):
            print(" ".join("%s=%s" % (k, v) for k, v in row.items() if k not in ("family", "us_per_sphere")), flush=True)
            rows.append(row)
    os.makedirs(os.path.dirname(args.output), exist_ok=True)
    fields = sorted({k for r in rows for k in r}, key=lambda k: (k not in ("family", "verdict", "value"), k))
    with open(args.output + ".csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)
    with open(args.output + ".md", "w") as f:
        f.write(markdown(rows))
    picture(rows, args.output + ".png")
    print("wrote", args.output + ".csv, .md, .png")


if __name__ == "__main__":
    main()
