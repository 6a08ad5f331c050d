#!/usr/bin/env python3
"""Size the arrester: from a shaft and a fleet of cars (the envelope) to the absorber settings that
meet every limit for every car, with the margins, all through TramcarBrake.fmu's fast path.

    python study/design.py --config study/design_example.toml --out out/design
                           [--workers N] [--scheduler ADDRESS] [--no-progress] [--no-figures]
                           [--fmu PATH] [--exhaustive POINTS]

Writes DIR/best.toml, DIR/designs.csv, DIR/window.png, DIR/pareto.png, DIR/report.md,
DIR/summary.json (and DIR/reliability/ with a [reliability] section). See study/README.md.

Method: the discrete choices (lists, the [[ropes]] catalogue) are enumerated. One continuous
variable is scanned on a grid, the ends of each feasible band are located with SciPy's `brentq` on
the smallest limit margin, and the objective is minimised inside each band with SciPy's
`minimize_scalar` (bounded); two or more continuous variables go to SciPy's
`differential_evolution` with the margins as a penalty. No monotonicity is assumed.
"""

from __future__ import annotations

import argparse
import hashlib
import itertools
import json
import math
import sys
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

import reliability  # noqa: E402
import tramcar_reliability as rel  # noqa: E402
from tramcar_runs import FAST_OUTPUTS, run_final, start_values_of  # noqa: E402

from reliability import DEFAULT_FMU, FLOAT, REPO  # noqa: E402  (the same FMU and number format)
ROPE = "rope"  # the discrete design variable of a [[ropes]] catalogue
ROPE_KEYS = ("rope.axialStiffness", "rope.breakingForce", "rope.linearDensity")
# limit name -> (the per-car quantity, "max" limit or "min" limit, unit, text of the quantity)
LIMITS = {
    "braking_distance_max": ("braking_distance", "max", "m", "brakingDistance"),
    "braking_distance_min": ("braking_distance", "min", "m", "brakingDistance"),
    "peak_deceleration_max": ("peak_deceleration", "max", "m/s²", "peakDeceleration"),
    "rope_safety_factor_min": ("rope_safety_factor", "min", "", "rope.breakingForce / peakRopeForce"),
    "plate_temperature_rise_max": ("plate_temperature_rise", "max", "K", "plate temperature rise"),
}
RESERVE = "reserve"  # pseudo-limit: a car not arrested, or a rope broken or run out, always fails
METHODS = ("mc", "form", "sorm", "is", "subset")


# ---------------------------------------------------------------- the config
@dataclass
class Axis:
    name: str
    values: np.ndarray
    spec: object  # the config entry (a list or {low, high, points})


@dataclass
class DesignConfig:
    envelope: list[Axis]
    discrete: dict  # name -> list of values (ROPE: list of row dicts)
    continuous: dict  # name -> (low, high)
    parameters: dict
    limits: dict  # limit name -> value
    objective: str
    sense: str  # "minimize" | "maximize"
    reliability: dict | None = None
    stop_time: float = 10.0
    scan_points: int = 17
    xtol: float = 1e-6  # of the continuous range, for brentq / minimize_scalar
    pool_min: int = 4000  # batches with fewer runs go in this process (a pool costs ~1 s to start)
    max_fallbacks: int = 20
    raw: dict = field(default_factory=dict)


def _axis_values(section: str, name: str, spec) -> np.ndarray:
    if isinstance(spec, dict):
        unknown = set(spec) - {"low", "high", "points"}
        if unknown or not {"low", "high", "points"} <= set(spec):
            raise ValueError(f"[{section}] {name}: a range needs low, high and points")
        lo, hi, n = float(spec["low"]), float(spec["high"]), int(spec["points"])
        if n < 1 or hi < lo or (n == 1 and hi != lo):
            raise ValueError(f"[{section}] {name}: needs low <= high and points >= 1")
        return np.linspace(lo, hi, n)
    if isinstance(spec, (list, tuple)) and spec:
        return np.array([float(v) for v in spec])
    if isinstance(spec, (int, float)):
        return np.array([float(spec)])
    raise ValueError(f"[{section}] {name}: give a list of values or {{low, high, points}}")


def load_config(path, nominal: dict) -> DesignConfig:
    """Read a TOML (or JSON) design config; `nominal` is the FMU's start values."""
    path = Path(path)
    raw = json.loads(path.read_text()) if path.suffix == ".json" else tomllib.loads(path.read_text())
    return config_from_dict(raw, nominal)


