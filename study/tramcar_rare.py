"""Small failure probabilities over the FMU with OpenTURNS: FORM, SORM, importance sampling at the
FORM design point and subset simulation, one estimate per failure mode (and crude Monte Carlo, `mc`,
as study/reliability.py has always done it).

Only glue is written here; every algorithm is OpenTURNS':
- the config's distributions (tramcar_reliability.make_distribution: uniform, normal, lognormal,
  truncnormal) as OpenTURNS distributions with the same parameters, hence the same inverse CDF;
- per failure mode a limit-state function, the normalised margin of tramcar_reliability.margins
  (< 0 is failure, exactly where mc counts a failure), as an `ot.PythonFunction` whose
  `func_sample` sends the whole block of points to the FMU's fast path (tramcar_runs.FastPool:
  one FMU run per point, the block through the process pool or a Dask scheduler);
- the result rows, design points, importance factors and convergence histories.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

import tramcar_reliability as rel
from tramcar_runs import FAST_OUTPUTS, FastPool, run_final, start_values_of

METHODS = ("mc", "form", "sorm", "is", "subset")
COLUMNS = ["failure_mode", "probability", "ci_low", "ci_high", "samples", "method", "cov", "runs", "beta", "converged",
           "trust"]
# Finite-difference step of FORM's gradient and SORM's Hessian, per input, as a fraction of the
# input's standard deviation. Measured (study/README.md): the gradient of every margin agrees to
# 6-7 digits for steps of 1e-2 to 1e-4 sigma; rounding noise shows below 1e-5 sigma.
FD_STEP = 1e-3
P0 = 0.1  # subset simulation: conditional probability of each intermediate level
IS_BLOCK = 500  # importance sampling: FMU runs per block (the CoV is checked after each block)


@dataclass
class Estimates:
    """What `estimate` returns: see tramcar_reliability.estimate."""

    method: str
    table: pd.DataFrame
    design_points: pd.DataFrame = field(default_factory=pd.DataFrame)
    history: pd.DataFrame = field(default_factory=pd.DataFrame)
    assumptions: str = ""
    seconds: float = 0.0
    runs: int = 0


# ---------------------------------------------------------------- distributions
def ot_marginal(dist):
    """The OpenTURNS distribution of a frozen scipy distribution made by make_distribution, with
    the same parameters (so the same CDF and inverse CDF)."""
    import openturns as ot

    name = dist.dist.name
    kw = dict(dist.kwds)
    loc, scale = float(kw.get("loc", 0.0)), float(kw.get("scale", 1.0))
    if name == "uniform":
        return ot.Uniform(loc, loc + scale)
    if name == "norm":
        return ot.Normal(loc, scale)
    if name == "lognorm":
        sigma = float(kw["s"]) if "s" in kw else float(dist.args[0])
        return ot.LogNormal(math.log(scale), sigma, loc)
    if name == "truncnorm":
        a, b = (float(kw["a"]), float(kw["b"])) if "a" in kw else map(float, dist.args[:2])
        low, high = loc + a * scale, loc + b * scale
        if not (math.isfinite(low) or math.isfinite(high)):
            return ot.Normal(loc, scale)
        # A one-sided cut: the other bound 40 sigma out, where the normal's tail (1e-349) is zero in
        # double precision. OpenTURNS' TruncatedNormal inverts its CDF far more accurately than the
        # generic TruncatedDistribution does (4e-7 relative at 1 - 1e-9).
        low = low if math.isfinite(low) else loc - 40.0 * scale
        high = high if math.isfinite(high) else loc + 40.0 * scale
        return ot.TruncatedNormal(loc, scale, low, high)
    raise ValueError(f"no OpenTURNS counterpart for scipy's {name}")


def ot_distribution(config: rel.Config):
    """The joint input distribution: the config's marginals, independent."""
    import openturns as ot

    marginals = [ot_marginal(d) for d in config.distributions.values()]
    joint = ot.JointDistribution(marginals)
    joint.setDescription(config.names)
    return joint


