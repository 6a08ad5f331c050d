"""Helpers shared by the test modules: running the FMU with fmpy and the closed forms of docs/MODEL.md.

Everything here is written from the project's specification of the physics (docs/MODEL.md; originally the docs/MODEL.md the project was given), independently of the
Rust code, so that the tests compare the FMU against the spec and not against itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

import numpy as np

REPO = Path(__file__).resolve().parents[2]

# Outputs (and calculated parameters) recorded by default in every run.
OUTPUTS = [
    "brakingDistance",
    "ropeForce",
    "peakRopeForce",
    "tramcar.position",
    "tramcar.velocity",
    "tramcar.acceleration",
    "peakDeceleration",
    "rope.payout",
    "rope.payoutSpeed",
    "absorber.absorbedEnergy",
    "absorber.plateTemperature",
    "arrestTime",
    "absorber.slipping",
    "rope.slack",
    "arrested",
    "rope.exhausted",
    "rope.broken",
    "estimatedBrakingDistance",
    "gravityDrive",
    "absorber.brakingForce",
    "absorber.breakawayForce",
    "rope.stiffness",
]

# docs/MODEL.md, section 8 (parameters, defaults and calibration): the spec's defaults, in the FMU's units.
SPEC_DEFAULTS = {
    "tramcar.mass": 3000.0,
    "tramcar.initialVelocity": 5.0,
    "tramcar.startPosition": 0.0,
    "shaft.angle": 20.0,  # deg
    "shaft.travelResistance": 0.015,
    "shaft.gravity": 9.81,
    "door.mass": 200.0,
    "absorber.count": 2,
    "absorber.rollerRadius": 0.20,
    "absorber.rollerInertia": 3.0,
    "absorber.frictionSurfaces": 4,
    "absorber.frictionCoefficient": 0.30,
    "absorber.staticFrictionRatio": 1.2,
    "absorber.frictionRadius": 0.10,
    "absorber.springPreload": 23700.0,
    "absorber.heatCapacity": 9200.0,
    "absorber.ambientTemperature": 293.15,
    "absorber.frictionFade": 0.0,
    "rope.preload": 1000.0,
    "rope.axialStiffness": 12.75e6,
    "rope.freeLength": 15.0,
    "rope.damping": 2000.0,
    "rope.linearDensity": 1.2,
    "rope.reserve": 20.0,
    "rope.breakingForce": 180000.0,
    "externalForce": 0.0,
}


def about(value: float, quoted: float, digits_step: float) -> bool:
    """True when `value` agrees with a figure quoted as "about `quoted`".

    The tolerance is the larger of 2 % and half a unit of the last quoted digit
    (`digits_step`, e.g. 0.1 for "9.8", 0.01 for "0.14"): a figure printed as 0.14 is any value
    that rounds to it, a figure printed as 9.8 is held to 2 %.
    """
    tol = max(0.02 * abs(quoted), 0.5 * digits_step)
    return abs(value - quoted) <= tol


@dataclass(frozen=True)
class Params:
    """The model constants of one run (MODEL.md symbols), SI units, angle in radians."""

    m: float
    v0: float
    x0: float
    alpha: float
    f: float
    g: float
    md: float
    N: int
    r: float
    J: float
    n: int
    mu: float
    peak: float
    rf: float
    Fp: float
    Cth: float
    theta_amb: float
    beta: float
    T0: float
    EA: float
    l0: float
    c: float
    rho: float
    reserve: float
    breaking: float

    @classmethod
    def from_values(cls, values: dict) -> "Params":
        v = values
        return cls(
            m=v["tramcar.mass"],
            v0=v["tramcar.initialVelocity"],
            x0=v["tramcar.startPosition"],
            alpha=math.radians(v["shaft.angle"]),
            f=v["shaft.travelResistance"],
            g=v["shaft.gravity"],
            md=v["door.mass"],
            N=int(v["absorber.count"]),
            r=v["absorber.rollerRadius"],
            J=v["absorber.rollerInertia"],
            n=int(v["absorber.frictionSurfaces"]),
            mu=v["absorber.frictionCoefficient"],
            peak=v["absorber.staticFrictionRatio"],
            rf=v["absorber.frictionRadius"],
            Fp=v["absorber.springPreload"],
            Cth=v["absorber.heatCapacity"],
            theta_amb=v["absorber.ambientTemperature"],
            beta=v["absorber.frictionFade"],
            T0=v["rope.preload"],
            EA=v["rope.axialStiffness"],
            l0=v["rope.freeLength"],
            c=v["rope.damping"],
            rho=v["rope.linearDensity"],
            reserve=v["rope.reserve"],
            breaking=v["rope.breakingForce"],
        )

    # ---- derived quantities, straight from docs/MODEL.md
    @property
    def M(self) -> float:
        return self.m + self.md

    @property
    def v1(self) -> float:
        """Velocity of car and door just after the plastic impact (startPosition = 0)."""
        return self.m * self.v0 / self.M

    @property
    def s_e(self) -> float:
        return math.sin(self.alpha) - self.f * math.cos(self.alpha)

    @property
    def Fk(self) -> float:
        return self.n * self.mu * self.Fp * self.rf / self.r

    @property
    def Fs(self) -> float:
        return self.peak * self.Fk

    @property
    def k0(self) -> float:
        return self.EA / self.l0

    @property
    def gravity_drive(self) -> float:
        return self.M * self.g * self.s_e

    def estimated_braking_distance(self) -> float:
        """docs/MODEL.md's closed form S for startPosition = 0 and F_ext = 0."""
        denominator = self.N * self.Fk - self.M * self.g * self.s_e
        if denominator <= 0.0:
            return math.inf
        lam = self.M / (self.M + self.N * (self.J / self.r**2 + self.rho * self.l0 / 3.0))
        numerator = 0.5 * self.M * self.v1**2 * lam + self.N * (self.Fk - self.T0) ** 2 / (2.0 * self.k0)
        return numerator / denominator


