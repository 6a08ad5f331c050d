"""The FMI Cross-Check files the packager writes (target/fmu/TramcarBrake_ref.csv, _ref.opt,
_in.csv, and the same files inside the FMU under extra/), read with fmpy's cross-check readers,
and a fresh fmpy run of the FMU compared against the reference with the cross-check criterion
(fmpy.cross_check.validate_result: at most 10 % of the samples of any output outside the
epsilon band around the reference)."""

from __future__ import annotations

import re
import zipfile
from pathlib import Path

import numpy as np
import pytest

# fmpy's band filter imports from the deprecated scipy.ndimage.filters namespace
pytestmark = pytest.mark.filterwarnings("ignore:Please import .* from the `scipy.ndimage` namespace:DeprecationWarning")

NAMES = ("TramcarBrake_ref.csv", "TramcarBrake_ref.opt", "TramcarBrake_in.csv")


@pytest.fixture(scope="module")
def files(fmu_path) -> dict[str, Path]:
    """The files beside the FMU (the packager writes them next to target/fmu/TramcarBrake.fmu)."""
    out = {name: fmu_path.parent / name for name in NAMES}
    for name, path in out.items():
        assert path.is_file(), f"{path} is missing: the packager writes it next to the FMU"
    return out


def test_the_fmu_carries_the_same_files_under_extra(fmu_path, files):
    with zipfile.ZipFile(fmu_path) as zf:
        for name, path in files.items():
            assert zf.read(f"extra/{name}") == path.read_bytes(), f"extra/{name} differs from {path}"


@pytest.fixture(scope="module")
def options(files):
    from fmpy.util import read_ref_opt_file

    return read_ref_opt_file(str(files["TramcarBrake_ref.opt"]))


def test_the_options_are_the_default_experiment(options, model_description):
    de = model_description.defaultExperiment
    assert options["StartTime"] == float(de.startTime)
    assert options["StopTime"] == float(de.stopTime)
    assert options["StepSize"] == float(de.stepSize)
    assert options["RelTol"] == float(de.tolerance)


def outputs(model_description) -> list[str]:
    return [v.name for v in model_description.modelVariables if v.causality == "output"]


@pytest.fixture(scope="module")
def reference(files, model_description):
    from fmpy.util import read_csv

    # with the names of every output: read_csv refuses a file that lacks one
    return read_csv(str(files["TramcarBrake_ref.csv"]), variable_names=outputs(model_description))


def test_the_reference_follows_the_csv_rules(files, reference, options, model_description):
    path = files["TramcarBrake_ref.csv"]
    assert path.stat().st_size <= 1_000_000, "a cross-check CSV must not be larger than 1 MB"
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    assert header == ['"time"'] + [f'"{n}"' for n in outputs(model_description)], "names quoted, time first"
    assert all(not line.endswith(",") for line in lines), "no separator at the end of a line"
    t = reference["time"]
    n = round((options["StopTime"] - options["StartTime"]) / options["StepSize"])
    assert len(t) == n + 1, "one row per output point of the DefaultExperiment"
    assert t[0] == options["StartTime"] and t[-1] == pytest.approx(options["StopTime"], abs=1e-12)
    assert np.all(np.diff(t) > 0), "time increases"
    assert np.allclose(np.diff(t), options["StepSize"], rtol=1e-9)
    for name in ("absorber.slipping", "rope.slack", "arrested", "rope.exhausted", "rope.broken"):
        assert set(np.unique(reference[name])) <= {0.0, 1.0}, f"{name}: Booleans as 0 and 1"
    # the run it records: the car is arrested, and stays arrested to the end
    assert reference["arrested"][-1] == 1.0 and reference["brakingDistance"][-1] > 0.0


