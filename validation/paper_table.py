"""The table of docs/paper.md, from the summaries the case runs wrote.

    python -m openmmlb.cases d3 --out out/paper/d3     (and the others; see each row's command)
    python validation/paper_table.py [--runs out/paper]

reads RUNS/<folder>/summary.json, writes results/paper.md (the table) and copies each
run's summary to results/paper/<folder>.json and its figures to results/figures/.
The acceptance bands are the independent numbers: the paper's values with the resolution allowance
stated in each row, Jeffery-Cox for the rigid fibres, and the trends the paper describes.
"""

import argparse
import dataclasses
import glob
import json
import os
import shutil

from openmmlb import cases

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def command(summary, folder):
    """The command that reproduces a run: the parameters that differ from the case's defaults."""
    name = summary["case"]
    diameter = summary["params"].get("diameter")
    scaled = diameter is not None and diameter != cases.parameters(name).diameter
    defaults = dataclasses.asdict(cases.parameters(name, diameter=diameter if scaled else None))
    sets = []
    for key, value in summary["params"].items():
        default = defaults.get(key)
        if isinstance(default, tuple):
            value = tuple(value)
        if value != default:
            text = ",".join("%g" % v if isinstance(v, float) else str(v) for v in value) if isinstance(value, tuple) else (
                "%g" % value if isinstance(value, float) else str(value).lower() if isinstance(value, bool) else str(value))
            sets.append("%s=%s" % (key, text))
    threads = summary.get("threads")
    return "`python -m openmmlb.cases %s%s%s%s --out out/paper/%s`" % (
        name, " --diameter %g" % diameter if scaled else "", " --threads %d" % threads if threads else "",
        " --set " + " ".join(sets) if sets else "", folder)


def where(summary):
    threads = summary.get("threads")
    return "%s%s, %s" % (summary.get("platform", "?"), ", %d thread%s" % (threads, "s" if threads > 1 else "") if threads else "",
                         minutes(summary.get("wall_s", 0)))


def minutes(seconds):
    return "%.0f s" % seconds if seconds < 120 else "%.1f min" % (seconds / 60)


def verdict(ok):
    return "yes" if ok else "**no**"


# the paper's orbits (section 3.1, Figs 3-4) by its modulus at D = 8
PAPER_F1 = {3.75: "rigid (nearly)", 1.25: "springy", 0.25: "springy (more bending)", 0.1: "snake or S-turn",
            0.025: "complex (never straight)"}


def paper_f1(modulus):
    """The paper's orbit at the modulus within 0.1% of this one (E at D = 8), or "-"."""
    near = min(PAPER_F1, key=lambda E: abs(E / modulus - 1))
    return PAPER_F1[near] if abs(near / modulus - 1) < 1e-3 else "-"


def start_label(summary):
    """How a tumbling run's fibre started: straight, or bowed (f1's seed)."""
    bow = summary["params"].get("bow", 0.0)
    return "bowed start, %g° per joint" % bow if bow else "straight start"


