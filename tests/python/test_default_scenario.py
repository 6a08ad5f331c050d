"""fmpy runs the default scenario (3000 kg at 5 m/s hitting the door at t = 0) and the physics holds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from helpers import final


@pytest.fixture(scope="module")
def default_run(sim):
    # 1 ms sampling, fine enough to integrate the sampled powers below.
    return sim.run(output_interval=0.001)


@pytest.fixture(scope="module")
def p(sim):
    return sim.params()


def test_calculated_parameters_follow_the_formulas(sim, p):
    got = sim.initialized(
        {},
        ["absorber.brakingForce", "absorber.breakawayForce", "rope.stiffness", "gravityDrive", "estimatedBrakingDistance"],
    )
    # docs/MODEL.md: F_k = 14.22 kN, F_s = 17.06 kN, k0 = 0.85 MN/m with the defaults.
    assert got["absorber.brakingForce"] == pytest.approx(14220.0, rel=1e-12)
    assert got["absorber.breakawayForce"] == pytest.approx(17064.0, rel=1e-12)
    assert got["rope.stiffness"] == pytest.approx(0.85e6, rel=1e-12)
    # gravityDrive uses the angle in radians: 20 deg, not 20 rad.
    assert got["gravityDrive"] == pytest.approx(p.gravity_drive, rel=1e-12)
    assert got["gravityDrive"] == pytest.approx(3200 * 9.81 * (math.sin(math.pi / 9) - 0.015 * math.cos(math.pi / 9)), rel=1e-12)
    assert got["estimatedBrakingDistance"] == pytest.approx(p.estimated_braking_distance(), rel=1e-12)


def test_estimate_is_infinite_when_absorbers_cannot_hold(sim):
    # N F_k = 2 * 4 * 0.3 * 5000 * 0.1 / 0.2 = 6000 N < M g s_e = 10.3 kN.
    start = {"absorber.springPreload": 5000.0}
    p = sim.params(start)
    assert p.N * p.Fk < p.gravity_drive
    got = sim.initialized(start, ["estimatedBrakingDistance"])
    assert got["estimatedBrakingDistance"] == math.inf


def test_car_is_arrested(default_run, p):
    r = default_run
    assert final(r, "arrested")
    assert not final(r, "absorber.slipping")
    assert not final(r, "rope.slack"), "the rope holds the car on the incline at the end"
    assert not final(r, "rope.broken")
    assert not final(r, "rope.exhausted")
    assert abs(final(r, "tramcar.velocity")) <= 1e-9
    assert abs(final(r, "rope.payoutSpeed")) <= 1e-9
    assert final(r, "brakingDistance") > 0.0
    assert final(r, "peakRopeForce") > p.T0
    assert 0.0 < final(r, "arrestTime") < 10.0
    assert final(r, "peakDeceleration") > 0.0
    assert final(r, "absorber.absorbedEnergy") > 0.0


def test_time_series_are_consistent(default_run, p):
    r = default_run
    assert r["time"][0] == 0.0 and r["time"][-1] == pytest.approx(10.0)
    bd = r["brakingDistance"]
    x = r["tramcar.position"]
    # brakingDistance is the running maximum of max(0, x): never decreasing, never below a sample of x.
    assert np.all(np.diff(bd) >= 0.0)
    assert np.all(bd >= np.maximum.accumulate(np.maximum(x, 0.0)) - 1e-12)
    # ... and no more than the sampled maximum plus what the car can travel between two samples
    # around its turning point (v = 0 there): 1/2 a dt^2 with a < 50 m/s2, dt = 1 ms.
    assert bd[-1] <= np.max(x) + 0.5 * 50.0 * 0.001**2
    # The rope only pulls; its peak is the running maximum of the sampled tension.
    T = r["ropeForce"]
    assert np.all(T >= 0.0)
    assert np.all(r["peakRopeForce"] >= np.maximum.accumulate(T) - 1e-9)
    assert np.all(np.diff(r["peakRopeForce"]) >= 0.0)
    # The pay-out only grows (forward-only absorber); its speed is >= 0.
    assert np.all(r["rope.payoutSpeed"] >= 0.0)
    assert np.all(np.diff(r["rope.payout"]) >= -1e-12)
    # Before the first stop arrestTime is 0; from the stop on it is constant.
    t_arrest = final(r, "arrestTime")
    before = r["time"] < t_arrest - 1e-9
    after = r["time"] > t_arrest + 1e-9
    assert np.all(r["arrestTime"][before] == 0.0)
    assert np.all(r["arrestTime"][after] == t_arrest)
    # The plastic impact at t = 0 keeps momentum: car and door move on at v1 = m v0 / (m + m_d)
    # (4.6875 m/s, against v0 = 5 m/s). 1 ms later the velocity has changed by at most
    # |dv/dt| * 1 ms, and |dv/dt| < 20 m/s2 in the first millisecond (rope force < 2 F_s).
    assert r["time"][1] == pytest.approx(0.001)
    assert r["tramcar.velocity"][1] == pytest.approx(p.v1, abs=0.02)
    assert r["tramcar.position"][0] == 0.0


def test_rope_law_at_rest(default_run, p):
    """At rest (v = w = 0) the tension is the elastic part alone: T = EA/(l0 + p) (x - p + T0 l0/EA)."""
    r = default_run
    x, pay, T = final(r, "tramcar.position"), final(r, "rope.payout"), final(r, "ropeForce")
    elastic = p.EA / (p.l0 + pay) * (x - pay + p.T0 * p.l0 / p.EA)
    assert T == pytest.approx(elastic, rel=1e-9)
    # and the rope holds the car: within the track's stiction band around the gravity drive.
    net = p.M * p.g * math.sin(p.alpha) - p.N * T
    assert abs(net) <= p.f * p.M * p.g * math.cos(p.alpha) * (1 + 1e-9)


def test_absorbed_energy_is_friction_work(default_run, p):
    """Without fade the braking force is the constant F_k: W = N F_k p, heat W/N per absorber."""
    r = default_run
    W, pay = final(r, "absorber.absorbedEnergy"), final(r, "rope.payout")
    assert W == pytest.approx(p.N * p.Fk * pay, rel=1e-9)
    assert final(r, "absorber.plateTemperature") == pytest.approx(p.theta_amb + W / (p.N * p.Cth), rel=1e-12)
    # over the whole series too
    assert np.allclose(r["absorber.absorbedEnergy"], p.N * p.Fk * r["rope.payout"], rtol=1e-9, atol=1e-6)


def test_absorbed_energy_is_bounded_by_the_energy_supplied(default_run, p):
    """The absorbers can dissipate no more than the energy put in, and with the defaults nearly all of it.

    Exactly true: after the plastic impact the system holds the kinetic energy
    1/2 M v1^2 + N (rho l0 / 6) v1^2 (car and door; the rope spans, linear velocity profile, roller
    at rest) and the pretension energy N T0^2 / (2 k0). Until the end, gravity does the work
    M g sin(a) x_end <= M g sin(a) S and track resistance takes f M g cos(a) * (path length) >=
    f M g cos(a) S, so gravity less resistance supplies at most M g s_e S. Every other term of
    the balance (rope damping, track resistance on the rebound, the kinetic and elastic energy left
    at rest) is >= 0, so
        W_abs <= 1/2 M v1^2 + N rho l0 v1^2 / 6 + N T0^2 / (2 k0) + M g s_e S  (+ E_l).
    E_l: docs/MODEL.md neglects the terms from dl/dp in the equations of motion; with the mass matrix
    M(l) of the kinetic energy, d/dt(1/2 q' M q') = (work of the forces) + 1/2 q' (dM/dt) q', so
    the model gains E_l = N rho / 6 * integral of w (v^2 + v w + w^2) dt >= 0 (an upper bound for
    whichever way the FMU treats those terms). It is evaluated here from the 1 ms samples, doubled
    against sampling error; it is some tens of joules against tens of kilojoules.

    Nearly all: with the defaults the losses besides the absorbers are a few percent at most:
    the rebound of the stretched rope gives back some 1e2 J of the gravity work, rope damping
    takes part of the (1 - lambda) ~ 5 % of the impact energy that goes into the roller
    transient, and the energy left at rest is (M g s_e / N)^2 / (2 k) ~ 16 J per rope. So
    W_abs >= 0.9 of the first four terms.
    """
    r = default_run
    S = final(r, "brakingDistance")
    W = final(r, "absorber.absorbedEnergy")
    supplied = (
        0.5 * p.M * p.v1**2
        + p.N * p.rho * p.l0 * p.v1**2 / 6.0
        + p.N * p.T0**2 / (2.0 * p.k0)
        + p.M * p.g * p.s_e * S
    )
    v, w, t = r["tramcar.velocity"], r["rope.payoutSpeed"], r["time"]
    power = p.N * p.rho / 6.0 * w * (v**2 + v * w + w**2)
    neglected = 2.0 * np.trapezoid(power, t)
    assert neglected < 1e-3 * supplied, "the neglected dl/dp terms should be tiny; check the bound"
    assert W <= supplied + neglected
    assert W >= 0.9 * supplied


def test_two_runs_are_identical(sim, default_run):
    """A second instance with the same start values reproduces the first bit for bit."""
    again = sim.run(output_interval=0.001)
    for name in ("brakingDistance", "peakRopeForce", "absorber.absorbedEnergy", "arrestTime"):
        assert np.array_equal(again[name], default_run[name]), name


def test_run_up_from_above_the_door_matches_the_activation_velocity(sim):
    """docs/MODEL.md phase 1: from rest at x = -L the car reaches the door with v^2 = 2 g L s_e.

    So a run-up over L = 5 m from rest brakes exactly like a car that starts at the door with
    that velocity (the impact is an event located by the integrator, tolerance 1e-8).
    """
    p = sim.params()
    L = 5.0
    v_door = math.sqrt(2.0 * p.g * L * p.s_e)
    run_up = sim.run({"tramcar.startPosition": -L, "tramcar.initialVelocity": 0.0}, stop_time=10.0)
    direct = sim.run({"tramcar.initialVelocity": v_door}, stop_time=10.0)
    assert final(run_up, "arrested") and final(direct, "arrested")
    assert final(run_up, "brakingDistance") == pytest.approx(final(direct, "brakingDistance"), rel=1e-5)
    assert final(run_up, "peakRopeForce") == pytest.approx(final(direct, "peakRopeForce"), rel=1e-4)
    assert final(run_up, "absorber.absorbedEnergy") == pytest.approx(final(direct, "absorber.absorbedEnergy"), rel=1e-5)
    # The run-up takes t_door = sqrt(2 L / (g s_e)); arrestTime counts from the impact.
    t_door = math.sqrt(2.0 * L / (p.g * p.s_e))
    assert final(run_up, "arrestTime") == pytest.approx(final(direct, "arrestTime"), abs=1e-4)
    x = run_up["tramcar.position"]
    t = run_up["time"]
    approach = t < t_door - 0.02
    # x(t) = -L + 1/2 g s_e t^2 during the approach
    assert np.allclose(x[approach], -L + 0.5 * p.g * p.s_e * t[approach] ** 2, rtol=0, atol=1e-6)
    assert np.all(run_up["brakingDistance"][approach] == 0.0)
    assert np.allclose(run_up["ropeForce"][approach], p.T0, rtol=1e-12, atol=0.0)
