"""The fast run path (study/tramcar_runs.py: FastRunner, run_final) and the reliability study
(study/reliability.py, study/tramcar_reliability.py).

- the fast path's final outputs equal simulate_fmu's (the study's old path) to the last bit;
- failure probabilities of cases with known answers: a distribution entirely inside / outside a
  limit gives 0 / 1 with the Clopper-Pearson bounds written out by hand; an exceedance probability
  that follows from docs/MODEL.md's closed form (the FMU's estimatedBrakingDistance);
- Sobol indices and Morris effects of a small additive function with known values;
- the Dask path and the process pool give the in-process numbers.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pandas as pd
import pytest

from helpers import REPO

STUDY = REPO / "study"
sys.path.insert(0, str(STUDY))

import tramcar_reliability as rel  # noqa: E402
import tramcar_runs as tr  # noqa: E402

# (start values, stop time): the default, the heaviest and fastest cell, a run-up on a steeper
# shaft, a light slow car with more rope pretension, a car the absorbers cannot hold (few plates).
CASES = [
    ({}, 10.0),
    ({"tramcar.mass": 5000.0, "tramcar.initialVelocity": 7.0}, 10.0),
    ({"tramcar.startPosition": -12.0, "tramcar.initialVelocity": 0.0, "shaft.angle": 25.0}, 13.0),
    ({"tramcar.mass": 1000.0, "tramcar.initialVelocity": 3.0, "rope.preload": 1500.0}, 10.0),
    ({"tramcar.mass": 5000.0, "tramcar.initialVelocity": 6.0, "absorber.springPreload": 9000.0}, 6.0),
]


@pytest.fixture(scope="module")
def ref(fmu_path):
    return tr.FmuRef.from_file(fmu_path)


def test_fast_path_equals_simulate_fmu_to_the_last_bit(ref):
    runner = tr.fast_runner(ref)
    saw_not_held = False
    for start_values, stop in CASES:
        old = tr.run_case(ref, {"start_values": start_values, "stop_time": stop, "output_interval": 0.01})
        names = list(start_values)
        new = runner.run(names, np.array([[start_values[k] for k in names]]).reshape(1, len(names)), stop)[0]
        for j, name in enumerate(tr.FAST_OUTPUTS):
            assert new[j] == float(old[name]), (start_values, name, new[j], old[name])
        saw_not_held |= not old["arrested"]
    assert saw_not_held, "one case must end not arrested, so that the Booleans are compared both ways"


def test_fast_path_resets_every_parameter_between_cases(ref):
    # One instance: a heavy fast case, then a case that sets nothing, must give the defaults.
    runner = tr.fast_runner(ref)
    heavy = runner.run(["tramcar.mass", "tramcar.initialVelocity"], [[5000.0, 7.0]], 10.0)
    default = runner.run([], np.zeros((1, 0)), 10.0)
    fresh = tr.run_case(ref, {"start_values": {}, "stop_time": 10.0, "output_interval": 0.1})
    assert default[0, tr.FAST_OUTPUTS.index("brakingDistance")] == fresh["brakingDistance"]
    assert heavy[0, 0] != default[0, 0]
    with pytest.raises(KeyError):
        runner.run(["tramcar.colour"], [[1.0]], 10.0)
    with pytest.raises(ValueError):
        runner.run(["absorber.count"], [[2.5]], 10.0)


def test_process_pool_and_dask_give_the_in_process_numbers(fmu_path):
    from dask.distributed import LocalCluster

    rng = np.random.default_rng(7)
    names = ["tramcar.mass", "tramcar.initialVelocity", "absorber.frictionCoefficient", "absorber.count"]
    values = np.column_stack([rng.uniform(1000, 6000, 300), rng.uniform(3, 8, 300), rng.uniform(0.27, 0.33, 300),
                              rng.integers(2, 4, 300)])
    local = tr.run_final(fmu_path, names, values, 10.0, workers=1, progress=False)
    pool = tr.run_final(fmu_path, names, values, 10.0, workers=2, progress=False, chunk=37)
    with LocalCluster(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None) as cluster:
        dask = tr.run_final(fmu_path, names, values, 10.0, scheduler=cluster.scheduler_address, progress=False,
                            chunk=41)
    assert list(local.columns) == tr.FAST_OUTPUTS
    pd.testing.assert_frame_equal(pool, local, check_exact=True)
    pd.testing.assert_frame_equal(dask, local, check_exact=True)
    assert local["brakingDistance"].nunique() == 300  # every row is its own case


# ---------------------------------------------------------------- the command
def _run(tmp_path, config_text, samples, *extra):
    import reliability

    cfg = tmp_path / "config.toml"
    cfg.write_text(config_text)
    out = tmp_path / "out"
    args = reliability.parse_args(["--config", str(cfg), "--samples", str(samples), "--out", str(out),
                                   "--workers", "1", "--no-progress", "--seed", "11", *extra])
    return reliability.run(args), out


def _fmu_arg(fmu_path):
    return ["--fmu", str(fmu_path), "--no-figures"]  # the figures are drawn by the --sobol test below


def test_probabilities_are_0_and_1_for_distributions_inside_and_outside_the_limits(fmu_path, tmp_path):
    # Light, slow cars: about 0.14 m of braking, rope force far below 180 kN / 3, always held.
    n = 400
    res, out = _run(tmp_path, """
