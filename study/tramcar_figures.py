"""The study's figures (PNG, matplotlib Agg). Every number plotted here came out of the FMU, except
the run-up figure's closed-form lines, which its caption names as such."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

DPI = 100


def _save(fig, path: Path) -> Path:
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def distance_vs_time(series: dict, masses: Sequence[float], velocities: Sequence[float], path: Path) -> Path:
    """The paper's Figure 6 (a)-(e): braking distance against time, one panel per mass, one curve
    per velocity. `series[(m, v)]` holds the FMU's recorded time and brakingDistance."""
    n = len(masses)
    cols = 3 if n > 3 else n
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.2 * rows), squeeze=False)
    letters = "abcdefghijklmnopqrstuvwxyz"
    t_end = max(_arrest_horizon(series[(m, v)]) for m in masses for v in velocities)
    for k, m in enumerate(masses):
        ax = axes[k // cols][k % cols]
        for v in velocities:
            s = series[(m, v)]
            ax.plot(s["time"], s["brakingDistance"], label=f"{v:g} m/s")
        ax.set_title(f"({letters[k]}) {m:g} kg")
        ax.set_xlim(0, t_end)
        ax.set_xlabel("time after impact [s]")
        ax.grid(alpha=0.3)
        if k % cols == 0:
            ax.set_ylabel("braking distance [m]")
    for k in range(n, rows * cols):
        axes[k // cols][k % cols].axis("off")
    handles, labels = axes[0][0].get_legend_handles_labels()
    if rows * cols > n:  # the legend fills the first empty panel
        spare = axes[n // cols][n % cols]
        spare.legend(handles, labels, title="initial velocity", loc="center")
    else:
        axes[0][0].legend(title="initial velocity", fontsize=8, loc="center right")
    fig.suptitle("Braking distance against time (FMU brakingDistance), per tramcar mass")
    fig.tight_layout()
    return _save(fig, path)


def _arrest_horizon(s: dict) -> float:
    """A time axis that ends a little after the distance stops growing."""
    d = np.asarray(s["brakingDistance"], float)
    t = np.asarray(s["time"], float)
    final = d[-1]
    grown = np.nonzero(d < final - 1e-6 * max(final, 1e-9))[0]
    t_stop = t[grown[-1] + 1] if grown.size and grown[-1] + 1 < t.size else t[-1]
    return float(min(t[-1], 1.25 * t_stop + 0.2))


def distance_vs_velocity(grid: pd.DataFrame, path: Path) -> Path:
    """The paper's Figure 7: braking distance against velocity, one line per mass."""
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for m, row in grid.iterrows():
        ax.plot(grid.columns.astype(float), row.values, "o-", label=f"{m:g} kg")
    ax.set_xlabel("initial velocity v0 [m/s]")
    ax.set_ylabel("braking distance [m]")
    ax.set_title("Braking distance against velocity (FMU), per mass")
    ax.grid(alpha=0.3)
    ax.legend(title="tramcar mass")
    fig.tight_layout()
    return _save(fig, path)


def distance_vs_mass(grid: pd.DataFrame, path: Path) -> Path:
    """The paper's Figure 8: braking distance against mass, one line per velocity."""
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for v in grid.columns:
        ax.plot(grid.index.astype(float), grid[v].values, "s-", label=f"{float(v):g} m/s")
    ax.set_xlabel("tramcar mass m [kg]")
    ax.set_ylabel("braking distance [m]")
    ax.set_title("Braking distance against mass (FMU), per velocity")
    ax.grid(alpha=0.3)
    ax.legend(title="initial velocity")
    fig.tight_layout()
    return _save(fig, path)


def rope_force_vs_time(
    series: dict, masses: Sequence[float], velocities: Sequence[float], breaking_force: float, safety: float, path: Path,
    peaks: dict | None = None,
) -> Path:
    """Rope tension against time: every mass at the highest velocity, every velocity at the
    highest mass; the lower row zooms into the first, sharp tension peak. The curves are the FMU's
    samples at the output interval, which can miss the top of that peak; `peaks[(m, v)]` (the FMU's
    exact `peakRopeForce`) is drawn as a marker at the time of the highest sample and given in the
    legend, so that the figure agrees with the tables (the design check uses `peakRopeForce`)."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.2), sharey=True, gridspec_kw={"height_ratios": [1.15, 1]})
    v_top, m_top = max(velocities), max(masses)
    t_end = max(_arrest_horizon(series[(m, v)]) for m in masses for v in velocities)
    limit = breaking_force / safety / 1e3
    t_peak = []

    def draw(col, key, label):
        s = series[key]
        t, f = np.asarray(s["time"], float), np.asarray(s["ropeForce"], float) / 1e3
        full, zoom = axes[0][col], axes[1][col]
        (line,) = full.plot(t, f, lw=1.2)
        zoom.plot(t, f, lw=1.2, color=line.get_color(), marker=".", ms=3)
        peak = peaks.get(key) if peaks else None
        if peak is None:
            line.set_label(label)
            return
        k = int(np.argmax(f))
        t_peak.append(t[k])
        p = peak / 1e3
        over = p > limit
        for ax in (full, zoom):
            ax.plot([t[k]], [p], ls="none", marker="X" if over else "v", ms=9 if over else 7, color=line.get_color(),
                    mec="k", mew=0.7, zorder=5)
        line.set_label(f"{label}: peak {p:.1f} kN{' > limit' if over else ''}")

    for m in masses:
        draw(0, (m, v_top), f"{m:g} kg")
    for v in velocities:
        draw(1, (m_top, v), f"{v:g} m/s")
    t_zoom = max(0.1, 4.0 * max(t_peak)) if t_peak else 0.3
    for col, title in ((0, f"every mass at {v_top:g} m/s"), (1, f"every velocity at {m_top:g} kg")):
        full, zoom = axes[0][col], axes[1][col]
        for ax in (full, zoom):
            ax.axhline(limit, color="r", ls="--", lw=1, label=f"breaking force / {safety:g} = {limit:.0f} kN")
            ax.grid(alpha=0.3)
        full.set_xlim(0, t_end)
        full.set_title(title)
        full.legend(fontsize=7.5, loc="upper right")
        zoom.set_xlim(0, t_zoom)
        zoom.set_xlabel("time after impact [s]")
        zoom.set_title(f"the first {t_zoom:g} s (dots: the output samples)", fontsize=9)
    top = max([limit] + [p / 1e3 for p in (peaks or {}).values()])
    axes[0][0].set_ylim(-2, top * 1.55)  # room for the legend above the curves
    for row in axes:
        row[0].set_ylabel("tension of one braking rope [kN]")
    fig.suptitle("Braking-rope tension against time (FMU ropeForce at the output interval; "
                 "markers: the exact peakRopeForce, X above the limit)", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def runup(runs: pd.DataFrame, mass: float, path: Path) -> Path:
    """Door-arrival velocity, kinetic energy and braking distance against run-up length L."""
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
    held_all = runs["held"].to_numpy(bool)
    top_held = float(runs.loc[held_all, "brakingDistance"].max()) if held_all.any() else 10.0
    y_top = max(12.0, 1.1 * top_held)
    for angle, grp in runs.groupby("shaft_angle_deg"):
        grp = grp.sort_values("runup_length_m")
        (line,) = axes[0].plot(grp["runup_length_m"], grp["v_closed_form_m_s"], "-", label=f"{angle:g}°")
        color = line.get_color()
        axes[0].plot(grp["runup_length_m"], grp["v_fmu_m_s"], "o", color=color, mfc="none")
        axes[1].plot(grp["runup_length_m"], grp["E_closed_form_J"] / 1e3, "-", color=color)
        axes[1].plot(grp["runup_length_m"], grp["E_fmu_J"] / 1e3, "o", color=color, mfc="none")
        held = grp["held"].to_numpy(bool)
        axes[2].plot(grp["runup_length_m"][held], grp["brakingDistance"][held], "o-", color=color)
        failed = grp[~held]
        if len(failed):
            axes[2].plot(failed["runup_length_m"], np.minimum(failed["brakingDistance"], y_top), "x", color=color,
                         ms=9, mew=2)
    axes[0].set_ylabel("door-arrival velocity [m/s]")
    axes[1].set_ylabel("kinetic energy at the door [kJ]")
    axes[2].set_ylabel("braking distance after the run-up [m]")
    axes[2].axhline(10.0, color="r", ls="--", lw=1)
    axes[2].set_ylim(0, y_top * 1.05)
    for ax in axes:
        ax.set_xlabel("run-up length L [m]")
        ax.grid(alpha=0.3)
    axes[0].legend(title="shaft angle", fontsize=8)
    axes[0].set_title("lines: sqrt(2 g L s_e); circles: FMU")
    axes[1].set_title("lines: m g L s_e; circles: FMU, m v²/2")
    axes[2].set_title("FMU brakingDistance (×: not held, clipped)")
    fig.suptitle(f"Run-up from rest, {mass:g} kg car (MT933 test procedure)")
    fig.tight_layout()
    return _save(fig, path)


def design_table(design: pd.DataFrame, limits, breaking_force: float, path: Path) -> Path:
    """A coloured table, masses x velocities: green when every check passes, red otherwise, with
    the braking distance, the rope safety factor and the failed checks in each cell."""
    masses = sorted(design["mass"].unique())
    velocities = sorted(design["velocity"].unique())
    fig, ax = plt.subplots(figsize=(1.7 * len(velocities) + 1.6, 0.75 * len(masses) + 1.9))
    ax.set_xlim(0, len(velocities))
    ax.set_ylim(0, len(masses))
    ax.invert_yaxis()
    for i, m in enumerate(masses):
        for j, v in enumerate(velocities):
            row = design[(design["mass"] == m) & (design["velocity"] == v)].iloc[0]
            ok = bool(row["passes"])
            ax.add_patch(plt.Rectangle((j, i), 1, 1, color="#4daf4a" if ok else "#e41a1c", alpha=0.45 if ok else 0.55))
            failed = [
                name
                for name, flag in (("distance", row["distance_ok"]), ("rope", row["rope_ok"]), ("held", row["held"]))
                if not flag
            ]
            text = f"{row['brakingDistance']:.2f} m\nSF {row['rope_safety_factor']:.2f}"
            if failed:
                text += "\n✗ " + ", ".join(failed)
            ax.text(j + 0.5, i + 0.5, text, ha="center", va="center", fontsize=8)
    ax.set_xticks(np.arange(len(velocities)) + 0.5, [f"{v:g} m/s" for v in velocities])
    ax.set_yticks(np.arange(len(masses)) + 0.5, [f"{m:g} kg" for m in masses])
    ax.tick_params(length=0)
    ax.set_xlabel("initial velocity")
    ax.set_ylabel("tramcar mass")
    ax.set_title(
        f"Design check: {limits.distance_min:g} m ≤ S ≤ {limits.distance_max:g} m, "
        f"rope SF = {breaking_force / 1e3:g} kN / peak ≥ {limits.safety_factor:g}, car held",
        fontsize=9,
    )
    fig.tight_layout()
    return _save(fig, path)


def montecarlo(samples: pd.DataFrame, breaking_force: float, safety: float, limits, path: Path) -> Path:
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.8))
    a1.hist(samples["brakingDistance"], bins=30, color="C0", alpha=0.8)
    a1.axvline(limits.distance_max, color="r", ls="--", lw=1)
    a1.set_xlabel("braking distance [m]")
    a2.hist(samples["peakRopeForce"] / 1e3, bins=30, color="C1", alpha=0.8)
    a2.axvline(breaking_force / safety / 1e3, color="r", ls="--", lw=1)
    a2.set_xlabel("peak rope force [kN]")
    for ax in (a1, a2):
        ax.set_ylabel("samples")
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(alpha=0.3)
    fig.suptitle(f"Monte-Carlo over tolerances, {len(samples)} FMU runs (dashed: limits)")
    fig.tight_layout()
    return _save(fig, path)


def field(df: pd.DataFrame, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(5, 4.5))
    ok = df["measured_m"].notna() & df["fmu_prediction_m"].notna()
    ax.plot(df.loc[ok, "measured_m"], df.loc[ok, "fmu_prediction_m"], "o")
    hi = float(np.nanmax([df.loc[ok, "measured_m"].max(), df.loc[ok, "fmu_prediction_m"].max(), 1e-3])) * 1.1
    ax.plot([0, hi], [0, hi], "k--", lw=1)
    ax.set_xlabel("measured braking length [m]")
    ax.set_ylabel("FMU braking distance [m]")
    ax.set_title("Field comparison")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


# ---------------------------------------------------------------- the reliability study
def reliability_distributions(samples: pd.DataFrame, limits, breaking_force: float, path: Path) -> Path:
    """Histograms of the braking distance, the peak rope force and the peak deceleration of every
    sample, with the limits (dashed) and the share of samples beyond each."""
    n = len(samples)
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    panels = [
        ("brakingDistance", 1.0, "braking distance [m]", limits.braking_distance_max, ">"),
        ("peakRopeForce", 1e-3, "peak rope force [kN]", breaking_force / limits.rope_safety_factor_min / 1e3, ">"),
        ("peakDeceleration", 1.0, "peak deceleration [m/s²]", limits.peak_deceleration_max, ">"),
    ]
    for ax, (col, scale, label, limit, _) in zip(axes, panels):
        x = samples[col].to_numpy(float) * scale
        x = x[np.isfinite(x)]
        share = float(np.mean(x > limit)) if len(x) else float("nan")
        # The axis ends at the 99.9th percentile (or a little past the limit): a long, thin tail
        # (cars that run away) would squeeze the rest into a few bins. Its count is written out.
        hi = max(float(np.quantile(x, 0.999)), 1.1 * limit) if len(x) else 1.0
        lo = min(float(x.min()), limit) if len(x) else 0.0
        tail = int(np.sum(x > hi))
        ax.hist(x[x <= hi], bins=60, range=(lo, hi), color="C0", alpha=0.85)
        ax.axvline(limit, color="r", ls="--", lw=1.2)
        note = f"limit {limit:.4g}: {100 * share:.3g} % beyond"
        if tail:
            note += f"\n{tail} samples above {hi:.4g} (max {x.max():.4g}) not drawn"
        ax.set_title(note, fontsize=8, color="r")
        ax.set_xlabel(label)
        ax.set_ylabel("samples")
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(alpha=0.3)
    fig.suptitle(f"Distributions over {n} FMU runs (dashed: limits; peak rope force limit: the smallest "
                 "breaking force / safety factor)", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def convergence(conv: pd.DataFrame, texts: dict, path: Path) -> Path:
    """The running estimate of every failure probability and its confidence band against the
    number of samples (log scale)."""
    modes = list(dict.fromkeys(conv["failure_mode"]))
    fig, axes = _panel_grid(len(modes), 4.6, 3.1)
    for ax, mode in zip(axes, modes):
        c = conv[conv["failure_mode"] == mode]
        ax.fill_between(c["samples"], c["ci_low"], c["ci_high"], color="C0", alpha=0.25, lw=0, label="interval")
        ax.plot(c["samples"], c["probability"], color="C0", lw=1.4, label="estimate")
        ax.set_xscale("log")
        ax.set_ylim(bottom=0)
        last = c.iloc[-1]
        ax.set_title(f"{mode}\n{texts.get(mode, '')}\nafter {int(last['samples'])}: {last['probability']:.3g} "
                     f"[{last['ci_low']:.3g}, {last['ci_high']:.3g}]", fontsize=8)
        ax.set_xlabel("samples")
        ax.set_ylabel("probability")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="center right")
    return _finish(fig, "Convergence of the failure probabilities (band: confidence interval)", path)


def importance_bars(design: pd.DataFrame, path: Path) -> Path:
    """FORM importance factors (squared direction cosines of the design point in the standard
    space) as bars, one panel per failure mode."""
    groups = list(design.groupby("failure_mode", sort=False))
    fig, axes = _panel_grid(len(groups), 4.8, 3.2)
    for ax, (mode, t) in zip(axes, groups):
        y = np.arange(len(t))
        ax.barh(y, t["importance"], color="C0")
        ax.set_yticks(y, [p.replace("absorber.", "abs.") for p in t["input"]], fontsize=8)
        ax.set_xlim(0, 1.05)
        ax.set_title(f"{mode}\nbeta_HL = {float(t['beta_hl'].iloc[0]):.3g}", fontsize=8)
        ax.set_xlabel("importance factor")
        ax.grid(alpha=0.3, axis="x")
    return _finish(fig, "Importance factors at the design point (they add up to 1 per mode)", path)


def rare_convergence(history: pd.DataFrame, texts: dict, path: Path) -> Path:
    """Importance sampling / subset simulation: the estimate and its interval (band and whiskers)
    against the FMU runs spent (subset: after each level, per repeat)."""
    modes = list(dict.fromkeys(history["failure_mode"]))
    fig, axes = _panel_grid(len(modes), 4.6, 3.1)
    for ax, mode in zip(axes, modes):
        c = history[history["failure_mode"] == mode]
        reps = c["repeat"].fillna(1) if "repeat" in c.columns else pd.Series(1, index=c.index)
        for rep in sorted(set(reps.dropna())):
            d = c[reps == rep]
            ax.fill_between(d["runs"], d["ci_low"].clip(lower=1e-300), d["ci_high"], color="C0", alpha=0.2, lw=0)
            yerr = np.vstack([(d["probability"] - d["ci_low"]).clip(lower=0), d["ci_high"] - d["probability"]])
            ax.errorbar(d["runs"], d["probability"], yerr=yerr, color="C0", lw=1.2, marker="o", ms=2.5, capsize=2)
        ax.set_yscale("log")
        last = c.iloc[-1]
        ax.set_title(f"{mode}\n{texts.get(mode, '')}\nlast: {last['probability']:.3g} "
                     f"[{last['ci_low']:.3g}, {last['ci_high']:.3g}]", fontsize=8)
        ax.set_xlabel("FMU runs")
        ax.set_ylabel("probability")
        ax.grid(alpha=0.3, which="both")
    return _finish(fig, "Convergence (band: normal-approximation interval)", path)


def sobol_bars(sobol: pd.DataFrame, path: Path) -> Path:
    """First- and total-order Sobol indices with their intervals, one panel per envelope and
    output."""
    groups = list(sobol.groupby(["envelope", "output"], sort=False))
    fig, axes = _panel_grid(len(groups), 5.0, 3.6)
    for ax, ((env, out), t) in zip(axes, groups):
        t = t.sort_values("ST", ascending=True)
        y = np.arange(len(t))
        ax.barh(y - 0.2, t["S1"], 0.4, xerr=t["S1_conf"], label="first order S1", color="C0", capsize=2)
        ax.barh(y + 0.2, t["ST"], 0.4, xerr=t["ST_conf"], label="total order ST", color="C1", capsize=2)
        ax.set_yticks(y, [p.replace("absorber.", "abs.") for p in t["parameter"]], fontsize=8)
        ax.set_xlim(min(0.0, float((t["S1"] - t["S1_conf"]).min())) - 0.02, 1.05)
        ax.set_title(f"{out} ({env})", fontsize=9)
        ax.grid(alpha=0.3, axis="x")
        ax.set_xlabel("Sobol index")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper right", fontsize=8, ncol=2)
    return _finish(fig, "Global sensitivity (SALib Sobol; whiskers: 95 % bootstrap intervals)", path, top=0.95)


def _panel_grid(n: int, width: float, height: float, cols: int = 3):
    """A figure of n panels, `cols` to a row; the spare panels of the last row are hidden."""
    cols = min(cols, n)
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(width * cols, height * rows), squeeze=False)
    flat = [ax for row in axes for ax in row]
    for ax in flat[n:]:
        ax.axis("off")
    return fig, flat[:n]


def _finish(fig, title: str, path: Path, top: float | None = None) -> Path:
    fig.suptitle(title, fontsize=10, x=0.02 if top else 0.5, ha="left" if top else "center")
    fig.tight_layout(rect=(0, 0, 1, top) if top else None)
    return _save(fig, path)


# ---------------------------------------------------------------- the design tool (study/design.py)
_WINDOW_ROWS = [
    ("braking_distance_max", "worst braking\ndistance [m]", ("braking_distance_max", "braking_distance_min")),
    ("peak_deceleration", "worst peak\ndeceleration [m/s²]", ("peak_deceleration_max",)),
    ("rope_safety_factor", "smallest rope\nsafety factor", ("rope_safety_factor_min",)),
]


def design_window(panels: list[dict], limits: dict, xname: str, path: Path) -> Path:
    """The design window: one column per discrete choice, three rows (worst braking distance, worst
    peak deceleration, smallest rope safety factor over the envelope) against the continuous
    design variable; limits dashed red with the forbidden side tinted, the feasible band(s) green,
    the optimum a black line and star; a choice without a feasible band says so in red."""
    n = len(panels)
    cols = min(n, 3)
    groups = int(np.ceil(n / cols))
    fig, axes = plt.subplots(3 * groups, cols, figsize=(4.3 * cols if cols > 1 else 5.6, 6.6 * groups), squeeze=False, sharex="col")
    scale = 1e3 if max(abs(float(np.max(p["x"]))) for p in panels) >= 1e4 else 1.0
    unit = f" [{'k' if scale == 1e3 else ''}N]" if "Preload" in xname or "Force" in xname else ""
    for k, p in enumerate(panels):
        g, c = divmod(k, cols)
        x = p["x"] / scale
        held = p["not_held"] == 0
        for r, (key, label, names) in enumerate(_WINDOW_ROWS):
            ax = axes[3 * g + r][c]
            y = p[key]
            ax.plot(x[held], y[held], "-", color="C0", lw=1.6)
            if r == 0 and (~held).any():  # x where some car is not held: the curves mean nothing there
                edges = np.concatenate([[x[0]], (x[1:] + x[:-1]) / 2, [x[-1]]])
                for i in np.nonzero(~held)[0]:
                    for rr in range(3):
                        axes[3 * g + rr][c].axvspan(edges[i], edges[i + 1], color="0.6", alpha=0.35, lw=0,
                                                    hatch="//")
                i0, i1 = np.nonzero(~held)[0][[0, -1]]
                if edges[i1 + 1] - edges[i0] > 0.15 * (x[-1] - x[0]):
                    ax.text((edges[i0] + edges[i1 + 1]) / 2, 0.5, "car not held\nor rope out",
                            transform=ax.get_xaxis_transform(), ha="center", va="center", fontsize=7, color="0.25")
            if key == "braking_distance_max" and "braking_distance_min" in limits:
                ax.plot(x[held], p["braking_distance_min"][held], "-", color="C0", lw=1.0, alpha=0.6)
            finite = y[held & np.isfinite(y)]
            top = float(np.max(finite)) if finite.size else 1.0
            lims = [limits[nm] for nm in names if nm in limits]
            if lims:
                top = min(top, 2.2 * max(lims))
            top = max(top, 1.15 * max(lims) if lims else top)
            ax.set_ylim(0, top * 1.05)
            for nm in names:
                if nm in limits:
                    v = limits[nm]
                    ax.axhline(v, color="C3", ls="--", lw=1.2)
                    upper = nm.endswith("_max")
                    ax.text(0.99, v, f"limit {v:g} ", transform=ax.get_yaxis_transform(), ha="right",
                            va="bottom" if upper else "top", fontsize=7, color="C3")
            for a, b in p["bands"]:
                ax.axvspan(a / scale, b / scale, color="#4daf4a", alpha=0.3, lw=0)
            for nm in names:  # a strip at the foot: where this row's limit alone is met
                if nm in p.get("meets", {}):
                    ax.fill_between(x, 0, 0.05, where=p["meets"][nm], step="mid", color="#1b9e77",
                                    transform=ax.get_xaxis_transform(), lw=0)
            if r == 0:
                for xe, why, side in p.get("band_ends", []):
                    ax.annotate(f"{xe / scale:.4g}\n({why})", (xe / scale, 1.0), xycoords=("data", "axes fraction"),
                                xytext=(0, -2), textcoords="offset points", ha="right" if side == "low" else "left",
                                va="top", fontsize=6.5, color="#1a7a1a")
            if p["optimum"] is not None:
                xo = p["optimum"] / scale
                ax.axvline(xo, color="k", lw=1.0)
                at_chosen = p["chosen"] and p["chosen_x"] == p["optimum"]
                ax.plot([xo], [np.interp(xo, x, y)], "*", color="k", ms=12 if at_chosen else 8,
                        mfc="gold" if at_chosen else "k")
            if p["chosen"] and p["chosen_x"] is not None and p["chosen_x"] != p["optimum"]:
                xc = p["chosen_x"] / scale  # moved off the optimum by the reliability check
                ax.axvline(xc, color="goldenrod", lw=1.2, ls="-.")
                ax.plot([xc], [np.interp(xc, x, y)], "*", color="k", mfc="gold", ms=12)
            ax.grid(alpha=0.3)
            if c == 0:
                ax.set_ylabel(label, fontsize=8)
            if r == 0:
                status = ("CHOSEN" if p["chosen"] else "window") if p["bands"] else "EMPTY WINDOW"
                import textwrap

                title = "\n".join(textwrap.wrap(p["title"], 34))
                ax.set_title(f"{title}\n{status}", fontsize=8.5, color="k" if p["bands"] else "C3",
                             fontweight="bold" if p["chosen"] or not p["bands"] else "normal")
            if r == 2:
                ax.set_xlabel(f"{xname}{unit}", fontsize=8)
            if not p["bands"]:
                ax.set_facecolor("#fbeaea")
                if r == 1:
                    ax.text(0.5, 0.2, "no value meets\nevery limit", transform=ax.transAxes, ha="center",
                            va="center", fontsize=11, color="C3", fontweight="bold", alpha=0.8)
    for k in range(n, groups * cols):
        g, c = divmod(k, cols)
        for r in range(3):
            axes[3 * g + r][c].axis("off")
    import textwrap

    title = ("Design window, worst case over the envelope. Green band: every limit met; dark strip at a "
             "panel's foot: that row's limit alone met; red dashed: a limit; black star: the choice's optimum; "
             "gold star: the chosen design")
    return _finish(fig, "\n".join(textwrap.wrap(title, 58 * cols if cols > 1 else 75)), path,
                   top=0.95 if groups == 1 else 0.975)


def design_pareto(feasible: pd.DataFrame, limits: dict, path: Path, chosen_point=None, labels=None) -> Path:
    """Worst braking distance against worst peak deceleration of the feasible designs (one colour
    per discrete choice); the non-dominated ones (neither smaller in both) joined."""
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    if len(feasible):
        for choice, grp in feasible.groupby("choice"):
            ax.plot(grp["braking_distance_max"], grp["peak_deceleration_max"], "o", ms=4, alpha=0.6,
                    label=(labels or {}).get(choice, f"choice {choice}"))
        pts = feasible[["braking_distance_max", "peak_deceleration_max"]].to_numpy()
        order = np.lexsort((pts[:, 1], pts[:, 0]))
        front, best = [], np.inf
        for i in order:
            if pts[i, 1] < best:
                front.append(pts[i])
                best = pts[i, 1]
        front = np.array(front)
        ax.plot(front[:, 0], front[:, 1], "k-", lw=1.2, label="non-dominated")
        if chosen_point is not None:
            ax.plot(*chosen_point, "*", color="k", mfc="gold", ms=14, label="chosen")
        ax.legend(fontsize=8)
    else:
        ax.text(0.5, 0.5, "no feasible design", transform=ax.transAxes, ha="center", va="center", fontsize=13,
                color="C3")
    if "braking_distance_max" in limits:
        ax.axvline(limits["braking_distance_max"], color="C3", ls="--", lw=1)
    if "peak_deceleration_max" in limits:
        ax.axhline(limits["peak_deceleration_max"], color="C3", ls="--", lw=1)
    ax.set_xlabel("worst braking distance over the envelope [m]")
    ax.set_ylabel("worst peak deceleration [m/s²]")
    ax.set_title("Feasible designs: distance against deceleration", fontsize=10)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)
