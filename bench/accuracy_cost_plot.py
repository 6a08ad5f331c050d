"""Draw the accuracy-cost curve from bench/accuracy_cost.csv (written by
`cargo bench --bench accuracy_cost`) into out/bench/accuracy_cost.png.

    .venv/bin/python bench/accuracy_cost_plot.py [--csv FILE] [--compare FILE] [--png FILE]

(bench/run_all.sh --regenerate draws the committed bench/accuracy_cost.png.)

Left: braking-distance and peak-rope-force relative error against the tolerance, with the work
(right-hand-side evaluations, accepted steps) on a second axis. Right: error against work; where
bench/compare_results.json exists (bench/compare.py), SciPy's RK45 and DOP853 points are drawn
beside ours.
"""

import argparse
import csv
import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = Path(__file__).resolve().parent
FLOOR = 1e-16  # errors of exactly 0 (the reference itself) are drawn at the floor


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--csv", default=str(HERE / "accuracy_cost.csv"))
    ap.add_argument("--compare", default=str(HERE / "compare_results.json"), help="bench/compare.py's results")
    ap.add_argument("--png", default=str(HERE.parent / "out" / "bench" / "accuracy_cost.png"))
    args = ap.parse_args()
    with open(args.csv) as f:
        rows = [r for r in csv.DictReader(f) if r["scenario"] == "default"]
    rows = [r for r in rows if float(r["rtol"]) >= 1e-12]
    rtol = [float(r["rtol"]) for r in rows]
    e_d = [max(float(r["distance_rel_error"]), FLOOR) for r in rows]
    e_f = [max(float(r["rope_force_rel_error"]), FLOOR) for r in rows]
    rhs = [int(r["rhs_evaluations"]) for r in rows]
    steps = [int(r["accepted_steps"]) for r in rows]
    events = {int(r["events"]) for r in rows}
    us = [float(r["median_ns_per_arrest"]) / 1e3 for r in rows]

    def decade(t):
        return abs(math.log10(t) - round(math.log10(t))) < 1e-6

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(13, 5.2))
    # Left: error against tolerance; the work on a second axis; one legend outside the markers.
    h1 = a1.loglog(rtol, e_d, "o-", label="braking distance error")
    h2 = a1.loglog(rtol, e_f, "s--", label="peak rope force error")
    a1.axvline(1e-8, color="grey", lw=0.8, ls=":")
    a1.set_xlabel("relative tolerance rtol")
    a1.set_ylabel("relative error vs. rtol 1e-14 run")
    a1.invert_xaxis()
    a1.set_ylim(top=max(e_d + e_f) * 30)  # room for the legend above the curves
    a1.grid(True, which="major", alpha=0.3)
    a1.set_ylim(bottom=min(e_d + e_f) / 8)
    a1.annotate("default rtol 1e-8", (1e-8, min(e_d + e_f) / 4), color="grey", fontsize=8, ha="center",
                bbox={"fc": "white", "ec": "none", "alpha": 0.9})
    w = a1.twinx()
    h3 = w.loglog(rtol, rhs, "^:", color="tab:green", label="rhs evaluations (right axis)")
    h4 = w.loglog(rtol, steps, "v:", color="tab:red", label="accepted steps (right axis)")
    w.set_ylabel("work per arrest")
    w.set_ylim(min(steps) / 3, max(rhs) * 3)
    handles = h1 + h2 + h3 + h4
    a1.legend(handles, [h.get_label() for h in handles], loc="upper left", fontsize=7.5, ncol=2, framealpha=0.95)
    ev = ", ".join(str(e) for e in sorted(events))
    a1.set_title(f"Default arrest 0 -> 10 s (events located: {ev} at every rtol)", fontsize=9)

    # Right: error against work; labels only at the decades, placed away from the other curves.
    a2.loglog(rhs, e_d, "o-", label="ours (FMU): braking distance")
    # Our decades sit close together: their labels go in two staggered rows under the curve, each
    # tied to its point by a thin line.
    base = min(e_d) / 30
    k = 0
    for x, y, t, u in zip(rhs, e_d, rtol, us):
        if decade(t):
            a2.annotate(f"{t:.0e}\n{u:.0f} µs", (x, y), xytext=(x, base / (8 if k % 2 else 1)), fontsize=6.5,
                        ha="center", va="top", color="tab:blue",
                        arrowprops={"arrowstyle": "-", "color": "tab:blue", "lw": 0.4, "alpha": 0.6})
            k += 1
    cmp_path = Path(args.compare)
    if cmp_path.exists():
        with open(cmp_path) as f:
            cmp = json.load(f)
        sw = cmp.get("scipy_sweep_default", [])
        if sw:
            a2.loglog([s["nfev"] for s in sw], [max(s["distance_error"], FLOOR) for s in sw], "d-",
                      color="tab:purple", label="SciPy RK45: braking distance")
            for i, s in enumerate(sw):
                if decade(s["rtol"]):
                    # above the point, unless the curve rises after it
                    rises = i + 1 < len(sw) and sw[i + 1]["distance_error"] > s["distance_error"]
                    a2.annotate(f"{s['rtol']:.0e}: {s['time_s'] * 1e3:.0f} ms",
                                (s["nfev"], max(s["distance_error"], FLOOR)), fontsize=6.5, color="tab:purple",
                                textcoords="offset points", xytext=(6, -5 if rises else 4), ha="left",
                                va="top" if rises else "bottom")
        sw8 = cmp.get("scipy_dop853_sweep_default", [])
        if sw8:
            a2.loglog([s["nfev"] for s in sw8], [max(s["distance_error"], FLOOR) for s in sw8], "x--",
                      color="tab:brown", label="SciPy DOP853: braking distance")
    a2.set_xlabel("right-hand-side evaluations per arrest")
    a2.set_ylabel("braking-distance relative error")
    # room for the two rows of labels below, the top label and the rightmost label
    a2.set_ylim(min(e_d) / 2000, a2.get_ylim()[1] * 10)
    a2.set_xlim(right=a2.get_xlim()[1] * 1.5)
    a2.grid(True, which="major", alpha=0.3)
    a2.legend(fontsize=8, loc="lower right", framealpha=0.95)
    a2.set_title("Error against work (labels: rtol and median time per arrest)", fontsize=9)
    fig.tight_layout()
    out = Path(args.png)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
