"""Small failure probabilities (study/tramcar_rare.py; study/reliability.py --method form, sorm,
is, subset), through the FMU:

- the config's four distribution kinds become OpenTURNS distributions with the same inverse CDF;
- the normalised margins are < 0 exactly where --method mc counts a failure;
- a case with an exactly known answer near 1e-6: only the impact velocity scatters (normal), the
  braking distance grows monotonically with it, so P(S > L) = Phi(-(v* - mu) / sigma) with
  S(v*) = L found by root-finding on the FMU itself: FORM and SORM within 2 %, is and subset within
  three times their reported CoV;
- near 2e-3 every method agrees with crude Monte Carlo (100,000 samples) within the MC interval
  widened by the method's own uncertainty, and any_failure is not below the largest single mode;
- limits that can never be exceeded give 0 / a "no failure found" row, never a crash; limits that
  are always exceeded give 1;
- --method mc is the default and writes the same probabilities.csv, with its old columns.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pandas as pd
import pytest
from scipy import optimize, stats

from helpers import REPO

STUDY = REPO / "study"
sys.path.insert(0, str(STUDY))

import tramcar_rare as rare  # noqa: E402
import tramcar_reliability as rel  # noqa: E402
import tramcar_runs as tr  # noqa: E402

MU, SIGMA = 5.0, 0.4  # m/s: the impact velocity of the known cases
DISTANCE = "braking_distance_above_limit"


@pytest.fixture(scope="module")
def nominal(fmu_path):
    return tr.start_values_of(fmu_path)


def _distance(fmu_path, v: float) -> float:
    runner = tr.fast_runner(tr.FmuRef.from_file(fmu_path))
    return float(runner.run(["tramcar.initialVelocity"], [[v]], 10.0)[0, tr.FAST_OUTPUTS.index("brakingDistance")])


def _exact(fmu_path, L: float) -> float:
    """P(S > L) for v ~ N(MU, SIGMA): v* from S(v*) = L by Brent's method on the FMU's own S(v)."""
    v_star = optimize.brentq(lambda v: _distance(fmu_path, v) - L, MU, MU + 8 * SIGMA, xtol=1e-10, rtol=1e-14)
    return float(stats.norm.sf((v_star - MU) / SIGMA))


def _config(nominal, L: float, extra: str = "") -> rel.Config:
    import tomllib

    return rel.config_from_dict(tomllib.loads(f"""
