"""The statistics of the reliability study (study/reliability.py): the input distributions of a
config file, the failure modes, their probabilities with confidence intervals, and the global
sensitivity analysis (SALib's Sobol indices and Morris screening).

Pure numpy / scipy / SALib on numbers that come out of the FMU; nothing here models the physics.
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
import pandas as pd
from scipy import stats

# The pseudo-parameter of a run-up: the car starts at rest `runup.length` metres above the door
# (tramcar.startPosition = -L, tramcar.initialVelocity = 0).
RUNUP = "runup.length"

# The default scatter, as the paper study's Monte-Carlo (tramcar_analysis.Tolerances): uniform
# within +-tolerance of the nominal value (the FMU's start value, docs/MODEL.md's default scenario).
DEFAULT_DISTRIBUTIONS = {
    "tramcar.mass": {"kind": "uniform", "rel": 0.05},
    "absorber.springPreload": {"kind": "uniform", "rel": 0.10},
    "absorber.frictionCoefficient": {"kind": "uniform", "rel": 0.10},
    "rope.preload": {"kind": "uniform", "rel": 0.20},
}


# ---------------------------------------------------------------- distributions
def make_distribution(name: str, spec: dict, nominal: float | None):
    """A frozen scipy.stats distribution from a config entry.

    kind = "uniform":     low, high  | rel (half-width relative to the nominal value)
    kind = "normal":      mean, std  | rel_std (std relative to the mean); mean defaults to nominal
    kind = "lognormal":   median, sigma (of log X) | mean, std; the centre defaults to nominal
    kind = "truncnormal": mean, std (or rel_std), low, high (the normal cut to [low, high])
    """
    spec = dict(spec)
    kind = spec.pop("kind", None)

    def centre(key):
        value = spec.get(key, nominal)
        if value is None:
            raise ValueError(f"{name}: give {key} (no nominal value to default to)")
        return float(value)

    def std(mean):
        if "std" in spec:
            return float(spec["std"])
        if "rel_std" in spec:
            return float(spec["rel_std"]) * abs(mean)
        raise ValueError(f"{name}: give std or rel_std")

    if kind == "uniform":
        if "rel" in spec:
            c, r = centre("mean"), float(spec["rel"])
            low, high = c - r * abs(c), c + r * abs(c)
        else:
            low, high = float(spec["low"]), float(spec["high"])
        if not high > low:
            raise ValueError(f"{name}: uniform needs low < high, got {low}, {high}")
        return stats.uniform(loc=low, scale=high - low)
    if kind == "normal":
        mean = centre("mean")
        sd = std(mean)
        if not sd > 0:
            raise ValueError(f"{name}: std must be > 0")
        return stats.norm(loc=mean, scale=sd)
    if kind == "lognormal":
        if "sigma" in spec:
            median, sigma = centre("median"), float(spec["sigma"])
        else:
            mean = centre("mean")
            cv = std(mean) / mean
            sigma = math.sqrt(math.log1p(cv * cv))
            median = mean / math.sqrt(1.0 + cv * cv)
        if not (sigma > 0 and median > 0):
            raise ValueError(f"{name}: lognormal needs median > 0 and sigma > 0")
        return stats.lognorm(s=sigma, scale=median)
    if kind == "truncnormal":
        mean = centre("mean")
        sd = std(mean)
        low, high = float(spec.get("low", -math.inf)), float(spec.get("high", math.inf))
        if not (sd > 0 and high > low):
            raise ValueError(f"{name}: truncnormal needs std > 0 and low < high")
        return stats.truncnorm((low - mean) / sd, (high - mean) / sd, loc=mean, scale=sd)
    raise ValueError(f"{name}: unknown distribution kind {kind!r} (uniform, normal, lognormal, truncnormal)")


def describe(spec: dict, dist) -> str:
    """A short text of a distribution for tables: kind and its 1 % / 50 % / 99 % points."""
    lo, mid, hi = dist.ppf([0.01, 0.5, 0.99])
    return f"{spec.get('kind')} (p1 {lo:.4g}, median {mid:.4g}, p99 {hi:.4g})"


# ---------------------------------------------------------------- the config
@dataclass
class Limits:
    braking_distance_max: float = 10.0  # m, MT933's upper bound of the braking distance
    peak_deceleration_max: float = 50.0  # m/s², about 5 g (an assumption: set your own)
    rope_safety_factor_min: float = 3.0  # rope.breakingForce / peakRopeForce


@dataclass
class Config:
    distributions: dict  # name -> frozen scipy distribution
    specs: dict  # name -> the config entry
    parameters: dict = field(default_factory=dict)  # fixed overrides of FMU start values
    limits: Limits = field(default_factory=Limits)
    custom_modes: dict = field(default_factory=dict)  # name -> {"output": .., "above"/"below": ..}
    stop_time: float = 10.0
    confidence: float = 0.95
    ci_method: str = "exact"  # scipy.stats.binomtest(...).proportion_ci method: exact | wilson

    @property
    def names(self) -> list[str]:
        return list(self.distributions)


def load_config(path, nominal: dict) -> Config:
    """Read a TOML (or JSON) config; `nominal` is the FMU's start values (the defaults)."""
    path = Path(path)
    raw = json.loads(path.read_text()) if path.suffix == ".json" else tomllib.loads(path.read_text())
    return config_from_dict(raw, nominal)


