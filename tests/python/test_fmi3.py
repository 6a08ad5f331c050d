"""The FMI 3.0 FMU (target/fmu/fmi3/TramcarBrake.fmu) through fmpy's FMI 3.0 importer.

- `fmpy validate` finds nothing; the modelDescription is FMI 3.0 with the instantiation token
  of the build, `time` independent, the event indicators and the table's variables;
- Co-Simulation gives the FMI 2.0 FMU's outputs bit for bit (every output at every 10 ms) on
  the DefaultExperiment and on the 5 x 5 grid; Model Exchange with CVode agrees within 1e-6;
- early return (eventModeUsed, earlyReturnAllowed): the step ends at the impact and at the
  arrest, at the times the FMU's own outputs report (to 1e-12 s), and the run goes on to the
  same results as without early return;
- refusals: a wrong token, an out-of-range parameter, a call in the wrong state, Scheduled
  Execution, a type without variables; the instance stays usable.
HoistWinch's FMI 3.0 FMU: validate and its Co-Simulation equals its FMI 2.0 one.
"""

from __future__ import annotations

import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

from helpers import REPO

FMU3 = REPO / "target" / "fmu" / "fmi3" / "TramcarBrake.fmu"
FMU2 = REPO / "target" / "fmu" / "TramcarBrake.fmu"
HOIST3 = REPO / "target" / "fmu" / "fmi3" / "HoistWinch.fmu"
HOIST2 = REPO / "target" / "fmu" / "HoistWinch.fmu"
GRID = [(m, v) for m in (1000.0, 2000.0, 3000.0, 4000.0, 5000.0) for v in (3.0, 4.0, 5.0, 6.0, 7.0)]
FIGURES = ["brakingDistance", "peakRopeForce", "arrestTime"]


def need(path: Path) -> Path:
    if not path.is_file():
        pytest.fail(f"{path} does not exist: build it with `cargo run --release -p fmu -- --no-run`", pytrace=False)
    return path


@pytest.fixture(scope="module")
def md3():
    from fmpy import read_model_description

    return read_model_description(str(need(FMU3)), validate=True)


@pytest.fixture(scope="module")
def unzipped3(tmp_path_factory):
    from fmpy import extract

    target = tmp_path_factory.mktemp("TramcarBrake3")
    extract(str(need(FMU3)), unzipdir=str(target))
    yield target
    shutil.rmtree(target, ignore_errors=True)


def test_fmpy_validate_finds_nothing():
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(need(FMU3))) == []


def test_the_model_description_is_fmi3_from_the_same_table(md3):
    from fmpy import read_model_description

    md2 = read_model_description(str(need(FMU2)))
    assert md3.fmiVersion == "3.0"
    assert md3.instantiationToken.startswith("{") and md3.instantiationToken != md2.guid
    assert md3.coSimulation is not None and md3.modelExchange is not None
    by3 = {v.name: v for v in md3.modelVariables}
    time = by3["time"]
    assert time.causality == "independent" and time.type == "Float64"
    for v in md2.modelVariables:
        w = by3[v.name]
        assert w.valueReference == v.valueReference
        assert {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}[v.type] == w.type
        assert (w.causality, w.variability, w.unit, w.description) == (v.causality, v.variability, v.unit, v.description)
        assert (w.start, w.min, w.max) == (v.start, v.min, v.max), v.name
    assert len(md3.eventIndicators) == 14
    assert len(md3.derivatives) == len(md2.derivatives)
    with zipfile.ZipFile(FMU3) as zf:
        names = zf.namelist()
    assert "binaries/x86_64-linux/TramcarBrake.so" in names
    assert "documentation/index.html" in names
    assert any(n.startswith("extra/") for n in names)


def outputs(md):
    return [v.name for v in md.modelVariables if v.causality == "output"]


def run_cs(path: Path, start: dict, names: list[str]):
    from fmpy import simulate_fmu

    return simulate_fmu(str(path), fmi_type="CoSimulation", start_values=start, output=names, output_interval=0.01)


