"""HoistWinch.fmu and the HoistRunaway SSP (issue 8): a hoist hauls the car, its rope fails, the
car runs away, hits the door and is arrested -- co-simulated by the plain fmpy master of
examples/hoist_runaway.py and by libcosim from the SSP.

Needs target/fmu/TramcarBrake.fmu (`cargo run --release -p fmu -- --no-run`) and then
target/fmu/HoistWinch.fmu and target/fmu/HoistRunaway.ssp
(`cargo run --release -p hoist --bin package-ssp`); a missing file fails the tests.
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from helpers import REPO

sys.path.insert(0, str(REPO / "examples"))
import hoist_runaway  # noqa: E402  (examples/hoist_runaway.py)
from hoist_runaway import ARRESTER, WINCH  # noqa: E402  the SSD's component names

FMU_DIR = REPO / "target" / "fmu"
HOIST_FMU = FMU_DIR / "HoistWinch.fmu"
TRAMCAR_FMU = FMU_DIR / "TramcarBrake.fmu"
SSP = FMU_DIR / "HoistRunaway.ssp"
BUILD = "cargo run --release -p hoist --bin package-ssp"


def _need(path: Path) -> Path:
    if not path.is_file():
        pytest.fail(f"{path} does not exist: build it with `{BUILD}`", pytrace=False)
    return path


@pytest.fixture(scope="module")
def ssp() -> Path:
    return _need(SSP)


@pytest.fixture(scope="module")
def scenario(ssp):
    return hoist_runaway.read_scenario(ssp)


@pytest.fixture(scope="module")
def coupled(ssp):
    """The coupled run at a 1 ms master step, recorded, until the car is arrested."""
    return hoist_runaway.run_coupled(ssp, step=1e-3, until_arrested=True)


@pytest.fixture(scope="module")
def coupled_half_step(ssp):
    return hoist_runaway.run_coupled(ssp, step=5e-4, until_arrested=True, record=False)


def _tramcar_defaults():
    from fmpy import read_model_description

    md = read_model_description(str(_need(TRAMCAR_FMU)))
    return {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"}


def _rel(a: float, b: float) -> float:
    return abs(a - b) / abs(b)


# ---------------------------------------------------------------- the FMU and the package


def test_hoist_fmu_validates_with_fmpy():
    from fmpy.validation import validate_fmu

    problems = validate_fmu(str(_need(HOIST_FMU)))
    assert problems == [], "fmpy validate found problems:\n" + "\n".join(problems)


def test_hoist_fmu_passes_fmutool_check():
    fmutool = Path(sys.executable).with_name("fmutool")
    cmd = [str(fmutool)] if fmutool.exists() else [sys.executable, "-m", "fmu_manipulation_toolbox.cli.fmutool"]
    proc = subprocess.run(cmd + ["-input", str(_need(HOIST_FMU)), "-check"], capture_output=True, text=True, timeout=120)
    output = re.sub(r"\x1b\[[0-9;]*m", "", proc.stdout + proc.stderr)
    errors = [line for line in output.splitlines() if re.match(r"\s*(ERROR|CRITICAL)\b", line)]
    assert proc.returncode == 0, output
    assert errors == [], "\n".join(errors)
    assert "compliant with FMI-2.0" in output, output


def test_hoist_fmu_layout_and_interface():
    from fmpy import read_model_description

    with zipfile.ZipFile(_need(HOIST_FMU)) as z:
        names = sorted(z.namelist())
    # linux64, and the other platforms when they were built (`--platforms`, test_platforms.py)
    binaries = [n for n in names if n.startswith("binaries/")]
    assert "binaries/linux64/HoistWinch.so" in binaries, names
    assert set(binaries) <= {
        "binaries/linux64/HoistWinch.so",
        "binaries/win64/HoistWinch.dll",
        "binaries/darwin64/HoistWinch.dylib",
    }, names
    assert [n for n in names if n not in binaries] == [
        "documentation/index.html",
        "documentation/licenses/LICENSE-APACHE.txt",
        "documentation/licenses/LICENSE-MIT.txt",
        "modelDescription.xml",
    ]
    md = read_model_description(str(HOIST_FMU))
    assert md.coSimulation.modelIdentifier == "HoistWinch"
    by_name = {v.name: v for v in md.modelVariables}
    assert {n for n, v in by_name.items() if v.causality == "input"} == {"car.position", "car.velocity"}
    force = by_name["hoistForce"]
    assert (force.causality, force.unit) == ("output", "N")
    assert "downhill positive" in force.description
    assert by_name["failureTime"].causality == "parameter"


def test_ssp_holds_the_two_fmus_and_a_schema_valid_ssd(ssp):
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(str(ssp), validate=True)  # XSD of SSP 1.0
    assert [e.name for e in ssd.system.elements] == [ARRESTER, WINCH] == ["arrester", "winch"]
    with zipfile.ZipFile(ssp) as z:
        names = set(z.namelist())
        assert names == {"SystemStructure.ssd", "resources/TramcarBrake.fmu", "resources/HoistWinch.fmu"}
        for member, built in [("resources/TramcarBrake.fmu", TRAMCAR_FMU), ("resources/HoistWinch.fmu", HOIST_FMU)]:
            assert z.read(member) == _need(built).read_bytes(), (
                f"{member} is not {built}: rebuild the SSP with `{BUILD}`"
            )


def test_ssd_connects_the_coupling_variables(scenario):
    assert sorted(scenario.connections) == sorted(
        [
            (ARRESTER, "tramcar.position", WINCH, "car.position"),
            (ARRESTER, "tramcar.velocity", WINCH, "car.velocity"),
            (WINCH, "hoistForce", ARRESTER, "externalForce"),
        ]
    )
    tramcar = scenario.components[ARRESTER].parameters
    assert tramcar["tramcar.startPosition"] < 0.0
    assert tramcar["tramcar.initialVelocity"] == 0.0


def _ssd_root(ssp: Path):
    import xml.etree.ElementTree as ET

    with zipfile.ZipFile(ssp) as z:
        return ET.fromstring(z.read("SystemStructure.ssd"))


SSD = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"
SSC = "{http://ssp-standard.org/SSP1/SystemStructureCommon}"
SSV = "{http://ssp-standard.org/SSP1/SystemStructureParameterValues}"
OMS = "{https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd}"


def test_ssd_carries_the_openmodelica_annotation_on_the_system(ssp):
    """OMSimulator decides the system's type only from its own annotation on the system
    (ssd:System/ssd:Annotations/ssc:Annotation[@type="org.openmodelica"]/oms:Annotations/
    oms:SimulationInformation with a master): without it the import fails with
    "[NewSystem] internal error". Its pugixml reader matches the prefixed names literally, so the
    prefix must be `oms`, too. libcosim's OSP annotation on the experiment stays."""
    root = _ssd_root(ssp)
    system = root.find(f"{SSD}System")
    annotations = system.findall(f"{SSD}Annotations/{SSC}Annotation[@type='org.openmodelica']")
    assert len(annotations) == 1
    masters = annotations[0].findall(f"{OMS}Annotations/{OMS}SimulationInformation/{OMS}FixedStepMaster")
    assert len(masters) == 1
    assert masters[0].get("description") == "oms-ma"
    assert float(masters[0].get("stepSize")) == 1e-3
    raw = zipfile.ZipFile(ssp).read("SystemStructure.ssd").decode()
    assert "<oms:Annotations>" in raw and "<oms:FixedStepMaster " in raw
    osp = root.findall(f"{SSD}DefaultExperiment/{SSD}Annotations/{SSC}Annotation[@type='com.opensimulationplatform']")
    assert len(osp) == 1
    step = osp[0].find("{http://opensimulationplatform.com/SSP/OSPAnnotations}Algorithm/"
                       "{http://opensimulationplatform.com/SSP/OSPAnnotations}FixedStepAlgorithm")
    assert float(step.get("baseStepSize")) == float(masters[0].get("stepSize"))


