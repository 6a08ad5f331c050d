"""The FMU as a file: archive layout, modelDescription.xml, and what two independent checkers say."""

from __future__ import annotations

import math
import re
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import pytest

from helpers import SPEC_DEFAULTS

# docs/MODEL.md, section 8 and the variable table of docs/variables.md: (causality, type) of every variable the spec names.
SPEC_VARIABLES = {
    **{
        name: ("parameter", "Real")
        for name in [
            "tramcar.mass", "tramcar.initialVelocity", "tramcar.startPosition", "shaft.angle",
            "shaft.travelResistance", "shaft.gravity", "door.mass", "absorber.rollerRadius",
            "absorber.rollerInertia", "absorber.frictionCoefficient", "absorber.staticFrictionRatio",
            "absorber.frictionRadius", "absorber.springPreload", "absorber.heatCapacity",
            "absorber.ambientTemperature", "absorber.frictionFade", "rope.preload",
            "rope.axialStiffness", "rope.freeLength", "rope.damping", "rope.linearDensity",
            "rope.reserve", "rope.breakingForce",
        ]
    },
    "absorber.count": ("parameter", "Integer"),
    "absorber.frictionSurfaces": ("parameter", "Integer"),
    **{
        name: ("calculatedParameter", "Real")
        for name in [
            "absorber.brakingForce", "absorber.breakawayForce", "rope.stiffness", "gravityDrive",
            "estimatedBrakingDistance",
        ]
    },
    "externalForce": ("input", "Real"),
    **{
        name: ("output", "Real")
        for name in [
            "brakingDistance", "ropeForce", "peakRopeForce", "tramcar.position", "tramcar.velocity",
            "tramcar.acceleration", "peakDeceleration", "rope.payout", "rope.payoutSpeed",
            "absorber.absorbedEnergy", "absorber.plateTemperature", "arrestTime",
        ]
    },
    **{
        name: ("output", "Boolean")
        for name in ["absorber.slipping", "rope.slack", "arrested", "rope.exhausted", "rope.broken"]
    },
}


@pytest.fixture(scope="module")
def xml_root(fmu_path):
    with zipfile.ZipFile(fmu_path) as zf:
        return ElementTree.fromstring(zf.read("modelDescription.xml"))


def test_archive_layout(fmu_path):
    from fmpy import platform, sharedLibraryExtension

    with zipfile.ZipFile(fmu_path) as zf:
        names = set(zf.namelist())
        assert zf.testzip() is None, "corrupt member in the FMU archive"
    # the binary of the platform the suite runs on (linux64 here; win64, darwin64 on the native
    # runners of .github/workflows/platforms.yml)
    binary = f"binaries/{platform}/TramcarBrake{sharedLibraryExtension}"
    for member in ("modelDescription.xml", binary, "documentation/index.html"):
        assert member in names, f"{member} missing from the FMU; it has {sorted(names)}"
    assert not [n for n in names if "\\" in n], "backslash in an archive path"


def test_fmpy_validate_reports_no_problems(fmu_path):
    from fmpy.validation import validate_fmu

    problems = validate_fmu(str(fmu_path))
    assert problems == [], "fmpy validate found problems:\n" + "\n".join(problems)


def test_fmpy_validate_cli(fmu_path):
    """The same through the command line users run (`fmpy validate`), which exits non-zero on problems."""
    fmpy_cli = Path(sys.executable).with_name("fmpy")
    cmd = [str(fmpy_cli)] if fmpy_cli.exists() else [sys.executable, "-c", "import sys; from fmpy.cli import main; sys.exit(main())"]
    proc = subprocess.run(cmd + ["validate", str(fmu_path)], capture_output=True, text=True, timeout=120)
    # `fmpy validate` prints "No problems found." or "N problems were found:" and exits with N.
    assert proc.returncode == 0, f"fmpy validate failed:\n{proc.stdout}\n{proc.stderr}"
    assert "No problems found." in proc.stdout, proc.stdout


