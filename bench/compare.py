"""Speed and accuracy of the FMU against the SciPy model an engineer would write, in one process.

    .venv/bin/python bench/compare.py [--fmu target/fmu/TramcarBrake.fmu] [--quick] [--json FILE]

Measures, on this machine and in this one Python process:
1. accuracy against a tight-tolerance run (ours at rtol 1e-12): ours at the default tolerance,
   SciPy's `solve_ivp` (RK45, the default method) over a sweep of tolerances, for the default
   scenario and the worst of the paper's 5 x 5 grid; SciPy's DOP853 at rtol 1e-13 shows that the
   two implementations are the same model;
2. time per arrest: SciPy at the loosest tolerance that is at least as accurate as our default,
   and the FMU (fmi2DoStep(0, 10) through fmpy's FMU2Slave, fmpy's ctypes overhead included), and
   the ratio of the two;
3. the FMU driven by fmpy: `simulate_fmu` at output intervals 1e-3 s and 1e-2 s, and a
   FMU2Slave doStep loop, against the native time per fmi2DoStep from bench/fmi_native.csv
   (`cargo bench --bench fmi_native`), i.e. the FMU's own share of fmpy's time per step.

Writes out/bench/compare_results.json (or --json FILE) and prints Markdown tables (pasted into BENCHMARKS.md).
"""

import argparse
import csv
import json
import math
import os
import platform
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import fmpy
import numpy as np
import scipy
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave

sys.path.insert(0, str(Path(__file__).resolve().parent))
import scipy_model  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
T_END = 10.0
MASSES = [1000.0, 2000.0, 3000.0, 4000.0, 5000.0]
VELOCITIES = [3.0, 4.0, 5.0, 6.0, 7.0]


def median_time(fn, min_reps=5, budget=1.5, max_reps=2001):
    """Median wall time of fn() in seconds: at least min_reps calls, about `budget` seconds."""
    t0 = time.perf_counter()
    fn()
    once = time.perf_counter() - t0
    reps = int(min(max_reps, max(min_reps, budget / max(once, 1e-9))))
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts), reps


class Ours:
    """The FMU in this process through fmpy's FMU2Slave: one instance, reset per arrest."""

    def __init__(self, unzipdir, md):
        self.md = md
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.slave = FMU2Slave(
            guid=md.guid,
            unzipDirectory=unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="bench",
        )
        self.slave.instantiate()
        self.out = [self.vr[n] for n in ("brakingDistance", "peakRopeForce", "arrestTime")]

    def start(self, mass=3000.0, velocity=5.0, tolerance=None):
        s = self.slave
        s.reset()
        s.setReal([self.vr["tramcar.mass"], self.vr["tramcar.initialVelocity"]], [mass, velocity])
        s.setupExperiment(tolerance=tolerance, startTime=0.0, stopTime=T_END)
        s.enterInitializationMode()
        s.exitInitializationMode()

    def arrest(self, mass=3000.0, velocity=5.0, tolerance=None):
        self.start(mass, velocity, tolerance)
        self.slave.doStep(0.0, T_END)
        d, f, ta = self.slave.getReal(self.out)
        return {"braking_distance": d, "peak_rope_force": f, "arrest_time": ta}


def rel(a, b):
    return abs(a - b) / abs(b)