def config_from_dict(raw: dict, nominal: dict) -> Config:
    known = {"run", "limits", "parameters", "distributions", "failure_modes"}
    unknown = set(raw) - known
    if unknown:
        raise ValueError(f"unknown config sections: {', '.join(sorted(unknown))}")
    params = {k: float(v) for k, v in raw.get("parameters", {}).items()}
    for k in params:
        if k not in nominal:
            raise ValueError(f"[parameters] {k} is not a parameter of the FMU")
    specs = raw.get("distributions", DEFAULT_DISTRIBUTIONS)
    dists = {}
    for name, spec in specs.items():
        if name != RUNUP and name not in nominal:
            raise ValueError(f"[distributions] {name} is not a parameter of the FMU (nor {RUNUP})")
        centre = None if name == RUNUP else params.get(name, nominal[name])
        dists[name] = make_distribution(name, spec, centre)
    if RUNUP in dists and ("tramcar.initialVelocity" in dists or "tramcar.startPosition" in dists):
        raise ValueError(f"{RUNUP} sets tramcar.startPosition and tramcar.initialVelocity: do not vary them too")
    lim = raw.get("limits", {})
    bad = set(lim) - set(Limits.__dataclass_fields__)
    if bad:
        raise ValueError(f"unknown [limits]: {', '.join(sorted(bad))}")
    limits = Limits(**{k: float(v) for k, v in lim.items()})
    custom = raw.get("failure_modes", {})
    for name, mode in custom.items():
        if ("above" in mode) == ("below" in mode) or "output" not in mode:
            raise ValueError(f"[failure_modes.{name}] needs output and exactly one of above / below")
    run = raw.get("run", {})
    return Config(distributions=dists, specs=dict(specs), parameters=params, limits=limits, custom_modes=custom,
                  stop_time=float(run.get("stop_time", 10.0)), confidence=float(run.get("confidence", 0.95)),
                  ci_method=str(run.get("ci_method", "exact")))


def transform(config: Config, u: np.ndarray) -> pd.DataFrame:
    """Inputs from points of the unit hypercube (one column per varied name): each column
    through its distribution's inverse CDF."""
    u = np.clip(np.asarray(u, dtype=float), 1e-12, 1.0 - 1e-12)  # keep unbounded tails finite
    return pd.DataFrame({name: dist.ppf(u[:, j]) for j, (name, dist) in enumerate(config.distributions.items())})


def sample(config: Config, n: int, seed: int) -> pd.DataFrame:
    """n independent samples of the varied inputs (numpy's default generator, inverse CDF)."""
    rng = np.random.default_rng(seed)
    return transform(config, rng.random((n, len(config.distributions))))