def test_the_input_file_holds_the_inputs_at_their_start_values(files, options, model_description):
    from fmpy.util import read_csv

    inputs = [v for v in model_description.modelVariables if v.causality == "input"]
    signal = read_csv(str(files["TramcarBrake_in.csv"]), variable_names=[v.name for v in inputs])
    assert signal["time"][0] == options["StartTime"] and signal["time"][-1] == options["StopTime"]
    for v in inputs:
        assert np.all(signal[v.name] == float(v.start)), v.name


@pytest.fixture(scope="module")
def fresh_run(unzipped, model_description, options, files, reference):
    """The FMU run by fmpy as the cross-check prescribes: the options of _ref.opt, the inputs
    of _in.csv, the variables of _ref.csv."""
    from fmpy import simulate_fmu
    from fmpy.util import read_csv

    signal = read_csv(str(files["TramcarBrake_in.csv"]))
    return simulate_fmu(
        str(unzipped),
        model_description=model_description,
        fmi_type="CoSimulation",
        start_time=options["StartTime"],
        stop_time=options["StopTime"],
        output_interval=options["StepSize"],
        relative_tolerance=options["RelTol"],
        input=signal,
        output=list(reference.dtype.names[1:]),
    )


def test_a_fresh_fmpy_run_passes_the_cross_check_criterion(fresh_run, reference, options):
    from fmpy.cross_check import validate_result
    from fmpy.util import validate_result as outliers

    problem = validate_result(
        result=fresh_run, reference=reference, t_start=options["StartTime"], t_stop=options["StopTime"]
    )
    assert problem is None, problem
    # the share of samples outside the band, for the worst output: 0 is the green "passed"
    assert outliers(result=fresh_run, reference=reference) == 0