def native_csv(path):
    path = Path(path)
    if not path.exists():
        return None, None
    with open(path) as f:
        rows = {r["measurement"]: r for r in csv.DictReader(f)}
    return rows, time.strftime("%Y-%m-%d %H:%M", time.localtime(path.stat().st_mtime))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fmu", default=str(ROOT / "target" / "fmu" / "TramcarBrake.fmu"))
    ap.add_argument("--quick", action="store_true", help="fewer tolerances and repetitions")
    ap.add_argument("--json", default=str(ROOT / "out" / "bench" / "compare_results.json"),
                    help="where to write the results (bench/run_all.sh --regenerate: bench/compare_results.json)")
    ap.add_argument("--native-csv", default=str(ROOT / "bench" / "fmi_native.csv"),
                    help="the native C-ABI timings (cargo bench --bench fmi_native)")
    args = ap.parse_args()

    res = {
        "machine": {
            "nproc": os.cpu_count(),
            "load_before": os.getloadavg(),
            "python": platform.python_version(),
            "scipy": scipy.__version__,
            "numpy": np.__version__,
            "fmpy": fmpy.__version__,
        }
    }
    unzipdir = tempfile.mkdtemp(prefix="tramcar-bench-")
    try:
        fmpy.extract(args.fmu, unzipdir=unzipdir)
        md = read_model_description(unzipdir)
        ours = Ours(unzipdir, md)
        run(args, res, ours, unzipdir, md)
        ours.slave.terminate()
        ours.slave.freeInstance()
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)
    res["machine"]["load_after"] = os.getloadavg()
    with open(args.json, "w") as f:
        json.dump(res, f, indent=1)
    print(f"\nwrote {args.json}")