[distributions]
"tramcar.mass" = {kind = "uniform", low = 1000.0, high = 1200.0}
"tramcar.initialVelocity" = {kind = "truncnormal", mean = 3.0, std = 0.1, low = 2.8, high = 3.2}
[limits]
braking_distance_max = 10.0
peak_deceleration_max = 1000.0
[failure_modes.distance_above_1cm]
output = "brakingDistance"
above = 0.01
""", n, *_fmu_arg(fmu_path))
    probs = pd.read_csv(out / "probabilities.csv")
    assert list(probs.columns) == ["failure_mode", "probability", "ci_low", "ci_high", "samples"]
    p = probs.set_index("failure_mode")
    assert (p["samples"] == n).all()
    # Clopper-Pearson at 95 %: k = 0 gives [0, 1 - 0.025^(1/n)], k = n gives [0.025^(1/n), 1].
    for mode in rel.FAILURE_MODES:
        assert p.loc[mode, "probability"] == 0.0, mode
        assert p.loc[mode, "ci_low"] == 0.0
        assert p.loc[mode, "ci_high"] == pytest.approx(1.0 - 0.025 ** (1.0 / n), rel=1e-9)
    assert p.loc["distance_above_1cm", "probability"] == 1.0
    assert p.loc["distance_above_1cm", "ci_low"] == pytest.approx(0.025 ** (1.0 / n), rel=1e-9)
    assert p.loc["distance_above_1cm", "ci_high"] == 1.0
    assert p.loc["any_failure", "probability"] == 1.0
    samples = pd.read_csv(out / "samples.csv")
    assert len(samples) == n
    assert samples["tramcar.mass"].between(1000.0, 1200.0).all()
    assert samples["tramcar.initialVelocity"].between(2.8, 3.2).all()
    assert samples["brakingDistance"].between(0.01, 10.0).all()


def _closed_form_coefficients(md_start):
    """docs/MODEL.md: S = [M v1^2 lambda / 2 + N (F_k - T0)^2 / (2 k0)] / (N F_k - M g s_e), v1 = m v0 / M,
    written as S = A v0^2 + B for the FMU's default parameters."""
    g = md_start
    m, md = g["tramcar.mass"], g["door.mass"]
    M = m + md
    N = g["absorber.count"]
    r, J = g["absorber.rollerRadius"], g["absorber.rollerInertia"]
    Fk = g["absorber.frictionSurfaces"] * g["absorber.frictionCoefficient"] * g["absorber.springPreload"] \
        * g["absorber.frictionRadius"] / r
    T0, k0 = g["rope.preload"], g["rope.axialStiffness"] / g["rope.freeLength"]
    lam = M / (M + N * (J / r**2 + g["rope.linearDensity"] * g["rope.freeLength"] / 3.0))
    a = math.radians(g["shaft.angle"])
    s_e = math.sin(a) - g["shaft.travelResistance"] * math.cos(a)
    den = N * Fk - M * g["shaft.gravity"] * s_e
    A = 0.5 * M * (m / M) ** 2 * lam / den
    B = N * (Fk - T0) ** 2 / (2.0 * k0) / den
    return A, B


def test_exceedance_probability_follows_from_the_closed_form(fmu_path, tmp_path):
    # v0 uniform on [3, 7] at the default 3000 kg: S = A v0^2 + B exceeds L when v0 > v* =
    # sqrt((L - B) / A), so P(S > L) = (7 - v*) / 4.
    A, B = _closed_form_coefficients(tr.start_values_of(fmu_path))
    L = A * 5.5**2 + B  # v* = 5.5 m/s: P = 0.375
    n = 2000
    res, out = _run(tmp_path, f"""
[distributions]
"tramcar.initialVelocity" = {{kind = "uniform", low = 3.0, high = 7.0}}
[failure_modes.closed_form_distance_above_L]
output = "estimatedBrakingDistance"
above = {L!r}
""", n, *_fmu_arg(fmu_path))
    samples = pd.read_csv(out / "samples.csv")
    v0 = samples["tramcar.initialVelocity"].to_numpy()
    np.testing.assert_allclose(samples["estimatedBrakingDistance"], A * v0**2 + B, rtol=1e-9)
    p = pd.read_csv(out / "probabilities.csv").set_index("failure_mode").loc["closed_form_distance_above_L"]
    assert p["probability"] == np.mean(v0 > 5.5)  # the tool counts what the closed form says
    exact = (7.0 - 5.5) / 4.0
    assert p["ci_low"] < exact < p["ci_high"]
    assert p["ci_high"] - p["ci_low"] < 0.05
    # The simulated braking distance is within about 1 % of the closed form (MODEL.md), so its
    # exceedance of L lies within the closed form's probability at L / 1.02 and L * 1.02.
    def p_cf(level):
        return float(np.clip((7.0 - math.sqrt((level - B) / A)) / 4.0, 0.0, 1.0))

    p_sim = float(np.mean(samples["brakingDistance"] > L))
    assert p_cf(L * 1.02) - 0.03 < p_sim < p_cf(L / 1.02) + 0.03


