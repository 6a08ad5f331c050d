"""Inputs between communication points (canInterpolateInputs, fmi2SetRealInputDerivatives) and
output derivatives (maxOutputDerivativeOrder, fmi2GetRealOutputDerivatives) through fmpy.

The ramp cases start the car at rest 5 m above the door on a shaft of 0.5 deg, where track
stiction holds it (sin a < f cos a, docs/MODEL.md phase 1) until the external force F = 1000 N/s * t
overcomes m g (f cos a - sin a); from then on m v' = m g sin a - f m g cos a + F, which gives the
closed form below.
"""

from __future__ import annotations

import math

import pytest

from helpers import LoggedSlave

SLOPE = 1000.0  # N/s
STOP = 2.0
RAMP_START = {"shaft.angle": 0.5, "tramcar.startPosition": -5.0, "tramcar.initialVelocity": 0.0}


def ramp_closed_form(p, t: float) -> tuple[float, float]:
    """Position and velocity under F = SLOPE t (MODEL.md phase 1, before the door)."""
    alpha = math.radians(RAMP_START["shaft.angle"])
    t_release = p.m * p.g * (p.f * math.cos(alpha) - math.sin(alpha)) / SLOPE
    assert 0.0 < t_release < STOP
    s = max(0.0, t - t_release)
    return RAMP_START["tramcar.startPosition"] + SLOPE * s**3 / (6.0 * p.m), SLOPE * s**2 / (2.0 * p.m)


@pytest.fixture(scope="module")
def p(sim):
    return sim.params(RAMP_START)


def test_the_capabilities_are_declared(model_description):
    cs = model_description.coSimulation
    assert cs.canInterpolateInputs is True
    assert cs.maxOutputDerivativeOrder == 2


def ramp_run(sim, h: float, derivatives: bool) -> tuple[float, float]:
    s = LoggedSlave(sim, "ramp")
    try:
        for name, value in RAMP_START.items():
            s.fmu.setReal([s.vr(name)], [value])
        s.initialize(stop_time=STOP, tolerance=1e-10)
        force = s.vr("externalForce")
        n = round(STOP / h)
        for k in range(n):
            t = k * h
            s.fmu.setReal([force], [SLOPE * t])
            if derivatives:
                s.fmu.setRealInputDerivatives([force], [1], [SLOPE])
            s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=(k + 1) * h - t)
        assert s.errors() == []
        return tuple(s.fmu.getReal([s.vr("tramcar.position"), s.vr("tramcar.velocity")]))
    finally:
        s.close()


def test_a_ramp_input_set_with_its_derivative_gives_the_closed_form(sim, p):
    x_cf, v_cf = ramp_closed_form(p, STOP)
    assert v_cf > 0.1, "the car is moving at the end"
    x, v = ramp_run(sim, 0.1, derivatives=True)
    assert x == pytest.approx(x_cf, abs=1e-7) and v == pytest.approx(v_cf, abs=1e-7)


def test_sampled_constant_inputs_converge_to_the_ramp(sim, p):
    """Without the derivative the force is held over each step: it lags the ramp by half a
    step, so the error shrinks with the master step (first order)."""
    x_cf, v_cf = ramp_closed_form(p, STOP)
    errors = []
    for h in (0.1, 0.01, 0.001):
        x, v = ramp_run(sim, h, derivatives=False)
        assert x < x_cf and v < v_cf, "a lagging force moves the car less"
        errors.append(abs(x - x_cf) + abs(v - v_cf))
    assert errors[1] < errors[0] / 5 and errors[2] < errors[1] / 5, errors
    assert errors[2] < 2e-3


# fmpy's own master (`simulate_fmu(..., set_input_derivatives=True)`) cannot be used here: fmpy
# 0.3.32 allocates its derivative buffer with 9 elements (`derivatives=(value_type * 9)()` in
# simulation.py, class Input) and fails with "Can only assign sequence of same size" for an FMU
# with one continuous input. The loops above call FMU2Slave.setRealInputDerivatives directly.


# (output, order, the output whose difference quotient it must match)
KNOWN = [
    ("tramcar.position", 1, "tramcar.position"),
    ("tramcar.position", 2, "tramcar.velocity"),
    ("tramcar.velocity", 1, "tramcar.velocity"),
    ("rope.payout", 1, "rope.payout"),
    ("rope.payout", 2, "rope.payoutSpeed"),
    ("rope.payoutSpeed", 1, "rope.payoutSpeed"),
    ("brakingDistance", 1, "brakingDistance"),
    ("absorber.absorbedEnergy", 1, "absorber.absorbedEnergy"),
    ("absorber.plateTemperature", 1, "absorber.plateTemperature"),
    ("arrestTime", 1, "arrestTime"),
]


def test_output_derivatives_are_the_difference_quotients_of_the_outputs(sim):
    s = LoggedSlave(sim, "output-derivatives")
    try:
        s.initialize()
        vrs = [s.vr(name) for name, _, _ in KNOWN]
        orders = [order for _, order, _ in KNOWN]
        watched = [s.vr(name) for _, _, name in KNOWN]
        delta = 1e-7
        t = 0.0
        for k in range(1, 31):  # probes every 0.05 s through the braking
            s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=0.05)
            t = k * 0.05
            d = s.fmu.getRealOutputDerivatives(vrs, orders)
            velocity, acceleration, speed = s.fmu.getReal(
                [s.vr("tramcar.velocity"), s.vr("tramcar.acceleration"), s.vr("rope.payoutSpeed")])
            assert d[0] == velocity and d[1] == acceleration and d[2] == acceleration and d[3] == speed
            state = s.fmu.getFMUstate()
            y0 = s.fmu.getReal(watched)
            s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=delta)
            y1 = s.fmu.getReal(watched)
            s.fmu.setFMUstate(state)
            s.fmu.freeFMUstate(state)
            for (name, order, _), di, a, b in zip(KNOWN, d, y0, y1):
                quotient = (b - a) / delta
                assert quotient == pytest.approx(di, rel=1e-3, abs=1e-6), f"t = {t}: d^{order} {name}"
        assert s.errors() == []
    finally:
        s.close()
