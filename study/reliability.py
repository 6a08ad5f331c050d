#!/usr/bin/env python3
"""Reliability of the arresting equipment: failure probabilities with confidence intervals over
scattered inputs, and (with --sobol) the global sensitivity of braking distance, peak rope force
and peak deceleration, all through TramcarBrake.fmu's fast path (one FMU instance per worker,
one fmi2DoStep per run).

    python study/reliability.py --config FILE --samples N --out DIR [--seed S]
                                [--scheduler ADDR] [--workers N] [--sobol]
    python study/reliability.py --config FILE --method {form,sorm,is,subset} --out DIR
                                [--runs-max N] [--cov-target X] [--seed S] ...

--method mc (the default; crude Monte Carlo over --samples) writes DIR/probabilities.csv,
DIR/samples.csv, DIR/distributions.png, DIR/convergence.png, DIR/convergence.csv, DIR/report.md,
DIR/summary.json. --method form / sorm / is / subset (OpenTURNS, small probabilities) writes
DIR/probabilities.csv (with the columns method, cov, runs, beta), DIR/design_points.csv and
DIR/importance.png (form, sorm, is), DIR/convergence.csv and DIR/convergence.png (is, subset; with
form and sorm those of any_failure, which is by subset), DIR/report.md, DIR/summary.json. With
--sobol also DIR/sobol.csv, DIR/morris.csv, DIR/sobol.png. See study/README.md.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

import tramcar_analysis as an  # noqa: E402
import tramcar_figures as figs  # noqa: E402
import tramcar_reliability as rel  # noqa: E402
from tramcar_rare import ASSUMPTIONS, COLUMNS, METHODS, mc_trust  # noqa: E402
from tramcar_runs import run_final, start_values_of  # noqa: E402

REPO = HERE.parent
DEFAULT_FMU = REPO / "target" / "fmu" / "TramcarBrake.fmu"
FLOAT = "%.10g"
SAMPLE_OUTPUTS = ["brakingDistance", "peakRopeForce", "peakDeceleration", "arrestTime", "absorber.absorbedEnergy",
                  "rope.payout", "arrested", "rope.broken", "rope.exhausted", "estimatedBrakingDistance"]
SENSITIVITY_OUTPUTS = ["brakingDistance", "peakRopeForce", "peakDeceleration"]
# The paper's 5 x 5 design: masses 1000-5000 kg, impact velocities 3-7 m/s, defaults otherwise.
PAPER_MASSES = [1000.0, 2000.0, 3000.0, 4000.0, 5000.0]
PAPER_VELOCITIES = [3.0, 4.0, 5.0, 6.0, 7.0]


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", required=True, help="TOML (or .json) file: distributions, parameters, limits")
    p.add_argument("--method", choices=METHODS, default="mc",
                   help="mc: crude Monte Carlo (default); form, sorm, is (importance sampling at the FORM design "
                   "point), subset (subset simulation): OpenTURNS, for small probabilities")
    p.add_argument("--samples", type=int, help="Monte-Carlo samples (required with --method mc)")
    p.add_argument("--runs-max", type=int, default=20_000,
                   help="FMU runs at most per estimate (form, sorm, is, subset; default 20000)")
    p.add_argument("--cov-target", type=float, default=0.1,
                   help="is and subset stop when the coefficient of variation reaches this (default 0.1)")
    p.add_argument("--out", required=True, help="output directory (created if missing)")
    p.add_argument("--seed", type=int, default=2016, help="random seed (default 2016)")
    p.add_argument("--scheduler", help="address of a Dask distributed scheduler (default: local process pool)")
    p.add_argument("--workers", type=int, default=2, help="processes of the local pool (default 2; 1: in this process)")
    p.add_argument("--sobol", action="store_true", help="Sobol indices (and a Morris screen) over the config's "
                   "distributions and over the paper's grid ranges")
    p.add_argument("--sobol-base", type=int, default=1024,
                   help="Saltelli base sample N (runs: N (D + 2) per envelope; a power of 2; default 1024)")
    p.add_argument("--morris-trajectories", type=int, default=50, help="Morris trajectories (default 50)")
    p.add_argument("--fmu", default=str(DEFAULT_FMU), help=f"the FMU (default {DEFAULT_FMU.relative_to(REPO)})")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--no-figures", action="store_true", help="write the tables only (no PNG)")
    return p.parse_args(argv)


# The FMU parameters of every sample and rope.breakingForce per sample (tramcar_reliability).
cases = rel.fmu_cases
_breaking_force = rel.breaking_force_of


def evaluator(config: rel.Config, nominal: dict, fmu, run_kw: dict, outputs=SENSITIVITY_OUTPUTS, desc="FMU runs"):
    """X in the unit hypercube -> the FMU's outputs (for SALib)."""

    def evaluate(X):
        inputs = rel.transform(config, X)
        names, values, stops = cases(config, inputs, nominal)
        res = run_final(fmu, names, values, stops, desc=desc, **run_kw)
        return {k: res[k].to_numpy() for k in outputs}

    return evaluate