# ---------------------------------------------------------------- the limit state on the FMU
class LimitState:
    """Points in physical units (one column per config input) -> the FMU's final outputs -> the
    normalised margins of every failure mode. `counter[mode]` counts the FMU runs spent for a mode."""

    def __init__(self, config: rel.Config, nominal: dict, pool: FastPool):
        self.config, self.nominal, self.pool = config, nominal, pool
        self.counter: dict[str, int] = {}
        self.limit: dict[str, int | None] = {}  # mode -> counter value its function may not pass

    def margins(self, X: np.ndarray) -> dict:
        """mode -> margin array of the points X (rows), one FMU run per row."""
        inputs = pd.DataFrame(np.asarray(X, dtype=float).reshape(-1, len(self.config.names)),
                              columns=self.config.names)
        names, values, stops = rel.fmu_cases(self.config, inputs, self.nominal)
        out = self.pool.run(names, values, stops)
        results = {k: out[:, j] for j, k in enumerate(FAST_OUTPUTS)}
        return rel.margin_arrays(results, rel.breaking_force_of(self.config, inputs, self.nominal), self.config,
                                 stops, rel.reserve_of(self.config, inputs, self.nominal))

    def function(self, mode: str, fd_step: float, budget: int | None = None):
        """The limit-state function of `mode` as an OpenTURNS function: whole samples at once,
        gradient and Hessian by centred finite differences with step fd_step x sigma per input.
        `budget`: FMU runs this function may still spend (then it raises, which stops the
        algorithm that called it)."""
        import openturns as ot

        self.counter.setdefault(mode, 0)
        self.limit[mode] = None if budget is None else self.counter[mode] + int(budget)

        def func_sample(X):
            X = np.asarray(X, dtype=float)
            limit = self.limit.get(mode)
            if limit is not None and self.counter[mode] + len(X) > limit:
                raise RuntimeError(f"the runs allowed ({budget}, --runs-max) are spent")
            self.counter[mode] += len(X)
            return self.margins(X)[mode].reshape(-1, 1)

        f = ot.PythonFunction(len(self.config.names), 1, func_sample=func_sample)
        f.setInputDescription(self.config.names)
        f.setOutputDescription([mode])
        steps = ot.Point([fd_step * float(d.std()) if np.isfinite(d.std()) and d.std() > 0 else fd_step
                          for d in self.config.distributions.values()])
        f.setGradient(ot.CenteredFiniteDifferenceGradient(steps, f.getEvaluation()))
        f.setHessian(ot.CenteredFiniteDifferenceHessian(steps, f.getEvaluation()))
        return f


def _event(dist, f):
    import openturns as ot

    return ot.ThresholdEvent(ot.CompositeRandomVector(f, ot.RandomVector(dist)), ot.Less(), 0.0)


def _beta(p: float) -> float:
    """Generalised reliability index -Phi^-1(P) (inf for P = 0, -inf for P = 1)."""
    return float(-stats.norm.ppf(p)) if p == p else math.nan


def _row(mode, method, p, lo, hi, samples, cov, runs, beta, converged, trust, note, seconds):
    return {"failure_mode": mode, "probability": p, "ci_low": lo, "ci_high": hi, "samples": samples,
            "method": method, "cov": cov, "runs": runs, "beta": beta, "converged": converged, "trust": trust,
            "note": note, "seconds": seconds}


def _normal_ci(p, cov, confidence):
    z = float(stats.norm.ppf(0.5 + confidence / 2.0))
    half = z * cov * p
    return max(0.0, p - half), min(1.0, p + half)