def config_from_dict(raw: dict, nominal: dict) -> DesignConfig:
    known = {"envelope", "design", "ropes", "parameters", "limits", "objective", "reliability", "run"}
    unknown = set(raw) - known
    if unknown:
        raise ValueError(f"unknown config sections: {', '.join(sorted(unknown))}")

    def param(section, name, allow_runup=False):
        if name in nominal or (allow_runup and name == rel.RUNUP):
            return
        raise ValueError(f"[{section}] {name} is not a parameter of the FMU" + (f" (nor {rel.RUNUP})" if allow_runup
                                                                                   else ""))

    envelope = []
    for name, spec in raw.get("envelope", {}).items():
        param("envelope", name, allow_runup=True)
        envelope.append(Axis(name, _axis_values("envelope", name, spec), spec))
    names = {a.name for a in envelope}
    if rel.RUNUP in names and names & {"tramcar.initialVelocity", "tramcar.startPosition"}:
        raise ValueError(f"[envelope] {rel.RUNUP} sets tramcar.startPosition and tramcar.initialVelocity: "
                         "do not vary them too")
    discrete, continuous = {}, {}
    for name, spec in raw.get("design", {}).items():
        param("design", name)
        if name in names:
            raise ValueError(f"[design] {name} is also an [envelope] axis")
        if isinstance(spec, dict):
            if set(spec) != {"low", "high"} or not float(spec["low"]) < float(spec["high"]):
                raise ValueError(f"[design] {name}: a continuous variable needs low < high (and nothing else)")
            if isinstance(nominal[name], int):
                raise ValueError(f"[design] {name} is an Integer parameter: give a list of values")
            continuous[name] = (float(spec["low"]), float(spec["high"]))
        elif isinstance(spec, list) and spec:
            if isinstance(nominal[name], int) and any(float(v) != int(v) for v in spec):
                raise ValueError(f"[design] {name} is an Integer parameter: give integral values")
            discrete[name] = [float(v) for v in spec]
        else:
            raise ValueError(f"[design] {name}: give a list (discrete choices) or {{low, high}} (continuous)")
    ropes = raw.get("ropes", [])
    if ropes:
        rows = []
        for i, row in enumerate(ropes):
            if "name" not in row:
                raise ValueError(f"[[ropes]] row {i + 1} needs a name")
            # in the catalogue's own order (a set's order would change with PYTHONHASHSEED, and
            # with it the columns of designs.csv and the lines of best.toml)
            extra = [k for k in row if k != "name"]
            for k in extra:
                param("ropes", k)
                if k in discrete or k in continuous:
                    raise ValueError(f"[[ropes]] sets {k}, which [design] varies too")
            rows.append({"name": str(row["name"]), **{k: float(row[k]) for k in extra}})
        discrete[ROPE] = rows
    if not discrete and not continuous:
        raise ValueError("[design] is empty: nothing to choose")
    params = {k: float(v) for k, v in raw.get("parameters", {}).items()}
    for k in params:
        param("parameters", k)
    lim = {k: float(v) for k, v in raw.get("limits", {}).items()}
    bad = set(lim) - set(LIMITS)
    if bad:
        raise ValueError(f"unknown [limits]: {', '.join(sorted(bad))} (known: {', '.join(LIMITS)})")
    obj = raw.get("objective", {"minimize": "peakDeceleration"})
    if len(obj) != 1 or next(iter(obj)) not in ("minimize", "maximize"):
        raise ValueError('[objective] needs exactly one of minimize = "<output>" or maximize = "<output>"')
    sense, output = next(iter(obj.items()))
    if output not in FAST_OUTPUTS:
        raise ValueError(f"[objective] {output!r} is not an output of the fast path ({', '.join(FAST_OUTPUTS)})")
    run = raw.get("run", {})
    unknown = set(run) - {"stop_time", "scan_points", "pool_min"}
    if unknown:
        raise ValueError(f"unknown [run] keys: {', '.join(sorted(unknown))} (stop_time, scan_points, pool_min)")
    cfg = DesignConfig(envelope=envelope, discrete=discrete, continuous=continuous, parameters=params, limits=lim,
                       objective=output, sense=sense, reliability=raw.get("reliability"),
                       stop_time=float(run.get("stop_time", 10.0)), scan_points=int(run.get("scan_points", 17)),
                       pool_min=int(run.get("pool_min", 4000)), raw=raw)
    if cfg.scan_points < 3:
        raise ValueError("[run] scan_points must be >= 3")
    if cfg.reliability is not None:
        r = cfg.reliability
        unknown = set(r) - {"distributions", "p_max", "method", "samples", "seed", "criterion", "confidence",
                            "runs_max", "cov_target"}
        if unknown:
            raise ValueError(f"unknown [reliability] keys: {', '.join(sorted(unknown))}")
        if "p_max" not in r or not 0 < float(r["p_max"]) < 1:
            raise ValueError("[reliability] needs p_max in (0, 1)")
        if r.get("method", "mc") not in METHODS:
            raise ValueError(f"[reliability] method must be one of {', '.join(METHODS)}")
        if r.get("criterion", "ci_high") not in ("ci_high", "estimate"):
            raise ValueError('[reliability] criterion is "ci_high" (the upper confidence bound) or "estimate"')
        # The distributions are checked now (against the FMU's parameters), not after the search.
        rel.config_from_dict({"distributions": r.get("distributions", {}), "parameters": params}, nominal)
    return cfg


def refined(axis: Axis, nominal: dict) -> np.ndarray:
    """The finer envelope's axis: twice the points of a continuous axis (a Real parameter or the
    run-up length) over the same span, with the given values kept; the ends are the corners."""
    if axis.name != rel.RUNUP and isinstance(nominal.get(axis.name), int):
        return axis.values
    lo, hi = float(axis.values.min()), float(axis.values.max())
    if lo == hi:
        return axis.values
    return np.unique(np.concatenate([axis.values, np.linspace(lo, hi, 2 * len(axis.values))]))


def cars_of(axes: list[tuple[str, np.ndarray]]) -> pd.DataFrame:
    """The envelope's grid: one row per car (every combination of the axes' values)."""
    if not axes:
        return pd.DataFrame(index=[0])
    grid = list(itertools.product(*[v for _, v in axes]))
    return pd.DataFrame(grid, columns=[n for n, _ in axes])


def car_text(car: dict) -> str:
    short = {"tramcar.mass": ("m", "kg"), "tramcar.initialVelocity": ("v0", "m/s"), rel.RUNUP: ("L", "m"),
             "shaft.angle": ("α", "°")}
    parts = []
    for k, v in car.items():
        s, u = short.get(k, (k, ""))
        parts.append(f"{s} = {v:g} {u}".rstrip())
    return ", ".join(parts) if parts else "the one car"


# ---------------------------------------------------------------- evaluating designs
class Evaluator:
    """Worst case of every limited output over a set of cars, for batches of designs, through
    run_final (one row per design and car). Designs are dicts of FMU parameter -> value."""

    def __init__(self, cfg: DesignConfig, nominal: dict, fmu: Path, run_kw: dict):
        self.cfg, self.nominal, self.fmu, self.run_kw = cfg, nominal, fmu, run_kw
        self.runs = 0
        self.reliability_runs = 0  # of them, in reliability.py's checks
        self.calls = 0
        self.rows: list[dict] = []  # every design evaluated (designs.csv)
        self._cache: dict = {}

    def evaluate(self, designs: list[dict], cars: pd.DataFrame, tag: str, meta: list[dict] | None = None,
                 desc: str = "design runs") -> list[dict]:
        key_cars = (tag, len(cars))
        todo = [i for i, d in enumerate(designs) if (key_cars, tuple(sorted(d.items()))) not in self._cache]
        if todo:
            n_cars = len(cars)
            inputs = pd.concat([cars.assign(**designs[i]) for i in todo], ignore_index=True)
            names, values, stops = reliability.cases(
                rel.Config(distributions={}, specs={}, parameters=self.cfg.parameters, stop_time=self.cfg.stop_time),
                inputs, self.nominal)
            n = len(values)
            kw = dict(self.run_kw)
            if n < self.cfg.pool_min:  # a pool or a Dask client costs more than these runs
                kw.update(workers=1, scheduler=None)
            res = run_final(self.fmu, names, values, stops, desc=desc, **kw)
            self.runs += n
            self.calls += 1
            full = {k: values[:, j] for j, k in enumerate(names)}
            for b, i in enumerate(todo):
                sl = slice(b * n_cars, (b + 1) * n_cars)
                stats = self._worst(res.iloc[sl].reset_index(drop=True), {k: v[sl] for k, v in full.items()}, cars)
                self._cache[(key_cars, tuple(sorted(designs[i].items())))] = stats
        out = []
        for i, d in enumerate(designs):
            s = self._cache[(key_cars, tuple(sorted(d.items())))]
            out.append(s)
            if i in todo:
                self.rows.append({"envelope": tag, **(meta[i] if meta else {}), **d, **s["row"]})
        return out

    def _value(self, name, cols, n):
        if name in cols:
            return np.asarray(cols[name], dtype=float)
        return np.full(n, float(self.nominal[name]))

    def _worst(self, res: pd.DataFrame, cols: dict, cars: pd.DataFrame) -> dict:
        cfg = self.cfg
        n = len(res)
        per_car = {
            "braking_distance": res["brakingDistance"].to_numpy(),
            "peak_deceleration": res["peakDeceleration"].to_numpy(),
            "rope_safety_factor": self._value("rope.breakingForce", cols, n) / res["peakRopeForce"].to_numpy(),
            "plate_temperature_rise": res["absorber.plateTemperature"].to_numpy()
            - self._value("absorber.ambientTemperature", cols, n),
        }
        reserve_fail = (~res["arrested"].to_numpy()) | res["rope.broken"].to_numpy() | res["rope.exhausted"].to_numpy()
        obj = res[cfg.objective].to_numpy()
        j_obj = int(np.argmax(obj) if cfg.sense == "minimize" else np.argmin(obj))
        row = {"objective": float(obj[j_obj]), "objective_car": car_text(cars.iloc[j_obj].to_dict())}
        margins, worst = {}, {}
        for q, x in per_car.items():
            jmax, jmin = int(np.argmax(x)), int(np.argmin(x))
            row[f"{q}_max"], row[f"{q}_max_car"] = float(x[jmax]), car_text(cars.iloc[jmax].to_dict())
            row[f"{q}_min"], row[f"{q}_min_car"] = float(x[jmin]), car_text(cars.iloc[jmin].to_dict())
        for name, limit in cfg.limits.items():
            q, kind, _, _ = LIMITS[name]
            x = per_car[q]
            j = int(np.argmax(x) if kind == "max" else np.argmin(x))
            margin = (limit - x[j]) if kind == "max" else (x[j] - limit)
            margins[name] = float(margin / abs(limit)) if limit else float(margin)
            worst[name] = {"value": float(x[j]), "car": cars.iloc[j].to_dict(), "margin": float(margin),
                           "failing_cars": int(np.sum((x > limit) if kind == "max" else (x < limit)))}
            row[f"margin_{name}"] = float(margin)
        fails = int(reserve_fail.sum())
        margins[RESERVE] = -fails / n if fails else math.inf
        j = int(np.argmax(reserve_fail))
        worst[RESERVE] = {"value": fails, "car": cars.iloc[j].to_dict(), "margin": -fails, "failing_cars": fails}
        row["cars_not_held_or_rope_out"] = fails
        row["cars_not_held_or_rope_out_car"] = car_text(cars.iloc[j].to_dict()) if fails else ""
        g = min(margins.values()) if margins else math.inf
        binding = min(margins, key=margins.get) if margins else ""
        row["min_relative_margin"] = g if math.isfinite(g) else np.nan
        row["binding_limit"] = binding if math.isfinite(g) else ""
        row["feasible"] = bool(g >= 0)
        # the car that binds: the worst car of the binding limit
        bind_car = worst[binding]["car"] if binding else {}
        return {"g": g, "feasible": g >= 0, "objective": row["objective"], "margins": margins, "worst": worst,
                "binding": binding, "binding_car": bind_car, "row": row, "per_car": per_car,
                "reserve_fail": reserve_fail}


