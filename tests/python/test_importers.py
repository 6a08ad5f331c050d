"""What the standard's own importers need of the FMU in Model Exchange (issue 21), checked with
a master that does exactly what the standard says (tests/python/me_master.py: fmpy's CVode
solver, restarted only when the FMU reports valuesOfContinuousStatesChanged or
nominalsOfContinuousStatesChanged, as the Reference FMUs' fmusim does):

- at tolerance 1e-8 it agrees with Co-Simulation to 1e-6, in FMI 2.0 and FMI 3.0 (before issue
  21 the FMU reported false at the mode switches where the states do not jump, and such a master
  was 5.6e-5 off: the control run below reproduces that);
- no event indicator is exactly zero except at an event instant, over every indicator vector
  the FMU hands out in these runs (CVode's root function, the accepted steps, the events).
"""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from helpers import REPO
from me_master import run_me

FIGURES = ["brakingDistance", "peakRopeForce", "arrestTime"]
FMUS = {"2.0": REPO / "target" / "fmu" / "TramcarBrake.fmu", "3.0": REPO / "target" / "fmu" / "fmi3" / "TramcarBrake.fmu"}
# the default experiment, a light slow car, a heavy fast one (the grid's corners of
# test_model_exchange.py), and a run-up with an external force
CASES = [
    {},
    {"tramcar.mass": 1000.0, "tramcar.initialVelocity": 3.0},
    {"tramcar.mass": 5000.0, "tramcar.initialVelocity": 7.0},
    {"tramcar.startPosition": -1.0, "tramcar.initialVelocity": 2.0, "externalForce": 2000.0},
]


@pytest.fixture(scope="module", params=["2.0", "3.0"])
def fmu(request, tmp_path_factory):
    from fmpy import extract, read_model_description

    path = FMUS[request.param]
    if not path.is_file():
        pytest.fail(f"{path} does not exist: build it with `cargo run --release -p fmu -- --no-run`", pytrace=False)
    target = tmp_path_factory.mktemp(f"TramcarBrake{request.param}")
    extract(str(path), unzipdir=str(target))
    md = read_model_description(str(target))
    assert md.fmiVersion == request.param
    yield target, md
    shutil.rmtree(target, ignore_errors=True)


def co_simulation(unzipdir, md, start_values: dict) -> dict:
    from fmpy import simulate_fmu

    r = simulate_fmu(str(unzipdir), model_description=md, fmi_type="CoSimulation", start_values=start_values,
                     stop_time=10.0, output_interval=0.01, output=FIGURES)
    return {n: float(r[n][-1]) for n in FIGURES}


def rel(a: float, b: float) -> float:
    return abs(a - b) / max(abs(b), 1e-300)


@pytest.mark.parametrize("case", range(len(CASES)))
def test_a_master_that_restarts_only_when_told_agrees_with_co_simulation(fmu, case):
    unzipdir, md = fmu
    start = CASES[case]
    me = run_me(unzipdir, md, FIGURES, start_values=start, tolerance=1e-8)
    cs = co_simulation(unzipdir, md, start)
    for name in FIGURES:
        assert rel(me.final[name], cs[name]) < 1e-6, f"{start}: {name} ME {me.final[name]!r} CS {cs[name]!r}"
    # the FMU asked for restarts, and not at every event (a rope-force peak switches nothing)
    assert 0 < me.restarts < len(me.events), (me.restarts, len(me.events))
    # no event indicator sits on zero between events
    off_event = [(t, z) for t, z, at_event in me.indicators if not at_event]
    assert len(off_event) > 1000
    zeros = [(t, int(np.flatnonzero(z == 0.0)[0])) for t, z in off_event if np.any(z == 0.0)]
    assert not zeros, f"{start}: {len(zeros)} of {len(off_event)} indicator vectors have an exact 0, first (t, index) {zeros[0]}"


def test_restarting_only_at_state_jumps_is_what_was_wrong(fmu):
    """The control: the same master restarting only where the states jump (what the FMU's flag
    said before issue 21) steps over the switches of the right-hand side with CVode's old history
    and is far off (the issue: 5.6e-5 in fmusim). So the test above can fail, and fails for the
    reason the issue gives."""
    unzipdir, md = fmu
    cs = co_simulation(unzipdir, md, {})
    wrong = run_me(unzipdir, md, ["brakingDistance"], tolerance=1e-8, restart_when="states-jumped")
    assert rel(wrong.final["brakingDistance"], cs["brakingDistance"]) > 1e-5
