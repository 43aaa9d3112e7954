"""What the cases share: progress lines, the output folder and summary, and the tumbling-fibre run
(a fibre in a Couette cell, sampled, analysed and drawn)."""

import dataclasses
import json
import math
import os
import sys
import time

import numpy as np
import openmm as mm
from openmm import app, unit

from .. import analysis
from ..core import LBFluidForce
from ..fibres import FibreBuilder, _rest_shape
from ..reporters import writePdb, writeVti
from ..scenes import couetteProfile, fluidBox
from ..units import viscosityFromTau


class Progress:
    """A progress line every few seconds: steps done, steps per second, time left."""

    def __init__(self, total, label="", every=10.0, stream=sys.stdout, quiet=False):
        self.total, self.label, self.every, self.stream, self.quiet = total, label, every, stream, quiet
        self.start = self.last = time.perf_counter()

    def __call__(self, done):
        now = time.perf_counter()
        if self.quiet or (now - self.last < self.every and done < self.total):
            return
        self.last = now
        rate = done / max(now - self.start, 1e-9)
        left = (self.total - done) / rate if rate > 0 else float("inf")
        self.stream.write("%s step %d/%d (%.0f%%), %.0f steps/s, %.0f s left\n"
                          % (self.label, done, self.total, 100.0 * done / max(self.total, 1), rate, left))
        self.stream.flush()

    def elapsed(self):
        return time.perf_counter() - self.start


def platform_and_properties(name, threads):
    platform = mm.Platform.getPlatformByName(name)
    properties = {"Threads": str(threads)} if threads and name == "CPU" else {}
    return platform, properties


def write_summary(out, summary):
    """summary.json and summary.txt in the output folder (the measured values next to the paper's)."""
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=2, default=float)
    lines = ["case %s on %s, %.0f s" % (summary["case"], summary.get("platform", "?"), summary.get("wall_s", 0))]
    for key, value in summary.get("measured", {}).items():
        paper = summary.get("paper", {}).get(key)
        lines.append("  %-28s %-14s%s" % (key, _fmt(value), "" if paper is None else "  (paper: %s)" % _fmt(paper)))
    for note in summary.get("notes", []):
        lines.append("  " + note)
    text = "\n".join(lines) + "\n"
    with open(os.path.join(out, "summary.txt"), "w") as f:
        f.write(text)
    return text


def _fmt(value):
    if isinstance(value, float):
        return "%.4g" % value
    return str(value)