def test_no_parameter_or_connector_name_starts_with_its_components_name(ssp):
    """OMSimulator reads a parameter binding `tramcar.startPosition` of component `tramcar` as
    the path tramcar -> startPosition ("Unknown signal", and the run silently keeps the default
    start). So no variable's first name segment may equal its component's name."""
    root = _ssd_root(ssp)
    components = root.findall(f"{SSD}System/{SSD}Elements/{SSD}Component")
    checked = 0
    for c in components:
        names = [k.get("name") for k in c.findall(f"{SSD}Connectors/{SSD}Connector")]
        names += [p.get("name") for p in c.findall(f".//{SSV}Parameter")]
        assert names and all(names)
        clashes = [n for n in names if n.split(".")[0] == c.get("name")]
        assert clashes == [], f"component {c.get('name')}: {clashes}"
        checked += len(names)
    assert {c.get("name") for c in components} == {ARRESTER, WINCH}
    for start, _, end, _ in hoist_runaway.read_scenario(ssp).connections:
        assert {start, end} <= {ARRESTER, WINCH}
    assert checked >= 20  # 7 + 8 connectors, 4 + 4 parameters


# ---------------------------------------------------------------- the coupled run (fmpy master)


def test_coupled_run_arrests_the_car(coupled, scenario):
    c = coupled.columns
    assert coupled.arrested
    assert c["tramcar.velocity"][-1] == 0.0
    assert coupled.door_time is not None and coupled.door_time > coupled.failure_time
    assert coupled.braking_distance > 1.0
    # brakingDistance is the greatest position past the door between the samples, too
    assert max(c["tramcar.position"]) <= coupled.braking_distance
    assert max(c["tramcar.position"]) == pytest.approx(coupled.braking_distance, rel=1e-6)
    # the car started where the SSD puts it and came down from above the door
    assert c["tramcar.position"][0] == scenario.components[ARRESTER].parameters["tramcar.startPosition"]
    defaults = _tramcar_defaults()
    assert max(c["ropeForce"]) < defaults["rope.breakingForce"]
    assert coupled.braking_distance < defaults["rope.reserve"]