def run(args, res, ours, unzipdir, md):
    P = scipy_model.Params()
    budget = 0.5 if args.quick else 2.0

    # ---------------------------------------------------------------- 1. accuracy
    ref = ours.arrest(tolerance=1e-12)
    ours_def = ours.arrest()
    dop = scipy_model.simulate(P, 1e-13, atol=1e-15, method="DOP853")
    res["reference"] = ref
    res["ours_default"] = ours_def
    res["scipy_dop853_1e-13"] = dop
    e_ours = rel(ours_def["braking_distance"], ref["braking_distance"])
    print("## Default scenario (3000 kg, 5 m/s): accuracy against ours at rtol 1e-12\n")
    print(f"reference braking distance {ref['braking_distance']:.12f} m, arrest time {ref['arrest_time']:.12f} s")
    print(
        f"SciPy DOP853 rtol 1e-13: {dop['braking_distance']:.12f} m "
        f"(rel. diff. {rel(dop['braking_distance'], ref['braking_distance']):.1e}), "
        f"arrest time {dop['arrest_time']:.12f} s: the same model\n"
    )
    print("| implementation | rtol | braking distance rel. error | peak rope force rel. error | rhs evals | steps | time per arrest |")
    print("|---|---|---|---|---|---|---|")
    t_ours, n_ours = median_time(lambda: ours.arrest(), budget=budget)
    res["ours_default_time_s"] = t_ours
    print(
        f"| FMU (fmi2DoStep(0, 10) via fmpy) | 1e-8 (default) | {e_ours:.1e} | "
        f"{rel(ours_def['peak_rope_force'], ref['peak_rope_force']):.1e} | | | {t_ours * 1e6:.0f} µs |"
    )
    tols = [1e-6, 1e-7, 1e-8, 3e-9, 1e-9, 3e-10, 1e-10, 3e-11, 1e-11]
    if args.quick:
        tols = [1e-7, 1e-9, 1e-10, 1e-11]
    sweep = []
    for rtol in tols:
        r = scipy_model.simulate(P, rtol)
        assert r["arrested"], f"SciPy run at rtol {rtol} not arrested"
        t, n = median_time(lambda: scipy_model.simulate(P, rtol), min_reps=3, budget=budget)
        e = rel(r["braking_distance"], ref["braking_distance"])
        ef = rel(r["peak_rope_force"], ref["peak_rope_force"])
        sweep.append({"rtol": rtol, "distance_error": e, "rope_force_error": ef, "time_s": t, **r})
        print(f"| SciPy solve_ivp RK45 | {rtol:.0e} | {e:.1e} | {ef:.1e} | {r['nfev']} | {r['steps']} | {t * 1e3:.1f} ms |")
    res["scipy_sweep_default"] = sweep
    # an engineer who knows the tolerances are tight might pick the 8th-order method instead
    sweep853 = []
    for rtol in ([1e-7, 1e-8, 3e-9, 1e-9, 3e-10, 1e-10] if not args.quick else [1e-8, 1e-9]):
        r = scipy_model.simulate(P, rtol, method="DOP853")
        assert r["arrested"]
        t, n = median_time(lambda: scipy_model.simulate(P, rtol, method="DOP853"), min_reps=3, budget=budget)
        e = rel(r["braking_distance"], ref["braking_distance"])
        ef = rel(r["peak_rope_force"], ref["peak_rope_force"])
        sweep853.append({"rtol": rtol, "distance_error": e, "rope_force_error": ef, "time_s": t, **r})
        print(f"| SciPy solve_ivp DOP853 | {rtol:.0e} | {e:.1e} | {ef:.1e} | {r['nfev']} | {r['steps']} | {t * 1e3:.1f} ms |")
    res["scipy_dop853_sweep_default"] = sweep853
    m853 = next((s for s in sweep853 if s["distance_error"] <= e_ours), sweep853[-1])
    res["matched_default_dop853"] = {"rtol": m853["rtol"], "ratio": m853["time_s"] / t_ours}
    matched = next((s for s in sweep if s["distance_error"] <= e_ours), None)
    if matched is None:
        matched = sweep[-1]
        note = " (no SciPy tolerance reached our accuracy; the tightest is used, which flatters SciPy)"
    else:
        note = ""
    ratio = matched["time_s"] / t_ours
    res["matched_default"] = {"rtol": matched["rtol"], "ratio": ratio, "note": note}
    print(
        f"\nmatched accuracy (default scenario): SciPy RK45 at rtol {matched['rtol']:.0e}{note}: "
        f"{matched['time_s'] * 1e3:.1f} ms per arrest vs {t_ours * 1e6:.0f} µs: **{ratio:.0f}x**"
    )
    print(
        f"matched accuracy (default scenario): SciPy DOP853 at rtol {m853['rtol']:.0e}: "
        f"{m853['time_s'] * 1e3:.1f} ms per arrest vs {t_ours * 1e6:.0f} µs: **{m853['time_s'] / t_ours:.0f}x**"
    )

    # worst case over the 5 x 5 grid
    grid_ref, grid_ours = {}, {}
    for m in MASSES:
        for v in VELOCITIES:
            grid_ref[m, v] = ours.arrest(m, v, tolerance=1e-12)
            grid_ours[m, v] = ours.arrest(m, v)
    worst_ours = max(rel(grid_ours[k]["braking_distance"], grid_ref[k]["braking_distance"]) for k in grid_ref)
    gtols = [1e-9, 3e-10, 1e-10, 3e-11, 1e-11] if not args.quick else [1e-9, 1e-10]
    grid_rows = []
    for rtol in gtols:
        errs = []
        for (m, v), rf in grid_ref.items():
            r = scipy_model.simulate(P.with_(mass=m, initial_velocity=v), rtol)
            errs.append(rel(r["braking_distance"], rf["braking_distance"]))
        grid_rows.append({"rtol": rtol, "worst_distance_error": max(errs), "median_distance_error": statistics.median(errs)})
    med_ours = statistics.median(rel(grid_ours[k]["braking_distance"], grid_ref[k]["braking_distance"]) for k in grid_ref)
    res["grid"] = {"ours_worst_default": worst_ours, "ours_median_default": med_ours, "scipy": grid_rows}
    print("\n## 5 x 5 grid: braking-distance relative error against ours at rtol 1e-12\n")
    print("| implementation | rtol | worst of 25 | median of 25 |")
    print("|---|---|---|---|")
    print(f"| FMU | 1e-8 (default) | {worst_ours:.1e} | {med_ours:.1e} |")
    for g in grid_rows:
        print(f"| SciPy RK45 | {g['rtol']:.0e} | {g['worst_distance_error']:.1e} | {g['median_distance_error']:.1e} |")
    for crit, key, ours_e in (("median", "median_distance_error", med_ours), ("worst case", "worst_distance_error", worst_ours)):
        gm = next((g for g in grid_rows if g[key] <= ours_e), None)
        note = ""
        if gm is None:
            gm = grid_rows[-1]
            note = f" (not reached: SciPy's best is {gm[key]:.1e}; its tightest tolerance is used, which flatters SciPy)"
        t_gm = next((s["time_s"] for s in sweep if s["rtol"] == gm["rtol"]), None)
        if t_gm is None:
            t_gm, _ = median_time(lambda: scipy_model.simulate(P, gm["rtol"]), min_reps=3, budget=budget)
        res[f"matched_grid_{key}"] = {"rtol": gm["rtol"], "scipy_time_s": t_gm, "ratio": t_gm / t_ours, "note": note}
        print(
            f"\nmatched accuracy (grid {crit}): SciPy RK45 at rtol {gm['rtol']:.0e}{note}: "
            f"{t_gm * 1e3:.1f} ms per default arrest vs {t_ours * 1e6:.0f} µs: **{t_gm / t_ours:.0f}x**"
        )

    # ---------------------------------------------------------------- 3. through fmpy
    print("\n## The FMU through fmpy (default arrest, 0 -> 10 s)\n")
    print("| driver | step | per arrest | per step |")
    print("|---|---|---|---|")
    out_names = ["brakingDistance", "ropeForce"]
    fm = {}
    for h in (1e-2, 1e-3):
        def sim():
            return simulate_fmu(
                unzipdir, model_description=md, stop_time=T_END, output_interval=h,
                fmi_type="CoSimulation", output=out_names, validate=False,
            )
        r = sim()
        assert abs(r["brakingDistance"][-1] - ours_def["braking_distance"]) < 1e-9
        t, _ = median_time(sim, min_reps=3, budget=budget)
        fm[f"simulate_fmu_{h:g}"] = t
        n = round(T_END / h)
        print(f"| fmpy simulate_fmu (extracted once) | {h:g} s | {t * 1e3:.1f} ms | {t / n * 1e6:.2f} µs |")

    s = ours.slave
    c = s.component
    raw = s._functions["fmi2DoStep"]
    vr4 = [ours.vr[n] for n in ("brakingDistance", "ropeForce", "tramcar.velocity", "tramcar.position")]
    for h in (1e-2, 1e-3):
        n = round(T_END / h)

        def loop_wrapper():
            ours.start()
            for i in range(n):
                s.doStep(i * h, h)

        def loop_get():
            ours.start()
            for i in range(n):
                s.doStep(i * h, h)
                s.getReal(vr4)

        def loop_raw():
            ours.start()
            for i in range(n):
                raw(c, i * h, h, 1)

        for name, fn in (("FMU2Slave.doStep loop", loop_wrapper), ("FMU2Slave.doStep + getReal(4)", loop_get), ("raw ctypes fmi2DoStep loop", loop_raw)):
            t, _ = median_time(fn, min_reps=3, budget=budget)
            fm[f"{name}_{h:g}"] = t
            print(f"| {name} | {h:g} s | {t * 1e3:.1f} ms | {t / n * 1e6:.2f} µs |")
    res["fmpy"] = fm

    native, stamp = native_csv(args.native_csv)
    res["native"] = native
    if native:
        nat = float(native["do_step_1e-3_run_mean"]["ns_per_call"])
        per = fm["FMU2Slave.doStep loop_0.001"] / 1e4 * 1e9
        raw_per = fm["raw ctypes fmi2DoStep loop_0.001"] / 1e4 * 1e9
        one = float(native["do_step_0_10"]["ns_per_arrest"])
        print(
            f"\nFMU's own share of fmpy's time per doStep at 1e-3 s: native {nat:.0f} ns "
            f"(bench/fmi_native.csv, {stamp}) of {per:.0f} ns per FMU2Slave.doStep = {nat / per:.0%}; "
            f"of {raw_per:.0f} ns per raw ctypes call = {nat / raw_per:.0%}"
        )
        print(
            f"native fmi2DoStep(0, 10) {one / 1e3:.0f} µs; SciPy at matched accuracy "
            f"{matched['time_s'] * 1e3:.1f} ms: {matched['time_s'] / (one * 1e-9):.0f}x (native, separate process)"
        )
        res["fmu_share_1e-3"] = nat / per
    else:
        print("\n(no bench/fmi_native.csv: run `cargo bench --bench fmi_native` for the native per-call time)")


if __name__ == "__main__":
    main()