class Simulator:
    """Runs the extracted FMU with fmpy (Co-Simulation; `run_me`: Model Exchange)."""

    def __init__(self, unzipdir: Path, model_description):
        self.unzipdir = str(unzipdir)
        self.md = model_description
        self.variables = {v.name: v for v in model_description.modelVariables}

    def start_value(self, name: str):
        var = self.variables[name]
        if var.type == "Integer":
            return int(var.start)
        if var.type == "Boolean":
            return var.start in (True, "true", "1")
        return float(var.start)

    def values(self, start_values: dict | None = None) -> dict:
        """The FMU's start values of every parameter and input, overridden by `start_values`."""
        out = {
            name: self.start_value(name)
            for name, var in self.variables.items()
            if var.causality in ("parameter", "input")
        }
        out.update(start_values or {})
        return out

    def params(self, start_values: dict | None = None) -> Params:
        return Params.from_values(self.values(start_values))

    def run(
        self,
        start_values: dict | None = None,
        output_interval: float = 0.01,
        stop_time: float = 10.0,
        output: Iterable[str] = OUTPUTS,
        input=None,
        **kwargs,
    ):
        from fmpy import simulate_fmu

        return simulate_fmu(
            self.unzipdir,
            model_description=self.md,
            fmi_type="CoSimulation",
            start_values=dict(start_values or {}),
            output_interval=output_interval,
            stop_time=stop_time,
            output=list(output),
            input=input,
            **kwargs,
        )

    def run_me(
        self,
        start_values: dict | None = None,
        solver: str = "CVode",
        output_interval: float = 0.01,
        stop_time: float = 10.0,
        output: Iterable[str] = OUTPUTS,
        **kwargs,
    ):
        """The same run through the FMU's Model Exchange interface and fmpy's integrator
        (`solver` "CVode" or "Euler"; fmpy's Euler takes one step per output interval)."""
        from fmpy import simulate_fmu

        return simulate_fmu(
            self.unzipdir,
            model_description=self.md,
            fmi_type="ModelExchange",
            solver=solver,
            start_values=dict(start_values or {}),
            output_interval=output_interval,
            stop_time=stop_time,
            output=list(output),
            **kwargs,
        )

    def initialized(self, start_values: dict | None, names: Iterable[str]) -> dict:
        """Values of `names` read right after fmi2ExitInitializationMode (calculated parameters)."""
        from fmpy.fmi2 import FMU2Slave

        fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName="initialized",
        )
        fmu.instantiate()
        try:
            fmu.setupExperiment(startTime=0.0)
            set_values(fmu, self.variables, start_values or {})
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            return get_values(fmu, self.variables, names)
        finally:
            fmu.terminate()
            fmu.freeInstance()


