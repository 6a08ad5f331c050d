"""The FMU's Model Exchange interface, through fmpy's own integrators and through `FMU2Model`.

The same TramcarBrake.fmu carries a CoSimulation and a ModelExchange element over the same
physics and variable table. Here: both checkers accept the FMU with both interfaces; fmpy's
CVode (rtol 1e-8) over the default 5 x 5 grid gives braking distance, peak rope force and arrest
time within 1e-4 relative of the Co-Simulation run (the FMU's own event-located integrator);
fmpy's fixed-step Euler runs the whole grid too and agrees loosely (its events are found only
at step ends); a run-up from 5 m above the door and a constant input force agree as well; and
bad calls of the Model Exchange functions are refused with fmi2Error and a message, the
instance then going on bit for bit as if they had not been made.
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
import zipfile
from ctypes import POINTER, byref, c_double, c_int, c_size_t, c_void_p
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest

from helpers import LoggedSlave, final, rel_diff

FIGURES = ["brakingDistance", "peakRopeForce", "arrestTime"]
RECORDED = FIGURES + ["arrested"]
# docs/MODEL.md's default grid: 1000 .. 5000 kg x 3 .. 7 m/s
GRID = [(m, v) for m in (1000.0, 2000.0, 3000.0, 4000.0, 5000.0) for v in (3.0, 4.0, 5.0, 6.0, 7.0)]
CVODE_RTOL = 1e-8
# fmpy's Euler takes one step per output interval; its events fall on step ends
# (first order: at 1e-4 s the largest difference over the grid was 6e-3, so 1.2e-2 at 2e-4 s)
EULER_STEP = 2e-4
EULER_STOP = 4.0  # s, after every first stop of the grid (the latest is about 3.01 s)
EULER_CELLS = GRID
EULER_TOLERANCE = 0.02
FMI2_ERROR = 3


def cell(m: float, v: float) -> dict:
    return {"tramcar.mass": m, "tramcar.initialVelocity": v, "tramcar.startPosition": 0.0}


def figures(result) -> dict:
    return {name: final(result, name) for name in RECORDED}


# ---------------------------------------------------------------- the FMU with both interfaces


@pytest.fixture(scope="module")
def xml_root(fmu_path):
    with zipfile.ZipFile(fmu_path) as zf:
        return ElementTree.fromstring(zf.read("modelDescription.xml"))


def test_the_fmu_declares_both_interfaces(xml_root, model_description):
    me = xml_root.findall("ModelExchange")
    cs = xml_root.findall("CoSimulation")
    assert len(me) == 1 and len(cs) == 1, "one ModelExchange and one CoSimulation element"
    assert me[0].get("modelIdentifier") == cs[0].get("modelIdentifier") == "TramcarBrake"
    assert me[0].get("completedIntegratorStepNotNeeded") == "false"
    assert me[0].get("providesDirectionalDerivative") == "false"
    assert xml_root.get("numberOfEventIndicators") == "14"
    # the states are the variables the derivatives name; ModelStructure/Derivatives lists them
    md = model_description
    assert md.numberOfContinuousStates == 11
    assert md.numberOfEventIndicators == 14
    derivatives = [d.variable for d in md.derivatives]
    assert len(derivatives) == 11
    states = [d.derivative.name for d in derivatives]
    assert states[:3] == ["tramcar.position", "tramcar.velocity", "rope.payout"]
    assert derivatives[0].name == "tramcar.velocity", "der(position) is the velocity output"
    assert len(set(states)) == 11


def test_fmpy_validate_is_clean_with_both_interfaces(fmu_path, xml_root):
    assert xml_root.find("ModelExchange") is not None and xml_root.find("CoSimulation") is not None
    fmpy_cli = Path(sys.executable).with_name("fmpy")
    cmd = [str(fmpy_cli)] if fmpy_cli.exists() else [sys.executable, "-c", "import sys; from fmpy.cli import main; sys.exit(main())"]
    proc = subprocess.run(cmd + ["validate", str(fmu_path)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, f"fmpy validate failed:\n{proc.stdout}\n{proc.stderr}"
    assert "No problems found." in proc.stdout, proc.stdout


def test_fmutool_check_is_clean_with_both_interfaces(fmu_path, xml_root):
    assert xml_root.find("ModelExchange") is not None and xml_root.find("CoSimulation") is not None
    fmutool = Path(sys.executable).with_name("fmutool")
    cmd = [str(fmutool)] if fmutool.exists() else [sys.executable, "-m", "fmu_manipulation_toolbox.cli.fmutool"]
    proc = subprocess.run(cmd + ["-input", str(fmu_path), "-check"], capture_output=True, text=True, timeout=120)
    output = re.sub(r"\x1b\[[0-9;]*m", "", proc.stdout + proc.stderr)
    errors = [line for line in output.splitlines() if re.match(r"\s*(ERROR|CRITICAL)\b", line)]
    assert proc.returncode == 0, f"fmutool -check exited {proc.returncode}:\n{output}"
    assert errors == [], "fmutool -check logged errors:\n" + "\n".join(errors)
    assert "compliant with FMI-2.0" in output, output


# ---------------------------------------------------------------- fmpy's integrators


@pytest.fixture(scope="module")
def cs_grid(sim):
    """The Co-Simulation reference of every grid cell (the default experiment, 10 s)."""
    return {c: figures(sim.run(cell(*c), output=RECORDED)) for c in GRID}


def test_cvode_over_the_default_grid_agrees_with_co_simulation(sim, cs_grid):
    worst = {name: 0.0 for name in FIGURES}
    for c in GRID:
        cs = cs_grid[c]
        me = figures(
            sim.run_me(cell(*c), solver="CVode", relative_tolerance=CVODE_RTOL, output_interval=0.01, output=RECORDED)
        )
        assert me["arrested"] == cs["arrested"], f"{c}: arrested ME {me['arrested']} CS {cs['arrested']}"
        assert me["arrested"], f"{c}: the car is not arrested after 10 s"
        for name in FIGURES:
            d = rel_diff(me[name], cs[name])
            worst[name] = max(worst[name], d)
            assert d < 1e-4, f"{c}: {name} ME {me[name]!r} CS {cs[name]!r} (relative difference {d:.2e})"
    print("CVode vs Co-Simulation, largest relative differences over the grid:", worst)


EVENT = re.compile(r"t = ([0-9.eE+-]+) s: (.*)")


def mode_switches(sim, start_values: dict, fmi_type: str) -> list[tuple[float, str]]:
    """(time, what) of every model event the FMU logs (category logEvents) in a 10 s run, the
    numbers in the text removed."""
    seen = []

    def logger(env, instance, status, category, message):
        if category == b"logEvents":
            m = EVENT.search(message.decode())
            assert m, message
            seen.append((float(m.group(1)), re.sub(r"[-+]?\d+\.\d+", "#", m.group(2))))

    kwargs = {"solver": "CVode", "relative_tolerance": CVODE_RTOL} if fmi_type == "ModelExchange" else {}
    from fmpy import simulate_fmu

    simulate_fmu(
        sim.unzipdir, model_description=sim.md, fmi_type=fmi_type, start_values=start_values,
        output=["brakingDistance"], output_interval=0.01, stop_time=10.0, debug_logging=True,
        logger=logger, **kwargs,
    )
    return seen


@pytest.mark.parametrize("c", [(3000.0, 5.0), (1000.0, 3.0), (5000.0, 7.0)])
def test_cvode_makes_the_same_mode_switches_as_co_simulation(sim, c):
    """No chattering at the switching surfaces and no switch missed or late: the master's
    event location finds the mode switches of the FMU's own integrator, one for one."""
    cs = mode_switches(sim, cell(*c), "CoSimulation")
    me = mode_switches(sim, cell(*c), "ModelExchange")
    assert len(cs) >= 5
    assert [w for _, w in me] == [w for _, w in cs], f"{c}:\nME {me}\nCS {cs}"
    for (tm, w), (tc, _) in zip(me, cs):
        assert abs(tm - tc) <= 1e-6 * max(1.0, tc), f"{c}: {w} at {tm} (ME) and {tc} (CS)"


