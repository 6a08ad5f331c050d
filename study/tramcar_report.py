"""report.md: the study's tables beside the paper's published figures, the figures, and the
conclusions drawn from the numbers (every sentence with a number in it is computed here)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from tramcar_analysis import PAPER


def _fmt(x, digits=4) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    if isinstance(x, (bool, np.bool_)):
        return "yes" if x else "no"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, float) and math.isinf(x):
        return "∞"
    ax = abs(float(x))
    if ax != 0 and (ax < 1e-3 or ax >= 1e6):
        return f"{float(x):.3e}"
    return f"{float(x):.{digits}g}"


def _table(df: pd.DataFrame, digits=4) -> str:
    head = "| " + " | ".join(str(c) for c in df.columns) + " |"
    sep = "|" + "|".join("---" for _ in df.columns) + "|"
    body = ["| " + " | ".join(_fmt(v, digits) if not isinstance(v, str) else v for v in row) + " |" for row in df.itertuples(index=False)]
    return "\n".join([head, sep, *body])


def _dev(ours: float, paper: float) -> str:
    return f"{100.0 * (ours - paper) / paper:+.1f} %"


def write_report(path, s: dict) -> str:
    """Write report.md from the study's results `s` (see paper_study.run_study) and return it."""
    a = s["anova"].set_index("source")
    R_m, R_v = s["R_mass"], s["R_velocity"]
    F_m, F_v = a.loc["mass", "F"], a.loc["velocity", "F"]
    p_m, p_v = a.loc["mass", "p"], a.loc["velocity", "p"]
    df_m, df_v, df_e = int(a.loc["mass", "df"]), int(a.loc["velocity", "df"]), int(a.loc["error", "df"])
    fcrit_m, fcrit_v = s["F_crit_1pct_mass"], s["F_crit_1pct_velocity"]
    paper_design = s["paper_design"]
    lines: list[str] = []
    add = lines.append

    add("# The paper's study over TramcarBrake.fmu")
    add("")
    add(
        "Reproduces the analysis of *braking dynamic model of the energy absorber of slipping-tramcar "
        "prevention equipment* (Shock and Vibration, 2016) with the FMU: every braking distance, rope "
        "force and state below is an output of `TramcarBrake.fmu` run through fmpy; the statistics "
        "are computed from those outputs by `study/paper_study.py`."
    )
    add("")
    add(f"- FMU: `{s['fmu_name']}` (sha256 `{s['fmu_sha256'][:16]}…`), GUID `{s['guid']}`")
    add(f"- Grid: {len(s['masses'])} masses × {len(s['velocities'])} velocities, one run per cell"
        + (" (**--quick**: a coarse grid, not comparable with the paper's 5 × 5 figures)" if s["quick"] else ""))
    add(f"- Runs: {s['n_runs']} FMU runs via {s['backend']}; stop time {s['stop_time']:g} s, "
        f"communication interval {s['output_interval']:g} s")
    if s["overrides"]:
        add("- Parameters changed from the FMU's defaults: " + ", ".join(f"`{k}` = {v:g}" for k, v in s["overrides"].items()))
    add("")

    # ---------------------------------------------------------------- conclusions
    add("## Conclusions from the numbers")
    add("")
    dominant = "mass" if (R_m > R_v and F_m > F_v) else ("velocity" if (R_v > R_m and F_v > F_m) else None)
    if dominant:
        other = "velocity" if dominant == "mass" else "mass"
        add(
            f"- **Tramcar {dominant} dominates** the braking distance: range R_{dominant} = "
            f"{_fmt(max(R_m, R_v))} m > R_{other} = {_fmt(min(R_m, R_v))} m, and F_{dominant} = "
            f"{_fmt(max(F_m, F_v))} > F_{other} = {_fmt(min(F_m, F_v))}."
        )
    else:
        add(f"- Range and F disagree on the dominant factor: R_mass = {_fmt(R_m)} m, R_velocity = "
            f"{_fmt(R_v)} m, F_mass = {_fmt(F_m)}, F_velocity = {_fmt(F_v)}.")
    for name, F, p, fc, d in (("mass", F_m, p_m, fcrit_m, df_m), ("velocity", F_v, p_v, fcrit_v, df_v)):
        verdict = "significant" if p < 0.01 else "**not** significant"
        add(f"- {name.capitalize()} is {verdict} at the 1 % level: F = {_fmt(F)} "
            f"{'>' if F > fc else '≤'} F_0.01({d}, {df_e}) = {_fmt(fc)}, p = {_fmt(p, 3)}.")
    if paper_design:
        devs = {
            "F_mass": (F_m, PAPER["F_mass"]), "F_velocity": (F_v, PAPER["F_velocity"]),
            "R_mass": (R_m, PAPER["R_mass"]), "R_velocity": (R_v, PAPER["R_velocity"]),
        }
        worst = max(abs(o - p) / p for o, p in devs.values())
        add(f"- Against the paper's Tables 4 and 5 the F and R values differ by at most "
            f"{100 * worst:.1f} % ({'within' if worst <= 0.15 else 'outside'} 15 %): "
            + ", ".join(f"{k} {_dev(o, p)}" for k, (o, p) in devs.items()) + ".")
        ratio_ours, ratio_paper = F_m / F_v, PAPER["F_mass"] / PAPER["F_velocity"]
        add(f"- F_mass / F_velocity = {ratio_ours:.2f} (paper {ratio_paper:.2f}: \"factor A is twice as factor B\").")
    cf = s["closed_form_errors"]
    add(f"- The closed form `estimatedBrakingDistance` is within {cf.max():.2f} % of the simulation on every cell "
        f"(min {cf.min():.2f} %){'' if cf.max() <= 2.0 else ' — more than 2 % somewhere'}; the paper's formula "
        f"was within {PAPER['formula_error_max_pct']} % (min {PAPER['formula_error_min_pct']} %) of its Simulink runs.")
    bf = s["best_fit"]
    add(f"- Best empirical regression ({bf['name']}): {bf['expression']}; error {bf['max']:.2f} % max, "
        f"{bf['min']:.2f} % min.")
    d = s["design"]
    n_pass = int(d["passes"].sum())
    add(f"- Design check: {n_pass} of {len(d)} cells pass every check "
        f"(distance band {int(d['distance_ok'].sum())}/{len(d)}, rope safety factor ≥ {s['limits'].safety_factor:g} "
        f"{int(d['rope_ok'].sum())}/{len(d)}, car held {int(d['held'].sum())}/{len(d)}).")
    add("")

    # ---------------------------------------------------------------- Table 3
    add("## Braking distance grid (paper's Table 3), m — `grid.csv`")
    add("")
    g = s["grid"].copy()
    g.insert(0, "mass [kg] \\ v0 [m/s]", [f"{m:g}" for m in g.index])
    g.columns = [g.columns[0]] + [f"{float(c):g}" for c in g.columns[1:]]
    add(_table(g.reset_index(drop=True)))
    add("")
    add("![Figure 6: braking distance against time](fig6_distance_time.png)")
    add("")
    add("![Figure 7: braking distance against velocity](fig7_distance_velocity.png) "
        "![Figure 8: braking distance against mass](fig8_distance_mass.png)")
    add("")

    # ---------------------------------------------------------------- Table 4
    add("## Analysis of variance (paper's Table 4) — `anova.csv`")
    add("")
    rows = []
    for src in ("mass", "velocity", "error", "total"):
        r = a.loc[src]
        paper_ss = PAPER.get(f"SS_{src}")
        paper_f = PAPER.get(f"F_{src}")
        rows.append([src, r["SS"], paper_ss if paper_ss else math.nan, int(r["df"]), r["MS"],
                     PAPER.get(f"MS_{src}", math.nan), r["F"], paper_f if paper_f else math.nan, r["p"]])
    add(_table(pd.DataFrame(rows, columns=["source", "SS", "SS paper", "df", "MS", "MS paper", "F", "F paper", "p"])))
    add("")
    add(f"Critical values: F_0.05({df_m}, {df_e}) = {_fmt(s['F_crit_5pct_mass'])}, "
        f"F_0.01({df_m}, {df_e}) = {_fmt(fcrit_m)}.")
    if not paper_design:
        add("")
        add("(The paper's figures belong to its 5 × 5 design; this grid differs, so they are shown only for reference.)")
    add("")

    # ---------------------------------------------------------------- Table 5
    add("## Range analysis (paper's Table 5), m — `range.csv`")
    add("")
    rt = s["range"].copy()
    rt.columns = ["statistic", "mass level [kg]", "mean S [m]", "velocity level [m/s]", "mean S [m]"]
    add(_table(rt))
    add("")
    add(f"R_mass = {_fmt(R_m)} m (paper {PAPER['R_mass']}), R_velocity = {_fmt(R_v)} m (paper {PAPER['R_velocity']}).")
    add("")

    # ---------------------------------------------------------------- Table 6
    add("## Braking-distance formulas (paper's Table 6) — `formula.csv`, `formula_summary.csv`")
    add("")
    add("The closed form is the FMU's own calculated parameter `estimatedBrakingDistance` (docs/MODEL.md's "
        "energy balance, not the paper's lost equation 10); the regressions are fitted to `grid.csv` by "
        "least squares on the relative error. Error = |formula − simulation| / simulation.")
    add("")
    add(_table(s["formula_summary"][["formula", "expression", "max_error_pct", "min_error_pct"]]))
    add("")
    add(f"Paper: max {PAPER['formula_error_max_pct']} %, min {PAPER['formula_error_min_pct']} %.")
    add("")

    # ---------------------------------------------------------------- rope force and design
    add("## Rope force and design check — `cells.csv`, `design.csv`")
    add("")
    add("![Rope force against time](rope_force_time.png)")
    add("")
    add("The curves are `ropeForce` at the output interval, which cuts off the top of the sharp first peak "
        "(lower panels); the markers are the exact `peakRopeForce`, the value the design check uses.")
    add("")
    lim = s["limits"]
    add(f"Checks per cell: braking distance within MT933's {lim.distance_min:g}–{lim.distance_max:g} m band; "
        f"breaking force ({s['breaking_force'] / 1e3:g} kN) / peak rope force ≥ {lim.safety_factor:g}; "
        "car arrested at the stop time with no rope broken or run out.")
    add("")
    add("![Design check](design_check.png)")
    add("")
    failing = d[~d["passes"]]
    if len(failing):
        add("Failing cells:")
        add("")
        for r in failing.itertuples(index=False):
            why = []
            if not r.distance_ok:
                why.append(f"S = {r.brakingDistance:.3g} m outside the band")
            if not r.rope_ok:
                why.append(f"rope safety factor {r.rope_safety_factor:.2f} < {lim.safety_factor:g}")
            if not r.held:
                why.append("car not held")
            add(f"- {r.mass:g} kg, {r.velocity:g} m/s: " + "; ".join(why))
        add("")

    # ---------------------------------------------------------------- run-up
    ru = s.get("runup")
    if ru is not None and len(ru):
        add("## Run-up (MT933 activation velocity and kinetic energy) — `runup.csv`")
        add("")
        add(f"The car ({s['runup_mass']:g} kg) starts at rest L metres above the door "
            "(`tramcar.startPosition = -L`, `tramcar.initialVelocity = 0`). **Lines** are the closed-form "
            "relations v = sqrt(2 g L s_e) and E = m g L s_e (s_e = sin α − f cos α), evaluated here from the "
            "FMU's parameters. **Circles** come from the FMU: `tramcar.velocity` at the last communication "
            "point before `tramcar.position` reaches 0, advanced to x = 0 with the FMU's own "
            "`tramcar.acceleration` there (constant in the approach phase), and E = m v²/2 from that velocity. "
            "The third panel is the FMU's `brakingDistance` after the run-up.")
        add("")
        err = ru["v_rel_error_pct"].abs()
        add(f"FMU against closed form: door-arrival velocity within {err.max():.3f} % over {len(ru)} runs.")
        add("")
        add("![Run-up](runup.png)")
        add("")

    # ---------------------------------------------------------------- Monte-Carlo
    mc = s.get("montecarlo")
    if mc is not None:
        tol = s["tolerances"]
        add("## Monte-Carlo over tolerances — `montecarlo.csv`, `montecarlo_samples.csv`")
        add("")
        add(f"{s['mc_samples']} FMU runs at {s['mc_mass']:g} kg, {s['mc_velocity']:g} m/s (seed {s['seed']}), each "
            f"factor independent and uniform within ± its tolerance: tramcar mass ±{100 * tol.mass:g} % "
            f"(the paper's weighing tolerance), absorber spring preload ±{100 * tol.spring_preload:g} %, "
            f"friction coefficient ±{100 * tol.friction:g} %, rope preload ±{100 * tol.rope_preload:g} %.")
        add("")
        add(_table(mc))
        add("")
        fr = s["mc_pass_fraction"]
        nominal_cell = d[(d["mass"] == s["mc_mass"]) & (d["velocity"] == s["mc_velocity"])]
        add(f"Of the samples, {100 * fr['passes']:.1f} % pass every design check "
            f"(distance band {100 * fr['distance_ok']:.1f} %, rope safety factor {100 * fr['rope_ok']:.1f} %, "
            f"car held {100 * fr['held']:.1f} %)."
            + (f" The nominal cell itself {'passes' if bool(nominal_cell['passes'].iloc[0]) else 'fails'} the check."
               if len(nominal_cell) else ""))
        add("")
        add("![Monte-Carlo](montecarlo.png)")
        add("")

    # ---------------------------------------------------------------- field
    fs = s.get("field_summary")
    if fs is not None:
        add(f"## Field comparison (paper's Table 10) — `field.csv` from `{s['field_file']}`")
        add("")
        add(_table(s["field"]))
        add("")
        add(_table(fs))
        add("")
        add(f"Paper (formula against field test): max {PAPER['field_error_max_pct']} %, "
            f"min {PAPER['field_error_min_pct']} %.")
        add("")
        add("![Field comparison](field.png)")
        add("")

    text = "\n".join(lines)
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text)
    return text