# ---------------------------------------------------------------- the search
def combos(cfg: DesignConfig) -> list[dict]:
    """Every combination of the discrete choices: {name: value} (ROPE: the row dict)."""
    names = list(cfg.discrete)
    return [dict(zip(names, vals)) for vals in itertools.product(*[cfg.discrete[n] for n in names])] or [{}]


def params_of(combo: dict, x: dict) -> dict:
    """FMU parameters of a design: the discrete choices (a rope row expanded) and the continuous values."""
    out = {}
    for k, v in combo.items():
        if k == ROPE:
            out.update({kk: vv for kk, vv in v.items() if kk != "name"})
        else:
            out[k] = v
    out.update(x)
    return out


def combo_text(combo: dict) -> str:
    return ", ".join(f"{k} = {v['name'] if k == ROPE else f'{v:g}'}" for k, v in combo.items()) or "the one choice"


SHORT_NAMES = {"absorber.count": ("absorbers", ""), "rope.freeLength": ("free rope", " m"),
               "absorber.frictionSurfaces": ("friction surfaces", ""), ROPE: ("rope", "")}


def combo_short(combo: dict) -> str:
    """A short label of a choice for figures: "4 absorbers, free rope 25 m, rope 18 mm"."""
    parts = []
    for k, v in combo.items():
        name, unit = SHORT_NAMES.get(k, (k, ""))
        if k == "absorber.count":
            parts.append(f"{v:g} absorbers")
        elif k == ROPE:
            parts.append(f"rope {v['name']}")
        else:
            parts.append(f"{name} {v:g}{unit}")
    return ", ".join(parts) or "the one choice"


def _meta(ci: int, combo: dict, stage: str) -> dict:
    m = {"choice": ci, "stage": stage}
    if ROPE in combo:
        m[ROPE] = combo[ROPE]["name"]
    return m


def _better(cfg, a: float, b: float) -> bool:
    return a < b if cfg.sense == "minimize" else a > b


def search_1d(ev: Evaluator, cfg: DesignConfig, combo: dict, ci: int, cars, tag, scan=None) -> dict:
    """One continuous variable x: the scan, the feasible bands (ends by brentq on the smallest
    margin), the best objective within each band (minimize_scalar, bounded). Returns the scan,
    the bands and the candidate designs (feasible, best first)."""
    from scipy.optimize import brentq, minimize_scalar

    (name, (lo, hi)), = cfg.continuous.items()
    xtol = cfg.xtol * (hi - lo)
    meta = _meta(ci, combo, "scan")
    if scan is None:
        xs = np.linspace(lo, hi, cfg.scan_points)
        stats = ev.evaluate([params_of(combo, {name: float(x)}) for x in xs], cars, tag, [meta] * len(xs))
        scan = (xs, stats)
    xs, stats = scan
    refine_meta = [_meta(ci, combo, "refine")]

    def at(x):
        return ev.evaluate([params_of(combo, {name: float(x)})], cars, tag, refine_meta)[0]

    def g(x):
        v = at(x)["g"]
        return v if math.isfinite(v) else 1.0

    feas = [s["feasible"] for s in stats]
    bands = []
    # A band narrower than the scan step: the best margin between two infeasible scan points.
    if not any(feas):
        k = int(np.argmax([s["g"] for s in stats]))
        a, b = xs[max(k - 1, 0)], xs[min(k + 1, len(xs) - 1)]
        r = minimize_scalar(lambda x: -g(x), bounds=(a, b), method="bounded", options={"xatol": xtol})
        if at(r.x)["feasible"]:
            feas_x = float(r.x)
            k = int(np.searchsorted(xs, feas_x))
            xs = np.insert(xs, k, feas_x)
            stats = stats[:k] + [at(feas_x)] + stats[k:]
            feas = [s["feasible"] for s in stats]
    k = 0
    while k < len(xs):
        if not feas[k]:
            k += 1
            continue
        j = k
        while j + 1 < len(xs) and feas[j + 1]:
            j += 1
        ends = []
        for inner, outer in ((k, k - 1), (j, j + 1)):
            if 0 <= outer < len(xs):
                r = brentq(g, xs[outer], xs[inner], xtol=xtol, full_output=False)
                # the feasible side of the root, within xtol
                cand = [r, r + np.sign(xs[inner] - xs[outer]) * xtol, xs[inner]]
                ends.append(next(float(c) for c in cand if at(c)["feasible"]))
            else:
                ends.append(float(xs[inner]))
        bands.append((min(ends), max(ends)))
        k = j + 1
    candidates = []
    for a, b in bands:
        pts = [a, b] + [float(x) for x, f in zip(xs, feas) if f and a <= x <= b]
        if b > a:
            sign = 1.0 if cfg.sense == "minimize" else -1.0

            def f(x):
                s = at(x)
                return sign * s["objective"] if s["feasible"] else math.inf

            r = minimize_scalar(f, bounds=(a, b), method="bounded", options={"xatol": xtol})
            pts.append(float(r.x))
        for x in pts:
            s = at(x)
            if s["feasible"]:
                candidates.append({"combo": combo, "choice": ci, "x": {name: float(x)}, "stats": s})
    candidates.sort(key=lambda c: c["stats"]["objective"], reverse=cfg.sense == "maximize")
    return {"xs": xs, "stats": stats, "bands": bands, "candidates": _unique(candidates, cfg)}


