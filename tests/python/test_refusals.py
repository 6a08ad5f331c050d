"""What the FMU refuses, and how it says so, through fmpy's FMU2Slave: fmi2Error (fmpy raises
FMICallException carrying the status) plus a logger message that names the variable, the value
and what is allowed (docs/refusals.md); and nothing is lost: the same instance,
driven on with well-formed calls, gives the reference result bit for bit."""

from __future__ import annotations

import math
import re
from ctypes import c_uint, c_double, POINTER, cast

import pytest

from helpers import LoggedSlave

NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?inf|NaN|nan")
FMI2_ERROR = 3

# The well-formed run every case must still reproduce: the default experiment's tolerance,
# STEPS steps of H from t = 0; a bad call goes in before setupExperiment ("instantiated"), in
# initialization mode ("initializationMode") or after BAD_AT steps ("stepComplete").
H = 0.05
STEPS = 20
BAD_AT = 10
REAL_OUTPUTS = [
    "brakingDistance", "ropeForce", "peakRopeForce", "tramcar.position", "tramcar.velocity",
    "tramcar.acceleration", "peakDeceleration", "rope.payout", "rope.payoutSpeed",
    "absorber.absorbedEnergy", "absorber.plateTemperature", "arrestTime",
]
BOOLEAN_OUTPUTS = ["absorber.slipping", "rope.slack", "arrested", "rope.exhausted", "rope.broken"]


def well_formed_run(s: LoggedSlave, phase: str | None = None, bad=None) -> list:
    """The reference call sequence on `s`, with `bad(s, t)` called once in `phase`."""
    if phase == "instantiated":
        bad(s, 0.0)
    s.fmu.setupExperiment(tolerance=1e-8, startTime=0.0, stopTime=10.0)
    s.fmu.enterInitializationMode()
    if phase == "initializationMode":
        bad(s, 0.0)
    s.fmu.exitInitializationMode()
    t = 0.0
    for k in range(STEPS):
        if phase == "stepComplete" and k == BAD_AT:
            bad(s, t)
        s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=H)
        t = (k + 1) * H
    reals = s.fmu.getReal([s.vr(n) for n in REAL_OUTPUTS])
    booleans = s.fmu.getBoolean([s.vr(n) for n in BOOLEAN_OUTPUTS])
    return [float(x).hex() for x in reals] + [bool(b) for b in booleans]


@pytest.fixture(scope="module")
def reference(sim):
    s = LoggedSlave(sim, "reference")
    try:
        result = well_formed_run(s)
        assert s.errors() == []
        return result
    finally:
        s.close()


@pytest.fixture
def inst(sim):
    instance = LoggedSlave(sim)
    yield instance
    instance.close()


def numbers_in(text: str) -> set[float]:
    return {float(n) for n in NUMBER.findall(text)}


def null_array_set_real(s, t):
    """fmi2SetReal with vr = value = NULL and nvr = 1 (a master's bug)."""
    s.fmu.fmi2SetReal(s.fmu.component, cast(None, POINTER(c_uint)), 1, cast(None, POINTER(c_double)))


