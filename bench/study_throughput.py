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
Every path must give the same numbers (the fast path the old path's, to the last bit). Prints a Markdown table (pasted
into BENCHMARKS.md) and writes the JSON. A benchmark, not a test: timings are never asserted.
"""

import argparse
import json
import os
import resource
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


def cpu_now():
    """CPU seconds of this process and of its finished (reaped) children: the pool's workers."""
    own = time.process_time()
    ch = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own + ch.ru_utime + ch.ru_stime


def timed(f, cpu=None):
    """(result, wall seconds, CPU seconds). `cpu`: a function giving the CPU seconds to count
    (default: this process and its reaped children)."""
    cpu = cpu or cpu_now
    c, t = cpu(), time.perf_counter()
    r = f()
    return r, time.perf_counter() - t, cpu() - c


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

    def record(key, label, n, wall, cpu):
        res[key] = {"runs": n, "wall_s": wall, "cpu_s": cpu, "runs_per_s": n / wall, "runs_per_cpu_s": n / cpu,
                    "load": os.getloadavg()[0]}
        rows.append((label, n, wall, cpu))
        print(f"  {label}: {n / wall:,.0f} runs/s ({n / cpu:,.0f} per CPU-second), load {res[key]['load']:.2f}",
              flush=True)

    # ---- the old path: simulate_fmu per case, the Monte-Carlo's output interval; its cases are
    # the first of the fast path's
    names, values = mc_inputs(fmu, args.runs)
    cases = [{"key": i, "start_values": dict(zip(names, map(float, row))), "stop_time": 10.0, "output_interval": 0.1}
             for i, row in enumerate(values[: args.old_runs])]
    for w in (1, 2):
        r, wall, cpu = timed(lambda: tr.run_cases(fmu, cases, workers=w, progress=False))
        record(f"old_{w}", f"old path (`run_cases`: `simulate_fmu` per run, output 0.1 s), {w} process{'es' * (w > 1)}",
               args.old_runs, wall, cpu)
    old_final = np.array([[x[k] for k in tr.FAST_OUTPUTS] for x in r], dtype=float)

    # ---- the fast path
    ref = tr.FmuRef.from_file(fmu)
    t = time.perf_counter()
    runner = tr.fast_runner(ref)
    res["fmu_load_s"] = time.perf_counter() - t
    runner.run(names, values[:200], 10.0)  # warm
    single, wall, cpu = timed(lambda: runner.run(names, values, 10.0), cpu=time.process_time)
    record("fast_in_process", "fast path in this process (one FMU2Slave, warm)", args.runs, wall, cpu)
    assert np.array_equal(single[: args.old_runs], old_final), "the fast path must give the old path's numbers"
    res["arrested_share"] = float(single[:, tr.FAST_OUTPUTS.index("arrested")].mean())

    for w in (1, 2):
        df, wall, cpu = timed(lambda: tr.run_final(fmu, names, values, 10.0, workers=w, pool=True, progress=False))
        assert np.array_equal(df.to_numpy(dtype=float), single)
        record(f"fast_pool_{w}", f"fast path, local pool of {w} worker process{'es' * (w > 1)} (start-up included)",
               args.runs, wall, cpu)

    # ---- Dask LocalCluster, 2 worker processes of 1 thread
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        addr = cluster.scheduler_address
        tr.run_final(fmu, names, values[:400], 10.0, scheduler=addr, progress=False)  # workers load the FMU

        def worker_cpu():
            import psutil

            times = client.run(lambda: sum(psutil.Process().cpu_times()[:2]))
            return sum(times.values()) + time.process_time()

        df, wall, cpu = timed(lambda: tr.run_final(fmu, names, values, 10.0, scheduler=addr, progress=False),
                              cpu=worker_cpu)
    assert np.array_equal(df.to_numpy(dtype=float), single)
    record("dask_2", "fast path, Dask `LocalCluster`, 2 worker processes (FMU loaded)", args.runs, wall, cpu)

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
    (anova, _, design), wall, cpu = timed(grid_stats, cpu=time.process_time)
    record("grid_stats", "5 x 5 grid statistics (25 runs, ANOVA, range analysis, design check), FMU loaded", 25,
           wall, cpu)

    q = {k: res[k] for k in ("old_1", "old_2", "fast_pool_1", "fast_pool_2", "dask_2", "fast_in_process")}
    res.update({
        "F_mass": float(anova.loc[0, "F"]), "F_velocity": float(anova.loc[1, "F"]),
        "ratio_fast_vs_old_1": q["fast_pool_1"]["runs_per_s"] / q["old_1"]["runs_per_s"],
        "ratio_fast_vs_old_2": q["fast_pool_2"]["runs_per_s"] / q["old_2"]["runs_per_s"],
        "ratio_fast_vs_old_per_cpu_s": q["fast_pool_2"]["runs_per_cpu_s"] / q["old_2"]["runs_per_cpu_s"],
        "scaling_pool_1_to_2": q["fast_pool_2"]["runs_per_s"] / q["fast_pool_1"]["runs_per_s"],
        "scaling_dask_2_vs_pool_1": q["dask_2"]["runs_per_s"] / q["fast_pool_1"]["runs_per_s"],
        "load_after": os.getloadavg(),
    })
    print(f"\n(load {res['load_before'][0]:.2f} before, {res['load_after'][0]:.2f} after; {os.cpu_count()} cores)\n")
    print("| path | runs | wall time | runs/s | CPU time | runs per CPU-second |")
    print("|---|---|---|---|---|---|")
    for label, n, wall, cpu in rows:
        print(f"| {label} | {n} | {wall:.3f} s | {n / wall:,.0f} | {cpu:.3f} s | {n / cpu:,.0f} |")
    print(f"\nfast / old: {res['ratio_fast_vs_old_1']:.1f}x (1 process), {res['ratio_fast_vs_old_2']:.1f}x (2), "
          f"{res['ratio_fast_vs_old_per_cpu_s']:.1f}x per CPU-second; pool 1 -> 2: {res['scaling_pool_1_to_2']:.2f}x; "
          f"Dask 2 / pool 1: {res['scaling_dask_2_vs_pool_1']:.2f}x; grid statistics "
          f"{1e3 * res['grid_stats']['wall_s']:.1f} ms")
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    with open(args.json, "w") as f:
        json.dump(res, f, indent=1)
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