# ---------------------------------------------------------------- FMU cases
def fmu_cases(config: Config, inputs: pd.DataFrame, nominal: dict) -> tuple[list[str], np.ndarray, np.ndarray]:
    """The FMU parameters of every sample (names, values, stop times). A run-up length L becomes
    tramcar.startPosition = -L, tramcar.initialVelocity = 0, and a stop time long enough to reach
    the door (the closed-form approach time, only to choose the horizon) plus the run's stop time."""
    n = len(inputs)
    cols: dict[str, np.ndarray] = {k: np.full(n, v) for k, v in config.parameters.items()}
    for name in inputs.columns:
        if name != RUNUP:
            cols[name] = inputs[name].to_numpy(dtype=float)
    stops = np.full(n, config.stop_time)
    if RUNUP in inputs.columns:
        L = inputs[RUNUP].to_numpy(dtype=float)
        cols["tramcar.startPosition"] = -L
        cols["tramcar.initialVelocity"] = np.zeros(n)

        def col(name):
            return cols.get(name, np.full(n, nominal[name]))

        a = np.radians(col("shaft.angle"))
        s_e = np.sin(a) - col("shaft.travelResistance") * np.cos(a)
        t_door = np.sqrt(2.0 * np.maximum(L, 0.0) / (col("shaft.gravity") * np.maximum(s_e, 1e-9)))
        stops = np.ceil(np.minimum(t_door, 1e4)) + config.stop_time
    names = list(cols)
    for name in names:
        if name in nominal and isinstance(nominal[name], int) and not isinstance(nominal[name], bool):
            cols[name] = np.round(cols[name])
    return names, np.column_stack([cols[k] for k in names]) if names else np.zeros((n, 0)), stops


def breaking_force_of(config: Config, inputs: pd.DataFrame, nominal: dict):
    """rope.breakingForce of every sample (a column where it scatters, else one number)."""
    if "rope.breakingForce" in inputs.columns:
        return inputs["rope.breakingForce"].to_numpy()
    return config.parameters.get("rope.breakingForce", nominal["rope.breakingForce"])


def reserve_of(config: Config, inputs: pd.DataFrame, nominal: dict):
    """rope.reserve of every sample (a column where it scatters, else one number)."""
    if "rope.reserve" in inputs.columns:
        return inputs["rope.reserve"].to_numpy()
    return config.parameters.get("rope.reserve", nominal["rope.reserve"])


# ---------------------------------------------------------------- failure modes
FAILURE_MODES = [
    "braking_distance_above_limit",
    "peak_deceleration_above_limit",
    "rope_safety_factor_below_limit",
    "car_not_held",
    "rope_broken_or_run_out",
]


def failure_flags(results: pd.DataFrame, breaking_force, config: Config) -> pd.DataFrame:
    """One Boolean column per failure mode (and `any_failure`), from the FMU's final outputs.

    `breaking_force`: rope.breakingForce per sample (or one number). `car_not_held`: the car is not
    `arrested` at the stop time (it is still moving, or runs away)."""
    flags = pd.DataFrame(_flag_arrays(results, breaking_force, config))
    flags["any_failure"] = flags.any(axis=1)
    return flags


def _flag_arrays(results, breaking_force, config: Config) -> dict:
    """failure_flags without any_failure, as a dict of arrays (`results`: a DataFrame or a dict of
    arrays, one per FMU output)."""
    lim = config.limits

    def col(name):
        return np.asarray(results[name])

    safety = np.asarray(breaking_force, dtype=float) / col("peakRopeForce")
    flags = {
        "braking_distance_above_limit": col("brakingDistance") > lim.braking_distance_max,
        "peak_deceleration_above_limit": col("peakDeceleration") > lim.peak_deceleration_max,
        "rope_safety_factor_below_limit": safety < lim.rope_safety_factor_min,
        "car_not_held": col("arrested") < 0.5,
        "rope_broken_or_run_out": (col("rope.broken") > 0.5) | (col("rope.exhausted") > 0.5),
    }
    for name, mode in config.custom_modes.items():
        x = col(mode["output"])
        flags[name] = x > float(mode["above"]) if "above" in mode else x < float(mode["below"])
    return flags