def _unique(cands, cfg=None):
    """The candidates without near-repeats (closer than 1e-4 of each continuous range: a band's
    end and the optimiser's result are often the same design)."""
    span = {k: (hi - lo) for k, (lo, hi) in cfg.continuous.items()} if cfg else {}
    out = []
    for c in cands:
        if not any(all(abs(c["x"][k] - o["x"][k]) <= 1e-4 * span.get(k, abs(o["x"][k]) or 1.0) for k in c["x"])
                   for o in out if o["combo"] == c["combo"]):
            out.append(c)
    return out


def search_nd(ev: Evaluator, cfg: DesignConfig, combo: dict, ci: int, cars, tag) -> dict:
    """Two or more continuous variables: SciPy's differential_evolution on the objective, with the
    smallest relative margin as a penalty (infeasible designs score worse than any feasible one);
    the population is evaluated in one batch per generation."""
    from scipy.optimize import differential_evolution

    names = list(cfg.continuous)
    bounds = [cfg.continuous[n] for n in names]
    sign = 1.0 if cfg.sense == "minimize" else -1.0
    meta = _meta(ci, combo, "evolution")

    def f(X):
        X = np.atleast_2d(X.T) if X.ndim == 2 else np.atleast_2d(X)
        stats = ev.evaluate([params_of(combo, dict(zip(names, map(float, x)))) for x in X], cars, tag,
                            [meta] * len(X))
        out = []
        for s in stats:
            if s["feasible"]:
                out.append(sign * s["objective"])
            else:
                out.append(1e12 * (1.0 + min(1.0, -s["g"] if math.isfinite(s["g"]) else 1.0)))
        return np.array(out)

    differential_evolution(f, bounds, vectorized=True, updating="deferred", popsize=10, maxiter=60, tol=1e-6,
                           seed=2016, polish=False)
    cands = []
    for key, s in list(ev._cache.items()):
        if key[0][0] != tag or not s["feasible"]:
            continue
        d = dict(key[1])
        if all(d.get(k) == v for k, v in params_of(combo, {}).items()):
            cands.append({"combo": combo, "choice": ci, "x": {n: d[n] for n in names}, "stats": s})
    cands.sort(key=lambda c: c["stats"]["objective"], reverse=cfg.sense == "maximize")
    return {"xs": None, "stats": None, "bands": [], "candidates": _unique(cands, cfg)}


def search_combo(ev, cfg, combo, ci, cars, tag, scan=None) -> dict:
    if len(cfg.continuous) == 1:
        return search_1d(ev, cfg, combo, ci, cars, tag, scan)
    if len(cfg.continuous) > 1:
        return search_nd(ev, cfg, combo, ci, cars, tag)
    s = ev.evaluate([params_of(combo, {})], cars, tag, [_meta(ci, combo, "choice")])[0]
    cands = [{"combo": combo, "choice": ci, "x": {}, "stats": s}] if s["feasible"] else []
    return {"xs": None, "stats": [s], "bands": [], "candidates": cands}


# ---------------------------------------------------------------- reliability
def check_reliability(cfg: DesignConfig, design: dict, car: dict, out: Path, fmu: Path, run_kw: dict,
                      label: str, figures: bool = True) -> dict:
    """P(any failure) of `design` at the car `car`, with the config's [reliability] distributions
    scattered about them, through reliability.py (its config, its run, its report in `out`)."""
    r = cfg.reliability
    method = r.get("method", "mc")
    params = {**cfg.parameters, **design}
    stop = cfg.stop_time
    car = dict(car)
    if rel.RUNUP in car:  # the run-up of the worst car, as reliability.py's cases() turns it into parameters
        L = car.pop(rel.RUNUP)
        names, values, stops = reliability.cases(
            rel.Config(distributions={}, specs={}, parameters=params, stop_time=cfg.stop_time),
            pd.DataFrame({rel.RUNUP: [L]}), start_values_of(fmu))
        params.update({"tramcar.startPosition": -L, "tramcar.initialVelocity": 0.0})
        stop = float(stops[0])
    params.update(car)
    lim = cfg.limits
    raw = {"parameters": params, "distributions": r.get("distributions", {}),
           "limits": {"braking_distance_max": lim.get("braking_distance_max", 1e300),
                      "peak_deceleration_max": lim.get("peak_deceleration_max", 1e300),
                      "rope_safety_factor_min": lim.get("rope_safety_factor_min", 0.0)},
           "failure_modes": {},
           "run": {"stop_time": stop, "confidence": float(r.get("confidence", 0.95))}}
    if "braking_distance_min" in lim:
        raw["failure_modes"]["braking_distance_below_limit"] = {"output": "brakingDistance",
                                                                "below": lim["braking_distance_min"]}
    if "plate_temperature_rise_max" in lim:
        amb = params.get("absorber.ambientTemperature", start_values_of(fmu)["absorber.ambientTemperature"])
        raw["failure_modes"]["plate_temperature_above_limit"] = {"output": "absorber.plateTemperature",
                                                                 "above": amb + lim["plate_temperature_rise_max"]}
    out.mkdir(parents=True, exist_ok=True)
    config_path = out / "config.json"
    config_path.write_text(json.dumps(raw, indent=2) + "\n")
    argv = ["--config", str(config_path), "--samples", str(int(r.get("samples", 2000))), "--out", str(out),
            "--seed", str(int(r.get("seed", 2016))), "--workers", str(run_kw["workers"]), "--fmu", str(fmu)]
    if run_kw.get("scheduler"):
        argv += ["--scheduler", run_kw["scheduler"]]
    if not run_kw.get("progress", True):
        argv.append("--no-progress")
    if not (figures and {"braking_distance_max", "peak_deceleration_max", "rope_safety_factor_min"} <= set(lim)):
        argv.append("--no-figures")  # reliability.py's histograms draw all three limits
    if method != "mc":  # reliability.py's small-probability methods (OpenTURNS): FORM, SORM, is, subset
        argv += ["--method", method, "--runs-max", str(int(r.get("runs_max", 20_000))),
                 "--cov-target", str(float(r.get("cov_target", 0.1)))]
    res = reliability.run(reliability.parse_args(argv))
    p = res["probabilities"].set_index("failure_mode").loc["any_failure"]
    crit = r.get("criterion", "ci_high")
    value = float(p["ci_high"] if crit == "ci_high" else p["probability"])
    # A method that gave no number (a search that did not converge) cannot pass the check.
    passes = math.isfinite(value) and value <= float(r["p_max"])
    return {"label": label, "probability": float(p["probability"]), "ci_low": float(p["ci_low"]),
            "ci_high": float(p["ci_high"]), "criterion": crit, "p_max": float(r["p_max"]),
            "passes": passes, "samples": int(r.get("samples", 2000)), "method": method,
            "dir": str(out), "car": car}