def test_hoist_force_pulls_until_the_failure_and_is_zero_after(coupled):
    t, force = coupled.time, coupled.columns["hoistForce"]
    failed = coupled.columns["rope.failed"]
    tf = coupled.failure_time
    before = [f for ti, f in zip(t, force) if ti < tf - 1e-9]
    after = [(f, ok) for ti, f, ok in zip(t, force, failed) if ti >= tf - 1e-9]
    assert before and after
    assert all(f < -5000.0 for f in before)  # the rope holds/hauls the car: uphill force
    assert all(f == 0.0 and ok for f, ok in after)


def test_car_follows_the_hoist_setpoint_before_the_failure(coupled, scenario):
    hoist = scenario.components[WINCH].parameters
    setpoint = hoist["hoist.speedSetpoint"]
    tf = coupled.failure_time
    ramp_end = hoist["hoist.rampTime"]
    c = coupled.columns
    window = [i for i, ti in enumerate(coupled.time) if ramp_end + 2.0 <= ti < tf]
    assert len(window) > 1000
    for i in window:
        assert c["hoist.speedReference"][i] == setpoint
        assert abs(c["drum.ropeSpeed"][i] - setpoint) < 1e-3 * abs(setpoint), coupled.time[i]
        assert abs(c["tramcar.velocity"][i] - setpoint) < 2e-3 * abs(setpoint), coupled.time[i]
    # On average the car moves at the setpoint times 1 + T/EA: the rope wound in at the drum
    # is stretched by T/EA.
    from fmpy import read_model_description

    hoist_vars = {v.name: v for v in read_model_description(str(_need(HOIST_FMU))).modelVariables}
    ea = float(hoist_vars["rope.axialStiffness"].start)
    i0, i1 = window[0], window[-1]
    mean_velocity = (c["tramcar.position"][i1] - c["tramcar.position"][i0]) / (coupled.time[i1] - coupled.time[i0])
    tension = c["rope.tension"][i1]
    assert mean_velocity == pytest.approx(setpoint * (1.0 + tension / ea), rel=1e-4)