# ---------------------------------------------------------------- FORM / SORM
def _design_point_search(event, start, second_order: bool = False):
    """FORM (or SORM) with AbdoRackwitz (gradient by finite differences through the FMU), and
    Cobyla (no gradient) from the same start if AbdoRackwitz does not converge. Returns
    (algorithm result or None, optimizer name, message)."""
    import openturns as ot

    messages = []
    for solver in (ot.AbdoRackwitz(), ot.Cobyla()):
        solver.setStartingPoint(start)
        solver.setMaximumIterationNumber(100 if solver.getClassName() == "AbdoRackwitz" else 400)
        solver.setMaximumConstraintError(1e-6)
        algo = (ot.SORM if second_order else ot.FORM)(solver, event)
        try:
            algo.run()
        except Exception as e:  # an optimizer that cannot go on (flat or singular limit state)
            messages.append(f"{solver.getClassName()}: {str(e).splitlines()[0][:160]}")
            continue
        res = algo.getResult()
        opt = res.getOptimizationResult()
        beta = res.getHasoferReliabilityIndex()
        if opt.getStatus() == ot.OptimizationResult.SUCCESS and opt.getConstraintError() <= 1e-4 and math.isfinite(beta):
            return res, solver.getClassName(), "; ".join(messages)
        messages.append(f"{solver.getClassName()}: {opt.getStatusMessage()[:160]} (constraint error "
                        f"{opt.getConstraintError():.2g})")
    return None, "", "; ".join(messages)


# Beyond this reliability index the curvatures are not computed: the inverse CDF of a bounded input
# has no usable derivatives that far out (P < 1e-15 by FORM in any case).
SORM_BETA_MAX = 8.0


def _flat_or_singular(event, res) -> str:
    """Why SORM's curvatures cannot be computed at FORM's design point ('' if they can): a gradient
    of the standard-space limit state that is zero or not finite (a flat margin, e.g. a Boolean
    mode's), or a Hessian that is not finite. (OpenTURNS' SORM would pass them to LAPACK, which
    aborts the process.)"""
    import openturns as ot

    f = ot.StandardEvent(event).getFunction()
    u = res.getStandardSpaceDesignPoint()
    grad = np.asarray(f.gradient(u), dtype=float).ravel()
    if not np.all(np.isfinite(grad)) or float(np.linalg.norm(grad)) == 0.0:
        return "the limit state's gradient there is zero or not finite"
    hess = np.asarray(f.hessian(u), dtype=float)
    if not np.all(np.isfinite(hess)):
        return "the limit state's Hessian there is not finite"
    return ""


def _design_rows(mode, method, res, names) -> list[dict]:
    x = list(res.getPhysicalSpaceDesignPoint())
    u = list(res.getStandardSpaceDesignPoint())
    imp = list(res.getImportanceFactors())
    return [{"failure_mode": mode, "method": method, "input": n, "design_point": x[j], "standard_point": u[j],
             "importance": imp[j], "beta_hl": res.getHasoferReliabilityIndex()} for j, n in enumerate(names)]


