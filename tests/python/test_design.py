"""The design tool (study/design.py): from an envelope of cars and limits to the device, through the FMU.

- a case with a closed-form answer (one car, impact at the door, only the braking-distance limit,
  minimise the peak deceleration): the tool's preload is the closed form's (docs/MODEL.md 7.3) within
  about 1 %, meets the limit in the simulation and lies within 0.5 % of a bisection on the simulation;
  on the way, the monotonicity the physics suggests (distance falls, deceleration rises with the
  preload) is checked on the tool's own scan;
- an infeasible config is reported infeasible, naming both conflicting limits and both cars;
- the chosen design meets every limit on the finer envelope (run again here, independently), and
  best.toml loads into reliability.py unchanged and into paper_study.py's --set;
- the optimum agrees with an exhaustive grid within 0.5 % (two counts x two catalogue ropes);
- the [reliability] check rejects a design at the edge of the window and accepts one further in,
  by crude MC and by subset simulation (reliability.py --method); an unknown method fails clearly.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from helpers import REPO, Params

STUDY = REPO / "study"
sys.path.insert(0, str(STUDY))

import design  # noqa: E402
import tramcar_reliability as rel  # noqa: E402
from tramcar_runs import run_final, start_values_of  # noqa: E402


def _run(tmp_path, fmu_path, text, *extra, name="config.toml"):
    cfg = tmp_path / name
    cfg.write_text(text)
    out = tmp_path / "out"
    args = design.parse_args(["--config", str(cfg), "--out", str(out), "--workers", "1", "--no-progress",
                              "--fmu", str(fmu_path), *extra])
    return design.run(args), out


CAR = {"tramcar.mass": 4000.0, "tramcar.initialVelocity": 6.0}
S_MAX = 3.0
CLOSED_FORM = f"""
[envelope]
"tramcar.mass" = [{CAR['tramcar.mass']}]
"tramcar.initialVelocity" = [{CAR['tramcar.initialVelocity']}]
[parameters]
"tramcar.startPosition" = 0.0
[design]
"absorber.springPreload" = {{low = 10000.0, high = 80000.0}}
[limits]
braking_distance_max = {S_MAX}
[objective]
minimize = "peakDeceleration"
"""


def _sim(fmu_path, preloads):
    names = ["tramcar.mass", "tramcar.initialVelocity", "tramcar.startPosition", "absorber.springPreload"]
    rows = [[CAR["tramcar.mass"], CAR["tramcar.initialVelocity"], 0.0, p] for p in np.atleast_1d(preloads)]
    return run_final(fmu_path, names, rows, 10.0, workers=1, progress=False)


def test_closed_form_case_smallest_preload_that_meets_the_distance(fmu_path, tmp_path):
    from scipy.optimize import bisect, brentq

    res, out = _run(tmp_path, fmu_path, CLOSED_FORM, "--no-figures")
    s = res["summary"]
    assert s["feasible"] and s["chosen"]["binding_limit"] == "braking_distance_max"
    fp = s["chosen"]["parameters"]["absorber.springPreload"]

    # The physics the tool could lean on, checked on its own scan: distance falls, deceleration rises.
    scan = pd.read_csv(out / "designs.csv")
    scan = scan[(scan["stage"] == "scan") & (scan["cars_not_held_or_rope_out"] == 0)]
    scan = scan.sort_values("absorber.springPreload")
    assert len(scan) >= 10
    assert (np.diff(scan["braking_distance_max"]) < 0).all()
    assert (np.diff(scan["peak_deceleration_max"]) > 0).all()

    # docs/MODEL.md 7.3, from the spec's closed form (helpers.Params), solved for the preload.
    nominal = start_values_of(fmu_path)

    def closed(p):
        return Params.from_values({**nominal, **CAR, "absorber.springPreload": p}).estimated_braking_distance() - S_MAX

    fp_closed = brentq(closed, 12000.0, 80000.0, xtol=1e-6)
    assert abs(fp - fp_closed) / fp_closed < 0.01, (fp, fp_closed)

    # The simulation: the tool's design meets the limit, and a bisection on the simulation agrees.
    assert _sim(fmu_path, fp)["brakingDistance"].iloc[0] <= S_MAX
    fp_bisect = bisect(lambda p: _sim(fmu_path, p)["brakingDistance"].iloc[0] - S_MAX, 10000.0, 80000.0, xtol=1e-3)
    assert abs(fp - fp_bisect) / fp_bisect < 0.005, (fp, fp_bisect)
    assert fp >= fp_bisect - 1e-3  # on the feasible side of the limit


INFEASIBLE = """
[envelope]
"tramcar.mass" = [1000.0, 5500.0]
"tramcar.initialVelocity" = [7.0]
[design]
"absorber.count" = [2]
"absorber.springPreload" = {low = 10000.0, high = 60000.0}
[limits]
braking_distance_max = 8.0
peak_deceleration_max = 84.0
[objective]
minimize = "peakDeceleration"
"""


def test_an_infeasible_config_names_both_limits_and_both_cars(fmu_path, tmp_path):
    # Two absorbers need about 28 kN of preload to stop the 5.5 t car in 8 m; the 1 t car then
    # gets some 86 m/s2, above the 84 allowed: the window is empty.
    res, out = _run(tmp_path, fmu_path, INFEASIBLE)
    s = res["summary"]
    assert not s["feasible"] and res["chosen"] is None
    assert not (out / "best.toml").exists()
    pair = [c for c in s["conflicts"] if set(c["limits"]) == {"braking_distance_max", "peak_deceleration_max"}]
    assert len(pair) == 1, s["conflicts"]
    cars = {c["limits"][i]: car for i, car in enumerate(pair[0]["cars"]) for c in pair}
    assert cars["braking_distance_max"]["tramcar.mass"] == 5500.0
    assert cars["peak_deceleration_max"]["tramcar.mass"] == 1000.0
    # the ranges each limit alone allows do not meet
    alone = pair[0]["meets_alone"]
    assert alone["peak_deceleration_max"][1] < alone["braking_distance_max"][0]
    lv = s["least_violating"]
    assert lv["min_relative_margin"] < 0
    report = (out / "report.md").read_text()
    assert "No feasible design" in report
    assert "**braking_distance_max** and **peak_deceleration_max** conflict" in report
    assert "m = 1000 kg" in report and "m = 5500 kg" in report
    assert "Least-violating design" in report
    assert (out / "window.png").stat().st_size > 10_000 and (out / "pareto.png").is_file()


SMALL = """
[envelope]
"tramcar.mass" = [1000.0, 5500.0]
"tramcar.initialVelocity" = {low = 5.0, high = 7.0, points = 2}
[design]
"absorber.count" = [2, 4]
"absorber.springPreload" = {low = 12000.0, high = 40000.0}  # below 12 kN some runs rock for long
[[ropes]]
name = "18 mm 6x19"
"rope.axialStiffness" = 12.75e6
"rope.breakingForce" = 180000.0
"rope.linearDensity" = 1.2
[[ropes]]
name = "22 mm 6x19"
"rope.axialStiffness" = 19.0e6
"rope.breakingForce" = 270000.0
"rope.linearDensity" = 1.8
[limits]
braking_distance_max = 8.0
peak_deceleration_max = 160.0
rope_safety_factor_min = 3.0
plate_temperature_rise_max = 150.0
[objective]
minimize = "peakDeceleration"
"""


def test_chosen_design_meets_every_limit_on_the_finer_envelope_and_best_toml_loads(fmu_path, tmp_path):
    import paper_study
    import reliability

    res, out = _run(tmp_path, fmu_path, SMALL, "--no-figures")
    s = res["summary"]
    assert s["feasible"]
    best = s["chosen"]["parameters"]
    # The finer envelope: twice the points of every continuous axis, the corners kept.
    fine = s["fine_envelope"]
    assert fine["tramcar.initialVelocity"] == [5.0, 7.0, 5.0, 7.0][:2] or len(fine["tramcar.initialVelocity"]) == 4
    assert min(fine["tramcar.mass"]) == 1000.0 and max(fine["tramcar.mass"]) == 5500.0
    assert len(fine["tramcar.mass"]) == 4 and len(fine["tramcar.initialVelocity"]) == 4
    # Run the fine envelope again here, independently of the tool's bookkeeping.
    cars = [(m, v) for m in fine["tramcar.mass"] for v in fine["tramcar.initialVelocity"]]
    names = ["tramcar.mass", "tramcar.initialVelocity", *best]
    r = run_final(fmu_path, names, [[m, v, *best.values()] for m, v in cars], 10.0, workers=1, progress=False)
    assert r["arrested"].all() and not r["rope.broken"].any() and not r["rope.exhausted"].any()
    assert r["brakingDistance"].max() <= 8.0
    assert r["peakDeceleration"].max() <= 160.0
    assert (best["rope.breakingForce"] / r["peakRopeForce"]).min() >= 3.0
    assert (r["absorber.plateTemperature"] - 293.15).max() <= 150.0
    assert abs(r["peakDeceleration"].max() - s["chosen"]["objective_fine"]) < 1e-9

    # best.toml unchanged as reliability.py's config: the same parameters, and it runs.
    text = (out / "best.toml").read_text()
    config = rel.load_config(out / "best.toml", start_values_of(fmu_path))
    assert config.parameters == {k: float(v) for k, v in best.items()}
    rr = reliability.run(reliability.parse_args(["--config", str(out / "best.toml"), "--samples", "20", "--out",
                                                 str(tmp_path / "rel"), "--workers", "1", "--no-progress",
                                                 "--no-figures", "--fmu", str(fmu_path)]))
    assert len(rr["samples"]) == 20
    # and its --set line as paper_study.py's arguments
    set_line = next(line for line in text.splitlines() if "--set" in line).lstrip("# ").split()
    args = paper_study.parse_args(["--out", str(tmp_path / "p"), *set_line])
    assert paper_study._parse_set(args.set) == {k: float(v) for k, v in best.items()}


def test_optimum_agrees_with_an_exhaustive_grid(fmu_path, tmp_path):
    res, out = _run(tmp_path, fmu_path, SMALL, "--exhaustive", "141")
    s = res["summary"]
    e = s["exhaustive"]
    assert s["feasible"] and e["best_objective"] is not None
    # The tool's optimum is no worse than the grid's best (minimise) and within 0.5 % of it.
    assert s["chosen"]["objective"] <= e["best_objective"] * (1 + 1e-12)
    assert abs(e["relative_difference"]) < 0.005
    # the choice is the grid's (4 absorbers: 2 cannot keep the rope's safety factor with the 18 mm
    # rope; the stiffer 22 mm rope raises the deceleration)
    assert s["chosen"]["parameters"]["absorber.count"] == e["best_design"]["absorber.count"]
    assert s["chosen"]["parameters"]["rope.breakingForce"] == e["best_design"]["rope.breakingForce"]
    assert s["runs"] - e["runs"] < e["runs"] / 2  # the search needs fewer runs than the 141-point grid
    designs = pd.read_csv(out / "designs.csv")
    for col in ("absorber.count", "absorber.springPreload", "braking_distance_max", "braking_distance_max_car",
                "margin_rope_safety_factor_min", "feasible", "objective", "rope"):
        assert col in designs.columns
    assert set(designs["rope"]) == {"18 mm 6x19", "22 mm 6x19"}


RELIABLE = CLOSED_FORM + """
[reliability]
p_max = 0.1
criterion = "estimate"
samples = 200
seed = 5
distributions = {"absorber.frictionCoefficient" = {kind = "normal", rel_std = 0.03}}
"""


def test_reliability_check_rejects_the_edge_of_the_window(fmu_path, tmp_path):
    res, out = _run(tmp_path, fmu_path, RELIABLE, "--no-figures")
    s = res["summary"]
    checks = s["reliability_checks"]
    # At the edge the worst car's distance is the limit: about half of the scattered runs exceed it.
    assert checks[0]["passes"] is False and checks[0]["probability"] > 0.3
    assert checks[-1]["passes"] is True and checks[-1]["probability"] <= 0.1
    assert s["feasible"]
    assert s["chosen"]["parameters"]["absorber.springPreload"] > s["windows"][0]["best"]["absorber.springPreload"]
    assert (out / "reliability" / "check1" / "probabilities.csv").is_file()


def test_a_small_probability_method_checks_the_design_and_json_equals_toml(fmu_path, tmp_path):
    # The same check by subset simulation (reliability.py --method subset, OpenTURNS): the edge of
    # the window is rejected again and a design further in accepted, and the check's own files say
    # which method estimated `any_failure`.
    sub = RELIABLE.replace('criterion = "estimate"', 'criterion = "estimate"\nmethod = "subset"\nruns_max = 3000')
    res, out = _run(tmp_path, fmu_path, sub, "--no-figures")
    s = res["summary"]
    checks = s["reliability_checks"]
    assert {c["method"] for c in checks} == {"subset"}
    assert checks[0]["passes"] is False and checks[0]["probability"] > 0.3
    assert checks[-1]["passes"] is True and checks[-1]["probability"] <= 0.1
    probs = pd.read_csv(out / "reliability" / "check1" / "probabilities.csv").set_index("failure_mode")
    assert probs.loc["any_failure", "method"] == "subset" and probs.loc["any_failure", "runs"] <= 3000
    with pytest.raises(SystemExit, match="method must be one of"):
        _run(tmp_path, fmu_path, RELIABLE.replace('criterion = "estimate"', 'method = "bogus"'))
    import tomllib

    nominal = start_values_of(fmu_path)
    a = design.config_from_dict(tomllib.loads(SMALL), nominal)
    (tmp_path / "c.json").write_text(json.dumps(tomllib.loads(SMALL)))
    b = design.load_config(tmp_path / "c.json", nominal)
    assert a.discrete == b.discrete and a.continuous == b.continuous and a.limits == b.limits
    with pytest.raises(ValueError, match="not a parameter of the FMU"):
        design.config_from_dict({"design": {"absorber.colour": [1, 2]}}, nominal)
    with pytest.raises(ValueError, match="unknown \\[limits\\]"):
        design.config_from_dict({"design": {"absorber.count": [2]}, "limits": {"speed_max": 1}}, nominal)
    assert math.isclose(design.refined(design.Axis("x", np.array([1.0, 3.0]), None), nominal)[1], 1 + 2 / 3)


def test_two_continuous_variables_go_to_differential_evolution(fmu_path, tmp_path):
    # The closed-form case with the rope pretension free as well: the peak deceleration hardly
    # depends on it, so the optimum's objective must match a grid over both within 0.5 %.
    text = CLOSED_FORM.replace('[limits]', '"rope.preload" = {low = 500.0, high = 8000.0}\n[limits]')
    res, out = _run(tmp_path, fmu_path, text, "--no-figures")
    s = res["summary"]
    assert s["feasible"]
    assert set(pd.read_csv(out / "designs.csv")["stage"]) >= {"evolution", "fine check"}
    best = s["chosen"]["parameters"]
    chk = run_final(fmu_path, ["tramcar.mass", "tramcar.initialVelocity", *best],
                    [[CAR["tramcar.mass"], CAR["tramcar.initialVelocity"], *best.values()]], 10.0, workers=1,
                    progress=False)
    assert chk["brakingDistance"].iloc[0] <= S_MAX and chk["arrested"].iloc[0]
    P, T = np.linspace(25000.0, 35000.0, 41), np.linspace(500.0, 8000.0, 6)
    rows = [[CAR["tramcar.mass"], CAR["tramcar.initialVelocity"], p, t] for p in P for t in T]
    r = run_final(fmu_path, ["tramcar.mass", "tramcar.initialVelocity", "absorber.springPreload", "rope.preload"],
                  rows, 10.0, workers=1, progress=False)
    ok = (r["brakingDistance"] <= S_MAX) & r["arrested"] & ~r["rope.exhausted"] & ~r["rope.broken"]
    grid_best = r.loc[ok, "peakDeceleration"].min()
    assert s["chosen"]["objective"] <= grid_best * 1.005, (s["chosen"]["objective"], grid_best)


def _finer_envelope_with_a_heavier_car(monkeypatch, factor):
    """Make the finer envelope hold one more car, `factor` times the heaviest (the real one adds
    none heavier: over these envelopes the worst car is a corner)."""
    real = design.refined

    def heavier(axis, nominal):
        v = real(axis, nominal)
        return np.append(v, factor * v.max()) if axis.name == "tramcar.mass" else v

    monkeypatch.setattr(design, "refined", heavier)


def test_a_design_that_fails_the_finer_envelope_gives_way_to_the_next_best(fmu_path, tmp_path, monkeypatch):
    # Over these envelopes the worst car is always a corner, so the real finer envelope never
    # catches a design out; here it is made to contain a heavier car (5% above the heaviest) to
    # exercise the fall-back: the coarse optimum fails there, the report says so, and the tool
    # moves to that choice's optimum on the finer envelope.
    _finer_envelope_with_a_heavier_car(monkeypatch, 1.05)
    text = CLOSED_FORM.replace(f'"tramcar.mass" = [{CAR["tramcar.mass"]}]', '"tramcar.mass" = [3000.0, 4000.0]')
    res, out = _run(tmp_path, fmu_path, text, "--no-figures")
    s = res["summary"]
    first, second = s["fine_checks"][0], s["fine_checks"][1]
    assert first["fine_feasible"] is False and first["fine_binding_limit"] == "braking_distance_max"
    assert second["fine_feasible"] is True
    assert second["design"]["absorber.springPreload"] > first["design"]["absorber.springPreload"]
    assert s["chosen"]["parameters"]["absorber.springPreload"] == second["design"]["absorber.springPreload"]
    assert s["chosen"]["worst"]["braking_distance_max"]["car"]["tramcar.mass"] == 4200.0
    assert s["chosen"]["margins"]["braking_distance_max"] >= 0
    assert "fails braking_distance_max" in (out / "report.md").read_text()


def test_the_rope_catalogue_keeps_its_order_whatever_the_hash_seed(fmu_path):
    # The [[ropes]] parameters were once collected in a set, so the columns of designs.csv and the
    # lines of best.toml changed with PYTHONHASHSEED (a regenerated result that differs in order
    # only). Each seed here is a fresh interpreter: the order must be the catalogue's own.
    code = (
        "import sys, json; sys.path.insert(0, sys.argv[1]); import design; "
        "from tramcar_runs import start_values_of; "
        "cfg = design.load_config(sys.argv[1] + '/design_example_6t.toml', start_values_of(sys.argv[2])); "
        "print(json.dumps([list(r) for r in cfg.discrete[design.ROPE]]))"
    )
    orders = set()
    for seed in ("0", "1", "2"):
        env = {**os.environ, "PYTHONHASHSEED": seed}
        out = subprocess.run([sys.executable, "-c", code, str(STUDY), str(fmu_path)], env=env,
                             capture_output=True, text=True, check=True).stdout
        orders.add(out.strip())
    assert len(orders) == 1, orders
    rows = json.loads(orders.pop())
    assert rows[0] == ["name", "rope.axialStiffness", "rope.breakingForce", "rope.linearDensity"]


def test_a_run_up_envelope_and_a_maximised_objective(fmu_path, tmp_path):
    # The car runs up 3 m from rest down the shaft (the envelope's runup.length), and two objectives
    # that must choose the same device: the least peak deceleration, and the longest braking
    # distance (the track there is used in full), both under braking_distance_max. Each is the
    # smallest preload that meets the distance, so the two agree and the distance limit binds.
    runup = f"""