def test_the_criterion_catches_a_wrong_result(fresh_run, reference, options):
    """The band is not so wide that anything passes: a braking distance 30 % too long, or a
    result that stops early, is refused."""
    from fmpy.cross_check import validate_result

    wrong = fresh_run.copy()
    wrong["brakingDistance"] *= 1.3
    problem = validate_result(result=wrong, reference=reference, t_start=options["StartTime"],
                              t_stop=options["StopTime"])
    assert problem is not None and "brakingDistance" in problem, problem
    short = fresh_run[: len(fresh_run) // 2]
    assert validate_result(result=short, reference=reference, t_start=options["StartTime"],
                           t_stop=options["StopTime"]) is not None


def test_the_fresh_run_reproduces_the_reference_closely(fresh_run, reference):
    """Beyond the band: fmpy's master computes the communication points its own way, but the
    FMU's results hardly depend on that (integrator tolerance 1e-8)."""
    assert np.array_equal(fresh_run["time"], reference["time"]) or np.allclose(
        fresh_run["time"], reference["time"], rtol=0, atol=1e-12
    )
    for name in reference.dtype.names[1:]:
        y, y_ref = fresh_run[name].astype(np.float64), reference[name]
        scale = max(1.0, float(np.max(np.abs(y_ref))))
        assert np.max(np.abs(y - y_ref)) <= 1e-6 * scale, name


# ---------------------------------------------------------------- as the standard's importers read it

# The Reference FMUs' fmusim (v0.0.39, the last C version) reads a CSV file (`--input-file`,
# FMIStaticInput.c over csv.c) cell by cell with FMIParseValues (FMIUtil.c), by the variable's
# type, for FMI 2.0 and FMI 3.0 alike: a Float32/Float64 (Real) cell is whitespace-separated
# values each read with strtod, an integer cell values read with strtol/strtoul, and the cell
# is refused unless that consumes it whole; a Boolean cell is values each exactly "0", "1",
# "false" or "true" ("Values for Boolean must be one of 0, 1, false, or true."). The same
# rules written out here (a C floating-point literal, a decimal integer):
C_FLOAT = re.compile(r"[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|inf|infinity|nan)", re.IGNORECASE)
C_INTEGER = re.compile(r"[+-]?\d+")
FLOAT_TYPES = {"Real", "Float64", "Float32"}
INTEGER_TYPES = {"Integer", "Enumeration", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64"}


def fmusim_reads(type_: str, cell: str) -> bool:
    """Whether fmusim's FMIParseValues accepts `cell` for a variable of `type_` (one value)."""
    values = cell.split()
    if len(values) != 1:
        return False
    if type_ in FLOAT_TYPES:
        return C_FLOAT.fullmatch(values[0]) is not None
    if type_ in INTEGER_TYPES:
        return C_INTEGER.fullmatch(values[0]) is not None
    if type_ == "Boolean":
        return values[0] in ("0", "1", "false", "true")
    raise AssertionError(f"no rule for {type_}")


def read_as_fmusim(text: str, model_description) -> tuple[list[str], list[list[str]]]:
    """The header and the cells, as fmusim's csv.c splits them (RFC 4180: comma, double
    quotes), every cell checked with fmusim's rules for its variable's type; a refused cell
    fails with its row, column and text."""
    import csv
    import io

    types = {v.name: v.type for v in model_description.modelVariables}
    rows = list(csv.reader(io.StringIO(text)))
    header, body = rows[0], rows[1:]
    assert header[0] == "time"
    unknown = [n for n in header[1:] if n not in types]
    assert not unknown, f"fmusim: Variable {unknown[0]} not found."
    for i, row in enumerate(body, start=2):
        assert len(row) == len(header), f"row {i}: {len(row)} columns for {len(header)} names"
        assert fmusim_reads("Float64", row[0]), f"row {i}: time {row[0]!r}"
        for name, cell in zip(header[1:], row[1:]):
            assert fmusim_reads(types[name], cell), f"row {i}, {name} ({types[name]}): fmusim refuses {cell!r}"
    return header, body


@pytest.mark.parametrize("fmi", ["2.0", "3.0"])
def test_the_reference_and_input_files_read_back_as_fmusim_and_fmpy_read_them(fmi, fmu_path, files):
    """Issue 21: Booleans were written 0.0/1.0, which fmusim refuses. Both FMUs carry the same
    files under extra/; each is read with the types of that FMU's modelDescription.xml, by
    fmusim's rules and by fmpy's reader, and the two readings agree on every value."""
    from fmpy import read_model_description
    from fmpy.util import read_csv

    fmu = fmu_path if fmi == "2.0" else fmu_path.parent / "fmi3" / fmu_path.name
    md = read_model_description(str(fmu))
    assert md.fmiVersion == fmi
    with zipfile.ZipFile(fmu) as zf:
        for name in ("TramcarBrake_ref.csv", "TramcarBrake_in.csv"):
            text = zf.read(f"extra/{name}").decode()
            assert text == files[name].read_text()
            header, body = read_as_fmusim(text, md)
            by_fmpy = read_csv(str(files[name]))
            assert list(by_fmpy.dtype.names) == header
            assert len(by_fmpy) == len(body)
            types = {v.name: v.type for v in md.modelVariables}
            for j, column in enumerate(header):
                cells = [row[j] for row in body]
                if types.get(column) == "Boolean":
                    assert set(cells) <= {"0", "1"}, f"{name}: {column}: {set(cells)}"
                    as_fmusim = np.array([1.0 if c in ("1", "true") else 0.0 for c in cells])
                else:
                    as_fmusim = np.array([float(c) for c in cells])
                assert np.array_equal(by_fmpy[column], as_fmusim), f"{name}: {column}"


def test_fmusims_rules_refuse_what_issue_21_found():
    """The rules above are fmusim's: 0.0 is no Boolean, 2.0 no Integer, 1.5x no Float."""
    assert not fmusim_reads("Boolean", "0.0") and not fmusim_reads("Boolean", "1.0")
    assert fmusim_reads("Boolean", "1") and fmusim_reads("Boolean", "false")
    assert not fmusim_reads("Integer", "2.0") and fmusim_reads("Int32", "-2")
    assert not fmusim_reads("Float64", "1.5x") and fmusim_reads("Float64", "-2.5e-310")