[distributions]
"tramcar.initialVelocity" = {{kind = "normal", mean = {MU}, std = {SIGMA}}}
{extra}
[limits]
braking_distance_max = {L!r}
"""), nominal)


def _row(est, mode=DISTANCE):
    return est.table.set_index("failure_mode").loc[mode]


def test_openturns_distributions_have_the_configs_inverse_cdf(nominal):
    specs = {
        "tramcar.mass": {"kind": "normal", "mean": 6000.0, "rel_std": 0.025},
        "tramcar.initialVelocity": {"kind": "uniform", "low": 5.0, "high": 8.0},
        "absorber.frictionCoefficient": {"kind": "truncnormal", "rel_std": 0.05, "low": 0.24, "high": 0.36},
        "absorber.springPreload": {"kind": "lognormal", "rel_std": 0.05},
        "rope.preload": {"kind": "truncnormal", "std": 500.0, "low": 1000.0},  # one-sided
        "rope.axialStiffness": {"kind": "lognormal", "median": 2e7, "sigma": 0.1},
    }
    config = rel.config_from_dict({"distributions": specs}, nominal)
    joint = rare.ot_distribution(config)
    u = np.array([1e-9, 1e-3, 0.2, 0.5, 0.77, 0.999, 1 - 1e-9])
    for j, (name, dist) in enumerate(config.distributions.items()):
        marginal = joint.getMarginal(j)
        q = np.array([marginal.computeQuantile(float(x))[0] for x in u])
        # OpenTURNS inverts the truncated normal's CDF numerically: agreement to ~1e-9 relative
        np.testing.assert_allclose(q, dist.ppf(u), rtol=1e-8, err_msg=name)
        np.testing.assert_allclose([marginal.computeCDF(float(x)) for x in dist.ppf(u)], u, rtol=1e-7, err_msg=name)


def test_margins_are_negative_exactly_where_mc_counts_a_failure(fmu_path, nominal):
    config = rel.load_config(STUDY / "reliability_example.toml", nominal)
    inputs = rel.sample(config, 400, 5)
    names, values, stops = rel.fmu_cases(config, inputs, nominal)
    results = tr.run_final(fmu_path, names, values, stops, workers=1, progress=False)
    flags = rel.failure_flags(results, rel.breaking_force_of(config, inputs, nominal), config)
    g = rel.margins(results, rel.breaking_force_of(config, inputs, nominal), config, stops,
                    rel.reserve_of(config, inputs, nominal))
    assert list(g.columns) == list(flags.columns)
    for mode in flags.columns:
        assert ((g[mode] < 0) == flags[mode]).all(), mode
        assert 0 < flags[mode].sum() < len(flags), mode  # both sides are exercised
    # a continuous margin where the output is continuous: the braking distance's is (L - S) / L
    np.testing.assert_allclose(g[DISTANCE], (10.0 - results["brakingDistance"]) / 10.0, rtol=0, atol=1e-12)


@pytest.fixture(scope="module")
def known_1e6(fmu_path):
    L = round(_distance(fmu_path, MU + 4.75 * SIGMA), 3)
    return L, _exact(fmu_path, L)


@pytest.mark.parametrize("method", ["form", "sorm", "is", "subset"])
def test_exactly_known_probability_near_1e_6(fmu_path, nominal, known_1e6, method):
    L, exact = known_1e6
    assert 5e-7 < exact < 2e-6
    est = rel.estimate(_config(nominal, L), method, fmu_path, nominal, modes=[DISTANCE], runs_max=10_000,
                       cov_target=0.1, seed=3, workers=1, progress=False)
    r = _row(est)
    assert r["method"] == method and r["converged"], r.to_dict()
    assert r["runs"] <= 10_000 + rare.PILOT
    if method in ("form", "sorm"):
        assert r["probability"] == pytest.approx(exact, rel=0.02)  # exact in 1-D up to the root's tolerance
        assert r["beta"] == pytest.approx(-stats.norm.ppf(exact), rel=1e-3)
        d = est.design_points.set_index("input").loc["tramcar.initialVelocity"]
        assert d["importance"] == pytest.approx(1.0)
        assert _distance(fmu_path, d["design_point"]) == pytest.approx(L, rel=1e-4)  # the design point is v*
    else:
        assert 0 < r["cov"] < 0.5
        assert abs(r["probability"] - exact) <= 3 * r["cov"] * r["probability"], (r["probability"], exact, r["cov"])
        assert r["ci_low"] < r["probability"] < r["ci_high"]


@pytest.fixture(scope="module")
def near_1e3(fmu_path, nominal):
    """A 2-D case near 2e-3 (velocity and mass), with a second, correlated mode on the rope payout,
    and crude Monte Carlo with 100,000 samples."""
    L = round(_distance(fmu_path, MU + 3.0 * SIGMA), 3)
    extra = """"tramcar.mass" = {kind = "normal", rel_std = 0.05}