# ---------------------------------------------------------------- infeasibility
def limit_range(ev: Evaluator, cfg: DesignConfig, combo: dict, ci: int, name: str, xs: np.ndarray,
                mask: np.ndarray, limit: str, cars) -> list[float]:
    """Where one limit alone is met along the continuous variable: from its first to its last scan
    point that meets it, each end moved to the limit's own crossing (brentq on its margin) when the
    neighbouring scan point does not meet it."""
    from scipy.optimize import brentq

    xtol = cfg.xtol * (xs[-1] - xs[0])
    meta = [_meta(ci, combo, "refine")]

    def m(x):
        v = ev.evaluate([params_of(combo, {name: float(x)})], cars, "coarse", meta)[0]["margins"][limit]
        return v if math.isfinite(v) else 1.0

    idx = np.nonzero(mask)[0]
    lo_k, hi_k = int(idx[0]), int(idx[-1])
    lo = brentq(m, xs[lo_k - 1], xs[lo_k], xtol=xtol) if lo_k > 0 else float(xs[0])
    hi = brentq(m, xs[hi_k], xs[hi_k + 1], xtol=xtol) if hi_k < len(xs) - 1 else float(xs[-1])
    return [float(lo), float(hi)]


def conflicts(cfg: DesignConfig, results: list[dict]) -> list[dict]:
    """Limits that no design meets together: for each discrete choice, the scan's designs that
    meet each limit alone; two limits conflict when each is met somewhere but never both at once.
    A limit met nowhere is reported alone. The cars are the worst cars of each limit at the
    design of the choice that violates the pair least."""
    found = []
    for res in results:
        stats = res["stats"] or []
        if not stats or any(s["feasible"] for s in stats):
            continue
        names = [n for n in list(cfg.limits) + [RESERVE]]
        meets = {n: np.array([s["margins"][n] >= 0 for s in stats]) for n in names}
        for n in names:
            if not meets[n].any():
                k = int(np.argmax([s["margins"][n] for s in stats]))
                found.append({"choice": res["choice"], "combo": combo_text(res["combo"]), "limits": [n],
                              "design": res["x_of"](k),
                              "cars": [stats[k]["worst"][n]["car"]],
                              "amounts": {n: stats[k]["worst"][n]["margin"]}})
        for a, b in itertools.combinations(names, 2):
            if meets[a].any() and meets[b].any() and not (meets[a] & meets[b]).any():
                k = int(np.argmax([min(s["margins"][a], s["margins"][b]) for s in stats]))
                s = stats[k]
                found.append({"choice": res["choice"], "combo": combo_text(res["combo"]), "limits": [a, b],
                              "design": res["x_of"](k),
                              "cars": [s["worst"][a]["car"], s["worst"][b]["car"]],
                              "amounts": {a: s["worst"][a]["margin"], b: s["worst"][b]["margin"]},
                              "meets_alone": {a: res["range_of"](meets[a], a), b: res["range_of"](meets[b], b)}})
    return found


# ---------------------------------------------------------------- the command
def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", required=True, help="TOML (or .json): envelope, design, parameters, limits, objective")
    p.add_argument("--out", required=True, help="output directory (created if missing)")
    p.add_argument("--workers", type=int, default=2, help="processes of the local pool (default 2; 1: in this process)")
    p.add_argument("--scheduler", help="address of a Dask distributed scheduler (default: local process pool)")
    p.add_argument("--fmu", default=str(DEFAULT_FMU), help=f"the FMU (default {DEFAULT_FMU.relative_to(REPO)})")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--no-figures", action="store_true", help="write the tables only (no PNG)")
    p.add_argument("--exhaustive", type=int, metavar="POINTS", default=0,
                   help="also evaluate every discrete choice at POINTS evenly spaced values of the continuous "
                        "variable (one only) and report how far the optimum is from that grid's best")
    return p.parse_args(argv)