def rows_for(folder, summary, runs):
    m, name = summary["measured"], summary["case"]
    out = []
    if name in ("d1", "d3"):
        T = m.get("period")
        kind = "rigid body" if summary["params"].get("rigid") else "flexible (E = %g, G = E/2.6)" % summary["params"]["young_modulus"]
        allowance = 0.05 if name == "d1" else 0.08
        if T is None:
            out.append(("%s, r = 9, D = %g, %s: Tλ" % (name, summary["params"]["diameter"], kind), "no period", "49.8", "-"))
        else:
            out.append(("%s, r = 9, D = %g, %s: Tλ (r_e)" % (name, summary["params"]["diameter"], kind),
                        "%.2f (%.2f)" % (T, m["r_e"]), "49.8 (7.8)",
                        "%s (within %d%%: %.1f-%.1f)" % (verdict(abs(T / 49.8 - 1) <= allowance), allowance * 100,
                                                          49.8 * (1 - allowance), 49.8 * (1 + allowance))))
            out.append(("%s: angular distribution, max abs(C - C_Jeffery)" % name, "%.3f" % m["cdf_deviation"], "≤ 0.05",
                        verdict(m["cdf_deviation"] <= 0.05)))
    elif name in ("e1", "e2", "e3"):
        D, R = summary["params"]["diameter"], summary["params"]["reynolds"]
        bands = {"rigid": (31.8, 35.2), "flexible": (33.4, 36.9)}
        paper = {"rigid": "33.5", "flexible": "35.16"} if name != "e2" else {"rigid": "-", "flexible": "-"}
        for kind in ("rigid", "flexible"):
            T = m.get("period_%s" % kind)
            if T is None:
                continue
            if name == "e2":
                e1 = runs.get("e1", {}).get("measured", {}).get("period_%s" % kind)
                check = "T(26.7) > T(16) = %.2f: %s" % (e1, verdict(T > e1)) if e1 else "-"
            else:
                lo, hi = bands[kind]
                check = "%s (%.1f-%.1f%s)" % (verdict(lo <= T <= hi), lo, hi, ", Jeffery-Cox 31.99 below" if kind == "rigid" else "")
                if name == "e3" and "e1" in runs:
                    e1 = runs["e1"]["measured"].get("period_%s" % kind)
                    check += "; against e1 (D = 8): %+.1f%%" % (100 * (T / e1 - 1))
            out.append(("%s, 5 spheres, D = %g, R = %.3g, %s: Tλ" % (name, D, R, kind), "%.2f" % T, paper[kind], check))
        if "gap" in m:
            out.append(("%s: flexible/rigid gap" % name, "%.1f%%" % (100 * m["gap"]), "5%" if name != "e2" else "< 4%",
                        "reported, not a target (this model's gear modes)"))
    elif name == "f1":
        # the case's own rule, applied to every f1 summary alike (some were written before the rule)
        falls = cases.flexibility_series.period_falls([v.get("period") for k, v in m.items() if k.startswith("E=")])
        scatter = cases.flexibility_series.PERIOD_SCATTER
        D = summary["params"]["diameter"]
        variant = start_label(summary) + ("" if summary["params"].get("shear_ratio", 1 / 2.6) else ", no torsion")
        for key, value in m.items():
            if key.startswith("E="):
                E = float(key[2:])
                paper = paper_f1(E * D / 8)  # the paper's modulus of the same bending ratio (D = 8)
                out.append(("f1, r = 9, D = %g, %s, E = %.4g (the paper's %.3g)" % (D, variant, E, E * D / 8),
                            "Tλ = %s, %s, l_min = %.4f" % ("%.2f" % value["period"] if "period" in value else "none",
                                                            value["orbit"], value["l_min"]), paper,
                            verdict(paper.split(" (")[0].startswith(value["orbit"].split(" ")[0])) if paper != "-" else "-"))
        out.append(("f1 (%s, D = %g): Tλ falls as E falls (or stays within %.1f%%)" % (variant, D, 100 * scatter),
                    str(falls), "yes (Fig. 4)", verdict(bool(falls)) if falls is not None else "-"))
    elif name == "f2":
        # runs from the same start (straight, or bowed as f1's) make one series
        bow = summary["params"].get("bow", 0.0)
        series = {other: run for other, run in runs.items() if run["case"] == "f2" and run["params"].get("bow", 0.0) == bow}
        start = ", " + start_label(summary) if bow else ""
        measured_elsewhere = {key for other, run in series.items() if other != folder
                              for key, value in run["measured"].items() if key.startswith("R=") and "period" in value}
        for key, value in m.items():
            if key.startswith("R=") and not ("period" not in value and key in measured_elsewhere):
                out.append(("f2, r = 9, D = %g%s, E = %g, %s (tau = %.3f)" % (summary["params"]["diameter"], start,
                                                                               summary["params"]["young_modulus"],
                                                                               key.replace("R=", "R = "), value["tau"]),
                            "Tλ = %s, %s, l_min = %.4f" % ("%.2f" % value["period"] if "period" in value else
                                                            "none (under two periods in the run)", value["orbit"], value["l_min"]),
                            "rises with R", "-"))
        # the trend over the series (a value may have been measured in a longer run of its own)
        known = {}
        for other in sorted(series, key=position):
            for key, value in series[other]["measured"].items():
                if key.startswith("R=") and "period" in value:
                    known[float(key[2:])] = value["period"]
        periods = [known[R] for R in sorted(known)]
        rises = all(a <= b for a, b in zip(periods[:-1], periods[1:])) if len(periods) > 1 else None
        if folder == max(series, key=position):
            out.append(("f2%s: Tλ rises with R (%s)" % (start, ", ".join("R = %g: %.2f" % (R, known[R]) for R in sorted(known))),
                        str(rises) if rises is not None else "undecided (fewer than two periods measured)",
                        "yes (Figs. 7-8)", verdict(bool(rises)) if rises is not None else "-"))
    return out


ORDER = ["d1", "d3", "d3_rigid", "e1", "e2", "e3", "f1", "f1_straight", "f1_no_torsion", "f1_bow0.1", "f1_D6", "f2",
         "f2_R10-40", "f2_R30", "f2_R57.6", "f2_bow0.5"]


def position(folder):
    """Where a run's rows go in the table: the cases' order, then any other folder by name."""
    return (ORDER.index(folder), "") if folder in ORDER else (len(ORDER), folder)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", default=os.path.join(ROOT, "out", "paper"))
    args = parser.parse_args()
    runs = {}
    for path in sorted(glob.glob(os.path.join(args.runs, "*", "summary.json"))):
        runs[os.path.basename(os.path.dirname(path))] = json.load(open(path))
    lines = ["| case and quantity | measured | paper | within the band? | command | platform, wall time |",
             "|---|---|---|---|---|---|"]
    os.makedirs(os.path.join(os.path.dirname(HERE), "results", "paper"), exist_ok=True)
    os.makedirs(os.path.join(ROOT, "results", "figures"), exist_ok=True)
    for folder in sorted(runs, key=position):
        summary = runs[folder]
        for k, (what, measured, paper, check) in enumerate(rows_for(folder, summary, runs)):
            lines.append("| %s | %s | %s | %s | %s | %s |" % (what, measured, paper, check, command(summary, folder) if k == 0 else "",
                                                              where(summary) if k == 0 else ""))
        shutil.copy(os.path.join(args.runs, folder, "summary.json"), os.path.join(os.path.dirname(HERE), "results", "paper", folder + ".json"))
        for figure in glob.glob(os.path.join(args.runs, folder, "**", "*.png"), recursive=True):
            relative = os.path.relpath(figure, os.path.join(args.runs, folder)).replace(os.sep, "_")
            shutil.copy(figure, os.path.join(ROOT, "results", "figures", "%s_%s" % (folder, relative)))
    text = "\n".join(lines) + "\n"
    with open(os.path.join(os.path.dirname(HERE), "results", "paper.md"), "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main()