def paper_config(nominal: dict) -> rel.Config:
    """The paper's grid ranges as uniform distributions, every other parameter at the FMU's default."""
    return rel.config_from_dict({"distributions": {
        "tramcar.mass": {"kind": "uniform", "low": PAPER_MASSES[0], "high": PAPER_MASSES[-1]},
        "tramcar.initialVelocity": {"kind": "uniform", "low": PAPER_VELOCITIES[0], "high": PAPER_VELOCITIES[-1]},
    }}, nominal)


def sensitivity(args, config: rel.Config, nominal: dict, fmu: Path, run_kw: dict, out: Path) -> dict:
    problem = rel.unit_problem(config.names)
    sob = rel.sobol_indices(problem, evaluator(config, nominal, fmu, run_kw, desc="Sobol (config)"),
                            args.sobol_base, args.seed, config.confidence)
    mor = rel.morris_screen(problem, evaluator(config, nominal, fmu, run_kw, desc="Morris (config)"),
                            args.morris_trajectories, args.seed, confidence=config.confidence)
    paper = paper_config(nominal)
    pproblem = rel.unit_problem(paper.names)
    psob = rel.sobol_indices(pproblem, evaluator(paper, nominal, fmu, run_kw, desc="Sobol (paper grid)"),
                             args.sobol_base, args.seed, paper.confidence)
    # The paper's ANOVA on its 5 x 5 grid, through the same fast path.
    grid = np.array([(m, v, 0.0) for m in PAPER_MASSES for v in PAPER_VELOCITIES])
    g = run_final(fmu, ["tramcar.mass", "tramcar.initialVelocity", "tramcar.startPosition"], grid, 10.0,
                  workers=1, progress=False)
    S = g["brakingDistance"].to_numpy().reshape(len(PAPER_MASSES), len(PAPER_VELOCITIES))
    anova = an.anova_two_factor(S, "mass", "velocity").set_index("source")

    rows = []
    for envelope, tables in (("config", sob), ("paper grid", psob)):
        for output, t in tables.items():
            for r in t.itertuples(index=False):
                rows.append({"envelope": envelope, "output": output, "parameter": r.parameter, "S1": r.S1,
                             "S1_conf": r.S1_conf, "ST": r.ST, "ST_conf": r.ST_conf})
    sobol = pd.DataFrame(rows)
    sobol["rank_ST"] = sobol.groupby(["envelope", "output"])["ST"].rank(ascending=False, method="first").astype(int)
    sobol.to_csv(out / "sobol.csv", index=False, float_format=FLOAT)
    morris = pd.concat([t.assign(output=o)[["output", "parameter", "mu_star", "mu_star_conf", "sigma"]]
                        for o, t in mor.items()], ignore_index=True)
    morris.to_csv(out / "morris.csv", index=False, float_format=FLOAT)
    if not args.no_figures:
        figs.sobol_bars(sobol, out / "sobol.png")
    pd_ = psob["brakingDistance"].set_index("parameter")
    return {
        "sobol": sobol, "morris": morris, "anova": anova,
        "paper_ST_mass": float(pd_.loc["tramcar.mass", "ST"]),
        "paper_ST_velocity": float(pd_.loc["tramcar.initialVelocity", "ST"]),
        "paper_S1_mass": float(pd_.loc["tramcar.mass", "S1"]),
        "paper_S1_velocity": float(pd_.loc["tramcar.initialVelocity", "S1"]),
        "anova_F_mass": float(anova.loc["mass", "F"]), "anova_F_velocity": float(anova.loc["velocity", "F"]),
        "runs": args.sobol_base * (len(config.names) + 2 + len(paper.names) + 2)
        + args.morris_trajectories * (len(config.names) + 1) + len(grid),
    }


