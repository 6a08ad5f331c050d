#!/usr/bin/env python3
"""HoistRunaway: a hoist hauls a tramcar up the incline, the hoist rope fails, the car runs
away, hits the intercepting door and is arrested -- two FMUs co-simulated by a plain fmpy
master (``FMU2Slave``), with the scenario taken from the SSP package.

    cargo run --release -p fmu -- --no-run                 # TramcarBrake.fmu
    cargo run --release -p hoist --bin package-ssp         # HoistWinch.fmu + HoistRunaway.ssp
    python3 examples/hoist_runaway.py                      # CSV + PNG in target/hoist_runaway/

in any Python with fmpy and matplotlib (``python3 -m pip install fmpy==0.3.32 matplotlib==3.11.2``,
the versions the tests use). The script finds the SSP and its output folder relative to itself,
so it runs from any directory.

The master reads ``SystemStructure.ssd`` of ``target/fmu/HoistRunaway.ssp``: the two components
(their FMUs under ``resources/``; ``arrester`` is TramcarBrake, ``winch`` is HoistWinch), the
parameter values and the connections

    arrester.tramcar.position -> winch.car.position      (m, downhill positive)
    arrester.tramcar.velocity -> winch.car.velocity      (m/s, downhill positive)
    winch.hoistForce          -> arrester.externalForce  (N, downhill positive; < 0 while hauling)

and steps both FMUs with the same communication step (Jacobi: both step from the values of the
same instant, then the outputs are passed on). The inputs are set in initialization mode, so
the hoist takes up the car where it stands. Where the car crosses the door (x = 0) the step is
refined on a saved FMU state of TramcarBrake (bisection on the step length) to measure the
door-arrival velocity, the velocity just before the impact.

FMI 3.0: with ``--fmi-version 3`` the same master runs the FMI 3.0 FMUs of the same models,
``target/fmu/fmi3/TramcarBrake.fmu`` and ``target/fmu/fmi3/HoistWinch.fmu`` (written beside the
FMI 2.0 ones by ``cargo run --release -p fmu -- --no-run`` and
``cargo run --release -p hoist --bin package-fmu``), through fmpy's ``FMU3Slave``, with the
scenario, connections and step of the same SSD (the SSP itself carries the FMI 2.0 FMUs only):

    python3 examples/hoist_runaway.py --fmi-version 3     # CSV + PNG in target/hoist_runaway/fmi3/

The FMUs are instantiated without Event Mode and early return, so ``fmi3DoStep`` is the FMI 2.0
step and the run is the FMI 2.0 run bit for bit (tests/python/test_hoist.py checks it).
"""

from __future__ import annotations

import argparse
import csv
import math
import shutil
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

REPO = Path(__file__).resolve().parents[1]
DEFAULT_SSP = REPO / "target" / "fmu" / "HoistRunaway.ssp"
DEFAULT_OUT = REPO / "target" / "hoist_runaway"
# The FMI 3.0 FMUs (the packagers write them beside the FMI 2.0 ones).
DEFAULT_FMI3_DIR = REPO / "target" / "fmu" / "fmi3"

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
}

# The SSD's component names: TramcarBrake and HoistWinch. (No variable of a component may start
# with the component's name: OMSimulator would read such a name as a path.)
ARRESTER, WINCH = "arrester", "winch"

# What the CSV records: (column, component, variable).
RECORD = [
    ("tramcar.position", ARRESTER, "tramcar.position"),
    ("tramcar.velocity", ARRESTER, "tramcar.velocity"),
    ("tramcar.acceleration", ARRESTER, "tramcar.acceleration"),
    ("hoistForce", WINCH, "hoistForce"),
    ("ropeForce", ARRESTER, "ropeForce"),
    ("brakingDistance", ARRESTER, "brakingDistance"),
    ("rope.tension", WINCH, "rope.tension"),
    ("drum.ropeSpeed", WINCH, "drum.ropeSpeed"),
    ("hoist.speedReference", WINCH, "hoist.speedReference"),
    ("motor.torque", WINCH, "motor.torque"),
    ("arrested", ARRESTER, "arrested"),
    ("rope.failed", WINCH, "rope.failed"),
]


@dataclass
class Component:
    name: str
    source: str  # path inside the SSP
    parameters: dict[str, float | int | bool]


@dataclass
class Scenario:
    components: dict[str, Component]
    connections: list[tuple[str, str, str, str]]  # (from element, output, to element, input)
    start_time: float
    stop_time: float