def _form_mode(ls, dist, mode, method, fd_step, confidence, budget):
    """FORM or SORM of one mode; `budget`: the FMU runs the design point searches may spend."""
    t0 = time.perf_counter()
    f = ls.function(mode, fd_step, budget)
    event = _event(dist, f)
    res, solver, msg = _design_point_search(event, dist.getMean())
    if res is None:
        note = f"design point search did not converge ({msg})"
        return _row(mode, method, math.nan, math.nan, math.nan, 0, math.nan, ls.counter[mode], math.nan, False,
                    "no: not converged", note, time.perf_counter() - t0), [], None
    p, beta = float(res.getEventProbability()), float(res.getGeneralisedReliabilityIndex())
    note = f"design point by {solver}"
    if method == "sorm":
        flat = _flat_or_singular(event, res)
        if res.getHasoferReliabilityIndex() > SORM_BETA_MAX:
            note += f"; beta > {SORM_BETA_MAX:g}: curvatures not computed, the FORM value"
        elif flat:
            return _row(mode, method, math.nan, math.nan, math.nan, 0, math.nan, ls.counter[mode], math.nan, False,
                        "no: no curvatures", f"design point by {solver}, but {flat}: SORM's curvatures do not "
                        "exist there (FORM's value is in the form row)", time.perf_counter() - t0), [], None
        else:
            # SORM: the same (deterministic) design point search, then the curvatures by finite differences
            sres, ssolver, smsg = _design_point_search(event, dist.getMean(), second_order=True)
            if sres is None:
                return _row(mode, method, math.nan, math.nan, math.nan, 0, math.nan, ls.counter[mode], math.nan,
                            False, "no: not converged", f"SORM's design point search did not converge ({smsg})",
                            time.perf_counter() - t0), [], None
            res, which = sres, ""
            for which, pf, bf in (("Tvedt", res.getEventProbabilityTvedt, res.getGeneralisedReliabilityIndexTvedt),
                                  ("Hohenbichler", res.getEventProbabilityHohenbichler,
                                   res.getGeneralisedReliabilityIndexHohenbichler),
                                  ("Breitung", res.getEventProbabilityBreitung,
                                   res.getGeneralisedReliabilityIndexBreitung)):
                try:
                    p, beta = float(pf()), float(bf())
                except Exception:
                    continue
                if 0.0 <= p <= 1.0:
                    break
            note += f"; SORM ({which}), curvatures by finite differences"
    if res.getIsStandardPointOriginInFailureSpace():
        note += "; the mean point fails (P > 0.5)"
    trust = ("converged; unverified: FORM has no error estimate (a linearised limit state), compare is or subset"
             if method == "form" else
             "converged; unverified: SORM has no error estimate (a quadratic limit state), compare is or subset")
    rows = _design_rows(mode, method, res, ls.config.names)
    return _row(mode, method, p, math.nan, math.nan, 0, math.nan, ls.counter[mode], beta, True, trust, note,
                time.perf_counter() - t0), rows, res


PILOT = 200  # crude Monte-Carlo runs shared by all modes, to check FORM's / SORM's / IS's design point
PILOT_ALPHA = 1e-3  # a method's probability is flagged when the pilot's failure count is this unlikely under it


def _pilot_check(row, pilot: pd.DataFrame | None, confidence: float = 0.95):
    """Flag a form / sorm / is estimate that a small crude Monte Carlo contradicts (a design point
    that misses the failure domain, e.g. where a margin jumps): the pilot's failure count must not be
    less likely than PILOT_ALPHA on either side under the method's probability."""
    if pilot is None or row["failure_mode"] not in pilot.columns:
        return row
    n = len(pilot)
    k = int((pilot[row["failure_mode"]] < 0).sum())
    if not math.isfinite(row["probability"]):
        # No design point (no limit-state boundary was found). Where every pilot run fails, the
        # failure domain covers the sampled inputs: P = 1 by the pilot (its exact binomial lower
        # bound), as crude MC would say; where none fails, say so, and give no number.
        row["runs"] += n
        row["note"] += f"; pilot: {k} failures in {n} crude MC runs"
        if k == n:
            lo, hi = rel.proportion_ci(n, n, confidence)  # Clopper-Pearson
            row.update(probability=1.0, ci_low=lo, ci_high=hi,
                       samples=n, beta=-math.inf, converged=True,
                       trust=f"yes: every one of the {n} pilot runs fails (no limit-state boundary for the design "
                             "point search): P = 1 by crude MC")
        elif k == 0:
            row["trust"] = f"no failure found: no design point, and none of the {n} pilot runs fails"
        return row
    p = min(max(float(row["probability"]), 0.0), 1.0)
    tail = min(float(stats.binom.sf(k - 1, n, p)), float(stats.binom.cdf(k, n, p)))
    row["runs"] += n
    row["note"] += f"; pilot: {k} failures in {n} crude MC runs"
    if tail < PILOT_ALPHA:
        row["trust"] = (f"no: contradicted by the pilot ({k} failures in {n} crude MC runs are that unlikely, "
                        f"{tail:.1g}, under P = {p:.3g}: the design point misses the failure domain); use subset")
        row["converged"] = False
    return row