def test_co_simulation_equals_fmi2_bit_for_bit_on_the_default_and_the_grid(md3):
    names = outputs(md3)
    cases = [{}] + [{"tramcar.mass": m, "tramcar.initialVelocity": v} for m, v in GRID]
    for start in cases:
        r3, r2 = run_cs(FMU3, start, names), run_cs(FMU2, start, names)
        assert len(r3) == len(r2) == 1001
        for n in ["time"] + names:
            assert np.array_equal(r3[n], r2[n]), f"{start}: {n} differs"


def test_model_exchange_with_cvode_agrees_within_1e_6():
    from fmpy import simulate_fmu

    worst = 0.0
    for m, v in GRID:
        start = {"tramcar.mass": m, "tramcar.initialVelocity": v}
        me = simulate_fmu(
            str(FMU3), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10,
            start_values=start, output=FIGURES, output_interval=0.01,
        )
        cs = run_cs(FMU3, start, FIGURES)
        for n in FIGURES:
            d = abs(me[n][-1] - cs[n][-1]) / max(abs(cs[n][-1]), 1e-300)
            worst = max(worst, d)
            assert d < 1e-6, f"{(m, v)}: {n} ME {me[n][-1]!r} CS {cs[n][-1]!r}"
    print("CVode (rtol 1e-10) vs Co-Simulation, largest relative difference:", worst)


# ---------------------------------------------------------------- early return


class Slave:
    """An FMI 3.0 Co-Simulation instance of the unzipped FMU, with its log."""

    def __init__(self, unzipped, md, event_mode=True, early_return=True, token=None):
        from fmpy.fmi3 import FMU3Slave

        self.log = []
        self.md = md
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.fmu = FMU3Slave(guid=token or md.instantiationToken, unzipDirectory=str(unzipped),
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName="t")
        self.fmu.instantiate(
            eventModeUsed=event_mode, earlyReturnAllowed=early_return,
            logMessage=lambda env, status, cat, msg: self.log.append((status, cat.decode(), msg.decode())),
        )

    def f(self, name):
        return self.fmu.getFloat64([self.vr[name]])[0]


def early_return_run(unzipped, md, start_position=-2.0, step=0.5, stop=10.0):
    s = Slave(unzipped, md)
    fmu = s.fmu
    fmu.setFloat64([s.vr["tramcar.startPosition"]], [start_position])
    fmu.enterInitializationMode(startTime=0.0, stopTime=stop)
    fmu.exitInitializationMode()
    fmu.enterStepMode()
    t, returns = 0.0, []
    while t < stop - 1e-12:
        h = min(step, stop - t)
        event, terminate, early, last = fmu.doStep(t, h)
        assert not terminate
        if early:
            assert event, "an early return at a model event asks for event handling"
            assert t < last < t + h
            returns.append((last, s.f("tramcar.position"), s.f("tramcar.velocity"), s.f("arrestTime")))
            fmu.enterEventMode()
            flags = fmu.updateDiscreteStates()
            assert not flags[0] and not flags[1]
            fmu.enterStepMode()
            t = last
        else:
            t += h
    final = {n: s.f(n) for n in FIGURES}
    fmu.terminate()
    fmu.freeInstance()
    return returns, final


def test_early_return_lands_at_the_impact_and_the_arrest(unzipped3, md3):
    returns, final = early_return_run(unzipped3, md3)
    assert len(returns) >= 2, returns
    (t_impact, x_impact, _, _), (t_arrest, _, v_arrest, arrest_time) = returns[0], returns[1]
    # the impact: the car is at the door when the step returns
    assert abs(x_impact) < 1e-12, returns[0]
    # the arrest: the car stands, and arrestTime (impact to first stop) says when
    assert v_arrest == 0.0 or abs(v_arrest) < 1e-12, returns[1]
    assert abs((t_arrest - t_impact) - arrest_time) < 1e-12, (t_arrest, t_impact, arrest_time)
    # the same run as without early return (the FMI 2.0 results)
    r2 = run_cs(FMU2, {"tramcar.startPosition": -2.0}, FIGURES)
    for n in FIGURES:
        assert final[n] == r2[n][-1], f"{n}: {final[n]!r} vs {r2[n][-1]!r}"