def read_scenario(ssp: Path) -> Scenario:
    """The components, parameter values, connections and default experiment of the SSD."""
    with zipfile.ZipFile(ssp) as z:
        root = ET.fromstring(z.read("SystemStructure.ssd"))
    system = root.find("ssd:System", NS)
    components = {}
    for c in system.findall("ssd:Elements/ssd:Component", NS):
        params: dict[str, float | int | bool] = {}
        for p in c.findall(".//ssv:Parameter", NS):
            (value,) = list(p)
            kind = value.tag.split("}")[1]
            text = value.get("value")
            params[p.get("name")] = {"Real": float, "Integer": int}.get(kind, lambda s: s == "true")(text)
        components[c.get("name")] = Component(c.get("name"), c.get("source"), params)
    connections = [
        (c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
        for c in system.findall("ssd:Connections/ssd:Connection", NS)
    ]
    experiment = root.find("ssd:DefaultExperiment", NS)
    return Scenario(
        components,
        connections,
        float(experiment.get("startTime", "0")),
        float(experiment.get("stopTime", "1")),
    )


class Slave:
    """One FMU behind fmpy's FMU2Slave, its variables addressed by name."""

    def __init__(self, fmu: Path, instance_name: str, workdir: Path):
        self.unzipdir = extract(str(fmu), unzipdir=str(workdir / instance_name))
        md = read_model_description(self.unzipdir)
        self.variables = {v.name: v for v in md.modelVariables}
        self.fmu = FMU2Slave(
            guid=md.guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )
        self.fmu.instantiate()

    def vr(self, name: str) -> int:
        return self.variables[name].valueReference

    def set(self, name: str, value) -> None:
        v = self.variables[name]
        if v.type == "Real":
            self.fmu.setReal([v.valueReference], [float(value)])
        elif v.type == "Integer":
            self.fmu.setInteger([v.valueReference], [int(value)])
        else:
            self.fmu.setBoolean([v.valueReference], [bool(value)])

    def get(self, name: str):
        v = self.variables[name]
        if v.type == "Real":
            return self.fmu.getReal([v.valueReference])[0]
        if v.type == "Integer":
            return self.fmu.getInteger([v.valueReference])[0]
        return bool(self.fmu.getBoolean([v.valueReference])[0])

    def free(self) -> None:
        try:
            self.fmu.terminate()
        finally:
            self.fmu.freeInstance()


class _FMI3Calls:
    """The FMI 2.0 calls the master makes, on an FMI 3.0 Co-Simulation instance (fmpy's
    FMU3Slave, instantiated without Event Mode and early return): setupExperiment's start
    time goes to fmi3EnterInitializationMode, fmi3DoStep's extra results are checked and
    dropped, FMU states are fmi3GetFMUState / fmi3SetFMUState / fmi3FreeFMUState."""

    def __init__(self, fmu: FMU3Slave):
        self._fmu = fmu
        self._start_time = 0.0

    def setupExperiment(self, startTime: float = 0.0) -> None:
        self._start_time = startTime

    def enterInitializationMode(self) -> None:
        self._fmu.enterInitializationMode(startTime=self._start_time)

    def exitInitializationMode(self) -> None:
        self._fmu.exitInitializationMode()

    def doStep(self, currentCommunicationPoint: float, communicationStepSize: float) -> None:
        event, terminate, early, last = self._fmu.doStep(
            currentCommunicationPoint=currentCommunicationPoint,
            communicationStepSize=communicationStepSize,
        )
        if event or terminate or early:
            raise RuntimeError(
                f"fmi3DoStep at t = {currentCommunicationPoint!r}: eventHandlingNeeded {event}, "
                f"terminateSimulation {terminate}, earlyReturn {early} (lastSuccessfulTime {last!r}) "
                "without Event Mode and early return"
            )

    def getFMUstate(self):
        return self._fmu.getFMUState()

    def setFMUstate(self, state) -> None:
        self._fmu.setFMUState(state)

    def freeFMUstate(self, state) -> None:
        self._fmu.freeFMUState(state)

    def terminate(self) -> None:
        self._fmu.terminate()

    def freeInstance(self) -> None:
        self._fmu.freeInstance()


class Slave3(Slave):
    """One FMI 3.0 FMU behind fmpy's FMU3Slave, with the interface of `Slave` (the master's
    code is the same for both standards)."""

    def __init__(self, fmu: Path, instance_name: str, workdir: Path):
        self.unzipdir = extract(str(fmu), unzipdir=str(workdir / instance_name))
        md = read_model_description(self.unzipdir)
        if md.fmiVersion != "3.0":
            raise ValueError(f"{fmu} is an FMI {md.fmiVersion} FMU, not FMI 3.0")
        self.variables = {v.name: v for v in md.modelVariables}
        fmu3 = FMU3Slave(
            guid=md.instantiationToken,
            unzipDirectory=self.unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )
        # no Event Mode, no early return: fmi3DoStep is the FMI 2.0 step
        fmu3.instantiate(eventModeUsed=False, earlyReturnAllowed=False)
        self.fmu3 = fmu3
        self.fmu = _FMI3Calls(fmu3)

    def set(self, name: str, value) -> None:
        v = self.variables[name]
        if v.type == "Float64":
            self.fmu3.setFloat64([v.valueReference], [float(value)])
        elif v.type == "Int32":
            self.fmu3.setInt32([v.valueReference], [int(value)])
        elif v.type == "Boolean":
            self.fmu3.setBoolean([v.valueReference], [bool(value)])
        else:
            raise TypeError(f"{name}: type {v.type} not used by these FMUs")

    def get(self, name: str):
        v = self.variables[name]
        if v.type == "Float64":
            return self.fmu3.getFloat64([v.valueReference])[0]
        if v.type == "Int32":
            return self.fmu3.getInt32([v.valueReference])[0]
        if v.type == "Boolean":
            return bool(self.fmu3.getBoolean([v.valueReference])[0])
        raise TypeError(f"{name}: type {v.type} not used by these FMUs")


@dataclass
class Result:
    step: float
    columns: dict[str, list] = field(default_factory=dict)
    time: list[float] = field(default_factory=list)
    door_time: float | None = None  # when the car reaches the door
    door_velocity: float | None = None  # car velocity just before the impact, m/s
    failure_time: float | None = None
    braking_distance: float = 0.0
    arrested: bool = False
    peak_rope_force: float = 0.0  # TramcarBrake's peakRopeForce at the end, N
    arrest_time: float = 0.0  # TramcarBrake's arrestTime at the end (impact to arrest), s
    fmi_version: int = 2


def _refine_door_crossing(tramcar: Slave, state, t: float, h: float) -> tuple[float, float]:
    """The car crosses x = 0 within [t, t + h]: bisect the step length on the saved state until
    the crossing is bracketed to 1e-13 s; the velocity at the last position short of the door is
    the arrival velocity (error a * 1e-13 m/s). Leaves the FMU at the saved state."""
    lo, hi = 0.0, h
    v_lo = None
    while hi - lo > 1e-13:
        mid = 0.5 * (lo + hi)
        tramcar.fmu.setFMUstate(state)
        tramcar.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=mid)
        if tramcar.get("tramcar.position") < 0.0:
            lo, v_lo = mid, tramcar.get("tramcar.velocity")
        else:
            hi = mid
    if v_lo is None:  # the crossing is at t itself
        tramcar.fmu.setFMUstate(state)
        v_lo = tramcar.get("tramcar.velocity")
    tramcar.fmu.setFMUstate(state)
    return t + hi, v_lo