[envelope]
"tramcar.mass" = [{CAR['tramcar.mass']}]
"runup.length" = [2.0, 3.0]
[design]
"absorber.springPreload" = {{low = 10000.0, high = 80000.0}}
[limits]
braking_distance_max = {S_MAX}
"""
    chosen = {}
    for sense, output in (("minimize", "peakDeceleration"), ("maximize", "brakingDistance")):
        (tmp_path / sense).mkdir()
        res, out = _run(tmp_path / sense, fmu_path, runup + f'[objective]\n{sense} = "{output}"\n', "--no-figures")
        c = res["summary"]["chosen"]
        assert c is not None, res["summary"]
        chosen[sense] = c["parameters"]["absorber.springPreload"]
        worst = c["worst"]["braking_distance_max"]
        assert worst["car"]["runup.length"] == 3.0  # the longer run-up is the worse car
        assert 0 <= c["margins"]["braking_distance_max"] < 0.01 * S_MAX, c["margins"]
    assert chosen["maximize"] == pytest.approx(chosen["minimize"], rel=5e-3)
    assert 10000.0 < chosen["minimize"] < 80000.0  # inside the range: the limit, not a bound, decides


def test_when_every_design_fails_the_finer_envelope_the_report_says_so(fmu_path, tmp_path, monkeypatch):
    # The finer envelope made to hold a car no preload of the range stops within the track (three
    # times the heaviest): every design feasible on the envelope fails there. The report must say
    # that (not "no design meets the envelope"), and its least-violating design must be one of the
    # finer envelope's, which misses the distance, not a coarse design that misses nothing.
    _finer_envelope_with_a_heavier_car(monkeypatch, 3.0)
    text = CLOSED_FORM.replace('high = 80000.0', 'high = 30000.0')
    res, out = _run(tmp_path, fmu_path, text, "--no-figures")
    s = res["summary"]
    assert res["chosen"] is None and "chosen" not in s and s["fine_checks"], s
    assert all(not c["fine_feasible"] for c in s["fine_checks"])
    report = (out / "report.md").read_text()
    assert "none of the" in report and "re-checked meets them on the finer envelope" in report
    lv = s["least_violating"]
    assert lv["envelope"] == "fine" and lv["margin_braking_distance_max"] < 0, lv
    assert "misses braking_distance_max" in report