def pyplot():
    """matplotlib.pyplot on the file-only Agg backend."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save_figure(fig, out, name):
    """Lay out, write out/name (PNG, 100 dpi) and close the figure."""
    import matplotlib.pyplot as plt
    os.makedirs(out, exist_ok=True)
    fig.tight_layout()
    fig.savefig(os.path.join(out, name), dpi=100)
    plt.close(fig)


# ---- a fibre tumbling in a Couette cell --------------------------------------------------------

@dataclasses.dataclass
class TumblingScene:
    """The cell is H x W x W nodes (dx = 1 nm, dt = 1 ps, rho_f = 1 amu/nm^3), walls on x at 0 and
    H moving at -/+wall_speed along y, the fibre centred, its axis in the xy plane at `angle`
    degrees from x."""
    spheres: int
    diameter: float
    H: int
    W: int
    tau: float
    wall_speed: float
    quadratic: bool
    young_modulus: float
    shear_modulus: float  # 0: no torsion
    rigid: bool
    density: float = 1.0
    angle: float = 45.0
    precision: int = None  # LBFluidForce.Single or .Double (the default)
    bow: float = 0.0  # degrees: every joint starts bent by this in the xy plane (a C-shaped seed); the rest shape stays straight


def build_tumbling(scene, platform, properties):
    system, fluid, integrator = fluidBox((scene.H, scene.W, scene.W), tau=scene.tau, wall_speed=scene.wall_speed,
                                          equilibrium=LBFluidForce.Quadratic if scene.quadratic else LBFluidForce.Linear,
                                          precision=scene.precision)
    builder = FibreBuilder(system, integrator, fluid)
    a = math.radians(scene.angle)
    axis = np.array([math.cos(a), math.sin(a), 0.0])
    centre = np.array([scene.H / 2, scene.W / 2, scene.W / 2])
    fibre = builder.addFibre(scene.spheres, scene.diameter, centre - axis * scene.diameter * (scene.spheres - 1) / 2, axis,
                              scene.density, scene.young_modulus, shear_modulus=scene.shear_modulus or None,
                              rigid=scene.rigid)
    if scene.bow:
        if scene.rigid:
            raise ValueError("bow = %r degrees with rigid = True: a rigid fibre would keep the bow as its shape; "
                             "the bow seeds the buckling of a flexible fibre" % (scene.bow,))
        for particle, position in zip(fibre.particles, bowed_chain(scene.spheres, scene.diameter, centre, scene.angle, scene.bow)):
            builder.positions[particle] = position
    context = mm.Context(system, integrator, platform, properties)
    context.setPositions(builder.getPositions())
    fluid.setVelocityField(context, couetteProfile(fluid, scene.wall_speed))
    return system, fluid, integrator, builder, fibre, context


MAX_BOW = 10.0  # degrees per joint


def bowed_chain(spheres, diameter, centre, angle, bow):
    """Centres of a chain bent into a circular arc in the xy plane: bonds D long, each joint turning
    by `bow` degrees, the chord at `angle` degrees from x, the centre of mass at `centre`. A perfectly
    straight fibre centred in the cell keeps the scene's 180-degree symmetry about the centre, which
    never seeds the C-shaped (lowest) buckling mode; this bow is the imperfection that does. The centre
    of mass (not the chord) goes on the centre, so a fibre that straightens again starts out where the
    straight one sits; the bend still pushes it a fraction of a node off, and it then drifts with the
    flow (docs/cases.md)."""
    if not 0 <= bow <= MAX_BOW:
        raise ValueError("bow = %r degrees is outside [0, %g]: it seeds buckling, it is not a shape (a bent rest "
                         "shape is FibreBuilder.addFibre's rest_angle)" % (bow, MAX_BOW))
    # the builder's planar chain, its first bond turned back by half the arc so the chord lies at angle
    first = math.radians(angle) - math.radians(bow) * (spheres - 2) / 2
    axis, normal = np.array([math.cos(first), math.sin(first), 0.0]), np.array([-math.sin(first), math.cos(first), 0.0])
    chain = _rest_shape(np.zeros(3), axis, diameter, [math.radians(bow)] * (spheres - 2), normal)
    return chain - chain.mean(axis=0) + np.asarray(centre, dtype=float)


def run_tumbling(scene, periods, expected_period, out, platform, properties, label, samples_per_period=200,
                 discard_periods=0.5, quiet=False, figures=True):
    """Run the fibre for `periods` expected full periods (T lambda = expected_period), sampling its
    positions; returns the measurements (period T lambda by the end-sphere displacement after the
    first `discard_periods`, r_e, Jeffery's distribution, l_min, orbit class) and writes
    fibre.csv, trajectory.pdb/.dcd, flow.vti and the figures into out."""
    os.makedirs(out, exist_ok=True)
    system, fluid, integrator, builder, fibre, context = build_tumbling(scene, platform, properties)
    shear = 2 * scene.wall_speed / scene.H
    steps_per_period = expected_period / shear
    total = int(round(periods * steps_per_period))
    interval = max(1, int(round(steps_per_period / samples_per_period)))
    progress = Progress(total, label, quiet=quiet)
    times, frames = [], []
    pdb = os.path.join(out, "trajectory.pdb")
    writePdb(pdb, builder)
    dcd_file = open(os.path.join(out, "trajectory.dcd"), "wb")
    dcd = app.DCDFile(dcd_file, builder.topology, 1.0 * unit.picosecond, 0, interval)
    csv = open(os.path.join(out, "fibre.csv"), "w")
    csv.write("step,strain,angle_deg,end_to_end_ratio\n")
    done = 0
    while done < total:
        n = min(interval, total - done)
        integrator.step(n)
        done += n
        state = context.getState(getPositions=True)
        x = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)[fibre.particles]
        times.append(done)
        frames.append(x)
        dcd.writeModel(state.getPositions(), periodicBoxVectors=state.getPeriodicBoxVectors())
        ends = x[-1] - x[0]
        csv.write("%d,%.6f,%.5f,%.7f\n" % (done, done * shear, math.degrees(math.atan2(ends[1], ends[0])),
                                            np.linalg.norm(ends) / ((len(x) - 1) * scene.diameter)))
        progress(done)
    csv.close()
    dcd_file.close()
    writeVti(os.path.join(out, "flow.vti"), fluid, context)
    times, frames = np.array(times, dtype=float), np.array(frames)
    result = dict(steps=total, wall_s=progress.elapsed(), R=shear * (scene.spheres * scene.diameter) ** 2 / viscosityFromTau(scene.tau),
                  substeps=integrator.getSubsteps())
    try:
        period, count = analysis.periodFromDisplacement(times, frames, discard=discard_periods / periods)
        result.update(period=period * shear, periods_measured=count)
        r_e = analysis.aspectRatioFromPeriod(period * shear)
        result["r_e"] = r_e
        # the angular distribution over the whole periods after the discarded start
        start = discard_periods * steps_per_period
        end = start + count * period
        keep = (times >= start) & (times < end)
        result["cdf_deviation"] = analysis.orientationCdfDeviation(frames[keep], r_e)
    except ValueError as error:
        result["period_error"] = str(error)
    result["orbit"], result["l_min"] = analysis.orbitClass(frames, scene.diameter)
    if figures:
        draw_tumbling(out, times * shear, frames, result, scene, fluid, context)
    return result


def draw_tumbling(out, strain, frames, result, scene, fluid, context):
    plt = pyplot()
    phi = analysis.flowGradientAngle(frames)
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    ax = axes[0]
    ax.plot(strain, np.degrees(phi), label="measured")
    if "r_e" in result:
        jeffery = [analysis.jefferyAngle(phi[0], s - strain[0], result["r_e"]) for s in strain]
        ax.plot(strain, np.degrees(jeffery), "--", label="Jeffery, r_e = %.2f" % result["r_e"])
    ax.set_xlabel("strain  \u03bb t")
    ax.set_ylabel("angle from the gradient axis (deg)")
    title = "T\u03bb = %.2f" % result["period"] if "period" in result else "no period"
    ax.set_title(title)
    ax.legend()
    ax = axes[1]
    count = len(frames)
    period_frames = count if "period" not in result else max(2, int(round(result["period"] / (strain[1] - strain[0]))))
    L = scene.spheres * scene.diameter
    for k, i in enumerate(np.linspace(count - period_frames, count - 1, 12).astype(int)):
        x = frames[i] - frames[i].mean(axis=0)
        row, col = divmod(k, 4)
        ax.plot(x[:, 1] + 1.15 * L * col, x[:, 0] - 1.15 * L * row, "o-", ms=2.5, lw=1)
        ax.text(1.15 * L * col - 0.5 * L, -1.15 * L * row + 0.35 * L, "%d" % (k + 1), fontsize=6, ha="left")
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_xlabel("shapes over the last period, in the flow (y, across) - gradient (x, up) plane")
    ax.set_title("orbit: %s, l_min = %.3f" % (result["orbit"], result["l_min"]), pad=10)
    ax = axes[2]
    u = fluid.getVelocityField(context)
    k = u.shape[2] // 2
    image = ax.imshow(u[:, :, k, 1], origin="lower", aspect="equal", cmap="RdBu_r")
    fig.colorbar(image, ax=ax, label="u_y (nm/ps)")
    solid = fluid.getSolidField(context)[:, :, k] >= 0
    ax.contour(solid.astype(float), levels=[0.5], colors="k", linewidths=0.8)
    ax.set_xlabel("y (nodes)")
    ax.set_ylabel("x (nodes)")
    ax.set_title("flow at the end, mid z plane")
    save_figure(fig, out, "tumbling.png")