def run_coupled(
    ssp: Path = DEFAULT_SSP,
    step: float = 1e-3,
    stop_time: float | None = None,
    overrides: dict[str, dict] | None = None,
    until_arrested: bool = False,
    record: bool = True,
    fmi_version: int = 2,
    fmi3_dir: Path = DEFAULT_FMI3_DIR,
) -> Result:
    """Co-simulates the SSP's two FMUs with communication step `step` until `stop_time` (the
    SSD's stopTime by default), or until the car is arrested (`until_arrested`).
    `overrides` = {component: {variable: value}} changes parameter values of the scenario.
    `fmi_version` 3: the FMI 3.0 FMUs of the same models instead, from `fmi3_dir` (the file
    name of each component's FMU in the SSP), with the same scenario, connections and step."""
    if fmi_version not in (2, 3):
        raise ValueError(f"fmi_version {fmi_version!r}: 2 or 3")
    scenario = read_scenario(ssp)
    stop = scenario.stop_time if stop_time is None else stop_time
    workdir = Path(tempfile.mkdtemp(prefix="hoist_runaway_"))
    slaves: dict[str, Slave] = {}
    try:
        with zipfile.ZipFile(ssp) as z:
            z.extractall(workdir / "ssp")
        for name, c in scenario.components.items():
            if fmi_version == 2:
                slaves[name] = Slave(workdir / "ssp" / c.source, name, workdir)
            else:
                fmu3 = Path(fmi3_dir) / Path(c.source).name
                if not fmu3.is_file():
                    raise FileNotFoundError(f"{fmu3} does not exist (the FMI 3.0 FMU of component {name})")
                slaves[name] = Slave3(fmu3, name, workdir)
        tramcar, hoist = slaves[ARRESTER], slaves[WINCH]
        t0 = scenario.start_time

        # Initialization: parameters, then the connections in initialization mode, in the
        # SSD's order (car position and velocity to the hoist, then the hoist's force back).
        for name, s in slaves.items():
            s.fmu.setupExperiment(startTime=t0)
            s.fmu.enterInitializationMode()
            params = dict(scenario.components[name].parameters)
            params.update((overrides or {}).get(name, {}))
            for var, value in params.items():
                s.set(var, value)

        def exchange():
            for a, out, b, inp in scenario.connections:
                slaves[b].set(inp, slaves[a].get(out))

        exchange()
        for s in slaves.values():
            s.fmu.exitInitializationMode()
        # the outputs after initialization (same values, now from the initialized models)
        exchange()

        result = Result(step=step, failure_time=hoist.get("failureTime"), fmi_version=fmi_version)
        if record:
            result.columns = {col: [] for col, _, _ in RECORD}

        def sample(t):
            if record:
                result.time.append(t)
                for col, comp, var in RECORD:
                    result.columns[col].append(slaves[comp].get(var))

        sample(t0)
        n = int(math.ceil((stop - t0) / step - 1e-9))
        for k in range(n):
            t = t0 + k * step
            h = min(step, stop - t)
            x, v = tramcar.get("tramcar.position"), tramcar.get("tramcar.velocity")
            # a crossing of the door within this step is possible: keep the state before it
            near_door = result.door_time is None and x < 0.0 and x + h * (abs(v) + 50.0 * h) >= 0.0
            state = tramcar.fmu.getFMUstate() if near_door else None
            for s in slaves.values():
                s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            if state is not None:
                if tramcar.get("tramcar.position") >= 0.0:
                    after = tramcar.fmu.getFMUstate()
                    result.door_time, result.door_velocity = _refine_door_crossing(tramcar, state, t, h)
                    tramcar.fmu.setFMUstate(after)
                    tramcar.fmu.freeFMUstate(after)
                tramcar.fmu.freeFMUstate(state)
            exchange()
            sample(t + h)
            if until_arrested and tramcar.get("arrested"):
                break
        result.braking_distance = tramcar.get("brakingDistance")
        result.arrested = tramcar.get("arrested")
        result.peak_rope_force = tramcar.get("peakRopeForce")
        result.arrest_time = tramcar.get("arrestTime")
        return result
    finally:
        for s in slaves.values():
            s.free()
        shutil.rmtree(workdir, ignore_errors=True)