def set_values(fmu, variables: dict, values: dict) -> None:
    for name, value in values.items():
        var = variables[name]
        if var.type == "Real":
            fmu.setReal([var.valueReference], [float(value)])
        elif var.type == "Integer":
            fmu.setInteger([var.valueReference], [int(value)])
        elif var.type == "Boolean":
            fmu.setBoolean([var.valueReference], [bool(value)])
        else:
            raise TypeError(f"{name}: unsupported type {var.type}")


def get_values(fmu, variables: dict, names: Iterable[str]) -> dict:
    out = {}
    for name in names:
        var = variables[name]
        if var.type == "Real":
            out[name] = fmu.getReal([var.valueReference])[0]
        elif var.type == "Integer":
            out[name] = fmu.getInteger([var.valueReference])[0]
        elif var.type == "Boolean":
            out[name] = bool(fmu.getBoolean([var.valueReference])[0])
        else:
            raise TypeError(f"{name}: unsupported type {var.type}")
    return out


def final(result, name: str):
    value = result[name][-1]
    return bool(value) if result[name].dtype == np.bool_ else float(value)


def rel_diff(a: float, b: float) -> float:
    scale = max(abs(a), abs(b))
    return 0.0 if scale == 0.0 else abs(a - b) / scale


class LoggedSlave:
    """An fmpy `FMU2Slave` whose logger callback collects every message as (status, category,
    message), so that a test can check what the FMU reported. `loggingOn` is false by default:
    error messages must reach the logger all the same. `model_exchange=True` makes it an
    `FMU2Model` (the FMU's Model Exchange interface) instead."""

    def __init__(
        self, sim, name: str = "refusals", logging_on: bool = False, model_exchange: bool = False
    ):
        from ctypes import byref

        from fmpy.fmi1 import calloc, free
        from fmpy.fmi2 import (
            FMU2Model,
            FMU2Slave,
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )
        from fmpy.logging import addLoggerProxy

        self.name = name
        self.messages: list[tuple[int, str, str]] = []

        def logger(env, instance_name, status, category, message):
            self.messages.append((status, category.decode(), message.decode()))

        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        # fmpy's proxy formats the printf-style message before our logger sees it
        addLoggerProxy(byref(self.callbacks))
        self.variables = sim.variables
        if model_exchange:
            self.fmu = FMU2Model(
                guid=sim.md.guid,
                unzipDirectory=sim.unzipdir,
                modelIdentifier=sim.md.modelExchange.modelIdentifier,
                instanceName=name,
            )
        else:
            self.fmu = FMU2Slave(
                guid=sim.md.guid,
                unzipDirectory=sim.unzipdir,
                modelIdentifier=sim.md.coSimulation.modelIdentifier,
                instanceName=name,
            )
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=logging_on)

    def vr(self, name: str) -> int:
        return self.variables[name].valueReference

    def errors(self) -> list[str]:
        """Messages logged with status fmi2Error or worse."""
        return [m for s, _, m in self.messages if s >= 3]

    def take_messages(self) -> list[tuple[int, str, str]]:
        """The messages logged since the last call (and forget them)."""
        out, self.messages[:] = list(self.messages), []
        return out

    def initialize(self, stop_time: float | None = 10.0, tolerance: float | None = 1e-8) -> None:
        self.fmu.setupExperiment(tolerance=tolerance, startTime=0.0, stopTime=stop_time)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def close(self) -> None:
        self.fmu.freeInstance()