def run(args) -> dict:
    fmu = Path(args.fmu)
    if not fmu.is_file():
        raise SystemExit(f"{fmu} not found: build it with `cargo run --release -p fmu -- --no-run` or pass --fmu PATH")
    nominal = start_values_of(fmu)
    try:
        cfg = load_config(args.config, nominal)
    except (ValueError, KeyError) as e:
        raise SystemExit(f"{args.config}: {e}") from None
    if args.exhaustive and len(cfg.continuous) != 1:
        raise SystemExit("--exhaustive needs exactly one continuous design variable")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    run_kw = {"workers": args.workers, "scheduler": args.scheduler, "progress": not args.no_progress}
    ev = Evaluator(cfg, nominal, fmu, run_kw)
    t0 = time.perf_counter()
    axes = [(a.name, a.values) for a in cfg.envelope]
    cars = cars_of(axes)
    fine_cars = cars_of([(a.name, refined(a, nominal)) for a in cfg.envelope])
    all_combos = combos(cfg)

    # 1. the scans of every discrete choice in one batch (the pool's work), then the refinement
    scans = [None] * len(all_combos)
    if len(cfg.continuous) == 1:
        (name, (lo, hi)), = cfg.continuous.items()
        xs = np.linspace(lo, hi, cfg.scan_points)
        designs = [params_of(c, {name: float(x)}) for c in all_combos for x in xs]
        meta = [_meta(ci, c, "scan") for ci, c in enumerate(all_combos) for _ in xs]
        stats = ev.evaluate(designs, cars, "coarse", meta, desc="design scan")
        scans = [(xs, stats[i * len(xs):(i + 1) * len(xs)]) for i in range(len(all_combos))]
    results = []
    for ci, combo in enumerate(all_combos):
        res = search_combo(ev, cfg, combo, ci, cars, "coarse", scans[ci])
        res.update(choice=ci, combo=combo)
        cont = list(cfg.continuous)
        if res["xs"] is not None:
            xs_c = res["xs"]
            res["x_of"] = lambda k, xs_c=xs_c, combo=combo: params_of(combo, {cont[0]: float(xs_c[k])})
            res["range_of"] = (lambda mask, limit, xs_c=xs_c, combo=combo, ci=ci:
                               limit_range(ev, cfg, combo, ci, cont[0], xs_c, mask, limit, cars))
        else:
            res["x_of"] = lambda k, combo=combo: params_of(combo, {})
            res["range_of"] = lambda mask, limit: []
        results.append(res)
    t_search = time.perf_counter() - t0

    # 2. the candidates, best first; each checked on the finer envelope (and for reliability)
    queue = sorted([c for r in results for c in r["candidates"][:1]], key=lambda c: c["stats"]["objective"],
                   reverse=cfg.sense == "maximize")
    spare = {r["choice"]: list(r["candidates"][1:]) for r in results}
    checks, rel_checks, chosen = [], [], None
    refined_choices = set()
    while queue and len(checks) < cfg.max_fallbacks:
        cand = queue.pop(0)
        design = params_of(cand["combo"], cand["x"])
        fine = ev.evaluate([design], fine_cars, "fine", [_meta(cand["choice"], cand["combo"], "fine check")])[0]
        check = {"choice": cand["choice"], "design": design, "objective": cand["stats"]["objective"],
                 "fine_feasible": bool(fine["feasible"]), "fine_binding": fine["binding"],
                 "fine_g": fine["g"], "fine_stats": fine}
        checks.append(check)
        nxt = None
        if not fine["feasible"]:
            # the next best of this choice: its optimum on the finer envelope (once)
            if cand["choice"] not in refined_choices:
                refined_choices.add(cand["choice"])
                r2 = search_combo(ev, cfg, cand["combo"], cand["choice"], fine_cars, "fine")
                spare[cand["choice"]] = list(r2["candidates"][1:])
                nxt = r2["candidates"][0] if r2["candidates"] else None
                if nxt is not None:
                    nxt = {**nxt, "stats": nxt["stats"]}
        elif cfg.reliability is not None:
            label = f"check{len(rel_checks) + 1}"
            rc = check_reliability(cfg, design, fine["binding_car"] if fine["binding"] else cars.iloc[0].to_dict(),
                                   out / "reliability" / label, fmu, run_kw, label, figures=not args.no_figures)
            rc.update(choice=cand["choice"], design=design)
            ev.runs += rc["samples"]
            ev.reliability_runs += rc["samples"]
            rel_checks.append(rc)
            check["reliability"] = {k: rc[k] for k in ("probability", "ci_high", "passes")}
            if rc["passes"]:
                chosen = {**cand, "fine": fine, "reliability": rc}
                break
            nxt = spare[cand["choice"]].pop(0) if spare[cand["choice"]] else None
        else:
            chosen = {**cand, "fine": fine}
            break
        if nxt is not None:
            queue.append(nxt)
            queue.sort(key=lambda c: c["stats"]["objective"], reverse=cfg.sense == "maximize")

    exhaustive = None
    if args.exhaustive:
        (name, (lo, hi)), = cfg.continuous.items()
        grid = np.linspace(lo, hi, args.exhaustive)
        designs = [params_of(c, {name: float(x)}) for c in all_combos for x in grid]
        meta = [_meta(ci, c, "exhaustive") for ci, c in enumerate(all_combos) for _ in grid]
        runs_before, te = ev.runs, time.perf_counter()
        st = ev.evaluate(designs, cars, "exhaustive", meta, desc="exhaustive grid")
        feas = [(s["objective"], d) for s, d in zip(st, designs) if s["feasible"]]
        best = (min if cfg.sense == "minimize" else max)(feas, key=lambda t: t[0]) if feas else None
        exhaustive = {"points": args.exhaustive, "runs": ev.runs - runs_before, "seconds": time.perf_counter() - te,
                      "best_objective": best[0] if best else None, "best_design": best[1] if best else None}
        if best and chosen:
            exhaustive["relative_difference"] = (chosen["stats"]["objective"] - best[0]) / abs(best[0])
    t_total = time.perf_counter() - t0
    summary = write_outputs(args, cfg, nominal, fmu, out, ev, cars, fine_cars, results, checks, rel_checks, chosen,
                            exhaustive, t_search, t_total)
    return {"summary": summary, "config": cfg, "results": results, "chosen": chosen, "evaluator": ev}


def _json(x):
    if isinstance(x, dict):
        return {str(k): _json(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json(v) for v in x]
    if isinstance(x, (np.floating, np.integer)):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, (np.bool_,)):
        return bool(x)
    return x


def _toml_value(v) -> str:
    if isinstance(v, str):
        return json.dumps(v)
    if float(v) == int(v) and abs(v) < 1e15:
        return str(int(v)) if isinstance(v, int) else f"{float(v):.1f}"
    return repr(float(v))


def best_parameters(cfg: DesignConfig, chosen: dict, nominal: dict) -> dict:
    """The chosen device as FMU parameters: the fixed [parameters] and the design's values
    (Integer parameters as integers)."""
    out = {**cfg.parameters, **params_of(chosen["combo"], chosen["x"])}
    return {k: int(round(v)) if isinstance(nominal[k], int) else float(v) for k, v in out.items()}