def run_standalone(
    ssp: Path = DEFAULT_SSP,
    initial_velocity: float = 5.0,
    step: float = 1e-3,
    stop_time: float = 30.0,
) -> Result:
    """TramcarBrake alone, started at the door (startPosition 0) with `initial_velocity` (the
    velocity before the impact), the scenario's other tramcar parameters and no external force;
    runs until the car is arrested."""
    scenario = read_scenario(ssp)
    params = dict(scenario.components[ARRESTER].parameters)
    params.update({"tramcar.startPosition": 0.0, "tramcar.initialVelocity": initial_velocity})
    workdir = Path(tempfile.mkdtemp(prefix="tramcar_standalone_"))
    tramcar = None
    try:
        with zipfile.ZipFile(ssp) as z:
            z.extractall(workdir / "ssp")
        tramcar = Slave(workdir / "ssp" / scenario.components[ARRESTER].source, ARRESTER, workdir)
        tramcar.fmu.setupExperiment(startTime=0.0)
        tramcar.fmu.enterInitializationMode()
        for var, value in params.items():
            tramcar.set(var, value)
        tramcar.set("externalForce", 0.0)
        tramcar.fmu.exitInitializationMode()
        result = Result(step=step)
        for k in range(int(round(stop_time / step))):
            tramcar.fmu.doStep(currentCommunicationPoint=k * step, communicationStepSize=step)
            if tramcar.get("arrested"):
                break
        result.braking_distance = tramcar.get("brakingDistance")
        result.arrested = tramcar.get("arrested")
        return result
    finally:
        if tramcar is not None:
            tramcar.free()
        shutil.rmtree(workdir, ignore_errors=True)