[failure_modes.payout_above_level]
output = "rope.payout"
above = %r
""" % (L - 0.01,)
    config = _config(nominal, L, extra)
    mc = rel.estimate(config, "mc", fmu_path, nominal, samples=100_000, seed=21, workers=2, progress=False)
    return config, mc.table.set_index("failure_mode")


@pytest.mark.parametrize("method", ["form", "sorm", "is", "subset"])
def test_every_method_agrees_with_mc_near_1e_3(fmu_path, nominal, near_1e3, method):
    config, mc = near_1e3
    modes = [DISTANCE, "payout_above_level", "any_failure"]
    est = rel.estimate(config, method, fmu_path, nominal, modes=modes, runs_max=6000, cov_target=0.1, seed=5,
                       workers=1, progress=False)
    t = est.table.set_index("failure_mode")
    for mode in modes:
        m, r = mc.loc[mode], t.loc[mode]
        assert 5e-4 < m["probability"] < 1e-2, (mode, m["probability"])
        assert r["converged"], (mode, r.to_dict())
        own = 3 * r["cov"] * r["probability"] if math.isfinite(r["cov"]) else 0.0
        assert m["ci_low"] - own <= r["probability"] <= m["ci_high"] + own, (mode, r["probability"], m.to_dict())
    # the union is not below its largest member (within the estimates' uncertainty)
    largest = max(t.loc[DISTANCE, "probability"], t.loc["payout_above_level", "probability"])
    any_ = t.loc["any_failure"]
    assert any_["method"] == "subset"
    assert any_["probability"] >= largest - 3 * any_["cov"] * any_["probability"] - \
        (3 * max(t.loc[[DISTANCE, "payout_above_level"], "cov"].fillna(0)) * largest)
    assert mc.loc["any_failure", "probability"] >= mc.loc[[DISTANCE, "payout_above_level"], "probability"].max()


# ---------------------------------------------------------------- never / always
NEVER = """
[distributions]
"tramcar.mass" = {kind = "uniform", low = 1000.0, high = 1200.0}
"tramcar.initialVelocity" = {kind = "truncnormal", mean = 3.0, std = 0.1, low = 2.8, high = 3.2}
[limits]
peak_deceleration_max = 1000.0
"""
ALWAYS = NEVER + """
[failure_modes.distance_above_1cm]
output = "brakingDistance"
above = 0.01
"""


@pytest.mark.parametrize("method", ["form", "sorm", "is", "subset"])
def test_limits_never_exceeded_give_0_or_no_failure_found_and_always_exceeded_give_1(fmu_path, nominal, method):
    import tomllib

    config = rel.config_from_dict(tomllib.loads(ALWAYS), nominal)
    est = rel.estimate(config, method, fmu_path, nominal, modes=[DISTANCE, "distance_above_1cm"], runs_max=3000,
                       seed=1, workers=1, progress=False)
    t = est.table.set_index("failure_mode")
    never, always = t.loc[DISTANCE], t.loc["distance_above_1cm"]
    # never: no number (the row says "no failure found" and why); an upper bound where subset gives one
    assert not never["converged"] and math.isnan(never["probability"]), never.to_dict()
    assert never["trust"].startswith("no failure found"), never.to_dict()
    # always: 1, with the exact binomial lower bound of the samples that all failed, and no false CoV
    assert always["probability"] == 1.0 and always["converged"], always.to_dict()
    assert always["ci_high"] == 1.0 and 0.98 < always["ci_low"] < 1.0, always.to_dict()
    if method in ("form", "sorm"):  # no limit-state boundary: the design point search fails on both
        for r in (never, always):
            assert "did not converge" in r["note"] and "pilot: " in r["note"]
        assert "every one of the 200 pilot runs fails" in always["trust"]
    else:  # importance sampling falls back to subset simulation without a design point
        assert always["method"] == never["method"] == "subset"
        assert always["cov"] == 0.0 and always["samples"] <= 420, always.to_dict()  # one first level, not repeated
        # the levels went down to about p0^7 without a failure: P is below that, no more is known
        assert 0 < never["ci_high"] < 1e-5 and "raise --runs-max" in never["trust"], never.to_dict()


# ---------------------------------------------------------------- the command
def _cli(tmp_path, name, config_text, *extra):
    import reliability

    cfg = tmp_path / "config.toml"
    cfg.write_text(config_text)
    out = tmp_path / name
    reliability.main(["--config", str(cfg), "--out", str(out), "--workers", "1", "--no-progress", "--seed", "4",
                      *extra])
    return out


def test_the_command_writes_each_methods_files(fmu_path, tmp_path, known_1e6):
    L, exact = known_1e6
    text = f"""
