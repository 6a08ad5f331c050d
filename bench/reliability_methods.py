#!/usr/bin/env python3
"""Benchmark of study/reliability.py's methods (BENCHMARKS.md section "Small failure probabilities").

1. Near 1e-6 with 2 and with 7 scattered inputs (the braking distance limit L set so that FORM gives
   1e-6; rope.reserve 60 m): FORM, SORM, importance sampling (at most 10,000 runs, CoV target 0.10) and subset
   simulation (at most 20,000 runs, CoV target 0.25): probability, CoV, runs, seconds; and crude
   Monte Carlo's cost for the same CoV, (1 - p) / (p CoV^2) runs at the runs/s crude MC reaches on
   the same machine in the same run (20,000 runs of the same config).
2. The example config (study/reliability_example.toml): all five methods, every failure mode.

    .venv/bin/python bench/reliability_methods.py [--workers 2] [--out bench/reliability_methods.json]

Every number is measured in this run through the FMU (target/fmu/TramcarBrake.fmu).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "study"))

import numpy as np  # noqa: E402

import tramcar_reliability as rel  # noqa: E402
from tramcar_runs import start_values_of  # noqa: E402

FMU = REPO / "target" / "fmu" / "TramcarBrake.fmu"
MODE = "braking_distance_above_limit"
TWO = {
    "tramcar.mass": {"kind": "normal", "mean": 6000.0, "rel_std": 0.025},
    "tramcar.initialVelocity": {"kind": "normal", "mean": 6.0, "std": 0.3},
}
# The example config's seven inputs, friction and spring preload held to 2 % (with the example's 5 %
# they dominate and 1e-6 lies beyond the rope reserve, where the braking distance jumps)
SEVEN = dict(TWO, **{
    "absorber.frictionCoefficient": {"kind": "truncnormal", "rel_std": 0.02, "low": 0.24, "high": 0.36},
    "absorber.springPreload": {"kind": "lognormal", "rel_std": 0.02},
    "rope.preload": {"kind": "uniform", "rel": 0.20},
    "rope.axialStiffness": {"kind": "normal", "rel_std": 0.05},
    "shaft.angle": {"kind": "uniform", "low": 19.0, "high": 21.0},
})


PARAMETERS = {"rope.reserve": 60.0}  # m of rope on the drums: no run-out within the limits below


def config(dists, L, nominal):
    return rel.config_from_dict({"distributions": dists, "parameters": PARAMETERS,
                                 "limits": {"braking_distance_max": L}}, nominal)


def level_for(dists, target, nominal, workers):
    """L with FORM's P(S > L) = target (bisection on log P)."""
    lo, hi = 5.0, 50.0
    for _ in range(12):
        mid = 0.5 * (lo + hi)
        r = rel.estimate(config(dists, mid, nominal), "form", FMU, nominal, modes=[MODE], workers=1,
                         progress=False).table.iloc[0]
        p = r["probability"] if r["converged"] else 0.0
        lo, hi = (mid, hi) if p > target else (lo, mid)
    return round(0.5 * (lo + hi), 3)


def row(est, mode=MODE):
    r = est.table.set_index("failure_mode").loc[mode]
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in {"method": r["method"], "probability": float(r["probability"]), "cov": float(r["cov"]),
                         "ci_low": float(r["ci_low"]), "ci_high": float(r["ci_high"]), "runs": int(r["runs"]),
                         "seconds": float(r["seconds"]), "trust": r["trust"]}.items()}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=str(REPO / "bench" / "reliability_methods.json"))
    ap.add_argument("--skip-example", action="store_true")
    args = ap.parse_args()
    nominal = start_values_of(FMU)
    kw = {"workers": args.workers, "progress": False, "seed": 2016}
    result = {"machine": {"cpus": os.cpu_count(), "load_at_start": os.getloadavg()[0]}, "rare": {}, "example": {}}
    for name, dists in (("2 inputs", TWO), ("7 inputs", SEVEN)):
        L = level_for(dists, 1e-6, nominal, args.workers)
        cfg = config(dists, L, nominal)
        # crude MC's throughput on this config, in this run
        t0 = time.perf_counter()
        mc = rel.estimate(cfg, "mc", FMU, nominal, samples=20_000, modes=[MODE], **kw)
        mc_rate = 20_000 / (time.perf_counter() - t0)
        res = {"L": L, "mc_runs_per_s": mc_rate, "mc_20000": row(mc), "methods": {}}
        for method, runs_max, cov in (("form", 20_000, 0.1), ("sorm", 20_000, 0.1), ("is", 10_000, 0.10),
                                      ("subset", 20_000, 0.25)):
            t0 = time.perf_counter()
            est = rel.estimate(cfg, method, FMU, nominal, modes=[MODE], runs_max=runs_max, cov_target=cov, **kw)
            r = row(est)
            r["wall_s"] = time.perf_counter() - t0
            if r["cov"]:
                n_mc = (1 - r["probability"]) / (r["probability"] * r["cov"] ** 2)
                r["mc_runs_same_cov"] = n_mc
                r["mc_seconds_same_cov"] = n_mc / mc_rate
                r["speedup_vs_mc"] = n_mc / mc_rate / r["wall_s"]
            res["methods"][method] = r
            print(name, method, json.dumps(r), flush=True)
        result["rare"][name] = res
    if not args.skip_example:
        cfg = rel.load_config(REPO / "study" / "reliability_example.toml", nominal)
        for method in ("mc", "form", "sorm", "is", "subset"):
            t0 = time.perf_counter()
            est = rel.estimate(cfg, method, FMU, nominal, samples=100_000, runs_max=20_000, cov_target=0.1, **kw)
            wall = time.perf_counter() - t0
            result["example"][method] = {"wall_s": wall, "runs": est.runs,
                                         "modes": {m: row(est, m) for m in est.table["failure_mode"]}}
            print("example", method, f"{wall:.1f} s", est.runs, flush=True)
    result["machine"]["load_at_end"] = os.getloadavg()[0]
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    print("wrote", args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