def write_csv(result: Result, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time"] + list(result.columns))
        cols = list(result.columns.values())
        for i, t in enumerate(result.time):
            w.writerow([repr(t)] + [int(c[i]) if isinstance(c[i], bool) else repr(c[i]) for c in cols])


def plot(result: Result, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = result.time
    c = result.columns
    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    panels = [
        ("car position (m)", [("tramcar.position", 1.0, "car"),]),
        ("car velocity (m/s)", [("tramcar.velocity", 1.0, "car"), ("hoist.speedReference", 1.0, "hoist speed reference")]),
        ("hoist force on car (kN)", [("hoistForce", 1e-3, "hoistForce (downhill positive)")]),
        ("braking-rope force (kN)", [("ropeForce", 1e-3, "tension of one braking rope")]),
    ]
    for ax, (label, series) in zip(axes, panels):
        for col, scale, name in series:
            ax.plot(t, [scale * y for y in c[col]], label=name)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        for when, what, style in [(result.failure_time, "rope fails", "--"), (result.door_time, "impact", ":")]:
            if when is not None:
                ax.axvline(when, color="k", linestyle=style, linewidth=0.8, label=what)
        ax.legend(loc="best", fontsize=8)
    axes[0].axhline(0.0, color="r", linewidth=0.8)
    axes[0].text(t[0], 0.5, "intercepting door (x = 0)", color="r", fontsize=8)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(
        f"HoistRunaway: door reached at {result.door_velocity:.3f} m/s, "
        f"braking distance {result.braking_distance:.3f} m (step {result.step * 1e3:g} ms"
        + (", FMI 3.0 FMUs)" if result.fmi_version == 3 else ")")
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _shown(path: Path) -> str:
    """`path` relative to the working directory when it lies below it."""
    try:
        return str(Path(path).resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ssp", type=Path, default=DEFAULT_SSP, help="the SSP package (default: %(default)s)")
    ap.add_argument("--step", type=float, default=1e-3, help="communication step, s (default: %(default)s)")
    ap.add_argument("--stop-time", type=float, default=None, help="stop time, s (default: the SSD's)")
    ap.add_argument("--csv", type=Path, default=None,
                    help="default: target/hoist_runaway/hoist_runaway.csv (fmi3/hoist_runaway.csv with --fmi-version 3)")
    ap.add_argument("--png", type=Path, default=None,
                    help="default: target/hoist_runaway/hoist_runaway.png (fmi3/hoist_runaway.png with --fmi-version 3)")
    ap.add_argument("--fmi-version", type=int, choices=(2, 3), default=2,
                    help="2: the SSP's FMI 2.0 FMUs (default); 3: the FMI 3.0 FMUs of --fmi3-dir, "
                         "with the SSP's scenario, connections and step")
    ap.add_argument("--fmi3-dir", type=Path, default=DEFAULT_FMI3_DIR,
                    help="where the FMI 3.0 FMUs are (default: %(default)s)")
    args = ap.parse_args()
    out = DEFAULT_OUT if args.fmi_version == 2 else DEFAULT_OUT / "fmi3"
    args.csv = args.csv or out / "hoist_runaway.csv"
    args.png = args.png or out / "hoist_runaway.png"
    if not args.ssp.is_file():
        raise SystemExit(
            f"{args.ssp} does not exist: build it with `cargo run --release -p fmu -- --no-run` "
            "and `cargo run --release -p hoist --bin package-ssp`"
        )
    if args.fmi_version == 3:
        missing = [p for p in (args.fmi3_dir / "TramcarBrake.fmu", args.fmi3_dir / "HoistWinch.fmu") if not p.is_file()]
        if missing:
            raise SystemExit(
                f"{', '.join(map(str, missing))} missing: build them with `cargo run --release -p fmu -- --no-run` "
                "and `cargo run --release -p hoist --bin package-fmu`"
            )
        print(f"FMI 3.0: {_shown(args.fmi3_dir / 'TramcarBrake.fmu')} and {_shown(args.fmi3_dir / 'HoistWinch.fmu')}, "
              f"scenario of {_shown(args.ssp)}")
    r = run_coupled(args.ssp, step=args.step, stop_time=args.stop_time, fmi_version=args.fmi_version,
                    fmi3_dir=args.fmi3_dir)
    write_csv(r, args.csv)
    plot(r, args.png)
    print(f"rope failure at      {r.failure_time:g} s")
    if r.door_time is not None:
        print(f"door reached at      {r.door_time:.6f} s with {r.door_velocity:.6f} m/s")
    print(f"braking distance     {r.braking_distance:.6f} m")
    if args.fmi_version == 3:
        print(f"peak rope force      {r.peak_rope_force / 1000:.3f} kN")
        print(f"arrest time          {r.arrest_time:.6f} s")
    print(f"arrested             {r.arrested}")
    print(f"wrote {args.csv} and {args.png}")


if __name__ == "__main__":
    main()