def test_door_arrival_velocity_is_measured_exactly(coupled):
    """The bisection on the FMU state against two closed forms: constant acceleration from the
    last sample before the door (v² = v_k² - 2 a x_k), and the free run from the turning point
    above the door (v² = 2 g (sin α - f cos α) (0 - x_turn)) of docs/MODEL.md's approach phase."""
    t, c = coupled.time, coupled.columns
    k = max(i for i, ti in enumerate(t) if ti < coupled.door_time and c["tramcar.position"][i] < 0.0)
    x_k, v_k, a_k = c["tramcar.position"][k], c["tramcar.velocity"][k], c["tramcar.acceleration"][k]
    assert c["tramcar.acceleration"][k - 1] == pytest.approx(a_k, rel=1e-12)  # really constant
    assert coupled.door_velocity == pytest.approx(math.sqrt(v_k**2 - 2.0 * a_k * x_k), rel=1e-9)

    d = _tramcar_defaults()
    alpha = math.radians(d["shaft.angle"])
    s_e = math.sin(alpha) - d["shaft.travelResistance"] * math.cos(alpha)
    x_turn = min(x for ti, x in zip(t, c["tramcar.position"]) if ti >= coupled.failure_time)
    assert coupled.door_velocity == pytest.approx(math.sqrt(2.0 * d["shaft.gravity"] * s_e * -x_turn), rel=1e-6)


def test_braking_distance_equals_a_standalone_run_from_the_door(coupled, ssp):
    """After the failure the external force is exactly 0, so from the door on the coupled run is
    TramcarBrake's own arrest with the door-arrival velocity as initialVelocity."""
    alone = hoist_runaway.run_standalone(ssp, initial_velocity=coupled.door_velocity, step=1e-3)
    assert alone.arrested
    assert _rel(coupled.braking_distance, alone.braking_distance) < 1e-3
    # in fact it agrees to the integrator's accuracy
    assert _rel(coupled.braking_distance, alone.braking_distance) < 1e-8


def test_halving_the_master_step_changes_the_braking_distance_by_less_than_1e_3(coupled, coupled_half_step):
    assert coupled_half_step.arrested
    assert _rel(coupled.braking_distance, coupled_half_step.braking_distance) < 1e-3
    assert _rel(coupled.door_velocity, coupled_half_step.door_velocity) < 1e-3