def test_fmutool_check_reports_no_errors(fmu_path):
    """fmu-manipulation-toolbox: XSD and semantic checks of the FMI standard.

    `fmutool -check` logs every violation at level ERROR (lines starting `ERROR    |`), then
    `-check: N error(s) found.` and exits with code 7 (CHECK_FAILED); a compliant FMU logs
    `This FMU seems to be compliant with FMI-2.0.` and exits 0.
    """
    fmutool = Path(sys.executable).with_name("fmutool")
    cmd = [str(fmutool)] if fmutool.exists() else [sys.executable, "-m", "fmu_manipulation_toolbox.cli.fmutool"]
    proc = subprocess.run(
        cmd + ["-input", str(fmu_path), "-check"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    output = re.sub(r"\x1b\[[0-9;]*m", "", proc.stdout + proc.stderr)  # strip colour codes
    error_lines = [line for line in output.splitlines() if re.match(r"\s*(ERROR|CRITICAL)\b", line)]
    assert proc.returncode == 0, f"fmutool -check exited {proc.returncode}:\n{output}"
    assert error_lines == [], "fmutool -check logged errors:\n" + "\n".join(error_lines)
    assert "compliant with FMI-2.0" in output, output


def test_root_attributes(xml_root):
    assert xml_root.tag == "fmiModelDescription"
    assert xml_root.get("fmiVersion") == "2.0"
    assert xml_root.get("modelName") == "TramcarBrake"
    assert xml_root.get("variableNamingConvention") == "structured"
    guid = xml_root.get("guid")
    assert guid and re.fullmatch(r"\{?[0-9a-fA-F]{8}(-[0-9a-fA-F]{4}){3}-[0-9a-fA-F]{12}\}?", guid), guid
    cs = xml_root.findall("CoSimulation")
    assert len(cs) == 1, "exactly one CoSimulation element"
    # and one ModelExchange element over the same binary (test_model_exchange.py)
    me = xml_root.findall("ModelExchange")
    assert len(me) == 1, "exactly one ModelExchange element"
    assert me[0].get("modelIdentifier") == "TramcarBrake"
    cs = cs[0]
    assert cs.get("modelIdentifier") == "TramcarBrake"
    assert cs.get("canHandleVariableCommunicationStepSize") == "true"


def test_default_experiment(xml_root):
    exp = xml_root.find("DefaultExperiment")
    assert exp is not None
    assert float(exp.get("startTime", "0")) == 0.0
    assert float(exp.get("stopTime")) == 10.0
    assert float(exp.get("stepSize")) == 0.01


def test_unit_definitions(xml_root):
    units = {u.get("name"): u for u in xml_root.iter("Unit")}
    deg = units.get("deg")
    assert deg is not None, f"no unit deg; units: {sorted(units)}"
    base = deg.find("BaseUnit")
    assert base is not None and base.get("rad") == "1", "deg must have a rad base unit"
    assert math.isclose(float(base.get("factor")), math.pi / 180.0, rel_tol=1e-15)
    assert float(base.get("offset", "0")) == 0.0
    # Every unit a variable uses is defined, and SI units have factor 1.
    used = {r.get("unit") for r in xml_root.iter("Real") if r.get("unit")}
    assert used <= set(units), f"units used but not defined: {sorted(used - set(units))}"
    for name, expected in {"N": {"kg": "1", "m": "1", "s": "-2"}, "m/s": {"m": "1", "s": "-1"}, "J": {"kg": "1", "m": "2", "s": "-2"}}.items():
        assert name in units, name
        b = units[name].find("BaseUnit")
        assert {k: v for k, v in b.attrib.items() if k not in ("factor", "offset")} == expected, name
        assert float(b.get("factor", "1")) == 1.0


def test_variables_match_the_spec(model_description):
    """Every variable docs/MODEL.md names is there with its causality and type; the only others are
    Real locals (the further continuous states, their derivatives and the energy account)."""
    have = {v.name: (v.causality, v.type) for v in model_description.modelVariables}
    assert {k: have.get(k) for k in SPEC_VARIABLES} == SPEC_VARIABLES
    extra = {k: v for k, v in have.items() if k not in SPEC_VARIABLES}
    assert all(v == ("local", "Real") for v in extra.values()), extra
    assert set(extra) == {
        "rope.stretch", "rope.stretchRate", "rope.payoutAcceleration",
        "absorber.absorbedPower", "absorber.heatingRate",
        "energy.trackResistance", "energy.trackResistancePower",
        "energy.externalWork", "energy.externalPower",
        "energy.ropeDamping", "energy.ropeDampingPower",
        "energy.neglectedTerms", "energy.neglectedTermsPower",
    }
    refs = [v.valueReference for v in model_description.modelVariables]
    assert len(set(refs)) == len(refs), "value references are not unique"
    for v in model_description.modelVariables:
        assert v.description, f"{v.name} has no description"


def test_start_values_are_the_spec_defaults(model_description):
    starts = {v.name: v.start for v in model_description.modelVariables if v.name in SPEC_DEFAULTS}
    assert set(starts) == set(SPEC_DEFAULTS)
    for name, expected in SPEC_DEFAULTS.items():
        assert float(starts[name]) == pytest.approx(expected, rel=1e-12), name


def test_angle_parameter_is_in_degrees(model_description):
    angle = next(v for v in model_description.modelVariables if v.name == "shaft.angle")
    assert angle.unit == "deg" or angle.declaredType is not None and angle.declaredType.unit == "deg"


def test_model_structure_lists_exactly_the_outputs(model_description):
    outputs = {u.variable.name for u in model_description.outputs}
    expected = {n for n, (c, _) in SPEC_VARIABLES.items() if c == "output"}
    assert outputs == expected
    initial = {u.variable.name for u in model_description.initialUnknowns}
    # Calculated parameters and outputs with initial="calculated"/"approx" are initial unknowns.
    assert {"estimatedBrakingDistance", "gravityDrive", "absorber.brakingForce"} <= initial