def run(args) -> dict:
    fmu = Path(args.fmu)
    if not fmu.is_file():
        raise SystemExit(f"{fmu} not found: build it with `cargo run --release -p fmu -- --no-run` or pass --fmu PATH")
    if args.method == "mc" and args.samples is None:
        raise SystemExit("--samples is required with --method mc")
    if args.method == "mc" and args.samples < 1:
        raise SystemExit("--samples must be >= 1")
    if args.method != "mc" and (args.runs_max < 100 or not args.cov_target > 0):
        raise SystemExit("--runs-max must be >= 100 and --cov-target > 0")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    nominal = start_values_of(fmu)
    try:
        config = rel.load_config(args.config, nominal)
    except (ValueError, KeyError) as e:
        raise SystemExit(f"{args.config}: {e}") from None
    run_kw = {"workers": args.workers, "scheduler": args.scheduler, "progress": not args.no_progress}
    if args.method != "mc":
        return run_rare(args, config, nominal, fmu, out, run_kw)
    t0 = time.perf_counter()
    inputs = rel.sample(config, args.samples, args.seed)
    names, values, stops = cases(config, inputs, nominal)
    results = run_final(fmu, names, values, stops, desc="reliability", **run_kw)
    t_runs = time.perf_counter() - t0
    flags = rel.failure_flags(results, _breaking_force(config, inputs, nominal), config)
    probs = rel.probabilities(flags, config.confidence, config.ci_method)
    probs.to_csv(out / "probabilities.csv", index=False, float_format=FLOAT)
    samples = pd.concat([inputs, results[SAMPLE_OUTPUTS], flags], axis=1)
    samples.insert(0, "sample", np.arange(len(samples)))
    samples.to_csv(out / "samples.csv", index=False, float_format=FLOAT)
    conv = rel.convergence(flags, confidence=config.confidence, method=config.ci_method)
    conv.to_csv(out / "convergence.csv", index=False, float_format=FLOAT)
    if not args.no_figures:
        breaking = _breaking_force(config, inputs, nominal)
        figs.reliability_distributions(samples, config.limits, float(np.min(breaking)), out / "distributions.png")
        figs.convergence(conv, rel.mode_texts(config), out / "convergence.png")

    sens = sensitivity(args, config, nominal, fmu, run_kw, out) if args.sobol else None
    summary = {
        "fmu_sha256": hashlib.sha256(fmu.read_bytes()).hexdigest(), "config": str(args.config),
        "method": "mc", "assumptions": ASSUMPTIONS["mc"],
        "samples": args.samples, "seed": args.seed, "runs_seconds": t_runs,
        "backend": f"Dask scheduler {args.scheduler}" if args.scheduler else f"{args.workers} local worker(s)",
        "probabilities": {r.failure_mode: [r.probability, r.ci_low, r.ci_high] for r in probs.itertuples()},
        "trust": {r.failure_mode: mc_trust(int(flags[r.failure_mode].sum()), len(flags), r.ci_high)
                  for r in probs.itertuples()},
    }
    if sens:
        summary.update({k: v for k, v in sens.items() if not isinstance(v, pd.DataFrame)})
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    write_report(out / "report.md", args, config, probs, flags, sens, t_runs)
    return {"probabilities": probs, "samples": samples, "summary": summary, "sensitivity": sens}


def run_rare(args, config: rel.Config, nominal: dict, fmu: Path, out: Path, run_kw: dict) -> dict:
    """--method form / sorm / is / subset: every failure mode's estimate (tramcar_reliability.estimate)
    and its files."""
    est = rel.estimate(config, args.method, fmu, nominal, runs_max=args.runs_max, cov_target=args.cov_target,
                       seed=args.seed, **run_kw)
    probs = est.table
    probs[COLUMNS].to_csv(out / "probabilities.csv", index=False, float_format=FLOAT)
    if len(est.design_points):
        est.design_points.to_csv(out / "design_points.csv", index=False, float_format=FLOAT)
    if len(est.history):
        est.history.to_csv(out / "convergence.csv", index=False, float_format=FLOAT)
    if not args.no_figures:
        if len(est.design_points):
            figs.importance_bars(est.design_points, out / "importance.png")
        if len(est.history):
            figs.rare_convergence(est.history, rel.mode_texts(config), out / "convergence.png")

    def num(x):
        return None if x is None or (isinstance(x, float) and not math.isfinite(x)) else float(x)

    sens = sensitivity(args, config, nominal, fmu, run_kw, out) if args.sobol else None
    summary = {
        "fmu_sha256": hashlib.sha256(fmu.read_bytes()).hexdigest(), "config": str(args.config),
        "method": args.method, "assumptions": est.assumptions, "runs_max": args.runs_max,
        "cov_target": args.cov_target, "seed": args.seed, "runs": est.runs, "runs_seconds": est.seconds,
        "backend": f"Dask scheduler {args.scheduler}" if args.scheduler else f"{args.workers} local worker(s)",
        "estimates": {r.failure_mode: {"method": r.method, "probability": num(r.probability), "ci_low": num(r.ci_low),
                                       "ci_high": num(r.ci_high), "cov": num(r.cov), "runs": int(r.runs),
                                       "beta": num(r.beta), "converged": bool(r.converged), "trust": r.trust,
                                       "note": r.note, "seconds": float(r.seconds)}
                      for r in probs.itertuples()},
    }
    if sens:
        summary.update({k: v for k, v in sens.items() if not isinstance(v, pd.DataFrame)})
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    write_rare_report(out / "report.md", args, config, est)
    return {"probabilities": probs, "estimates": est, "summary": summary, "sensitivity": sens}