def test_example_writes_csv_and_png(ssp, tmp_path):
    csv_path, png_path = tmp_path / "run.csv", tmp_path / "run.png"
    proc = subprocess.run(
        [sys.executable, str(REPO / "examples" / "hoist_runaway.py"), "--ssp", str(ssp),
         "--step", "0.002", "--stop-time", "16", "--csv", str(csv_path), "--png", str(png_path)],
        capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "arrested             True" in proc.stdout, proc.stdout
    lines = csv_path.read_text().splitlines()
    assert lines[0].split(",")[:5] == ["time", "tramcar.position", "tramcar.velocity", "tramcar.acceleration", "hoistForce"]
    assert len(lines) == 1 + 8001
    assert png_path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ---------------------------------------------------------------- an SSP importer: libcosim


def test_libcosim_runs_the_ssp_and_agrees_with_the_fmpy_master(ssp, coupled, scenario):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    # libcosim reads the SSP archive itself: components, parameter bindings, connections
    execution = CosimExecution.from_ssp_file(ssp_path=str(ssp), step_size=1_000_000)  # 1 ms in ns
    index = {s.name.decode(): s.index for s in execution.slave_infos()}
    assert set(index) == {ARRESTER, WINCH}
    refs = {n: {v.name.decode(): v.reference for v in execution.slave_variables(i)} for n, i in index.items()}
    observer = CosimObserver.create_last_value()
    assert execution.add_observer(observer=observer)
    stop_ns = int(round(scenario.stop_time * 1e9))
    assert execution.simulate_until(target_time=stop_ns)
    assert execution.status().current_time == stop_ns

    tramcar, arrester = index[ARRESTER], refs[ARRESTER]
    distance, velocity = observer.last_real_values(tramcar, [arrester["brakingDistance"], arrester["tramcar.velocity"]])
    (arrested,) = observer.last_boolean_values(tramcar, [arrester["arrested"]])
    (failed,) = observer.last_boolean_values(index[WINCH], [refs[WINCH]["rope.failed"]])
    assert arrested and failed and velocity == 0.0
    # the same Jacobi coupling at the same step: the same braking distance
    assert _rel(distance, coupled.braking_distance) < 1e-9


def test_hoist_readme_libcosim_snippet_prints_the_result(ssp, coupled):
    """hoist/README.md's libcosim snippet, run as written from the repository root: it is quiet
    (libcosim's default log level traces every step) and prints the braking distance."""
    text = (REPO / "hoist" / "README.md").read_text(encoding="utf-8")
    section = text.split("**libcosim**", 1)[1]
    code = section.split("```python\n", 1)[1].split("```", 1)[0]
    assert 'ssp_path="target/fmu/HoistRunaway.ssp"' in code
    proc = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    lines = (proc.stdout + proc.stderr).splitlines()
    assert len(lines) < 20, f"{len(lines)} lines of output, e.g. {lines[:5]}"
    expected = f"braking distance {coupled.braking_distance:.3f} m, velocity 0.0 m/s, arrested: True"
    assert expected in proc.stdout, proc.stdout
    assert expected in section  # the README says what it prints


# ---------------------------------------------------------------- the same system in FMI 3.0

HOIST_FMU3 = FMU_DIR / "fmi3" / "HoistWinch.fmu"
TRAMCAR_FMU3 = FMU_DIR / "fmi3" / "TramcarBrake.fmu"
BUILD3 = "cargo run --release -p fmu -- --no-run` and `cargo run --release -p hoist --bin package-fmu"
LINUX_BINARY = {2: "binaries/linux64/{}.so", 3: "binaries/x86_64-linux/{}.so"}


def _need3(path: Path) -> Path:
    if not path.is_file():
        pytest.fail(f"{path} does not exist: build it with `{BUILD3}`", pytrace=False)
    return path


@pytest.fixture(scope="module")
def coupled_fmi3(ssp):
    """The FMI 3.0 system: examples/hoist_runaway.py's master over target/fmu/fmi3/*.fmu with
    the SSD's scenario, connections and 1 ms step, recorded, until the car is arrested."""
    # The FMI 3.0 FMUs must be the models in the SSP: one binary serves both standards, so
    # each FMI 3.0 FMU carries the very binary of the FMI 2.0 FMU in the SSP.
    with zipfile.ZipFile(ssp) as z:
        for model in ("TramcarBrake", "HoistWinch"):
            with zipfile.ZipFile(z.open(f"resources/{model}.fmu")) as fmu2, \
                    zipfile.ZipFile(_need3({"TramcarBrake": TRAMCAR_FMU3, "HoistWinch": HOIST_FMU3}[model])) as fmu3:
                assert fmu3.read(LINUX_BINARY[3].format(model)) == fmu2.read(LINUX_BINARY[2].format(model)), (
                    f"fmi3/{model}.fmu is not the build of the SSP's {model}.fmu: rebuild with `{BUILD3}` "
                    f"and `{BUILD}`"
                )
    return hoist_runaway.run_coupled(ssp, step=1e-3, until_arrested=True, fmi_version=3)


def _bits(value):
    """A float as its IEEE 754 bits (so that -0.0 and 0.0 differ); other values as they are."""
    import struct

    return struct.pack("<d", value).hex() if isinstance(value, float) else value


def test_fmi3_system_gives_the_fmi2_arrest_bit_for_bit(coupled, coupled_fmi3):
    """The FMI 3.0 Co-Simulation without Event Mode and early return is the FMI 2.0 step: the
    arrest of the FMI 3.0 system equals the FMI 2.0 system's to the bit -- the figures and every
    recorded variable at every communication point."""
    assert coupled_fmi3.fmi_version == 3 and coupled.fmi_version == 2
    assert coupled_fmi3.arrested and coupled.arrested
    figures = ["braking_distance", "peak_rope_force", "arrest_time", "door_time", "door_velocity",
               "failure_time", "arrested"]
    for name in figures:
        assert _bits(getattr(coupled_fmi3, name)) == _bits(getattr(coupled, name)), (
            f"{name}: FMI 3.0 {getattr(coupled_fmi3, name)!r}, FMI 2.0 {getattr(coupled, name)!r}"
        )
    assert coupled.braking_distance > 1.0 and coupled.peak_rope_force > 0.0 and coupled.arrest_time > 0.0
    # TramcarBrake's own peak (between the samples too) agrees with what the master recorded
    peak_sampled = max(coupled_fmi3.columns["ropeForce"])
    assert peak_sampled <= coupled_fmi3.peak_rope_force == pytest.approx(peak_sampled, rel=1e-3)
    assert coupled_fmi3.time == coupled.time and len(coupled.time) > 10_000
    assert list(coupled_fmi3.columns) == list(coupled.columns)
    for col, values in coupled.columns.items():
        differ = [i for i, (a, b) in enumerate(zip(coupled_fmi3.columns[col], values)) if _bits(a) != _bits(b)]
        assert not differ, f"{col}: {len(differ)} samples differ, first at t = {coupled.time[differ[0]]}"


def test_fmi3_example_prints_the_fmi2_figures(ssp, coupled, coupled_fmi3, tmp_path):
    """`examples/hoist_runaway.py --fmi-version 3` (hoist/README.md) runs the FMI 3.0 FMUs and
    prints the FMI 2.0 system's figures."""
    csv_path, png_path = tmp_path / "run3.csv", tmp_path / "run3.png"
    proc = subprocess.run(
        [sys.executable, str(REPO / "examples" / "hoist_runaway.py"), "--fmi-version", "3", "--ssp", str(ssp),
         "--csv", str(csv_path), "--png", str(png_path)],
        capture_output=True, text=True, timeout=600,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    out = proc.stdout
    assert out.startswith("FMI 3.0: ") and "fmi3/TramcarBrake.fmu and " in out and "fmi3/HoistWinch.fmu," in out, out
    assert f"door reached at      {coupled.door_time:.6f} s with {coupled.door_velocity:.6f} m/s" in out, out
    assert f"braking distance     {coupled.braking_distance:.6f} m" in out, out
    assert f"peak rope force      {coupled.peak_rope_force / 1000:.3f} kN" in out, out
    assert f"arrest time          {coupled.arrest_time:.6f} s" in out, out
    assert "arrested             True" in out, out
    assert png_path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # hoist/README.md shows this output
    readme = (REPO / "hoist" / "README.md").read_text(encoding="utf-8")
    assert "python3 examples/hoist_runaway.py --fmi-version 3" in readme
    for line in out.splitlines()[1:-1]:  # without the paths of the first and the last line
        assert line in readme, f"hoist/README.md does not show `{line}`"
