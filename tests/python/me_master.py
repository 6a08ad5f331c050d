"""A Model Exchange master that does exactly what the standard says, and no more: fmpy's CVode
solver (SUNDIALS CVODE, BDF) driven by hand, restarted (CVodeReInit) only when the FMU reports
`valuesOfContinuousStatesChanged` or `nominalsOfContinuousStatesChanged` at an event, as the
Reference FMUs' fmusim (v0.0.39, FMICVode.c) does. fmpy's own `simulate_fmu` restarts CVode
after every event whatever the FMU says, so it cannot tell whether the FMU reports a switch of
the right-hand side; this master can (issue 21).

It also records every event-indicator vector the FMU returns (in CVode's root function, at
every accepted step and around every event), with whether that evaluation was at an event
instant, so that a test can check that no indicator sits on zero between events.
"""

from __future__ import annotations

import ctypes

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


@dataclass
class MeRun:
    """What one run gave: the final values of `names`, the event instants, the number of
    events the FMU said changed the states (CVode restarts), and every indicator evaluation
    as (time, z, at_event)."""

    final: dict
    events: list[float] = field(default_factory=list)
    restarts: int = 0
    indicators: list[tuple[float, np.ndarray, bool]] = field(default_factory=list)


def run_me(
    unzipdir: Path,
    model_description,
    names: list[str],
    start_values: dict | None = None,
    stop_time: float = 10.0,
    tolerance: float = 1e-8,
    output_interval: float = 0.01,
    restart_when: str = "flags",
) -> MeRun:
    """Run the extracted FMU (FMI 2.0 or 3.0, by its modelDescription) in Model Exchange from 0
    to `stop_time` and return the final values of `names` (Float64/Real and Boolean).

    `restart_when`: "flags", restart CVode when the FMU's flags say so (the standard);
    "states-jumped", only when the continuous states read after the event differ from those
    before it (what the flags said before issue 21: the control that shows the difference)."""
    assert restart_when in ("flags", "states-jumped")
    from fmpy import instantiate_fmu
    from fmpy.sundials import CVodeSolver

    md = model_description
    fmi3 = md.fmiVersion.startswith("3")
    variables = {v.name: v for v in md.modelVariables}
    fmu = instantiate_fmu(str(unzipdir), md, fmi_type="ModelExchange")
    nx, nz = md.numberOfContinuousStates, md.numberOfEventIndicators
    run = MeRun(final={})
    at_event = [False]

    def update_discrete_states():
        """The event iteration; whether the master must restart its integrator."""
        restart = False
        needed = True
        while needed:
            if fmi3:
                needed, terminate, nominals, values, _, _ = fmu.updateDiscreteStates()
            else:
                needed, terminate, nominals, values, _, _ = fmu.newDiscreteStates()
            assert not terminate, "the FMU asked to terminate"
            restart = restart or bool(nominals) or bool(values)
        return restart

    def get_z(z, n):
        fmu.getEventIndicators(z, n)
        values = np.ctypeslib.as_array(ctypes.cast(z, ctypes.POINTER(ctypes.c_double)), (n,))
        run.indicators.append((t_now[0], values.copy(), at_event[0]))

    def set_time(t):
        t_now[0] = t
        fmu.setTime(t)

    t_now = [0.0]
    try:
        if fmi3:
            fmu.enterInitializationMode(tolerance=tolerance, startTime=0.0, stopTime=stop_time)
        else:
            fmu.setupExperiment(tolerance=tolerance, startTime=0.0, stopTime=stop_time)
            fmu.enterInitializationMode()
        for name, value in (start_values or {}).items():
            v = variables[name]
            if v.type in ("Integer", "Int32"):
                (fmu.setInt32 if fmi3 else fmu.setInteger)([v.valueReference], [int(value)])
            else:
                (fmu.setFloat64 if fmi3 else fmu.setReal)([v.valueReference], [float(value)])
        fmu.exitInitializationMode()  # to Event Mode (Model Exchange, both standards)
        at_event[0] = True
        z0 = np.zeros(nz)
        get_z(np.ctypeslib.as_ctypes(z0), nz)
        update_discrete_states()
        get_z(np.ctypeslib.as_ctypes(z0), nz)
        at_event[0] = False
        fmu.enterContinuousTimeMode()

        class NoInput:
            def apply(self, t, *args, **kwargs):
                pass

        solver = CVodeSolver(
            set_time=set_time,
            startTime=0.0,
            maxStep=stop_time / 50.0,
            relativeTolerance=tolerance,
            get_nominals=fmu.getNominalsOfContinuousStates,
            nx=nx,
            nz=nz,
            get_x=fmu.getContinuousStates,
            set_x=fmu.setContinuousStates,
            get_dx=fmu.getContinuousStateDerivatives if fmi3 else fmu.getDerivatives,
            get_z=get_z,
            input=NoInput(),
        )
        time = 0.0
        k = 0
        while time < stop_time - 1e-12 * stop_time:
            t_next = min(stop_time, (k + 1) * output_interval)
            state_event, _, time = solver.step(time, t_next)
            if not state_event and abs(time - t_next) <= 1e-12 * max(1.0, t_next):
                k += 1
            set_time(time)
            step_event, terminate = fmu.completedIntegratorStep()
            assert not terminate, "the FMU asked to terminate"
            if state_event or step_event:
                run.events.append(time)
                at_event[0] = True
                fmu.enterEventMode()
                get_z(np.ctypeslib.as_ctypes(z0), nz)
                x_before = np.zeros(nx)
                fmu.getContinuousStates(np.ctypeslib.as_ctypes(x_before), nx)
                restart = update_discrete_states()
                if restart_when == "states-jumped":
                    x_after = np.zeros(nx)
                    fmu.getContinuousStates(np.ctypeslib.as_ctypes(x_after), nx)
                    restart = not np.array_equal(x_before, x_after)
                get_z(np.ctypeslib.as_ctypes(z0), nz)
                at_event[0] = False
                fmu.enterContinuousTimeMode()
                if restart:
                    run.restarts += 1
                    solver.reset(time)
        for name in names:
            v = variables[name]
            if v.type == "Boolean":
                run.final[name] = bool(fmu.getBoolean([v.valueReference])[0])
            else:
                run.final[name] = (fmu.getFloat64 if fmi3 else fmu.getReal)([v.valueReference])[0]
        del solver
        fmu.terminate()
    finally:
        fmu.freeInstance()
    return run