def margins(results: pd.DataFrame, breaking_force, config: Config, stop_times, reserve) -> pd.DataFrame:
    """One normalised margin per failure mode (and `any_failure`, the smallest of them), from the
    FMU's final outputs: dimensionless, > 0 safe, < 0 failure, and < 0 exactly where
    `failure_flags` is True, so that every method estimates the event that `mc` counts.

    - braking distance: (L - brakingDistance) / L; peak deceleration: (a_max - peakDeceleration) /
      a_max; rope safety factor: (rope.breakingForce / peakRopeForce - n_min) / n_min; a custom
      mode: (threshold - output) / |threshold| (above) or (output - threshold) / |threshold| (below;
      divided by 1 where the threshold is 0);
    - `rope_broken_or_run_out` (Boolean outputs): the remaining rope reserve and force reserve,
      min(1 - rope.payout / rope.reserve, 1 - peakRopeForce / rope.breakingForce);
    - `car_not_held` (Boolean): the same rope margins and, for an arrested car, the time reserve
      1 - arrestTime / stop time (a car that stops ever later is ever closer to not being held).

    Where the continuous margin and the FMU's Boolean disagree (the Boolean is the definition), the
    margin is moved to -1e-12 (failure) or +1e-12 (safe): the margin guides the search (FORM's
    design point, subset simulation's intermediate levels), the Boolean decides what fails.
    `reserve`: rope.reserve per sample (or one number); `stop_times`: each run's stop time."""
    return pd.DataFrame(margin_arrays(results, breaking_force, config, stop_times, reserve))


def margin_arrays(results, breaking_force, config: Config, stop_times, reserve) -> dict:
    """`margins` as a dict of arrays (`results`: a DataFrame or a dict of arrays), without pandas:
    the limit-state functions call it once per block of points."""
    lim = config.limits

    def col(name):
        return np.asarray(results[name])

    flags = _flag_arrays(results, breaking_force, config)
    n = len(col("brakingDistance"))
    force = col("peakRopeForce")
    safety = np.asarray(breaking_force, dtype=float) / force
    reserve = np.broadcast_to(np.asarray(reserve, dtype=float), (n,))
    with np.errstate(divide="ignore", invalid="ignore"):
        rope = np.minimum(np.where(reserve > 0, 1.0 - col("rope.payout") / reserve, -1.0),
                          1.0 - force / np.asarray(breaking_force, dtype=float))
    arrested = col("arrested") > 0.5
    time_left = np.where(arrested, 1.0 - col("arrestTime") / np.asarray(stop_times, dtype=float), -1.0)
    def scale(limit):  # a limit of 0 (a safety factor that is not asked for) is scaled by 1
        return limit if limit > 0 else 1.0

    g = {
        "braking_distance_above_limit": (lim.braking_distance_max - col("brakingDistance"))
        / scale(lim.braking_distance_max),
        "peak_deceleration_above_limit": (lim.peak_deceleration_max - col("peakDeceleration"))
        / scale(lim.peak_deceleration_max),
        "rope_safety_factor_below_limit": (safety - lim.rope_safety_factor_min) / scale(lim.rope_safety_factor_min),
        "car_not_held": np.minimum(rope, time_left),
        "rope_broken_or_run_out": rope,
    }
    for name, mode in config.custom_modes.items():
        x = col(mode["output"])
        t = float(mode.get("above", mode.get("below")))
        scale = abs(t) if t != 0 else 1.0
        g[name] = (t - x) / scale if "above" in mode else (x - t) / scale
    for name in list(g):
        c = np.nan_to_num(np.asarray(g[name], dtype=float), nan=0.0, posinf=1e6, neginf=-1e6)
        g[name] = np.where(flags[name], np.minimum(c, -1e-12), np.maximum(c, 1e-12))
    g["any_failure"] = np.min(np.column_stack(list(g.values())), axis=1)
    return g


