"""The FMU against docs/MODEL.md's reference figures and closed form over the paper's 5 x 5 study.

The reference figures come from an independent simulation of the same equations; the closed form
`estimatedBrakingDistance` is within about 1 % of the full simulation on the default grid
(MODEL.md), so 2 % is the tolerance that tells a physics error from the formula's approximation.
"""

from __future__ import annotations

import numpy as np
import pytest

from helpers import about, final

MASSES = [1000.0, 2000.0, 3000.0, 4000.0, 5000.0]
VELOCITIES = [3.0, 4.0, 5.0, 6.0, 7.0]


@pytest.fixture(scope="module")
def grid(sim):
    """Braking distance and closed-form estimate for every (mass, velocity) cell."""
    S = np.zeros((len(MASSES), len(VELOCITIES)))
    E = np.zeros_like(S)
    arrested = np.zeros_like(S, dtype=bool)
    for i, m in enumerate(MASSES):
        for j, v0 in enumerate(VELOCITIES):
            r = sim.run({"tramcar.mass": m, "tramcar.initialVelocity": v0})
            S[i, j] = final(r, "brakingDistance")
            E[i, j] = final(r, "estimatedBrakingDistance")
            arrested[i, j] = final(r, "arrested")
    return S, E, arrested


def test_heavy_fast_car(sim):
    """5000 kg at 7 m/s: about 9.8 m, about 61 kN per rope, first stop about 3.0 s after impact."""
    r = sim.run({"tramcar.mass": 5000.0, "tramcar.initialVelocity": 7.0})
    assert final(r, "arrested")
    S, T, t = final(r, "brakingDistance"), final(r, "peakRopeForce"), final(r, "arrestTime")
    assert about(S, 9.8, 0.1), f"braking distance {S} m, reference about 9.8 m"
    assert about(T, 61e3, 1e3), f"peak rope force {T} N, reference about 61 kN"
    assert about(t, 3.0, 0.1), f"arrest time {t} s, reference about 3.0 s"


def test_light_slow_car(sim):
    """1000 kg at 3 m/s: about 0.14 m."""
    r = sim.run({"tramcar.mass": 1000.0, "tramcar.initialVelocity": 3.0})
    assert final(r, "arrested")
    S = final(r, "brakingDistance")
    assert about(S, 0.14, 0.01), f"braking distance {S} m, reference about 0.14 m"


def test_every_cell_is_arrested(grid):
    _, _, arrested = grid
    assert arrested.all(), f"not arrested in cells {np.argwhere(~arrested).tolist()}"


def test_closed_form_matches_simulation_on_the_grid(grid, sim):
    S, E, _ = grid
    # The FMU's estimate is the formula of docs/MODEL.md (independently coded in helpers.py).
    for i, m in enumerate(MASSES):
        for j, v0 in enumerate(VELOCITIES):
            expected = sim.params({"tramcar.mass": m, "tramcar.initialVelocity": v0}).estimated_braking_distance()
            assert E[i, j] == pytest.approx(expected, rel=1e-12)
    rel = np.abs(S - E) / E
    worst = np.unravel_index(np.argmax(rel), rel.shape)
    assert rel.max() <= 0.02, (
        f"simulation and closed form differ by {100 * rel.max():.2f} % at "
        f"{MASSES[worst[0]]} kg, {VELOCITIES[worst[1]]} m/s: S = {S[worst]}, estimate = {E[worst]}"
    )


def test_grid_is_monotonic(grid):
    S, _, _ = grid
    assert np.all(np.diff(S, axis=0) > 0), "heavier car must brake longer at every velocity"
    assert np.all(np.diff(S, axis=1) > 0), "faster car must brake longer at every mass"


def test_range_analysis_and_variance_match_the_calibration(grid):
    """docs/MODEL.md: mass F ~ 14.4, velocity F ~ 7.6, R_mass ~ 5.0 m, R_velocity ~ 3.6 m (one run per cell)."""
    S, _, _ = grid
    a, b = S.shape
    grand = S.mean()
    ss_mass = b * ((S.mean(axis=1) - grand) ** 2).sum()
    ss_vel = a * ((S.mean(axis=0) - grand) ** 2).sum()
    ss_err = ((S - grand) ** 2).sum() - ss_mass - ss_vel
    ms_err = ss_err / ((a - 1) * (b - 1))
    F_mass = ss_mass / (a - 1) / ms_err
    F_vel = ss_vel / (b - 1) / ms_err
    R_mass = np.ptp(S.mean(axis=1))
    R_vel = np.ptp(S.mean(axis=0))
    assert about(F_mass, 14.4, 0.1), F_mass
    assert about(F_vel, 7.6, 0.1), F_vel
    assert about(R_mass, 5.0, 0.1), R_mass
    assert about(R_vel, 3.6, 0.1), R_vel
    assert F_mass > F_vel and R_mass > R_vel, "mass dominates, as the paper concludes"