def test_euler_runs_the_grid_and_agrees_loosely(sim):
    for c in EULER_CELLS:
        cs = figures(sim.run(cell(*c), stop_time=EULER_STOP, output=RECORDED))
        me = figures(
            sim.run_me(
                cell(*c),
                solver="Euler",
                step_size=EULER_STEP,
                output_interval=EULER_STEP,
                stop_time=EULER_STOP,
                output=RECORDED,
            )
        )
        assert me["arrestTime"] > 0.0, f"{c}: the car has not stopped after {EULER_STOP} s"
        assert me["arrested"] == cs["arrested"], c
        diffs = {name: rel_diff(me[name], cs[name]) for name in FIGURES}
        print(f"Euler (h = {EULER_STEP} s) vs Co-Simulation at {c}:", {k: f"{v:.1e}" for k, v in diffs.items()})
        for name, d in diffs.items():
            assert d < EULER_TOLERANCE, f"{c}: {name} ME {me[name]!r} CS {cs[name]!r} ({d:.2e})"


def test_a_run_up_through_model_exchange(sim):
    """From 5 m above the door: the car runs up, hits the door (the impact is an event of the
    master's integrator) and is arrested as in Co-Simulation."""
    start = {"tramcar.startPosition": -5.0}
    cs = figures(sim.run(start, output=RECORDED))
    r = sim.run_me(start, solver="CVode", relative_tolerance=CVODE_RTOL, output=RECORDED + ["tramcar.position"])
    me = figures(r)
    assert r["tramcar.position"][0] == -5.0
    assert me["arrested"] and cs["arrested"]
    assert me["brakingDistance"] > 0.0
    for name in FIGURES:
        assert rel_diff(me[name], cs[name]) < 1e-4, f"{name}: ME {me[name]!r} CS {cs[name]!r}"