# ---------------------------------------------------------------- importance sampling
def _is_mode(ls, dist, mode, fd_step, confidence, runs_max, cov_target, seed):
    import openturns as ot

    t0 = time.perf_counter()
    # the design point search may spend half the runs; the sampling (or subset simulation) the rest
    row, design, res = _form_mode(ls, dist, mode, "is", fd_step, confidence, runs_max // 2)
    ls.limit[mode] = None  # the sampling's blocks are counted against runs_max below
    if res is None:  # no design point to centre on: subset simulation for this mode
        srow, hist = _subset_mode(ls, dist, mode, confidence, runs_max - ls.counter[mode], cov_target, seed,
                                  fd_step)
        srow["method"] = "subset"
        srow["note"] = f"importance sampling needs a design point: {row['note']}; subset simulation instead"
        srow["runs"] = ls.counter[mode]
        srow["seconds"] = time.perf_counter() - t0
        return srow, [], hist
    spent = ls.counter[mode]
    blocks = max(1, (runs_max - spent) // IS_BLOCK)
    ot.RandomGenerator.SetSeed(seed)
    algo = ot.PostAnalyticalImportanceSampling(res)
    algo.setBlockSize(IS_BLOCK)
    algo.setMaximumOuterSampling(int(blocks))
    algo.setMaximumCoefficientOfVariation(cov_target)
    algo.setConvergenceStrategy(ot.Full())
    algo.run()
    r = algo.getResult()
    p, cov = float(r.getProbabilityEstimate()), float(r.getCoefficientOfVariation())
    n = int(r.getOuterSampling() * r.getBlockSize())
    conv = np.asarray(algo.getConvergenceStrategy().getSample())
    z = float(stats.norm.ppf(0.5 + confidence / 2.0))
    hist = pd.DataFrame({"failure_mode": mode, "runs": spent + IS_BLOCK * conv[:, 2], "probability": conv[:, 0],
                         "ci_low": np.maximum(0, conv[:, 0] - z * np.sqrt(conv[:, 1])),
                         "ci_high": conv[:, 0] + z * np.sqrt(conv[:, 1])})
    runs = ls.counter[mode]
    if p > 0:
        lo, hi = _normal_ci(p, cov, confidence)
        ok = cov <= cov_target
        trust = f"yes: CoV {cov:.2g} <= {cov_target:g}" if ok else f"partly: CoV {cov:.2g} > target {cov_target:g}"
    else:
        lo, hi, cov, ok = 0.0, math.nan, math.nan, False
        trust = "no failure found"
    note = row["note"] + f"; {n} samples centred at the design point"
    return _row(mode, "is", p, lo, hi, n, cov, runs, _beta(p), p > 0, trust, note, time.perf_counter() - t0), design, \
        hist


# ---------------------------------------------------------------- subset simulation
def _subset_once(event, n_level, seed, stop):
    import openturns as ot

    ot.RandomGenerator.SetSeed(seed)
    algo = ot.SubsetSampling(event)
    algo.setConditionalProbability(P0)
    # One MCMC step of every chain per FMU block: blocks of N p0 points (larger blocks bias
    # OpenTURNS' chains; measured in study/README.md).
    block = max(1, int(round(n_level * P0)))
    algo.setBlockSize(block)
    algo.setMaximumOuterSampling(max(1, n_level // block))
    algo.setStopCallback(stop)
    try:
        algo.run()
    except RuntimeError as e:  # the stop callback: --runs-max reached before the last level
        if "Interruption" not in str(e):
            raise
        return None, algo
    return algo, None


def _subset_mode(ls, dist, mode, confidence, runs_max, cov_target, seed, fd_step):
    """Subset simulation (OpenTURNS SubsetSampling, p0 = 0.1, N = runs_max / 7 per level): repeated
    with the next seeds, and the runs averaged, while the CoV is above `cov_target` and the budget
    allows another run of the same cost."""
    t0 = time.perf_counter()
    f = ls.function(mode, fd_step)
    event = _event(dist, f)
    n_level = max(100, int(runs_max // 7 // 10 * 10))
    start = ls.counter[mode]
    estimates, variances, hist, notes, levels = [], [], [], [], []
    no_failure = False
    cut = None  # (levels, margin level, P(margin < that level)) of a run stopped by --runs-max
    while True:
        before = ls.counter[mode]
        algo, stopped = _subset_once(event, n_level, seed + len(estimates),
                                     lambda: ls.counter[mode] - start >= runs_max)
        if algo is None:
            if not estimates:
                thr = list(stopped.getThresholdPerStep())
                if thr:
                    cut = (len(thr), thr[-1], P0 ** len(thr))
            notes.append(f"a run stopped at --runs-max {runs_max} before it reached the failure domain"
                         + (" (not counted)" if estimates else ""))
            break
        r = algo.getResult()
        thresholds = list(algo.getThresholdPerStep())
        cost = ls.counter[mode] - before
        p = float(r.getProbabilityEstimate())
        if thresholds and thresholds[-1] > 0:  # the levels stopped above the failure domain
            no_failure = True
            cut = (len(thresholds), thresholds[-1], p)
            notes.append(f"smallest margin level reached {thresholds[-1]:.3g} > 0 after {len(thresholds)} levels "
                         f"(P(margin < {thresholds[-1]:.3g}) ~ {p:.2g})")
            break
        if p >= 1.0:  # every sample of the first level fails: nothing to refine, no need to repeat
            estimates.append(1.0)
            variances.append(0.0)
            levels.append(len(thresholds))
            break
        pe = list(algo.getProbabilityEstimatePerStep())
        ce = list(algo.getCoefficientOfVariationPerStep())
        # OpenTURNS' CoV leaves out the first (crude MC) level's term (1 - p0) / (N p0) of Au and
        # Beck's sum over the levels (its per-level list starts at 0): added here
        first = math.sqrt((1 - P0) / (n_level * P0)) if len(pe) > 1 else 0.0
        cov = math.sqrt(float(r.getCoefficientOfVariation()) ** 2 + first * first)
        estimates.append(p)
        variances.append((cov * p) ** 2)
        levels.append(len(thresholds))
        k = len(estimates)
        for j, (pj, cj) in enumerate(zip(pe, ce)):
            cj = cov if j == len(pe) - 1 else math.sqrt(cj * cj + (first * first if j > 0 else
                                                                    (1 - pj) / (n_level * pj)))
            lo, hi = _normal_ci(pj, cj, confidence)
            hist.append({"failure_mode": mode, "runs": before - start + (j + 1) * cost / len(pe), "probability": pj,
                         "ci_low": lo, "ci_high": hi, "repeat": k})
        p_all = float(np.mean(estimates))
        cov_all = math.sqrt(sum(variances)) / k / p_all if p_all > 0 else math.nan
        used = ls.counter[mode] - start
        if not (cov_all > cov_target) or used + cost > runs_max:
            break
    runs = ls.counter[mode] - start
    hist = pd.DataFrame(hist)
    if not estimates:
        # No failure was reached. The failure domain lies inside {margin < the last level}, whose
        # probability (about p0^levels) bounds P from above; no number is given for P itself
        # when the budget ran out (the next levels might have reached it), 0 when the levels
        # stalled above the failure domain (the margin has a floor above 0 there).
        bound = f"P < about {cut[2]:.1g} (P(margin < {cut[1]:.3g}), {cut[0]} levels)" if cut else "no level finished"
        if no_failure:
            return _row(mode, "subset", 0.0, 0.0, cut[2], runs, math.nan, runs, math.inf, False,
                        f"no failure found: the levels stalled above the failure domain; {bound}",
                        "no failure found: " + "; ".join(notes), time.perf_counter() - t0), hist
        return _row(mode, "subset", math.nan, 0.0, cut[2] if cut else math.nan, runs, math.nan, runs, math.nan, False,
                    f"no failure found within --runs-max {runs_max}: {bound}; raise --runs-max",
                    "not converged: " + "; ".join(notes), time.perf_counter() - t0), hist
    p, k = float(np.mean(estimates)), len(estimates)
    cov = math.sqrt(sum(variances)) / k / p if p > 0 else 0.0
    lo, hi = _normal_ci(p, cov, confidence)
    if p >= 1.0:  # all n_level samples failed: the exact binomial lower bound, not a normal interval
        lo, hi = rel.proportion_ci(n_level, n_level, confidence)
    ok = cov <= cov_target
    trust = (f"yes: CoV {cov:.2g} <= {cov_target:g}" if ok else f"partly: CoV {cov:.2g} > target {cov_target:g}") \
        if p < 1 else "yes: every sample of the first level fails"
    note = (f"{k} run(s) of {n_level} samples per level, p0 = {P0:g}, levels {levels}"
            + (f"; {'; '.join(notes)}" if notes else ""))
    return _row(mode, "subset", p, lo, hi, runs, cov, runs, _beta(p), True, trust, note,
                time.perf_counter() - t0), hist


# ---------------------------------------------------------------- crude Monte Carlo
def mc_trust(k: int, n: int, ci_high: float) -> str:
    """Whether a crude Monte-Carlo estimate of k failures in n samples can be trusted."""
    if k >= 10:
        return f"yes: {k} failures in {n}"
    return f"few failures ({k} in {n}): read the interval" if k else f"no failure in {n} samples: P < {ci_high:.2g}"


def _mc(config, fmu, nominal, n, seed, workers, scheduler, progress, modes):
    """As reliability.py has always done it: the same samples, the same exact / Wilson intervals."""
    t0 = time.perf_counter()
    inputs = rel.sample(config, n, seed)
    names, values, stops = rel.fmu_cases(config, inputs, nominal)
    results = run_final(fmu, names, values, stops, workers=workers, scheduler=scheduler, progress=progress,
                        desc="reliability (mc)")
    flags = rel.failure_flags(results, rel.breaking_force_of(config, inputs, nominal), config)
    probs = rel.probabilities(flags, config.confidence, config.ci_method)
    seconds = time.perf_counter() - t0
    rows = []
    for r in probs.itertuples():
        if modes is not None and r.failure_mode not in modes:
            continue
        k = int(flags[r.failure_mode].sum())
        cov = math.sqrt((1 - r.probability) / (n * r.probability)) if k else math.nan
        trust = mc_trust(k, n, r.ci_high)
        rows.append(_row(r.failure_mode, "mc", r.probability, r.ci_low, r.ci_high, n, cov, n, _beta(r.probability),
                         True, trust, f"{n} samples, {config.ci_method} interval", seconds))
    return rows, probs, flags


ASSUMPTIONS = {
    "mc": "Crude Monte Carlo: independent samples of the inputs through their inverse CDFs; the probability is "
          "the share of failed runs, its interval the binomial one of [run] ci_method. Nothing is assumed "
          "about the limit state, but the smallest probability it resolves is about 3 / samples.",
    "form": "FORM: the inputs are mapped to independent standard normals (each input's CDF, then Phi^-1); the "
            "design point is the failure point nearest the origin of that standard space (AbdoRackwitz with "
            "gradients by centred finite differences through the FMU, Cobyla if AbdoRackwitz does not "
            "converge), and the limit state is replaced by its tangent hyperplane there: P = Phi(-beta). "
            "Exact for a limit state that is linear in the standard space; no error estimate; wrong where the "
            "failure domain is curved strongly or has several design points.",
    "sorm": "SORM: FORM's design point, and the limit state replaced by a paraboloid whose curvatures come "
            "from the Hessian by centred finite differences through the FMU (Tvedt's formula, Hohenbichler's "
            "or Breitung's where it is undefined). Exact for a quadratic limit state in the standard space; "
            "no error estimate.",
    "is": "Importance sampling: FORM's design point, then samples of the standard normal centred at it "
          "(OpenTURNS PostAnalyticalImportanceSampling) weighted by the ratio of the densities, in blocks of "
          f"{IS_BLOCK} until the CoV reaches the target or the runs run out. Unbiased whatever the shape of "
          "the limit state, efficient when the failure domain lies around one design point.",
    "subset": f"Subset simulation (OpenTURNS SubsetSampling): the rare event as a product of conditional "
              f"events margin < t_1, t_1 > t_2 > ... > 0, each threshold the p0 = {P0:g} quantile of the "
              f"previous level's N samples, each level's samples from Markov chains of length 1/p0 = "
              f"{int(1 / P0)} started at the previous level's failures (modified Metropolis). The CoV is "
              f"OpenTURNS' estimate, which accounts for the chains' correlation only approximately, plus the "
              f"first level's binomial term (1 - p0) / (N p0), which OpenTURNS leaves out.",
}


def estimate(config: rel.Config, method: str, fmu, nominal: dict | None = None, *, samples=None,
             runs_max: int = 20_000, cov_target: float = 0.1, seed: int = 2016, workers: int = 2,
             scheduler=None, progress: bool = True, modes=None, fd_step=None) -> Estimates:
    """See tramcar_reliability.estimate."""
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r} ({', '.join(METHODS)})")
    if runs_max < 100:
        raise ValueError("runs_max must be at least 100")
    if not cov_target > 0:
        raise ValueError("cov_target must be > 0")
    fmu = Path(fmu)
    nominal = nominal if nominal is not None else start_values_of(fmu)
    fd_step = FD_STEP if fd_step is None else float(fd_step)
    all_modes = list(rel.FAILURE_MODES) + list(config.custom_modes) + ["any_failure"]
    modes = all_modes if modes is None else [m for m in all_modes if m in set(modes)]
    t0 = time.perf_counter()
    if method == "mc":
        rows, _, _ = _mc(config, fmu, nominal, int(samples or runs_max), seed, workers, scheduler, progress, modes)
        table = pd.DataFrame(rows)
        return Estimates("mc", table, assumptions=ASSUMPTIONS["mc"], seconds=time.perf_counter() - t0,
                         runs=int(table["runs"].iloc[0]) if len(table) else 0)

    import openturns as ot

    dist = ot_distribution(config)
    rows, designs, hists = [], [], []
    with FastPool(fmu, workers=workers, scheduler=scheduler, progress=progress, desc=f"reliability ({method})") \
            as pool:
        ls = LimitState(config, nominal, pool)
        pilot = None
        if method in ("form", "sorm", "is"):
            inputs = rel.sample(config, PILOT, seed + 7919)
            pilot = pd.DataFrame(ls.margins(inputs.to_numpy()))
        for mode in modes:
            if mode == "any_failure" or method == "subset":
                row, hist = _subset_mode(ls, dist, mode, config.confidence, runs_max, cov_target, seed, fd_step)
                if mode == "any_failure" and method != "subset":
                    row["note"] = "union of the modes: subset simulation on the smallest normalised margin; " + \
                        row["note"]
                rows.append(row)
                hists.append(hist)
            elif method in ("form", "sorm"):
                row, design, _ = _form_mode(ls, dist, mode, method, fd_step, config.confidence, runs_max)
                rows.append(_pilot_check(row, pilot, config.confidence))
                designs += design
            else:
                row, design, hist = _is_mode(ls, dist, mode, fd_step, config.confidence, runs_max, cov_target, seed)
                rows.append(_pilot_check(row, pilot, config.confidence) if row["method"] == "is" else row)
                designs += design
                hists.append(hist)
        runs = pool.runs
    table = pd.DataFrame(rows)
    history = pd.concat([h for h in hists if len(h)], ignore_index=True) if any(len(h) for h in hists) else \
        pd.DataFrame(columns=["failure_mode", "runs", "probability", "ci_low", "ci_high"])
    text = ASSUMPTIONS[method]
    if pilot is not None:
        text += (f" Each estimate is checked against a pilot of {PILOT} crude Monte-Carlo runs shared by all modes "
                 f"(and counted in each mode's runs): an estimate under which the pilot's failure count has a "
                 f"probability below {PILOT_ALPHA:g} is marked not trusted.")
    if method != "subset":
        text += " any_failure (the union of the modes) is estimated by subset simulation on the smallest " \
                "normalised margin of all modes."
    return Estimates(method, table, pd.DataFrame(designs), history, text, time.perf_counter() - t0, runs)