def _p(x, digits=3) -> str:
    return "–" if x is None or not math.isfinite(x) else f"{x:.{digits}g}"


def write_rare_report(path: Path, args, config: rel.Config, est) -> None:
    texts = rel.mode_texts(config)
    pct = int(round(100 * config.confidence))
    lines = [f"# Reliability study: --method {est.method}, {est.runs} FMU runs", "",
             f"Config `{Path(args.config).name}`, seed {args.seed}, at most {args.runs_max} FMU runs per estimate, "
             f"CoV target {args.cov_target:g}, {est.seconds:.1f} s. Every number comes from TramcarBrake.fmu (one "
             "fmi2DoStep per run); the algorithms are OpenTURNS'.", "", "## Method and its assumptions", "",
             est.assumptions, "", "## Inputs", "", "| input | distribution |", "|---|---|"]
    lines += _inputs_table(config)
    lines += ["", f"## Failure probabilities ({pct} % normal-approximation intervals for is and subset)", "",
              "| failure mode | criterion | method | probability | CoV | interval | beta | runs | trusted? | note |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for r in est.table.itertuples():
        interval = f"{_p(r.ci_low)} – {_p(r.ci_high)}" if math.isfinite(r.ci_low) else "–"
        lines.append(f"| {r.failure_mode} | {texts.get(r.failure_mode, '')} | {r.method} | {_p(r.probability, 4)} | "
                     f"{_p(r.cov, 2)} | {interval} | {_p(r.beta)} | {int(r.runs)} | {r.trust} | {r.note} |")
    lines += ["", "The margins (`tramcar_reliability.margins`) are normalised so that < 0 is failure exactly where "
              "`--method mc` counts one; `runs` counts every FMU run spent on the estimate, the design point "
              "search included."]
    if len(est.design_points):
        lines += ["", "## Design points (most probable failure points)", "",
                  "| failure mode | input | design point | standard normal u* | importance factor |", "|---|---|---|---|---|"]
        for r in est.design_points.itertuples():
            lines.append(f"| {r.failure_mode} | `{r.input}` | {r.design_point:.5g} | {r.standard_point:.3f} | "
                         f"{r.importance:.3f} |")
        lines += ["", "Importance factors: the squared direction cosines of the design point in the standard space "
                  "(they add up to 1 per mode).", "", "![importance factors](importance.png)"]
    if len(est.history):
        lines += ["", "![convergence](convergence.png)"]
    path.write_text("\n".join(lines) + "\n")


def _inputs_table(config: rel.Config) -> list[str]:
    """The rows of a report's inputs table: each scattered input's distribution, each fixed one's value."""
    rows = [f"| `{name}` | {rel.describe(config.specs[name], dist)} |" for name, dist in config.distributions.items()]
    rows += [f"| `{name}` | fixed at {value:g} |" for name, value in config.parameters.items()
             if name not in config.distributions]
    return rows


def _fmt(x) -> str:
    return f"{x:.4g}" if isinstance(x, float) else str(x)


def write_report(path: Path, args, config: rel.Config, probs, flags, sens, t_runs) -> None:
    texts = rel.mode_texts(config)
    pct = int(round(100 * config.confidence))
    lines = [f"# Reliability study: {args.samples} FMU runs", "",
             f"Config `{Path(args.config).name}`, seed {args.seed}, {t_runs:.1f} s for the runs. Every number comes "
             "from TramcarBrake.fmu (one fmi2DoStep per run).", "",
             f"Method: crude Monte Carlo (`--method mc`). {ASSUMPTIONS['mc']}", "", "## Inputs", "",
             "| input | distribution |", "|---|---|"]
    lines += _inputs_table(config)
    lines += ["", f"## Failure probabilities ({pct} % intervals, {config.ci_method})", "",
              "| failure mode | criterion | failures | probability | interval | trusted |",
              "|---|---|---|---|---|---|"]
    for r in probs.itertuples():
        k = int(flags[r.failure_mode].sum())
        lines.append(f"| {r.failure_mode} | {texts.get(r.failure_mode, '')} | {k} | "
                     f"{r.probability:.4g} | {r.ci_low:.3g} – {r.ci_high:.3g} | {mc_trust(k, len(flags), r.ci_high)} |")
    lines += ["", "![distributions](distributions.png)", "", "![convergence](convergence.png)", ""]
    if sens:
        s = sens["sobol"]
        lines += ["## Global sensitivity (SALib Sobol, first and total order)", ""]
        for env in ("config", "paper grid"):
            lines += [f"**{env}**", "", "| output | parameter | S1 | ST | rank (ST) |", "|---|---|---|---|---|"]
            for r in s[s["envelope"] == env].sort_values(["output", "rank_ST"]).itertuples():
                lines.append(f"| {r.output} | `{r.parameter}` | {r.S1:.3f} ± {r.S1_conf:.3f} | "
                             f"{r.ST:.3f} ± {r.ST_conf:.3f} | {r.rank_ST} |")
            lines.append("")
        wide = s[(s["envelope"] == "config") & (s["ST_conf"] > 0.1)]
        if len(wide):
            held = float(1.0 - flags["car_not_held"].mean())
            lines += [f"Wide intervals (± > 0.1) for {', '.join(sorted(set(wide['output'])))}: such an output jumps "
                      f"where the car is not held or the rope runs out (here {100 * (1 - held):.3g} % of the "
                      "samples are not held), which a Sobol estimate needs many runs to resolve; raise "
                      "`--sobol-base` for tighter intervals, or read the ranking of the outputs with narrow ones.", ""]
        first = "mass" if sens["paper_ST_mass"] > sens["paper_ST_velocity"] else "velocity"
        agrees = (first == "mass") == (sens["anova_F_mass"] > sens["anova_F_velocity"])
        lines += [f"On the paper's ranges (mass uniform 1000–5000 kg, velocity uniform 3–7 m/s) the braking "
                  f"distance's total Sobol index is {sens['paper_ST_mass']:.3f} for the mass and "
                  f"{sens['paper_ST_velocity']:.3f} for the velocity: {first} ranks first. The two-factor ANOVA "
                  f"on the 5 x 5 grid (the paper's method) gives F = {sens['anova_F_mass']:.3g} for the mass and "
                  f"{sens['anova_F_velocity']:.3g} for the velocity (paper: 15.95 and 7.98); the rankings "
                  f"{'agree' if agrees else 'disagree'}.", "", "![Sobol indices](sobol.png)", "",
                  "Morris screening (`morris.csv`, mu* per unit of each input's quantile): "
                  + "; ".join(f"{o}: " + " > ".join(f"`{p}`" for p in rel.ranking(t, "mu_star"))
                              for o, t in sens["morris"].groupby("output")), ""]
    path.write_text("\n".join(lines) + "\n")


def main(argv=None) -> int:
    args = parse_args(argv)
    res = run(args)
    p = res["probabilities"].set_index("failure_mode")
    if args.method != "mc":
        print(f"wrote {Path(args.out).resolve()}: --method {args.method}, {res['summary']['runs']} runs in "
              f"{res['summary']['runs_seconds']:.1f} s; "
              + ", ".join(f"{m} {_p(p.loc[m, 'probability'], 4)} (CoV {_p(p.loc[m, 'cov'], 2)})" for m in p.index))
        return 0
    print(f"wrote {Path(args.out).resolve()}: {args.samples} runs in {res['summary']['runs_seconds']:.1f} s; "
          + ", ".join(f"{m} {p.loc[m, 'probability']:.4g} [{p.loc[m, 'ci_low']:.3g}, {p.loc[m, 'ci_high']:.3g}]"
                      for m in p.index))
    return 0


if __name__ == "__main__":
    sys.exit(main())