def test_a_constant_input_force_through_model_exchange(sim):
    """A downhill push of 2 kN as an fmpy input signal, in both interfaces."""
    push = np.array([(0.0, 2000.0), (10.0, 2000.0)], dtype=[("time", np.float64), ("externalForce", np.float64)])
    cs = figures(sim.run(input=push, output=RECORDED))
    me = figures(sim.run_me(input=push, solver="CVode", relative_tolerance=CVODE_RTOL, output=RECORDED))
    free = figures(sim.run_me(solver="CVode", relative_tolerance=CVODE_RTOL, output=RECORDED))
    assert me["brakingDistance"] > free["brakingDistance"], "the push lengthens the braking"
    for name in FIGURES:
        assert rel_diff(me[name], cs[name]) < 1e-4, f"{name}: ME {me[name]!r} CS {cs[name]!r}"


# ---------------------------------------------------------------- refusals through FMU2Model

H = 1e-3
STEPS = 300
BAD_AT = 150
REAL_OUTPUTS = [
    "brakingDistance", "ropeForce", "peakRopeForce", "tramcar.position", "tramcar.velocity",
    "tramcar.acceleration", "rope.payout", "rope.payoutSpeed", "absorber.absorbedEnergy",
    "absorber.plateTemperature", "arrestTime",
]
BOOLEAN_OUTPUTS = ["absorber.slipping", "rope.slack", "arrested"]


class Arrays:
    """The state, derivative and indicator vectors of a master, with their C pointers."""

    def __init__(self, nx: int, nz: int):
        self.x = np.zeros(nx)
        self.dx = np.zeros(nx)
        self.z = np.zeros(nz)
        self.px = self.x.ctypes.data_as(POINTER(c_double))
        self.pdx = self.dx.ctypes.data_as(POINTER(c_double))
        self.pz = self.z.ctypes.data_as(POINTER(c_double))


def event_iteration(fmu) -> None:
    needed = True
    while needed:
        needed, terminate, *_ = fmu.newDiscreteStates()
        assert not terminate


def me_run(s: LoggedSlave, nx: int, nz: int, phase: str | None = None, bad=None) -> list:
    """A well-formed Model Exchange run on `s` (explicit Euler, step H, events at step ends),
    with `bad(s, arrays)` called once in `phase`. Every output and state at the end, as hex."""
    fmu = s.fmu
    a = Arrays(nx, nz)
    if phase == "instantiated":
        bad(s, a)
    fmu.setupExperiment(tolerance=1e-8, startTime=0.0, stopTime=10.0)
    fmu.enterInitializationMode()
    if phase == "initializationMode":
        bad(s, a)
    fmu.exitInitializationMode()
    if phase == "eventMode":
        bad(s, a)
    event_iteration(fmu)
    fmu.enterContinuousTimeMode()
    events = 0
    for k in range(STEPS):
        if phase == "continuousTimeMode" and k == BAD_AT:
            bad(s, a)
        fmu.getContinuousStates(a.px, nx)
        fmu.getDerivatives(a.pdx, nx)
        fmu.setTime((k + 1) * H)
        a.x += H * a.dx
        fmu.setContinuousStates(a.px, nx)
        fmu.getEventIndicators(a.pz, nz)
        enter, terminate = fmu.completedIntegratorStep()
        assert not enter and not terminate
        if np.any(a.z[:-1] <= 0.0):
            events += 1
            fmu.enterEventMode()
            event_iteration(fmu)
            fmu.enterContinuousTimeMode()
    assert events >= 2, "the run crosses events (break-away, slack/taut)"
    fmu.getContinuousStates(a.px, nx)
    reals = fmu.getReal([s.vr(n) for n in REAL_OUTPUTS])
    booleans = fmu.getBoolean([s.vr(n) for n in BOOLEAN_OUTPUTS])
    return [float(v).hex() for v in list(reals) + list(a.x)] + [bool(b) for b in booleans]


