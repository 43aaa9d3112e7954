"""The relative viscosity of a dilute suspension in a Couette cell (Stokes flow, tau = 1, walls on x
at -/+U along y), from the force on the walls, tau_wall/(mu lambda), and from the bodies' stresslets,
1 + (1/V) sum S_xy/(mu lambda) (the two agree by the cell's momentum balance). docs/suspensions.md.

- viscosity_spheres: free neutrally buoyant spheres (D = 8) placed at random in an n^3 cell, several
  volume fractions and seeds; against Einstein's 1 + 2.5 phi and Batchelor & Green's 1 + 2.5 phi +
  5.2 phi^2 (simple shear, with their assumed pair distribution).
- viscosity_fibres: rigid and flexible fibres of 9 spheres (r = 9, D = 4, the paper's fibre of d3) at
  random places and orientations in the paper's cell; their particle stress against slender-body
  theory for the orientations they have: S = pi mu L^3/(6 ln 2r) (p.E.p) p p for each fibre
  (Batchelor 1970, leading order in 1/ln 2r), and a single fibre's stresslet over its orbit.

Each (volume fraction or count, seed, kind) is a point of the series: --workers N spreads them.
"""

import dataclasses
import math
import os

import numpy as np
import openmm as mm
from openmm import unit

from . import _common
from .. import analysis
from ..core import LBFluidForce
from ..fibres import FibreBuilder
from ..scenes import couetteCellSize, couetteProfile, fluidBox
from ..units import viscosityFromTau

NAMES = ("viscosity_spheres", "viscosity_fibres")


@dataclasses.dataclass
class Params:
    diameter: float = 8.0
    box: int = 40                          # spheres: the n^3 cell; fibres: 0, the paper's cell for 9 spheres
    volume_fractions: tuple = (0.02, 0.05, 0.1, 0.15)   # spheres
    counts: tuple = (1, 4)                 # fibres in the cell
    kinds: tuple = ("sphere",)             # "sphere", or "rigid" and "flexible" fibres
    seeds: tuple = (1, 2, 3)
    young_modulus: float = 7.7             # flexible fibres (d3's: bending ratio about 2), G = E/2.6
    shear: float = 1e-3                    # lambda, 1/dt
    tau: float = 1.0
    warmup: float = 2.0                    # in diffusion times (H/2)^2/nu before the average starts
    strain: float = 8.0                    # lambda t averaged over
    samples: int = 80


def defaults(name):
    if name == "viscosity_spheres":
        return Params()
    return Params(diameter=4.0, box=0, kinds=("rigid", "flexible"), seeds=(1, 2), shear=2e-3, warmup=1.0, strain=50.0,
                  samples=200)


EINSTEIN, BATCHELOR_GREEN = 2.5, 5.2
PAPER = {"viscosity_spheres": {"einstein_coefficient": EINSTEIN, "batchelor_green_coefficient": BATCHELOR_GREEN},
         "viscosity_fibres": {"particle_stress_over_slender_body": 1.0}}


def points(name, p):
    for kind in p.kinds:
        if kind not in (("sphere",) if name == "viscosity_spheres" else ("rigid", "flexible")):
            raise ValueError("%s: kinds = %r is not allowed: %s" % (
                name, p.kinds, "'sphere'" if name == "viscosity_spheres" else "'rigid' and/or 'flexible'"))
    amounts = p.volume_fractions if name == "viscosity_spheres" else p.counts
    for amount in amounts:
        if not amount > 0:
            raise ValueError("%s: %s = %r: each must be positive" % (
                name, "volume_fractions" if name == "viscosity_spheres" else "counts", amounts))
    tag = "phi%g" if name == "viscosity_spheres" else "n%d"
    return [("%s_%s_seed%d" % (kind, tag % amount, seed), (kind, amount, seed))
            for kind in p.kinds for amount in amounts for seed in p.seeds]


def cell(name, p):
    """(H, W): the gap and the two other sides in nodes."""
    if p.box:
        return p.box, p.box
    return couetteCellSize(9, p.diameter)