def write_outputs(args, cfg, nominal, fmu, out, ev, cars, fine_cars, results, checks, rel_checks, chosen, exhaustive,
                  t_search, t_total) -> dict:
    import tramcar_figures as figs

    conf = conflicts(cfg, results) if not chosen else []  # (its refinement runs go into designs.csv)
    designs = pd.DataFrame(ev.rows)
    designs.to_csv(out / "designs.csv", index=False, float_format=FLOAT)
    best = best_parameters(cfg, chosen, nominal) if chosen else None
    if best:
        sets = " ".join(f"--set {k}={v}" for k, v in best.items())
        lines = ["# The chosen design of study/design.py: FMU parameters. Paste the table into reliability.py's",
                 "# config, or pass it to paper_study.py as", f"#   {sets}", "[parameters]"]
        lines += [f'"{k}" = {_toml_value(v)}' for k, v in best.items()]
        (out / "best.toml").write_text("\n".join(lines) + "\n")
    elif (out / "best.toml").exists():
        (out / "best.toml").unlink()
    least = None
    if not chosen and designs.size:
        # The design that misses least: on the coarse envelope when nothing met it there; when
        # designs met it there but failed the finer envelope, among the finer envelope's rows
        # (a coarse row would be a design that misses nothing). When the designs failed only the
        # reliability check there is none: the re-check table says it all.
        pool = designs[designs["envelope"] == "coarse"]
        if pool["feasible"].any():
            pool = designs[(designs["envelope"] == "fine") & ~designs["feasible"].astype(bool)]
        if len(pool):
            k = pool["min_relative_margin"].fillna(-np.inf).idxmax()
            least = designs.loc[k].to_dict()
    if not args.no_figures:
        if cfg.continuous:
            figs.design_window(window_data(cfg, results, chosen), cfg.limits, list(cfg.continuous)[0],
                               out / "window.png")
        figs.design_pareto(designs[designs["feasible"] & (designs["envelope"] == "coarse")]
                           if len(designs) else designs, cfg.limits, out / "pareto.png",
                           labels={r["choice"]: combo_short(r["combo"]) for r in results},
                           chosen_point=(chosen["stats"]["row"]["braking_distance_max"],
                                         chosen["stats"]["row"]["peak_deceleration_max"]) if chosen else None)
    summary = {
        "fmu_sha256": hashlib.sha256(fmu.read_bytes()).hexdigest(), "config": str(args.config),
        "envelope": {a.name: a.values.tolist() for a in cfg.envelope}, "cars": len(cars),
        "fine_envelope": {a.name: refined(a, nominal).tolist() for a in cfg.envelope}, "fine_cars": len(fine_cars),
        "design": {"discrete": {k: ([r["name"] for r in v] if k == ROPE else v) for k, v in cfg.discrete.items()},
                   "continuous": cfg.continuous},
        "limits": cfg.limits, "objective": {cfg.sense: cfg.objective},
        "feasible": chosen is not None,
        "runs": ev.runs, "reliability_runs": ev.reliability_runs, "run_batches": ev.calls, "seconds": t_total,
        "search_seconds": t_search,
        "backend": f"Dask scheduler {args.scheduler}" if args.scheduler else f"{args.workers} local worker(s)",
        "designs_evaluated": len(designs),
        "windows": [{"choice": r["choice"], "combo": combo_text(r["combo"]),
                     "bands": [list(b) for b in r["bands"]],
                     "best": (r["candidates"][0]["x"] | {"objective": r["candidates"][0]["stats"]["objective"]})
                     if r["candidates"] else None} for r in results],
        "fine_checks": [{"choice": c["choice"], "design": c["design"], "objective": c["objective"],
                         "fine_feasible": c["fine_feasible"], "fine_binding_limit": c["fine_binding"],
                         **({"reliability": c["reliability"]} if "reliability" in c else {})} for c in checks],
    }
    if chosen:
        s = chosen["fine"]
        summary["chosen"] = {
            "choice": chosen["choice"], "combo": combo_text(chosen["combo"]), "parameters": best,
            "objective": chosen["stats"]["objective"], "objective_fine": s["objective"],
            "binding_limit": s["binding"], "binding_car": s["binding_car"],
            "margins": {n: s["worst"][n]["margin"] for n in cfg.limits},
            "worst": {n: {"value": s["worst"][n]["value"], "car": s["worst"][n]["car"]} for n in cfg.limits},
            "coarse_margins": {n: chosen["stats"]["worst"][n]["margin"] for n in cfg.limits},
        }
    else:
        summary["conflicts"] = conf
        summary["least_violating"] = least
    if rel_checks:
        summary["reliability_checks"] = [{k: v for k, v in rc.items() if k != "dir"} for rc in rel_checks]
    if exhaustive:
        summary["exhaustive"] = exhaustive
    summary = _json(summary)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    write_report(out / "report.md", args, cfg, summary, chosen, nominal)
    return summary


def window_data(cfg, results, chosen) -> list[dict]:
    """Per discrete choice: the scan along the (first) continuous variable, the bands, the optimum."""
    name = list(cfg.continuous)[0]
    panels = []
    for r in results:
        if r["xs"] is None:
            continue
        pts = sorted(((float(params_of(r["combo"], {name: x})[name]), s) for x, s in zip(r["xs"], r["stats"])),
                     key=lambda t: t[0])
        for c in r["candidates"]:
            pts.append((c["x"][name], c["stats"]))
        pts.sort(key=lambda t: t[0])
        best = r["candidates"][0] if r["candidates"] else None
        panels.append({
            "title": combo_short(r["combo"]), "x": np.array([p[0] for p in pts]),
            "braking_distance_max": np.array([p[1]["row"]["braking_distance_max"] for p in pts]),
            "braking_distance_min": np.array([p[1]["row"]["braking_distance_min"] for p in pts]),
            "peak_deceleration": np.array([p[1]["row"]["peak_deceleration_max"] for p in pts]),
            "rope_safety_factor": np.array([p[1]["row"]["rope_safety_factor_min"] for p in pts]),
            "not_held": np.array([p[1]["row"]["cars_not_held_or_rope_out"] for p in pts]),
            "meets": {n: np.array([p[1]["margins"][n] >= 0 for p in pts]) for n in cfg.limits},
            "bands": r["bands"],
            "band_ends": _band_ends(r, name),
            "optimum": best["x"][name] if best else None,
            "chosen": bool(chosen and chosen["choice"] == r["choice"] and name in chosen["x"]),
            "chosen_x": chosen["x"][name] if chosen and chosen["choice"] == r["choice"] and name in chosen["x"]
            else None,
        })
    return panels


SHORT_LIMIT = {"braking_distance_max": "distance", "braking_distance_min": "min. distance",
               "peak_deceleration_max": "deceleration", "rope_safety_factor_min": "rope SF",
               "plate_temperature_rise_max": "temperature", RESERVE: "not held"}


def _band_ends(r: dict, name: str) -> list:
    """The ends of each feasible band with the limit that closes it there (the end's binding limit);
    an end at the variable's range is marked "range"."""
    out = []
    xs = r["xs"]
    by_x = {c["x"][name]: c["stats"] for c in r["candidates"]}
    for a, b in r["bands"]:
        for xe, side in ((a, "low"), (b, "high")):
            s = by_x.get(xe)
            at_range = xe <= xs[0] or xe >= xs[-1]
            why = "range" if at_range or s is None else SHORT_LIMIT.get(s["binding"], s["binding"])
            out.append((xe, why, side))
    return out


def _fmt_car(car: dict) -> str:
    return car_text(car) if car else "the one car"