@pytest.fixture(scope="module")
def sizes(model_description):
    return model_description.numberOfContinuousStates, model_description.numberOfEventIndicators


@pytest.fixture(scope="module")
def me_reference(sim, sizes):
    s = LoggedSlave(sim, "me-reference", model_exchange=True)
    try:
        result = me_run(s, *sizes)
        assert s.errors() == []
        return result
    finally:
        s.close()


@pytest.fixture(scope="module")
def state_names(model_description):
    return [d.variable.derivative.name for d in model_description.derivatives]


def with_nan_state(s, a, i):
    nx = len(a.x)
    s.fmu.getContinuousStates(a.px, nx)
    x = a.x.copy()
    x[i] = math.nan
    s.fmu.setContinuousStates(x.ctypes.data_as(POINTER(c_double)), nx)


def too_many(s, a, function, n):
    buf = np.zeros(n)
    getattr(s.fmu, function)(buf.ctypes.data_as(POINTER(c_double)), n)


def raw_call(s, function: str, argtypes: list, *args):
    """An FMI function fmpy's class for this interface does not wrap (the other interface's),
    straight from the shared library; fmi2Error and worse raise FMICallException as in fmpy."""
    from fmpy.fmi1 import FMICallException

    f = getattr(s.fmu.dll, function)
    f.argtypes = [c_void_p] + argtypes
    f.restype = c_int
    status = f(s.fmu.component, *args)
    if status > 1:
        raise FMICallException(function=function, status=status)
    return status


# (phase, bad call (instance, arrays), words the error message must contain)
ME_CASES = {
    # call sequences of the Model Exchange state machine
    "states before initialization": (
        "instantiated",
        lambda s, a: s.fmu.setContinuousStates(a.px, len(a.x)),
        ["fmi2SetContinuousStates: not allowed in state instantiated", "allowed in: continuousTimeMode"],
    ),
    "time in initialization mode": (
        "initializationMode",
        lambda s, a: s.fmu.setTime(0.0),
        ["fmi2SetTime: not allowed in state initializationMode", "eventMode, continuousTimeMode"],
    ),
    "completed step in event mode": (
        "eventMode",
        lambda s, a: s.fmu.completedIntegratorStep(),
        ["fmi2CompletedIntegratorStep: not allowed in state eventMode"],
    ),
    "event iteration in continuous-time mode": (
        "continuousTimeMode",
        lambda s, a: s.fmu.newDiscreteStates(),
        ["fmi2NewDiscreteStates: not allowed in state continuousTimeMode", "allowed in: eventMode"],
    ),
    "continuous-time mode twice": (
        "continuousTimeMode",
        lambda s, a: s.fmu.enterContinuousTimeMode(),
        ["fmi2EnterContinuousTimeMode: not allowed in state continuousTimeMode"],
    ),
    "a Co-Simulation function": (
        "continuousTimeMode",
        lambda s, a: raw_call(s, "fmi2DoStep", [c_double, c_double, c_int], 0.15, 0.01, 1),
        ["fmi2DoStep: not allowed in state continuousTimeMode", "a function of Co-Simulation",
         "created for Model Exchange (fmuType = fmi2ModelExchange)"],
    ),
    # array sizes and NULL arrays
    "too few states": (
        "continuousTimeMode",
        lambda s, a: s.fmu.setContinuousStates(a.px, len(a.x) - 1),
        ["fmi2SetContinuousStates", "nx = 10, but this FMU has 11 continuous states"],
    ),
    "too many derivatives": (
        "continuousTimeMode",
        lambda s, a: too_many(s, a, "getDerivatives", len(a.x) + 1),
        ["fmi2GetDerivatives", "nx = 12, but this FMU has 11 continuous states"],
    ),
    "wrong number of event indicators": (
        "continuousTimeMode",
        lambda s, a: too_many(s, a, "getEventIndicators", len(a.z) + 1),
        ["fmi2GetEventIndicators", "ni = 15, but this FMU has 14 event indicators"],
    ),
    "wrong number of nominals": (
        "eventMode",
        lambda s, a: too_many(s, a, "getNominalsOfContinuousStates", 3),
        ["fmi2GetNominalsOfContinuousStates", "nx = 3"],
    ),
    "NULL states": (
        "continuousTimeMode",
        lambda s, a: s.fmu.setContinuousStates(None, len(a.x)),
        ["x[] is NULL with nx > 0"],
    ),
    "NULL eventInfo": (
        "eventMode",
        lambda s, a: s.fmu.fmi2NewDiscreteStates(s.fmu.component, None),
        ["fmi2NewDiscreteStates", "fmi2eventInfo is NULL"],
    ),
    "NULL step flag": (
        "continuousTimeMode",
        lambda s, a: s.fmu.fmi2CompletedIntegratorStep(s.fmu.component, 1, None, byref(c_int())),
        ["fmi2CompletedIntegratorStep", "enterEventMode is NULL"],
    ),
    # values
    "NaN state": (
        "continuousTimeMode",
        lambda s, a: with_nan_state(s, a, 3),
        ["fmi2SetContinuousStates", "x[3] = NaN ({state3}) is not a finite number"],
    ),
    "NaN time": (
        "continuousTimeMode",
        lambda s, a: s.fmu.setTime(math.nan),
        ["fmi2SetTime", "time = NaN is not a finite number"],
    ),
    "infinite time": (
        "eventMode",
        lambda s, a: s.fmu.setTime(math.inf),
        ["time = inf is not a finite number"],
    ),
    "time before the last event": (
        "continuousTimeMode",
        lambda s, a: s.fmu.setTime(-1.0),
        ["fmi2SetTime", "time = -1 is before the last event instant"],
    ),
    "NaN input in continuous-time mode": (
        "continuousTimeMode",
        lambda s, a: s.fmu.setReal([s.vr("externalForce")], [math.nan]),
        ["fmi2SetReal", "externalForce (vr 30) = NaN is not a finite number"],
    ),
    "Integer in continuous-time mode": (
        "continuousTimeMode",
        lambda s, a: s.fmu.setInteger([s.vr("absorber.count")], [3]),
        ["fmi2SetInteger: not allowed in state continuousTimeMode"],
    ),
    "fixed parameter in event mode": (
        "eventMode",
        lambda s, a: s.fmu.setReal([s.vr("tramcar.mass")], [2000.0]),
        ["cannot set tramcar.mass (vr 0) to 2000", "fixed parameter"],
    ),
    "a state variable is not settable": (
        "continuousTimeMode",
        lambda s, a: s.fmu.setReal([s.vr("tramcar.position")], [1.0]),
        ["cannot set tramcar.position (vr 34)", "outputs cannot be set"],
    ),
}