def run_point(name, p, point, platform_name, threads, out, quiet=False):
    kind, amount, seed = point
    platform, properties = _common.platform_and_properties(platform_name, threads)
    H, W = cell(name, p)
    wall_speed = p.shear * H / 2
    system, fluid, integrator = fluidBox((H, W, W), tau=p.tau, wall_speed=wall_speed, equilibrium=LBFluidForce.Linear)
    builder = FibreBuilder(system, integrator, fluid)
    sphere_volume = math.pi * p.diameter ** 3 / 6
    if kind == "sphere":
        count = int(round(amount * H * W * W / sphere_volume))
        builder.addRandomSpheres(count, p.diameter, 1.0, seed)
        bodies = [[q] for q in range(system.getNumParticles())]
    else:
        count = int(amount)
        E = p.young_modulus
        builder.addRandomFibres(count, 9, p.diameter, 1.0, E, seed, shear_modulus=E / 2.6, rigid=kind == "rigid")
        bodies = [list(f.particles) for f in builder.fibres]
    context = mm.Context(system, integrator, platform, properties)
    context.setPositions(builder.getPositions())
    fluid.setVelocityField(context, couetteProfile(fluid, wall_speed))
    nu = viscosityFromTau(p.tau)
    mu, volume = fluid.getDensity() * nu, H * W * W
    warmup = int(round(p.warmup * (H / 2) ** 2 / nu))
    steps = int(round(p.strain / p.shear))
    interval = max(1, steps // p.samples)
    progress = _common.Progress(warmup + steps, "%s %s" % (name, out), quiet=quiet)
    integrator.step(warmup)
    rows = []
    done = 0
    while done < steps:
        integrator.step(interval)
        done += interval
        tau_wall, rate, _ = analysis.wallShear(fluid, context)
        positions = context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        stresslets = [S[0, 1] for S in analysis.bodyStresslets(fluid, context, bodies, positions)]
        # the moments (x - H/2) F_y of the bodies' net fluid forces, which balance the repulsion (eq. 18)
        # between them and from the walls: the interparticle-force part of the bulk stress
        dipoles = analysis.forceMoments(fluid, context, bodies, positions)[0, 1]
        row = [tau_wall / (mu * rate), 1 + sum(stresslets) / volume / (mu * rate),
               1 + (sum(stresslets) + dipoles) / volume / (mu * rate)]
        if kind != "sphere":
            # slender-body theory for each fibre's end-to-end direction p: S_xy = C lambda p_x^2 p_y^2
            C = slender_body_coefficient(mu, 9 * p.diameter, 9.0)
            directions = [positions[b[-1]] - positions[b[0]] for b in bodies]
            theory = [C * rate * (d[0] * d[1] / (d @ d)) ** 2 for d in directions]
            row += [sum(stresslets), sum(theory), stresslets[0], theory[0]]
        rows.append(row)
        progress(warmup + done)
    rows = np.array(rows)
    os.makedirs(out, exist_ok=True)
    columns = "eta_wall,eta_stresslets,eta_stresslets_and_forces" + (",particle_S_xy,slender_body_S_xy,first_fibre_S_xy,first_fibre_slender_body" if kind != "sphere" else "")
    np.savetxt(os.path.join(out, "stress.csv"), np.column_stack([(np.arange(len(rows)) + 1) * interval * p.shear, rows]),
               delimiter=",", header="strain," + columns, comments="", fmt="%.9g")
    result = dict(kind=kind, seed=seed, count=count, volume_fraction=count * sphere_volume * (1 if kind == "sphere" else 9) / volume,
                  eta_wall=float(rows[:, 0].mean()), eta_stresslet=float(rows[:, 1].mean()),
                  eta_stresslet_force=float(rows[:, 2].mean()), steps=warmup + steps,
                  wall_s=progress.elapsed())
    if kind != "sphere":
        result.update(stress_over_theory=float(rows[:, 3].mean() / rows[:, 4].mean()),
                      first_fibre_stresslet=rows[:, 5].tolist(), first_fibre_theory=rows[:, 6].tolist(),
                      sample_strain=[(i + 1) * interval * p.shear for i in range(len(rows))])
    return result


def slender_body_coefficient(mu, length, aspect):
    """C of a slender fibre's stresslet S = C (p.E.p)(p p - I/3): pi mu L^3/(6 ln 2r) (Batchelor 1970,
    leading order in 1/ln 2r: the axial drag 2 pi mu/ln 2r per length against the strain along the axis)."""
    return math.pi * mu * length ** 3 / (6 * math.log(2 * aspect))


def fit_quadratic(phi, eta, sigma):
    """eta - 1 = A phi + B phi^2 by weighted least squares: returns A, B and their standard errors."""
    phi, eta, sigma = (np.asarray(v, dtype=float) for v in (phi, eta, sigma))
    sigma = np.where(sigma > 0, sigma, max(sigma.max(), 1e-12))
    M = np.stack([phi, phi ** 2], axis=1) / sigma[:, None]
    coefficients, _, _, _ = np.linalg.lstsq(M, (eta - 1) / sigma, rcond=None)
    covariance = np.linalg.inv(M.T @ M)
    return coefficients[0], coefficients[1], math.sqrt(covariance[0, 0]), math.sqrt(covariance[1, 1])


def summarize(name, p, results, platform_name):
    measured, groups = {}, {}
    for label, point in points(name, p):
        kind, amount, seed = point
        groups.setdefault((kind, amount), []).append(results[label])
    for (kind, amount), group in groups.items():
        eta = np.array([r["eta_wall"] for r in group])
        entry = dict(volume_fraction=float(np.mean([r["volume_fraction"] for r in group])), count=group[0]["count"],
                     eta=float(eta.mean()), eta_error=float(eta.std(ddof=1) / math.sqrt(len(eta))) if len(eta) > 1 else 0.0,
                     eta_from_stresslets=float(np.mean([r["eta_stresslet"] for r in group])),
                     eta_from_stresslets_and_forces=float(np.mean([r["eta_stresslet_force"] for r in group])), seeds=len(group))
        if kind != "sphere":
            ratios = np.array([r["stress_over_theory"] for r in group])
            entry.update(stress_over_slender_body=float(ratios.mean()),
                         stress_over_slender_body_error=float(ratios.std(ddof=1) / math.sqrt(len(ratios))) if len(ratios) > 1 else 0.0)
        measured["%s_%s" % (kind, ("phi%g" if kind == "sphere" else "n%d") % amount)] = entry
    notes = []
    if name == "viscosity_spheres":
        rows = [measured["sphere_phi%g" % phi] for phi in p.volume_fractions]
        if len(rows) >= 2:
            A, B, dA, dB = fit_quadratic([r["volume_fraction"] for r in rows], [r["eta"] for r in rows],
                                         [r["eta_error"] for r in rows])
            measured.update(einstein_coefficient=A, einstein_coefficient_error=dA, batchelor_green_coefficient=B,
                            batchelor_green_coefficient_error=dB)
        notes.append("eta - 1 = A phi + B phi^2 fitted to the seeds' means, weighted by their standard errors")
    else:
        notes.append("slender-body theory: S_xy = pi mu L^3/(6 ln 2r) lambda p_x^2 p_y^2 for each fibre's end-to-end p")
    return dict(case=name, params=dataclasses.asdict(p), measured=measured, paper=PAPER[name], platform=platform_name,
                wall_s=sum(r["wall_s"] for r in results.values()), notes=notes, points=results)


def draw(out, p, summary):
    plt = _common.pyplot()
    measured = summary["measured"]
    if summary["case"] == "viscosity_spheres":
        fig, ax = plt.subplots(figsize=(5.2, 3.8))
        rows = [measured["sphere_phi%g" % phi] for phi in p.volume_fractions]
        phi = np.array([r["volume_fraction"] for r in rows])
        ax.errorbar(phi, [r["eta"] for r in rows], yerr=[r["eta_error"] for r in rows], fmt="o", capsize=3,
                    label="measured (wall force), %d seeds" % len(p.seeds))
        ax.plot(phi, [r["eta_from_stresslets"] for r in rows], "x", label="1 + \u03a3 S_xy/(V\u03bc\u03bb)")
        ax.plot(phi, [r["eta_from_stresslets_and_forces"] for r in rows], "+", ms=9,
                label="1 + \u03a3 (S_xy + x F_y)/(V\u03bc\u03bb)")
        grid = np.linspace(0, phi.max() * 1.05, 50)
        ax.plot(grid, 1 + EINSTEIN * grid, "k--", lw=0.8, label="Einstein 1 + 2.5\u03c6")
        ax.plot(grid, 1 + EINSTEIN * grid + BATCHELOR_GREEN * grid ** 2, "k:", label="Batchelor & Green + 5.2\u03c6\u00b2")
        if "einstein_coefficient" in measured:
            A, B = measured["einstein_coefficient"], measured["batchelor_green_coefficient"]
            ax.plot(grid, 1 + A * grid + B * grid ** 2, "C0-", lw=0.8, label="fit %.2f\u03c6 + %.1f\u03c6\u00b2" % (A, B))
        ax.set_xlabel("volume fraction \u03c6")
        ax.set_ylabel("relative viscosity")
        ax.set_title("spheres, D = %g, %d\u00b3 Couette cell" % (p.diameter, p.box))
        ax.legend(fontsize=7)
        _common.save_figure(fig, out, "viscosity.png")
        return
    fig, ax = plt.subplots(figsize=(5.2, 3.8))
    for label, result in summary["points"].items():
        if result["count"] == 1:
            line, = ax.plot(result["sample_strain"], result["first_fibre_stresslet"], lw=1, label="%s fibre, seed %d" % (result["kind"], result["seed"]))
            ax.plot(result["sample_strain"], result["first_fibre_theory"], "--", lw=0.8, color=line.get_color())
    ax.set_xlabel("strain \u03bb t after the warm-up")
    ax.set_ylabel("S_xy (kJ/mol); dashed: slender-body theory")
    ax.set_title("one r = 9 fibre over its orbit")
    ax.legend(fontsize=7)
    _common.save_figure(fig, out, "stresslet_orbit.png")