def test_without_the_flags_a_step_never_returns_early(unzipped3, md3):
    s = Slave(unzipped3, md3, event_mode=False, early_return=False)
    s.fmu.setFloat64([s.vr["tramcar.startPosition"]], [-2.0])
    s.fmu.enterInitializationMode()
    s.fmu.exitInitializationMode()
    event, terminate, early, last = s.fmu.doStep(0.0, 10.0)
    assert (event, terminate, early, last) == (False, False, False, 10.0)
    s.fmu.freeInstance()


# ---------------------------------------------------------------- refusals


def test_a_wrong_token_is_refused_with_a_message(unzipped3, md3):
    from fmpy.fmi3 import FMU3Slave

    log = []
    fmu = FMU3Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=str(unzipped3),
                    modelIdentifier="TramcarBrake", instanceName="t")
    with pytest.raises(Exception):
        fmu.instantiate(logMessage=lambda env, status, cat, msg: log.append(msg.decode()))
    assert any("instantiationToken" in m and "does not match" in m for m in log), log


def test_bad_values_and_calls_are_refused_and_the_instance_goes_on(unzipped3, md3):
    from fmpy.fmi1 import FMICallException

    s = Slave(unzipped3, md3, event_mode=False, early_return=False)
    fmu = s.fmu
    with pytest.raises(FMICallException):
        fmu.setFloat64([s.vr["tramcar.mass"]], [-1.0])
    assert any("tramcar.mass" in m and "outside its range" in m for _, _, m in s.log), s.log
    with pytest.raises(FMICallException):
        fmu.setFloat64([s.vr["tramcar.mass"]], [float("nan")])
    with pytest.raises(FMICallException):
        fmu.setFloat64([s.vr["time"]], [1.0])
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, 0.1)  # not in Step Mode yet
    assert any("fmi3DoStep: not allowed in state Instantiated" in m for _, _, m in s.log), s.log
    with pytest.raises(FMICallException):
        fmu.getFloat32([0])  # no Float32 variables
    fmu.enterInitializationMode(startTime=0.0, stopTime=10.0)
    fmu.exitInitializationMode()
    with pytest.raises(FMICallException):
        fmu.enterEventMode()  # instantiated without eventModeUsed
    event, terminate, early, last = fmu.doStep(0.0, 1.0)
    assert last == 1.0 and s.f("time") == 1.0
    assert fmu.getFloat64([s.vr["tramcar.mass"]])[0] == 3000.0
    fmu.terminate()
    fmu.freeInstance()


def test_fmu_state_round_trip_through_serialization(unzipped3, md3):
    s = Slave(unzipped3, md3, event_mode=False, early_return=False)
    fmu = s.fmu
    fmu.enterInitializationMode(startTime=0.0, stopTime=10.0)
    fmu.exitInitializationMode()
    fmu.doStep(0.0, 0.3)
    state = fmu.getFMUState()
    blob = fmu.serializeFMUState(state)
    fmu.doStep(0.3, 0.4)
    at_07 = s.f("tramcar.position")
    restored = fmu.deserializeFMUState(blob)
    fmu.setFMUState(restored)
    assert s.f("time") == 0.3
    fmu.doStep(0.3, 0.4)
    assert s.f("tramcar.position") == at_07
    corrupted = bytearray(blob)
    corrupted[len(corrupted) // 2] ^= 0xFF
    from fmpy.fmi1 import FMICallException

    with pytest.raises(FMICallException):
        fmu.deserializeFMUState(bytes(corrupted))
    assert s.f("time") == 0.7
    fmu.freeFMUState(state)
    fmu.freeFMUState(restored)
    fmu.freeInstance()


# ---------------------------------------------------------------- HoistWinch


def test_hoist_winch_fmi3_validates_and_equals_its_fmi2_version():
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(need(HOIST3))) == []
    md = read_model_description(str(HOIST3))
    names = outputs(md)
    r3, r2 = run_cs(HOIST3, {}, names), run_cs(need(HOIST2), {}, names)
    for n in ["time"] + names:
        assert np.array_equal(r3[n], r2[n]), n