@pytest.mark.parametrize("case", sorted(ME_CASES))
def test_a_bad_model_exchange_call_is_refused_and_the_run_goes_on(sim, sizes, me_reference, state_names, case):
    from fmpy.fmi1 import FMICallException

    phase, call, needles = ME_CASES[case]
    needles = [n.format(state3=state_names[3]) for n in needles]
    s = LoggedSlave(sim, "me-bad", model_exchange=True)
    seen = {}

    def bad(s, a):
        s.take_messages()
        with pytest.raises(FMICallException) as excinfo:
            call(s, a)
        seen["status"] = excinfo.value.status
        seen["messages"] = s.take_messages()

    try:
        result = me_run(s, *sizes, phase, bad)
        assert seen["status"] == FMI2_ERROR, f"{case}: status {seen['status']}, expected fmi2Error"
        errors = [(cat, m) for st, cat, m in seen["messages"] if st == FMI2_ERROR]
        assert errors, f"{case}: no error message logged: {seen['messages']}"
        category, message = errors[-1]
        assert category == "logStatusError"
        assert message.startswith("me-bad: "), f"the message does not name the instance: {message}"
        for needle in needles:
            assert needle in message, f"{case}: {message!r} lacks {needle!r}"
        assert s.errors() == [], "the well-formed calls after the refusal were all accepted"
        assert result == me_reference, f"{case}: the run after the refusal differs from the reference"
    finally:
        s.close()


def test_model_exchange_is_refused_by_a_co_simulation_instance(sim):
    """The other way round: a Co-Simulation instance refuses the Model Exchange functions."""
    from fmpy.fmi1 import FMICallException

    s = LoggedSlave(sim, "cs-instance")
    try:
        s.initialize()
        dx = np.zeros(11)
        for function, argtypes, args in [
            ("fmi2SetTime", [c_double], (0.5,)),
            ("fmi2EnterEventMode", [], ()),
            ("fmi2GetDerivatives", [POINTER(c_double), c_size_t], (dx.ctypes.data_as(POINTER(c_double)), 11)),
        ]:
            s.take_messages()
            with pytest.raises(FMICallException) as excinfo:
                raw_call(s, function, argtypes, *args)
            assert excinfo.value.status == FMI2_ERROR
            message = s.errors()[-1]
            assert f"{function}: not allowed in state stepComplete" in message, message
            assert "a function of Model Exchange" in message and "created for Co-Simulation" in message, message
        # and the instance steps on
        s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.1)
    finally:
        s.close()