# (phase, bad call (instance, time), words the error message must contain)
CASES = {
    # a parameter outside its declared min/max
    "parameter below min": (
        "instantiated",
        lambda s, t: s.fmu.setReal([s.vr("tramcar.mass")], [-1.0]),
        ["fmi2SetReal", "tramcar.mass (vr 0) = -1 kg is outside its range [1, 1000000] kg"],
    ),
    "parameter above max": (
        "initializationMode",
        lambda s, t: s.fmu.setReal([s.vr("shaft.angle")], [95.0]),
        ["shaft.angle (vr 3) = 95 deg", "[0, 89] deg"],
    ),
    # non-finite values
    "NaN parameter": (
        "instantiated",
        lambda s, t: s.fmu.setReal([s.vr("tramcar.initialVelocity")], [math.nan]),
        ["tramcar.initialVelocity (vr 1) = NaN is not a finite number", "[0, 50] m/s"],
    ),
    "infinite parameter": (
        "initializationMode",
        lambda s, t: s.fmu.setReal([s.vr("rope.preload")], [math.inf]),
        ["rope.preload (vr 18) = inf is not a finite number"],
    ),
    # Integer out of range
    "Integer below min": (
        "instantiated",
        lambda s, t: s.fmu.setInteger([s.vr("absorber.count")], [0]),
        ["fmi2SetInteger", "absorber.count (vr 7) = 0 is outside its range [1, 100]"],
    ),
    "Integer above max": (
        "initializationMode",
        lambda s, t: s.fmu.setInteger([s.vr("absorber.frictionSurfaces")], [101]),
        ["absorber.frictionSurfaces (vr 10) = 101 is outside its range [1, 100]"],
    ),
    # Booleans: the FMU has Boolean outputs only
    "Boolean output set": (
        "stepComplete",
        lambda s, t: s.fmu.setBoolean([s.vr("arrested")], [True]),
        ["fmi2SetBoolean", "cannot set arrested (vr 45)", "it is an output"],
    ),
    "Boolean set on a Real": (
        "initializationMode",
        lambda s, t: s.fmu.setBoolean([s.vr("tramcar.mass")], [True]),
        ["tramcar.mass (vr 0) is a Real variable, not a Boolean"],
    ),
    # unknown value references
    "unknown value reference": (
        "stepComplete",
        lambda s, t: s.fmu.setReal([12345], [1.0]),
        ["value reference 12345 does not exist"],
    ),
    "unknown value reference read": (
        "stepComplete",
        lambda s, t: s.fmu.getReal([4000000000]),
        ["fmi2GetReal", "value reference 4000000000 does not exist"],
    ),
    "Integer set on a Real": (
        "instantiated",
        lambda s, t: s.fmu.setInteger([s.vr("tramcar.mass")], [3]),
        ["tramcar.mass (vr 0) is a Real variable, not a Integer"],
    ),
    # fmi2SetString: there are no String variables
    "String set on a Real": (
        "stepComplete",
        lambda s, t: s.fmu.setString([s.vr("tramcar.mass")], ["heavy"]),
        ["fmi2SetString", "tramcar.mass (vr 0) is a Real variable, not a String"],
    ),
    # NULL arrays with nvr > 0
    "NULL arrays": ("stepComplete", null_array_set_real, ["fmi2SetReal", "vr[] is NULL with nvr > 0"]),
    # parameters that may not be set
    "fixed parameter after initialization": (
        "stepComplete",
        lambda s, t: s.fmu.setReal([s.vr("tramcar.mass")], [2000.0]),
        ["cannot set tramcar.mass (vr 0) to 2000", "fixed parameter"],
    ),
    "calculated parameter": (
        "initializationMode",
        lambda s, t: s.fmu.setReal([s.vr("absorber.brakingForce")], [1.0]),
        ["absorber.brakingForce (vr 25)", "calculated parameter"],
    ),
    "output": (
        "stepComplete",
        lambda s, t: s.fmu.setReal([s.vr("brakingDistance")], [1.0]),
        ["cannot set brakingDistance (vr 31) to 1", "outputs cannot be set"],
    ),
    # the input during stepping
    "input NaN during stepping": (
        "stepComplete",
        lambda s, t: s.fmu.setReal([s.vr("externalForce")], [math.nan]),
        ["externalForce (vr 30) = NaN is not a finite number"],
    ),
    "input outside its range during stepping": (
        "stepComplete",
        lambda s, t: s.fmu.setReal([s.vr("externalForce")], [-2.0e8]),
        ["externalForce (vr 30) = -200000000 N is outside its range [-100000000, 100000000] N"],
    ),
    # fmi2DoStep
    "zero step": (
        "stepComplete",
        lambda s, t: s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=0.0),
        ["fmi2DoStep", "communicationStepSize = 0", "finite number > 0"],
    ),
    "negative step": (
        "stepComplete",
        lambda s, t: s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=-0.01),
        ["communicationStepSize = -0.01"],
    ),
    "NaN step": (
        "stepComplete",
        lambda s, t: s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=math.nan),
        ["communicationStepSize = NaN"],
    ),
    "communication point ahead": (
        "stepComplete",
        lambda s, t: s.fmu.doStep(currentCommunicationPoint=t + 0.5, communicationStepSize=H),
        ["currentCommunicationPoint = 1 is not the instance's time 0.5"],
    ),
    "communication point behind": (
        "stepComplete",
        lambda s, t: s.fmu.doStep(currentCommunicationPoint=t - H, communicationStepSize=H),
        ["currentCommunicationPoint = 0.45 is not the instance's time 0.5"],
    ),
    "step past the stop time": (
        "stepComplete",
        lambda s, t: s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=20.0),
        ["after stopTime = 10"],
    ),
    "step before initialization": (
        "instantiated",
        lambda s, t: s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=H),
        ["fmi2DoStep: not allowed in state instantiated"],
    ),
    # input and output derivatives
    "input derivative of order 2": (
        "stepComplete",
        lambda s, t: s.fmu.setRealInputDerivatives([s.vr("externalForce")], [2], [1.0]),
        ["fmi2SetRealInputDerivatives", "order 2 of externalForce (vr 30) = 1", "only the first derivative"],
    ),
    "input derivative NaN": (
        "initializationMode",
        lambda s, t: s.fmu.setRealInputDerivatives([s.vr("externalForce")], [1], [math.nan]),
        ["externalForce (vr 30) = NaN", "not a finite number"],
    ),
    "input derivative of a parameter": (
        "instantiated",
        lambda s, t: s.fmu.setRealInputDerivatives([s.vr("tramcar.mass")], [1], [1.0]),
        ["tramcar.mass (vr 0)", "only derivatives of inputs"],
    ),
    "output derivative of order 3": (
        "stepComplete",
        lambda s, t: s.fmu.getRealOutputDerivatives([s.vr("tramcar.position")], [3]),
        ["fmi2GetRealOutputDerivatives", "order 3 for tramcar.position (vr 34)", "maxOutputDerivativeOrder = 2"],
    ),
    "output derivative the model does not know": (
        "stepComplete",
        lambda s, t: s.fmu.getRealOutputDerivatives([s.vr("ropeForce")], [1]),
        ["derivative of order 1 of ropeForce (vr 32) is not available"],
    ),
    "output derivative of an input": (
        "stepComplete",
        lambda s, t: s.fmu.getRealOutputDerivatives([s.vr("externalForce")], [1]),
        ["externalForce (vr 30)", "outputs only"],
    ),
    "output derivative before initialization": (
        "initializationMode",
        lambda s, t: s.fmu.getRealOutputDerivatives([s.vr("tramcar.position")], [1]),
        ["fmi2GetRealOutputDerivatives: not allowed in state initializationMode"],
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_bad_call_is_refused_with_a_message_and_the_run_goes_on(sim, reference, case):
    from fmpy.fmi1 import FMICallException

    phase, call, needles = CASES[case]
    s = LoggedSlave(sim, "bad")
    seen = {}

    def bad(s, t):
        s.take_messages()
        with pytest.raises(FMICallException) as excinfo:
            call(s, t)
        seen["status"] = excinfo.value.status
        seen["messages"] = s.take_messages()

    try:
        result = well_formed_run(s, phase, bad)
        assert seen["status"] == FMI2_ERROR, f"{case}: status {seen['status']}, expected fmi2Error"
        errors = [(cat, m) for st, cat, m in seen["messages"] if st == FMI2_ERROR]
        assert errors, f"{case}: no error message logged: {seen['messages']}"
        category, message = errors[-1]
        assert category == "logStatusError"
        assert message.startswith("bad: "), f"the message does not name the instance: {message}"
        for needle in needles:
            assert needle in message, f"{case}: {message!r} lacks {needle!r}"
        assert s.errors() == [], "the well-formed calls after the refusal were all accepted"
        assert result == reference, f"{case}: the run after the refusal differs from the reference"
    finally:
        s.close()


@pytest.mark.parametrize(
    "name,value,low,high",
    [
        ("tramcar.mass", -1.0, 1.0, 1.0e6),
        ("shaft.angle", 95.0, 0.0, 89.0),
        ("rope.breakingForce", 0.0, 1.0, 1.0e9),
    ],
)
def test_out_of_range_parameter_message_states_value_and_range(inst, name, value, low, high):
    from fmpy.fmi1 import FMICallException

    inst.fmu.setupExperiment(startTime=0.0)
    with pytest.raises(FMICallException) as excinfo:
        inst.fmu.setReal([inst.vr(name)], [value])
    assert excinfo.value.status == FMI2_ERROR, "out-of-range value must give fmi2Error"
    errors = inst.errors()
    assert errors, "no error message logged"
    text = " ".join(errors)
    assert name in text, f"message does not name the variable: {errors}"
    assert "refusals" in text, f"message does not name the instance: {errors}"
    found = numbers_in(text.replace(name, ""))
    for number in (value, low, high):
        assert number in found, f"message does not state {number}: {errors}"


def test_a_refused_call_changes_nothing(inst):
    """All values of a call are checked first: a call with one bad value applies none of them,
    and the instance stays usable."""
    from fmpy.fmi1 import FMICallException

    mass, velocity = inst.vr("tramcar.mass"), inst.vr("tramcar.initialVelocity")
    with pytest.raises(FMICallException) as excinfo:
        inst.fmu.setReal([velocity, mass], [6.0, -1.0])
    assert excinfo.value.status == FMI2_ERROR
    assert any("tramcar.mass (vr 0) = -1" in m for m in inst.errors())
    inst.fmu.setReal([mass], [4000.0])
    inst.initialize()
    assert inst.fmu.getReal([mass, velocity]) == [4000.0, 5.0]


def test_a_refusal_does_not_affect_other_instances(sim):
    """A refusal does not poison other instances: a fresh one runs the default scenario."""
    from fmpy.fmi1 import FMICallException

    bad = LoggedSlave(sim, "bad")
    with pytest.raises(FMICallException):
        bad.fmu.setReal([bad.vr("tramcar.mass")], [-1.0])
    good = LoggedSlave(sim, "good")
    try:
        good.initialize()
        good.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1.0)
        assert good.fmu.getReal([good.vr("brakingDistance")])[0] > 0.0
        assert good.errors() == []
    finally:
        good.close()
        bad.close()


def test_wrong_guid_is_refused_at_instantiate(sim, model_description):
    """A modelDescription.xml of another build (other GUID) must not drive this binary."""
    from fmpy.fmi2 import FMU2Slave

    probe = LoggedSlave(sim, "probe")  # only for its logger callbacks
    probe.close()
    wrong = FMU2Slave(
        guid="{00000000-0000-5000-8000-000000000000}",
        unzipDirectory=sim.unzipdir,
        modelIdentifier=model_description.coSimulation.modelIdentifier,
        instanceName="wrong-guid",
    )
    with pytest.raises(Exception, match="Failed to instantiate"):
        wrong.instantiate(callbacks=probe.callbacks)
    wrong.freeLibrary()
    assert any("GUID" in m and model_description.guid in m for _, _, m in probe.messages), probe.messages