def write_report(path: Path, args, cfg: DesignConfig, s: dict, chosen, nominal) -> None:
    L = [f"# Arrester design: {s['runs']} FMU runs, {s['seconds']:.1f} s", "",
         f"Config `{Path(args.config).name}`; {s['backend']}. Every number comes from TramcarBrake.fmu (one "
         "fmi2DoStep per run).", "", "## Envelope (the cars the design must stop)", ""]
    for name, vals in s["envelope"].items():
        L.append(f"- `{name}`: {', '.join(f'{v:g}' for v in vals)}")
    L += [f"- {s['cars']} cars; the finer envelope of the re-check: {s['fine_cars']} cars", "",
          "## Design variables", ""]
    for k, v in s["design"]["discrete"].items():
        L.append(f"- `{k}`: one of {', '.join(str(x) if isinstance(x, str) else f'{x:g}' for x in v)}")
    for k, (lo, hi) in s["design"]["continuous"].items():
        L.append(f"- `{k}`: continuous, {lo:g} – {hi:g}")
    for k, v in cfg.parameters.items():
        L.append(f"- `{k}` fixed at {v:g}")
    L += ["", "## Limits (the worst car of the envelope must meet each)", ""]
    for n, v in cfg.limits.items():
        q, kind, unit, text = LIMITS[n]
        L.append(f"- {text} {'≤' if kind == 'max' else '≥'} {v:g} {unit}".rstrip())
    L += ["- always: every car arrested, no rope broken or run out", "",
          f"Objective: {cfg.sense} the worst `{cfg.objective}` over the envelope.", "", "## Design windows", "",
          "| choice | feasible band(s) | best | objective |", "|---|---|---|---|"]
    cont = list(cfg.continuous)
    for w in s["windows"]:
        bands = "; ".join(f"{a:.6g} – {b:.6g}" for a, b in w["bands"]) or "**empty**"
        best = ", ".join(f"{k} = {w['best'][k]:.6g}" for k in cont) if w["best"] else "–"
        obj = f"{w['best']['objective']:.5g}" if w["best"] else "–"
        L.append(f"| {w['combo']} | {bands} | {best} | {obj} |")
    if cfg.continuous:
        L += ["", "![design window](window.png)", ""]
    if chosen:
        c = s["chosen"]
        L += ["## Chosen design", "", f"{c['combo']}" + (", " + ", ".join(f"`{k}` = {chosen['x'][k]:.6g}"
                                                                          for k in cont) if cont else ""),
              "", f"Worst `{cfg.objective}`: {c['objective']:.5g} on the envelope, {c['objective_fine']:.5g} on the "
              "finer envelope.", "", "| limit | worst value (finer envelope) | car | margin |", "|---|---|---|---|"]
        for n in cfg.limits:
            unit = LIMITS[n][2]
            L.append(f"| {n} | {c['worst'][n]['value']:.4g} {unit} | {_fmt_car(c['worst'][n]['car'])} | "
                     f"{c['margins'][n]:+.4g} {unit} |")
        L += ["", f"Binding limit: **{c['binding_limit']}**, at {_fmt_car(c['binding_car'])}.", "",
              "`best.toml`:", "", "```toml", (Path(args.out) / "best.toml").read_text().rstrip(), "```", ""]
    else:
        rejected = [c for c in s["fine_checks"] if c.get("reliability")]
        L += ["## No feasible design", ""]
        if rejected:
            L += [f"Designs meet every limit on the finer envelope, but none of the {len(rejected)} checked meets "
                  f"P(any failure) ≤ {cfg.reliability['p_max']:g} (table below): widen the window (another "
                  "choice, a wider range) or tighten the tolerances.", ""]
        elif s["fine_checks"]:
            L += [f"Designs meet every limit on the envelope, but none of the {len(s['fine_checks'])} re-checked "
                  "meets them on the finer envelope (table below): a car between the envelope's points is "
                  "worse than its corners. Give the envelope more points, or widen the window.", ""]
        else:
            L.append("No design of the search space meets every limit for every car of the envelope.")
            if len(cont) > 1:
                L.append(f"(Which limits conflict is read from the scan of one continuous variable; with "
                         f"{len(cont)} searched together by differential evolution, only the least-violating "
                         "design below is known: fix all but one of them to see the conflicts.)")
        for c in s.get("conflicts", []):
            who = " and ".join(_fmt_car(x) for x in c["cars"])
            amounts = ", ".join(f"{k} by {-v:.4g} {LIMITS[k][2] if k in LIMITS else 'car(s)'}"
                                for k, v in c["amounts"].items() if v < 0)
            if len(c["limits"]) == 1:
                L.append(f"- choice {c['choice']}: **{c['limits'][0]}** is met by no design (worst car "
                         f"{who}); the best design misses it: {amounts}.")
            else:
                alone = c.get("meets_alone", {})
                ranges = "; ".join(f"{k} (car {_fmt_car(car)}) alone is met for `{cont[0] if cont else 'x'}` in "
                                   f"{v[0]:.6g} – {v[1]:.6g}" for (k, v), car in zip(alone.items(), c["cars"]) if v)
                gap = ""
                if len(alone) == 2 and all(alone.values()):
                    (ra, rb) = alone.values()
                    width = max(ra[0] - rb[1], rb[0] - ra[1])
                    gap = f": a gap of {width:.4g} in `{cont[0]}` between the two" if width > 0 and cont else ""
                L.append(f"- choice {c['choice']} ({c.get('combo', '')}): **{c['limits'][0]}** and "
                         f"**{c['limits'][1]}** conflict. {ranges}{gap}.")
        lv = s.get("least_violating")
        if lv:
            viol = ", ".join(f"{n} by {-lv[f'margin_{n}']:.4g} {LIMITS[n][2]}".rstrip() for n in cfg.limits
                             if lv.get(f"margin_{n}", 0) < 0)
            d = ", ".join(f"`{k}` = {lv[k]:.6g}" for k in cont) if cont else ""
            L += ["", f"Least-violating design: choice {int(lv['choice'])} {d}: misses {viol or 'the reserve'}"
                  + (f"; {int(lv['cars_not_held_or_rope_out'])} car(s) not held or rope out"
                     if lv.get("cars_not_held_or_rope_out") else "") + "."]
        L.append("")
    if s["fine_checks"]:
        L += ["## Re-checks on the finer envelope", "",
              "| choice | design | objective | finer envelope | reliability |", "|---|---|---|---|---|"]
        for c in s["fine_checks"]:
            d = ", ".join(f"{k} = {c['design'][k]:.6g}" for k in cont) or "–"
            rr = c.get("reliability")
            rtxt = (f"P = {rr['probability']:.3g} (≤ {rr['ci_high']:.3g}): {'passes' if rr['passes'] else 'rejected'}"
                    if rr else "–")
            L.append(f"| {c['choice']} | {d} | {c['objective']:.5g} | "
                     f"{'meets every limit' if c['fine_feasible'] else 'fails ' + c['fine_binding_limit']} | {rtxt} |")
        L.append("")
    if s.get("reliability_checks"):
        r0 = s["reliability_checks"][0]
        L += [f"Reliability: P(any failure) ≤ p_max = {r0['p_max']:g} by the {r0['criterion']} of "
              f"{r0['samples']} samples ({r0['method']}), at the worst car of the finer envelope, with the "
              "config's distributions about the design; each check's reliability.py run is in "
              "`reliability/checkN/`.", ""]
    if s.get("exhaustive"):
        e = s["exhaustive"]
        rd = e.get("relative_difference")
        L += [f"Exhaustive grid ({e['points']} points per choice, {e['runs']} runs): best {e['best_objective']}"
              + (f"; the optimum differs by {100 * rd:+.3f} %." if rd is not None else "."), ""]
    L += [f"Runs: {s['runs']} ({s['reliability_runs']} of them in the reliability checks); "
          f"{s['designs_evaluated']} designs evaluated (`designs.csv`).", ""]
    path.write_text("\n".join(L))


def main(argv=None) -> int:
    res = run(parse_args(argv))
    s = res["summary"]
    if s["feasible"]:
        c = s["chosen"]
        print(f"chosen: {c['combo']} {res['chosen']['x']}; worst {res['config'].objective} {c['objective']:.5g}; "
              f"binding {c['binding_limit']}; {s['runs']} runs, {s['seconds']:.1f} s")
    else:
        print(f"no feasible design ({len(s.get('conflicts', []))} conflicts, see report.md); {s['runs']} runs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
