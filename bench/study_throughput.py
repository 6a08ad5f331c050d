"""Throughput of the study's two run paths through TramcarBrake.fmu, measured side by side in one run:

- the old path (`tramcar_runs.run_cases`: fmpy `simulate_fmu` per case, a ProcessPoolExecutor), on
  the Monte-Carlo's cases as `paper_study.py --samples` ran them before (output interval 0.1 s);
- the fast path (`tramcar_runs.run_final`: one FMU2Slave per worker, instantiated once; per case
  fmi2Reset, the parameters, one fmi2DoStep(0, 10), one read of the final outputs) in this process,
  on a local process pool of 1 and 2 workers, and on a Dask LocalCluster of 2 worker processes;
- the 5 x 5 grid statistics (25 runs, ANOVA, range analysis, design check) after the FMU is loaded.

    .venv/bin/python bench/study_throughput.py [--fmu target/fmu/TramcarBrake.fmu] [--runs 40000]
                                               [--old-runs 400] [--json out/bench/study_throughput.json]

The cases: the Monte-Carlo's tolerances (tramcar_analysis.Tolerances) at 5000 kg, 7 m/s, 0 -> 10 s.
Every run is checked (arrested, the same numbers on every path). Prints a Markdown table (pasted
into BENCHMARKS.md) and writes the JSON. A benchmark, not a test: timings are never asserted.
"""

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "study"))
import tramcar_analysis as an  # noqa: E402
import tramcar_runs as tr  # noqa: E402


def mc_inputs(fmu, n, seed=2016):
    nominal = {**tr.start_values_of(fmu), "tramcar.mass": 5000.0}
    s = an.sample_tolerances(nominal, n, an.Tolerances(), seed)
    names = list(s.columns) + ["tramcar.initialVelocity"]
    values = np.column_stack([s.to_numpy(float), np.full(n, 7.0)])
    return names, values


def timed(f):
    t = time.perf_counter()
    r = f()
    return r, time.perf_counter() - t


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fmu", default=str(ROOT / "target" / "fmu" / "TramcarBrake.fmu"))
    ap.add_argument("--runs", type=int, default=40000, help="runs per fast-path measurement")
    ap.add_argument("--old-runs", type=int, default=400, help="runs per old-path measurement")
    ap.add_argument("--json", default=str(ROOT / "out" / "bench" / "study_throughput.json"))
    args = ap.parse_args()
    fmu = args.fmu
    res = {"runs": args.runs, "old_runs": args.old_runs, "nproc": os.cpu_count(), "load_before": os.getloadavg()}
    rows = []

    # ---- the old path: simulate_fmu per case, the Monte-Carlo's output interval
    names, values = mc_inputs(fmu, args.old_runs)
    cases = [{"key": i, "start_values": dict(zip(names, map(float, row))), "stop_time": 10.0, "output_interval": 0.1}
             for i, row in enumerate(values)]
    old = {}
    for w in (1, 2):
        r, dt = timed(lambda: tr.run_cases(fmu, cases, workers=w, progress=False))
        assert all(x["arrested"] for x in r)
        old[w] = args.old_runs / dt
        rows.append((f"old path (`run_cases`: `simulate_fmu` per run, output 0.1 s), {w} process{'es' * (w > 1)}",
                     args.old_runs, dt, old[w]))
    old_final = np.array([[x[k] for k in tr.FAST_OUTPUTS] for x in r], dtype=float)

    # ---- the fast path
    names, values = mc_inputs(fmu, args.runs)
    ref = tr.FmuRef.from_file(fmu)
    runner, t_load = timed(lambda: tr.fast_runner(ref))
    runner.run(names, values[:200], 10.0)  # warm
    single, dt = timed(lambda: runner.run(names, values, 10.0))
    res["fast_in_process"] = args.runs / dt
    rows.append(("fast path in this process (one FMU2Slave, warm)", args.runs, dt, args.runs / dt))
    assert np.array_equal(single[: args.old_runs], old_final), "the fast path must give the old path's numbers"
    assert single[:, tr.FAST_OUTPUTS.index("arrested")].all()

    fast = {}
    for w in (1, 2):
        df, dt = timed(lambda: tr.run_final(fmu, names, values, 10.0, workers=w, pool=True, progress=False))
        assert np.array_equal(df.to_numpy(dtype=float), single)
        fast[w] = args.runs / dt
        rows.append((f"fast path, local pool of {w} worker process{'es' * (w > 1)} (start-up included)",
                     args.runs, dt, fast[w]))

    # ---- Dask LocalCluster, 2 worker processes of 1 thread
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        addr = cluster.scheduler_address
        tr.run_final(fmu, names, values[:400], 10.0, scheduler=addr, progress=False)  # workers load the FMU
        df, dt = timed(lambda: tr.run_final(fmu, names, values, 10.0, scheduler=addr, progress=False))
    assert np.array_equal(df.to_numpy(dtype=float), single)
    dask2 = args.runs / dt
    rows.append(("fast path, Dask `LocalCluster`, 2 worker processes (FMU loaded)", args.runs, dt, dask2))

    # ---- the 5 x 5 grid statistics after the FMU is loaded
    masses, velocities = [1000.0, 2000.0, 3000.0, 4000.0, 5000.0], [3.0, 4.0, 5.0, 6.0, 7.0]
    grid = np.array([(m, v) for m in masses for v in velocities])

    def grid_stats():
        import pandas as pd

        out = pd.DataFrame(runner.run(["tramcar.mass", "tramcar.initialVelocity"], grid, 10.0), columns=tr.FAST_OUTPUTS)
        S = out["brakingDistance"].to_numpy().reshape(5, 5)
        cells = out.assign(mass=grid[:, 0], velocity=grid[:, 1])
        return an.anova_two_factor(S), an.range_analysis(S, masses, velocities), \
            an.design_check(cells, 180000.0, an.DesignLimits())

    grid_stats()
    (anova, _, design), t_grid = timed(grid_stats)
    rows.append(("5 x 5 grid statistics (25 runs, ANOVA, range analysis, design check), FMU loaded", 25, t_grid,
                 25 / t_grid))

    res.update({
        "old_runs_per_s": old, "fast_pool_runs_per_s": fast, "dask_2_runs_per_s": dask2, "grid_stats_s": t_grid,
        "fmu_load_s": t_load, "F_mass": float(anova.loc[0, "F"]), "F_velocity": float(anova.loc[1, "F"]),
        "ratio_fast_vs_old_1": fast[1] / old[1], "ratio_fast_vs_old_2": fast[2] / old[2],
        "scaling_pool_1_to_2": fast[2] / fast[1], "scaling_dask_2_vs_pool_1": dask2 / fast[1],
        "load_after": os.getloadavg(),
    })
    print(f"\n(load {res['load_before'][0]:.2f} before, {res['load_after'][0]:.2f} after; {os.cpu_count()} cores)\n")
    print("| path | runs | wall time | runs/s |")
    print("|---|---|---|---|")
    for label, n, dt, rate in rows:
        print(f"| {label} | {n} | {dt:.3f} s | {rate:,.0f} |")
    print(f"\nfast / old: {res['ratio_fast_vs_old_1']:.1f}x (1 process), {res['ratio_fast_vs_old_2']:.1f}x (2); "
          f"pool 1 -> 2: {res['scaling_pool_1_to_2']:.2f}x; Dask 2 / pool 1: {res['scaling_dask_2_vs_pool_1']:.2f}x; "
          f"grid statistics {1e3 * t_grid:.1f} ms")
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    with open(args.json, "w") as f:
        json.dump(res, f, indent=1)
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
