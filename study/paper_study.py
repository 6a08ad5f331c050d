#!/usr/bin/env python3
"""The paper's study over TramcarBrake.fmu: sweep, ANOVA, range analysis, formula, figures, design
check, run-up, and optionally a field comparison and a Monte-Carlo over tolerances.

    python study/paper_study.py --out DIR [--quick] [--field FILE.csv] [--scheduler ADDRESS]
                                [--samples N] [--fmu PATH] [--set NAME=VALUE ...]

Every physical number comes from the FMU (through fmpy); see study/README.md for the outputs.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

import tramcar_analysis as an  # noqa: E402
import tramcar_figures as figs  # noqa: E402
from tramcar_report import write_report  # noqa: E402
from tramcar_runs import arrival_at_door, run_cases, run_final, start_values_of  # noqa: E402

REPO = HERE.parent
DEFAULT_FMU = REPO / "target" / "fmu" / "TramcarBrake.fmu"

FULL = {
    "masses": [1000.0, 2000.0, 3000.0, 4000.0, 5000.0],
    "velocities": [3.0, 4.0, 5.0, 6.0, 7.0],
    "output_interval": 0.01,
    "runup_angles": [10.0, 15.0, 20.0, 25.0, 30.0],
    "runup_lengths": [2.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0],
}
QUICK = {
    "masses": [1000.0, 3000.0, 5000.0],
    "velocities": [3.0, 5.0, 7.0],
    "output_interval": 0.05,
    "runup_angles": [15.0, 25.0],
    "runup_lengths": [5.0, 15.0],
}
FLOAT = "%.10g"  # CSV number format
STOP_TIME = 10.0  # s after the impact; every default cell is arrested within about 3 s
RUNUP_STOP_EXTRA = 10.0  # s of braking after the door-arrival time
SERIES = ["brakingDistance", "ropeForce"]
RUNUP_SERIES = ["tramcar.position", "tramcar.velocity", "tramcar.acceleration"]


def _parse_set(items) -> dict:
    out = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep:
            raise SystemExit(f"--set expects NAME=VALUE, got {item!r}")
        out[name.strip()] = float(value)
    return out


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", required=True, help="output directory (created if missing)")
    p.add_argument("--quick", action="store_true", help="3 x 3 grid, coarse output, small run-up set")
    p.add_argument("--field", help="CSV of field runs: mass, velocity, measured_length, roller_turns, roller_radius")
    p.add_argument("--scheduler", help="address of a Dask distributed scheduler (default: local process pool)")
    p.add_argument("--samples", type=int, default=0, help="Monte-Carlo samples over tolerances (0: none)")
    p.add_argument("--fmu", default=str(DEFAULT_FMU), help=f"the FMU (default {DEFAULT_FMU.relative_to(REPO)})")
    p.add_argument("--workers", type=int, default=2, help="processes of the local pool (default 2)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="change an FMU parameter for every run")
    p.add_argument("--safety-factor", type=float, default=3.0, help="rope safety factor of the design check")
    p.add_argument("--mc-mass", type=float, help="Monte-Carlo nominal mass, kg (default: the grid's largest)")
    p.add_argument("--mc-velocity", type=float, help="Monte-Carlo nominal velocity, m/s (default: the grid's largest)")
    p.add_argument("--seed", type=int, default=2016, help="Monte-Carlo random seed")
    p.add_argument("--no-runup", action="store_true", help="skip the run-up runs and figure")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p.parse_args(argv)


def _s_e(values: dict) -> float:
    a = math.radians(values["shaft.angle"])
    return math.sin(a) - values["shaft.travelResistance"] * math.cos(a)


def run_study(args: argparse.Namespace) -> dict:
    fmu = Path(args.fmu)
    if not fmu.is_file():
        raise SystemExit(
            f"{fmu} not found: build it with `cargo run --release -p fmu -- --no-run` or pass --fmu PATH"
        )
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    plan = QUICK if args.quick else FULL
    masses, velocities = plan["masses"], plan["velocities"]
    overrides = _parse_set(args.set)
    defaults = start_values_of(fmu)
    unknown = [k for k in overrides if k not in defaults]
    if unknown:
        raise SystemExit(f"--set: not a parameter of the FMU: {', '.join(unknown)}")
    for k, v in overrides.items():
        if isinstance(defaults[k], int) and not isinstance(defaults[k], bool):
            if v != int(v):
                raise SystemExit(f"--set: {k} is an Integer parameter, got {v}")
            overrides[k] = int(v)
    nominal = {**defaults, **overrides}
    base = dict(overrides)  # only what differs from the FMU's own start values is sent
    limits = an.DesignLimits(safety_factor=args.safety_factor)
    breaking = nominal["rope.breakingForce"]

    # ---------------------------------------------------------------- the cases
    cases: list[dict] = []
    for m in masses:
        for v in velocities:
            cases.append({
                "key": ("grid", m, v),
                "start_values": {**base, "tramcar.mass": m, "tramcar.initialVelocity": v, "tramcar.startPosition": 0.0},
                "stop_time": STOP_TIME, "output_interval": plan["output_interval"], "series": SERIES,
            })
    runup_mass = nominal["tramcar.mass"]
    if not args.no_runup:
        for angle in plan["runup_angles"]:
            s_e = _s_e({**nominal, "shaft.angle": angle})
            for L in plan["runup_lengths"]:
                # Only the stop time uses the closed form (a horizon long enough to reach the door).
                t_door = math.sqrt(2.0 * L / (nominal["shaft.gravity"] * s_e)) if s_e > 0 else 0.0
                cases.append({
                    "key": ("runup", angle, L),
                    "start_values": {**base, "shaft.angle": angle, "tramcar.startPosition": -L,
                                     "tramcar.initialVelocity": 0.0},
                    "stop_time": math.ceil(t_door + RUNUP_STOP_EXTRA),
                    "output_interval": plan["output_interval"], "series": RUNUP_SERIES,
                })
    mc_mass = args.mc_mass if args.mc_mass is not None else max(masses)
    mc_velocity = args.mc_velocity if args.mc_velocity is not None else max(velocities)
    tolerances = an.Tolerances()
    samples = None
    if args.samples > 0:
        samples = an.sample_tolerances({**nominal, "tramcar.mass": mc_mass}, args.samples, tolerances, args.seed)
    field_df = None
    if args.field:
        field_df = an.read_field(args.field)
        extra = [c for c in field_df.columns if c in defaults and c not in ("tramcar.mass", "tramcar.initialVelocity")]
        for i, row in field_df.iterrows():
            if not (np.isfinite(row["mass"]) and np.isfinite(row["velocity"])):
                continue
            sv = {**base, "tramcar.mass": float(row["mass"]), "tramcar.initialVelocity": float(row["velocity"]),
                  "tramcar.startPosition": 0.0}
            sv.update({c: float(row[c]) for c in extra if pd.notna(row[c])})
            cases.append({"key": ("field", i), "start_values": sv, "stop_time": STOP_TIME,
                          "output_interval": 0.1, "series": []})

    results = run_cases(fmu, cases, workers=args.workers, scheduler=args.scheduler,
                        progress=not args.no_progress, desc="TramcarBrake.fmu")
    mc_results = None
    if samples is not None:
        # Final values only: the fast path (one FMU instance per worker, one fmi2DoStep per run).
        mc_fixed = {**base, "tramcar.initialVelocity": mc_velocity, "tramcar.startPosition": 0.0}
        mc_fixed = {k: v for k, v in mc_fixed.items() if k not in samples.columns}
        mc_names = list(samples.columns) + list(mc_fixed)
        mc_values = np.column_stack([samples.to_numpy(float)] + [np.full(len(samples), float(v)) for v in mc_fixed.values()])
        mc_results = run_final(fmu, mc_names, mc_values, STOP_TIME, workers=args.workers, scheduler=args.scheduler,
                               progress=not args.no_progress, desc="Monte-Carlo")
    by_key = {r["key"]: r for r in results}

    # ---------------------------------------------------------------- grid, ANOVA, range
    cell_rows = []
    series = {}
    for m in masses:
        for v in velocities:
            r = by_key[("grid", m, v)]
            series[(m, v)] = r["series"]
            cell_rows.append({"mass": m, "velocity": v, **{k: r[k] for k in r if k not in ("key", "start_values", "series")}})
    cells = pd.DataFrame(cell_rows)
    S = cells["brakingDistance"].to_numpy().reshape(len(masses), len(velocities))
    grid = pd.DataFrame(S, index=pd.Index(masses, name="mass_kg"), columns=[f"{v:g}" for v in velocities])
    grid.to_csv(out / "grid.csv", float_format=FLOAT)
    cells.to_csv(out / "cells.csv", index=False, float_format=FLOAT)

    anova = an.anova_two_factor(S, "mass", "velocity")
    anova.to_csv(out / "anova.csv", index=False, float_format=FLOAT)
    rng_table = an.range_analysis(S, masses, velocities)
    rng_table.to_csv(out / "range.csv", index=False, float_format=FLOAT)
    R_mass, R_velocity = an.ranges(S)
    df_e = int(anova.set_index("source").loc["error", "df"])

    # ---------------------------------------------------------------- formulas
    E = cells["estimatedBrakingDistance"].to_numpy().reshape(S.shape)
    mm, vv = np.meshgrid(np.array(masses), np.array(velocities), indexing="ij")
    fits = an.fit_all(masses, velocities, S, nominal["door.mass"])
    best = an.best_fit(fits, masses, velocities, S)
    closed_err = 100.0 * np.abs(E - S) / S
    formula = pd.DataFrame({
        "mass": mm.ravel(), "velocity": vv.ravel(), "simulation_m": S.ravel(),
        "closed_form_m": E.ravel(), "closed_form_error_pct": closed_err.ravel(),
    })
    summary_rows = [{"formula": "closed form (estimatedBrakingDistance)",
                     "expression": "[M v1² λ/2 + N (F_k − T0)²/(2 k0)] / (N F_k − M g s_e)",
                     "coefficients": "", "max_error_pct": float(closed_err.max()),
                     "min_error_pct": float(closed_err.min()), "chosen": False}]
    for f in fits:
        tag = f.name.replace(" ", "_").replace("-", "_")
        pred = f.predict(mm, vv)
        err = f.errors_pct(mm, vv, S)
        formula[f"{tag}_m"] = pred.ravel()
        formula[f"{tag}_error_pct"] = err.ravel()
        summary_rows.append({"formula": f"regression: {f.name}", "expression": f.expression,
                             "coefficients": json.dumps({k: round(v, 10) for k, v in f.coefficients.items()}),
                             "max_error_pct": float(err.max()), "min_error_pct": float(err.min()),
                             "chosen": f is best})
    formula["regression_m"] = best.predict(mm, vv).ravel()
    formula["regression_error_pct"] = best.errors_pct(mm, vv, S).ravel()
    formula.to_csv(out / "formula.csv", index=False, float_format=FLOAT)
    formula_summary = pd.DataFrame(summary_rows)
    formula_summary.to_csv(out / "formula_summary.csv", index=False, float_format=FLOAT)
    best_err = best.errors_pct(mm, vv, S)

    # ---------------------------------------------------------------- design check
    design = an.design_check(cells, breaking, limits)
    design.to_csv(out / "design.csv", index=False, float_format=FLOAT)

    # ---------------------------------------------------------------- figures
    figs.distance_vs_time(series, masses, velocities, out / "fig6_distance_time.png")
    figs.distance_vs_velocity(grid, out / "fig7_distance_velocity.png")
    figs.distance_vs_mass(grid, out / "fig8_distance_mass.png")
    peaks = {(m, v): by_key[("grid", m, v)]["peakRopeForce"] for m in masses for v in velocities}
    figs.rope_force_vs_time(series, masses, velocities, breaking, limits.safety_factor, out / "rope_force_time.png",
                            peaks=peaks)
    figs.design_table(design, limits, breaking, out / "design_check.png")

    # ---------------------------------------------------------------- run-up
    runup = None
    if not args.no_runup:
        rows = []
        for angle in plan["runup_angles"]:
            vals = {**nominal, "shaft.angle": angle}
            s_e = _s_e(vals)
            g = vals["shaft.gravity"]
            for L in plan["runup_lengths"]:
                r = by_key[("runup", angle, L)]
                arrival = arrival_at_door(r["series"])
                v_fmu = arrival[1] if arrival else math.nan
                v_cf = math.sqrt(2.0 * g * L * s_e) if s_e > 0 else 0.0
                rows.append({
                    "shaft_angle_deg": angle, "runup_length_m": L, "s_e": s_e,
                    "v_closed_form_m_s": v_cf, "E_closed_form_J": runup_mass * g * L * s_e,
                    "t_door_fmu_s": arrival[0] if arrival else math.nan, "v_fmu_m_s": v_fmu,
                    "E_fmu_J": 0.5 * runup_mass * v_fmu**2,
                    "v_rel_error_pct": 100.0 * (v_fmu - v_cf) / v_cf if v_cf > 0 else math.nan,
                    "brakingDistance": r["brakingDistance"], "peakRopeForce": r["peakRopeForce"],
                    "arrested": r["arrested"], "rope.broken": r["rope.broken"], "rope.exhausted": r["rope.exhausted"],
                    "held": bool(r["arrested"] and not r["rope.broken"] and not r["rope.exhausted"]),
                })
        runup = pd.DataFrame(rows)
        runup.to_csv(out / "runup.csv", index=False, float_format=FLOAT)
        figs.runup(runup, runup_mass, out / "runup.png")

    # ---------------------------------------------------------------- Monte-Carlo
    mc_table = None
    mc_pass = None
    if samples is not None:
        res = mc_results
        mc = samples.copy()
        mc["tramcar.initialVelocity"] = mc_velocity
        for k in ("brakingDistance", "peakRopeForce", "arrestTime", "arrested", "rope.broken", "rope.exhausted",
                  "estimatedBrakingDistance"):
            mc[k] = res[k].to_numpy()
        mc_check = an.design_check(mc.rename(columns={"tramcar.mass": "mass", "tramcar.initialVelocity": "velocity"}),
                                   breaking, limits)
        for k in ("distance_ok", "rope_ok", "held", "passes"):
            mc[k] = mc_check[k].to_numpy()
        mc.to_csv(out / "montecarlo_samples.csv", index=False, float_format=FLOAT)
        mc_table = an.percentile_table(mc, ["brakingDistance", "peakRopeForce"])
        mc_table.columns = ["statistic", "brakingDistance_m", "peakRopeForce_N"]
        mc_table.to_csv(out / "montecarlo.csv", index=False, float_format=FLOAT)
        mc_pass = {k: float(mc[k].mean()) for k in ("distance_ok", "rope_ok", "held", "passes")}
        figs.montecarlo(mc, breaking, limits.safety_factor, limits, out / "montecarlo.png")

    # ---------------------------------------------------------------- field
    field_out = field_summary = None
    if field_df is not None:
        measured, source = an.field_measurement(field_df)
        pred = [by_key[("field", i)]["brakingDistance"] if ("field", i) in by_key else math.nan for i in field_df.index]
        est = [by_key[("field", i)]["estimatedBrakingDistance"] if ("field", i) in by_key else math.nan
               for i in field_df.index]
        field_out = pd.DataFrame({
            "run": np.arange(1, len(field_df) + 1),
            "mass": field_df["mass"], "velocity": field_df["velocity"],
            "measured_length": field_df["measured_length"], "roller_turns": field_df["roller_turns"],
            "roller_radius": field_df["roller_radius"],
            "measured_m": measured, "measurement": source,
            "fmu_prediction_m": pred, "fmu_error_pct": an.field_errors(measured, pred),
            "closed_form_m": est, "closed_form_error_pct": an.field_errors(measured, est),
        })
        field_out.to_csv(out / "field.csv", index=False, float_format=FLOAT)
        srows = []
        for label, col in (("FMU simulation", "fmu_error_pct"), ("closed form", "closed_form_error_pct")):
            e = field_out[col]
            ok = e.notna() & np.isfinite(e)
            srows.append({
                "prediction": label, "compared_runs": int(ok.sum()),
                "max_error_pct": float(e[ok].max()) if ok.any() else math.nan,
                "min_error_pct": float(e[ok].min()) if ok.any() else math.nan,
                "mean_error_pct": float(e[ok].mean()) if ok.any() else math.nan,
                "run_of_max": int(field_out.loc[e[ok].idxmax(), "run"]) if ok.any() else -1,
                "run_of_min": int(field_out.loc[e[ok].idxmin(), "run"]) if ok.any() else -1,
            })
        field_summary = pd.DataFrame(srows)
        field_summary.to_csv(out / "field_summary.csv", index=False, float_format=FLOAT)
        figs.field(field_out, out / "field.png")

    # ---------------------------------------------------------------- report and summary
    a = anova.set_index("source")
    fmu_bytes = fmu.read_bytes()
    from fmpy import read_model_description

    study = {
        "fmu_name": fmu.name, "fmu_sha256": hashlib.sha256(fmu_bytes).hexdigest(),
        "guid": read_model_description(str(fmu)).guid,
        "quick": bool(args.quick), "masses": masses, "velocities": velocities,
        "n_runs": len(cases) + args.samples, "backend": f"Dask scheduler {args.scheduler}" if args.scheduler
        else f"a local process pool of {args.workers}",
        "stop_time": STOP_TIME, "output_interval": plan["output_interval"], "overrides": overrides,
        "grid": grid, "anova": anova, "range": rng_table, "R_mass": R_mass, "R_velocity": R_velocity,
        "F_crit_1pct_mass": an.f_critical(0.01, len(masses) - 1, df_e),
        "F_crit_1pct_velocity": an.f_critical(0.01, len(velocities) - 1, df_e),
        "F_crit_5pct_mass": an.f_critical(0.05, len(masses) - 1, df_e),
        "paper_design": masses == FULL["masses"] and velocities == FULL["velocities"] and not overrides,
        "closed_form_errors": closed_err, "formula_summary": formula_summary,
        "best_fit": {"name": best.name, "expression": best.expression, "max": float(best_err.max()),
                     "min": float(best_err.min())},
        "design": design, "limits": limits, "breaking_force": breaking,
        "runup": runup, "runup_mass": runup_mass,
        "montecarlo": mc_table, "mc_samples": args.samples, "mc_mass": mc_mass, "mc_velocity": mc_velocity,
        "mc_pass_fraction": mc_pass, "tolerances": tolerances, "seed": args.seed,
        "field": field_out, "field_summary": field_summary, "field_file": Path(args.field).name if args.field else None,
    }
    write_report(out / "report.md", study)
    summary = {
        "fmu_sha256": study["fmu_sha256"], "grid_shape": list(S.shape),
        "F_mass": float(a.loc["mass", "F"]), "F_velocity": float(a.loc["velocity", "F"]),
        "p_mass": float(a.loc["mass", "p"]), "p_velocity": float(a.loc["velocity", "p"]),
        "SS_mass": float(a.loc["mass", "SS"]), "SS_velocity": float(a.loc["velocity", "SS"]),
        "R_mass": R_mass, "R_velocity": R_velocity,
        "closed_form_error_max_pct": float(closed_err.max()), "closed_form_error_min_pct": float(closed_err.min()),
        "regression": best.name, "regression_error_max_pct": float(best_err.max()),
        "regression_error_min_pct": float(best_err.min()),
        "design_cells_passing": int(design["passes"].sum()), "design_cells": int(len(design)),
        "mc_pass_fraction": mc_pass,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    study["summary"] = summary
    return study


def main(argv=None) -> int:
    args = parse_args(argv)
    study = run_study(args)
    s = study["summary"]
    print(f"wrote {Path(args.out).resolve()}: F_mass {s['F_mass']:.3g}, F_velocity {s['F_velocity']:.3g}, "
          f"R_mass {s['R_mass']:.3g} m, R_velocity {s['R_velocity']:.3g} m, closed form within "
          f"{s['closed_form_error_max_pct']:.2f} %, {s['design_cells_passing']}/{s['design_cells']} cells pass")
    return 0


if __name__ == "__main__":
    sys.exit(main())