def estimate(config: Config, method: str, fmu, nominal: dict | None = None, *, samples: int | None = None,
             runs_max: int = 20_000, cov_target: float = 0.1, seed: int = 2016, workers: int = 2,
             scheduler: str | None = None, progress: bool = True, modes: Sequence[str] | None = None,
             fd_step: float | None = None):
    """Every failure mode's probability by `method` (mc, form, sorm, is, subset) through the FMU's
    fast path: the one entry point of the reliability machinery for other tools (study/design.py).

    Returns a `tramcar_rare.Estimates`: `.table` (one row per failure mode and `any_failure`:
    failure_mode, probability, ci_low, ci_high, samples, method, cov, runs, beta, converged, trust,
    note, seconds), `.design_points` (form, sorm, is), `.history` (convergence, is and subset),
    `.assumptions` (a paragraph), `.seconds`. `mc` draws `samples` (default `runs_max`) as
    reliability.py does (same seed, same samples); `runs_max` caps the FMU runs of one estimate,
    `cov_target` stops is and subset; `modes` restricts the failure modes (default: all)."""
    import tramcar_rare

    return tramcar_rare.estimate(config, method, fmu, nominal, samples=samples, runs_max=runs_max,
                                 cov_target=cov_target, seed=seed, workers=workers, scheduler=scheduler,
                                 progress=progress, modes=modes, fd_step=fd_step)


def mode_texts(config: Config) -> dict:
    lim = config.limits
    out = {
        "braking_distance_above_limit": f"brakingDistance > {lim.braking_distance_max:g} m",
        "peak_deceleration_above_limit": f"peakDeceleration > {lim.peak_deceleration_max:g} m/s²",
        "rope_safety_factor_below_limit": f"rope.breakingForce / peakRopeForce < {lim.rope_safety_factor_min:g}",
        "car_not_held": "not arrested at the stop time",
        "rope_broken_or_run_out": "rope.broken or rope.exhausted",
    }
    for name, mode in config.custom_modes.items():
        out[name] = f"{mode['output']} {'>' if 'above' in mode else '<'} {mode.get('above', mode.get('below'))}"
    out["any_failure"] = "any of the above"
    return out


def proportion_ci(k: int, n: int, confidence: float = 0.95, method: str = "exact") -> tuple[float, float]:
    """Confidence interval of a binomial proportion k / n (scipy.stats.binomtest): "exact" is
    Clopper-Pearson, "wilson" the Wilson score interval."""
    ci = stats.binomtest(int(k), int(n)).proportion_ci(confidence_level=confidence, method=method)
    return float(ci.low), float(ci.high)


def probabilities(flags: pd.DataFrame, confidence: float = 0.95, method: str = "exact") -> pd.DataFrame:
    """failure_mode, probability, ci_low, ci_high, samples: one row per column of `flags`."""
    n = len(flags)
    rows = []
    for mode in flags.columns:
        k = int(flags[mode].sum())
        lo, hi = proportion_ci(k, n, confidence, method)
        rows.append({"failure_mode": mode, "probability": k / n, "ci_low": lo, "ci_high": hi, "samples": n})
    return pd.DataFrame(rows, columns=["failure_mode", "probability", "ci_low", "ci_high", "samples"])


def proportion_ci_many(k: np.ndarray, n: np.ndarray, confidence: float = 0.95, method: str = "exact"):
    """The same intervals as `proportion_ci`, vectorized, for the convergence curves: Clopper-Pearson
    from the beta distribution's quantiles (its definition), Wilson from its closed form."""
    k, n = np.asarray(k, dtype=float), np.asarray(n, dtype=float)
    alpha = 1.0 - confidence
    if method == "exact":
        with np.errstate(invalid="ignore"):
            lo = np.where(k > 0, stats.beta.ppf(alpha / 2, np.maximum(k, 1e-300), n - k + 1), 0.0)
            hi = np.where(k < n, stats.beta.ppf(1 - alpha / 2, k + 1, np.maximum(n - k, 1e-300)), 1.0)
        return lo, hi
    if method == "wilson":
        z = stats.norm.ppf(1 - alpha / 2)
        p = k / n
        centre = (p + z * z / (2 * n)) / (1 + z * z / n)
        half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
        return np.clip(centre - half, 0, 1), np.clip(centre + half, 0, 1)
    raise ValueError(f"unknown interval method {method!r} (exact, wilson)")