def test_convergence_intervals_are_scipys_binomtest_intervals():
    # The convergence curves use a vectorized form (beta quantiles, Wilson's closed form); they must
    # give scipy.stats.binomtest's intervals, which the probability table reports.
    for method in ("exact", "wilson"):
        for n in (1, 9, 400, 5000):
            for k in sorted({0, 1, n // 3, n - 1, n}):
                lo, hi = rel.proportion_ci_many([k], [n], 0.95, method)
                assert (lo[0], hi[0]) == pytest.approx(rel.proportion_ci(k, n, 0.95, method), abs=1e-9), (method, n, k)
    flags = pd.DataFrame({"a": np.arange(1000) % 7 == 0, "b": np.zeros(1000, bool)})
    conv = rel.convergence(flags).groupby("failure_mode").last()
    table = rel.probabilities(flags).set_index("failure_mode")
    for col in ("probability", "ci_low", "ci_high"):
        assert list(conv[col]) == pytest.approx(list(table[col]), abs=1e-9)
    assert table.loc["a", "probability"] == 143 / 1000


# ---------------------------------------------------------------- SALib on a known function
def test_sobol_and_morris_of_an_additive_function():
    # f = x1 + 2 x2 + 3 x3 + 0 x4 on the unit cube: Var = (1 + 4 + 9) / 12, S_i = ST_i = a_i^2 / 14;
    # every elementary effect of input i is a_i, so Morris gives mu* = |a_i| and sigma = 0.
    a = np.array([1.0, 2.0, 3.0, 0.0])
    problem = rel.unit_problem(["x1", "x2", "x3", "x4"])

    def evaluate(X):
        return {"f": X @ a}

    sob = rel.sobol_indices(problem, evaluate, base=4096, seed=3)["f"].set_index("parameter")
    exact = a**2 / 14.0
    np.testing.assert_allclose(sob["S1"], exact, atol=1e-3)
    np.testing.assert_allclose(sob["ST"], exact, atol=1e-3)
    assert (sob["S1_conf"] < 0.05).all() and (sob["ST_conf"] < 0.05).all()
    assert list(sob.sort_values("ST", ascending=False).index[:3]) == ["x3", "x2", "x1"]
    mor = rel.morris_screen(problem, evaluate, trajectories=20, seed=3)["f"].set_index("parameter")
    np.testing.assert_allclose(mor["mu_star"], np.abs(a), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(mor["sigma"], 0.0, atol=1e-9)


def test_example_config_with_sobol_ranks_mass_before_velocity_on_the_paper_grid(fmu_path, tmp_path):
    import reliability

    out = tmp_path / "example"
    args = reliability.parse_args(["--config", str(STUDY / "reliability_example.toml"), "--samples", "500", "--out",
                                   str(out), "--workers", "1", "--no-progress", "--sobol", "--sobol-base", "128",
                                   "--morris-trajectories", "6", "--fmu", str(fmu_path)])
    res = reliability.run(args)
    for name in ("probabilities.csv", "samples.csv", "sobol.csv", "morris.csv", "convergence.csv", "report.md",
                 "distributions.png", "convergence.png", "sobol.png"):
        assert (out / name).is_file(), name
    sobol = pd.read_csv(out / "sobol.csv")
    assert list(sobol.columns) == ["envelope", "output", "parameter", "S1", "S1_conf", "ST", "ST_conf", "rank_ST"]
    paper = sobol[(sobol["envelope"] == "paper grid") & (sobol["output"] == "brakingDistance")].set_index("parameter")
    assert paper.loc["tramcar.mass", "ST"] > paper.loc["tramcar.initialVelocity", "ST"]
    sens = res["sensitivity"]
    assert sens["anova_F_mass"] > sens["anova_F_velocity"]  # the paper's conclusion, by its method
    assert set(sobol[sobol["envelope"] == "config"]["parameter"]) == set(rel.load_config(
        STUDY / "reliability_example.toml", tr.start_values_of(fmu_path)).names)