[distributions]
"tramcar.initialVelocity" = {{kind = "normal", mean = {MU}, std = {SIGMA}}}
[limits]
braking_distance_max = {L!r}
"""
    out = _cli(tmp_path, "is", text, "--method", "is", "--runs-max", "2000", "--cov-target", "0.2",
               "--fmu", str(fmu_path))
    for name in ("probabilities.csv", "design_points.csv", "importance.png", "convergence.png", "convergence.csv",
                 "report.md", "summary.json"):
        assert (out / name).is_file(), name
    probs = pd.read_csv(out / "probabilities.csv")
    assert list(probs.columns) == rare.COLUMNS
    p = probs.set_index("failure_mode").loc[DISTANCE]
    assert p["method"] == "is" and p["runs"] <= 2000 + rare.PILOT
    assert abs(p["probability"] - exact) <= 3 * p["cov"] * p["probability"]
    report = (out / "report.md").read_text()
    assert "Importance sampling" in report and "importance.png" in report
    import json

    summary = json.loads((out / "summary.json").read_text())
    assert summary["method"] == "is" and summary["estimates"][DISTANCE]["converged"]
    # mc: the default, and the same file (its old columns) when asked for by name
    a = _cli(tmp_path, "default", text, "--samples", "300", "--fmu", str(fmu_path), "--no-figures")
    b = _cli(tmp_path, "mc", text, "--samples", "300", "--method", "mc", "--fmu", str(fmu_path), "--no-figures")
    assert (a / "probabilities.csv").read_bytes() == (b / "probabilities.csv").read_bytes()
    assert list(pd.read_csv(a / "probabilities.csv").columns) == ["failure_mode", "probability", "ci_low", "ci_high",
                                                                  "samples"]
    with pytest.raises(SystemExit):
        _cli(tmp_path, "none", text, "--fmu", str(fmu_path))  # mc needs --samples


def test_process_pool_and_dask_give_the_in_process_estimates(fmu_path, nominal, known_1e6):
    # Importance sampling sends blocks of 500 points and the pilot one of 200 to the pool or the Dask
    # workers (FORM's small blocks run in this process): the same seed gives the same numbers on
    # every backend.
    from dask.distributed import LocalCluster

    L, _ = known_1e6
    config = _config(nominal, L)
    kw = dict(modes=[DISTANCE], runs_max=1500, cov_target=0.01, seed=8, progress=False)
    local = rel.estimate(config, "is", fmu_path, nominal, workers=1, **kw).table
    pool = rel.estimate(config, "is", fmu_path, nominal, workers=2, **kw).table
    with LocalCluster(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None) as cluster:
        dask = rel.estimate(config, "is", fmu_path, nominal, scheduler=cluster.scheduler_address, **kw).table
    cols = ["probability", "cov", "runs", "samples", "beta"]
    assert local.loc[0, "samples"] >= 1000  # two blocks of 500 went out
    pd.testing.assert_frame_equal(pool[cols], local[cols], check_exact=True)
    pd.testing.assert_frame_equal(dask[cols], local[cols], check_exact=True)


def test_mc_reproduces_the_committed_example_bit_for_bit(fmu_path, tmp_path):
    # "--method mc gives today's probabilities.csv bit for bit": the committed run of
    # study/regenerate_results.sh (100,000 samples of study/reliability_example.toml) again, on two
    # workers; the Sobol part of that run does not touch these samples. A change of the physics
    # that moves any count fails here until the results are regenerated.
    import reliability

    out = tmp_path / "mc"
    reliability.main(["--config", str(STUDY / "reliability_example.toml"), "--samples", "100000", "--out", str(out),
                      "--workers", "2", "--no-progress", "--no-figures", "--fmu", str(fmu_path)])
    committed = STUDY / "results" / "reliability" / "probabilities.csv"
    assert (out / "probabilities.csv").read_bytes() == committed.read_bytes()