def convergence(flags: pd.DataFrame, points: int = 40, confidence: float = 0.95, method: str = "exact") -> pd.DataFrame:
    """The running estimate and its interval after the first n samples, at log-spaced n."""
    n_total = len(flags)
    ns = np.unique(np.geomspace(min(10, n_total), n_total, points).astype(int))
    counts = flags.cumsum().to_numpy()[ns - 1]
    frames = []
    for j, mode in enumerate(flags.columns):
        k = counts[:, j].astype(float)
        lo, hi = proportion_ci_many(k, ns, confidence, method)
        frames.append(pd.DataFrame({"samples": ns, "failure_mode": mode, "probability": k / ns, "ci_low": lo,
                                    "ci_high": hi}))
    return pd.concat(frames, ignore_index=True)


# ---------------------------------------------------------------- global sensitivity (SALib)
def unit_problem(names: Sequence[str]) -> dict:
    """A SALib problem over the unit hypercube: the study maps each coordinate through its input's
    inverse CDF (Sobol indices are unchanged by such a per-input monotone map)."""
    return {"num_vars": len(names), "names": list(names), "bounds": [[0.0, 1.0]] * len(names)}


def sobol_indices(problem: dict, evaluate: Callable[[np.ndarray], np.ndarray], base: int, seed: int,
                  confidence: float = 0.95) -> dict:
    """First- and total-order Sobol indices with confidence intervals (SALib: Saltelli's sampling
    with a scrambled Sobol sequence, `SALib.analyze.sobol`, bootstrap intervals).

    `evaluate(X)` maps the (base * (D + 2)) x D sample to a dict of output name -> values.
    Returns output name -> DataFrame(parameter, S1, S1_conf, ST, ST_conf)."""
    from SALib.analyze import sobol as sobol_analyze
    from SALib.sample import sobol as sobol_sample

    X = sobol_sample.sample(problem, base, calc_second_order=False, seed=seed)
    Y = evaluate(X)
    out = {}
    for name, y in Y.items():
        res = sobol_analyze.analyze(problem, np.asarray(y, dtype=float), calc_second_order=False,
                                    conf_level=confidence, seed=seed)
        out[name] = pd.DataFrame({"parameter": problem["names"], "S1": res["S1"], "S1_conf": res["S1_conf"],
                                  "ST": res["ST"], "ST_conf": res["ST_conf"]})
    return out


def morris_screen(problem: dict, evaluate: Callable[[np.ndarray], np.ndarray], trajectories: int, seed: int,
                  levels: int = 4, confidence: float = 0.95) -> dict:
    """Morris elementary effects (SALib): output name -> DataFrame(parameter, mu_star,
    mu_star_conf, sigma), mu_star in the output's units per unit of the hypercube coordinate."""
    from SALib.analyze import morris as morris_analyze
    from SALib.sample import morris as morris_sample

    X = morris_sample.sample(problem, trajectories, num_levels=levels, seed=seed)
    Y = evaluate(X)
    out = {}
    for name, y in Y.items():
        res = morris_analyze.analyze(problem, X, np.asarray(y, dtype=float), conf_level=confidence,
                                     num_levels=levels, seed=seed)
        out[name] = pd.DataFrame({"parameter": problem["names"], "mu_star": res["mu_star"],
                                  "mu_star_conf": res["mu_star_conf"], "sigma": res["sigma"]})
    return out


def ranking(table: pd.DataFrame, column: str) -> list[str]:
    return list(table.sort_values(column, ascending=False)["parameter"])
