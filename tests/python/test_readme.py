"""The README's variable table is the generated one, not a hand-made copy that can drift."""

from __future__ import annotations

import os
import re
import subprocess
import sys

from helpers import REPO

BEGIN = "<!-- variables:begin -->"
END = "<!-- variables:end -->"


def readme_section() -> str:
    text = (REPO / "README.md").read_text(encoding="utf-8")
    assert text.count(BEGIN) == 1 and text.count(END) == 1, "README must have one variables section"
    return text.split(BEGIN, 1)[1].split(END, 1)[0].strip()


def split_row(line: str) -> list[str]:
    """Cells of a Markdown table row (`\\|` is a literal bar inside a cell)."""
    cells = re.split(r"(?<!\\)\|", line.strip())
    assert cells[0] == "" and cells[-1] == "", f"not a table row: {line}"
    return [c.strip().replace("\\|", "|") for c in cells[1:-1]]


def same_number(text: str, value) -> bool:
    if value is None:
        return text == ""
    if isinstance(value, bool) or str(value) in ("true", "false"):
        return text == str(value).lower()
    return text != "" and float(text) == float(value)


def test_readme_table_matches_the_model_description(model_description):
    """Row for row, the README's table says what modelDescription.xml says.

    (That it is byte for byte the packager's table is checked by scripts/test.sh with
    `cargo run --release -p fmu -- --no-run --check-readme`.)
    """
    lines = [line for line in readme_section().splitlines() if line.strip()]
    assert len(lines) >= 2, "the README's variable table has not been generated: run the packager with --readme"
    header = split_row(lines[0])
    assert header == ["Name", "VR", "Causality", "Variability", "Type", "Unit", "Start", "Min", "Max", "Description"]
    assert re.fullmatch(r"\|(\s*:?-+:?\s*\|)+", lines[1].strip()), lines[1]
    rows = [dict(zip(header, split_row(line))) for line in lines[2:]]
    variables = model_description.modelVariables
    assert [r["Name"].strip("`") for r in rows] == [v.name for v in variables]
    for row, var in zip(rows, variables):
        assert int(row["VR"]) == var.valueReference, var.name
        assert row["Causality"] == var.causality, var.name
        assert row["Variability"] == var.variability, var.name
        assert row["Type"] == var.type, var.name
        assert row["Unit"] == (var.unit or ""), var.name
        assert same_number(row["Start"], var.start), (var.name, row["Start"], var.start)
        assert same_number(row["Min"], var.min), (var.name, row["Min"], var.min)
        assert same_number(row["Max"], var.max), (var.name, row["Max"], var.max)
        assert row["Description"] == " ".join(var.description.split()), var.name


def test_readme_names_the_two_commands():
    text = (REPO / "README.md").read_text(encoding="utf-8")
    assert "cargo run --release -p fmu" in text
    assert "scripts/test.sh" in text


def _fmpy_section_code_blocks() -> list[str]:
    text = (REPO / "README.md").read_text(encoding="utf-8")
    section = text.split("## Using the FMU from Python (fmpy)", 1)[1].split("\n## ", 1)[0]
    return [block.split("```", 1)[0] for block in section.split("```python\n")[1:]]


def _run_as_written(code: str, fmu_path, cwd):
    """The snippet saved as a file and run as the README says, from a directory that is not the
    repository root, with the FMU's path as its argument."""
    script = cwd / "snippet.py"
    script.write_text(code, encoding="utf-8")
    return subprocess.run(
        [sys.executable, str(script), str(fmu_path)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )


def test_readme_fmpy_example_runs(fmu_path, tmp_path):
    """The README's fmpy example is real code: run it as written (matplotlib without a display)
    on the built FMU, from outside the repository."""
    text = (REPO / "README.md").read_text(encoding="utf-8")
    assert "python3 -m pip install fmpy==0.3.32 matplotlib==3.11.2" in text
    pins = (REPO / "tests" / "python" / "requirements.txt").read_text()
    assert "fmpy==0.3.32" in pins and "matplotlib==3.11.2" in pins  # the install line's versions
    code = _fmpy_section_code_blocks()[0]
    assert "simulate_fmu" in code and "start_values" in code and "plt." in code
    proc = _run_as_written(code, fmu_path, tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "arrested: True" in proc.stdout, proc.stdout
    png = tmp_path / "braking.png"
    assert png.is_file() and png.stat().st_size > 1000


def test_readme_external_force_example_runs(fmu_path, tmp_path):
    """The externalForce example (numpy imported): the car is held at rest by the force until
    2 s, then runs down 20 m to the door and is arrested."""
    blocks = _fmpy_section_code_blocks()
    assert len(blocks) == 2
    code = blocks[1]
    assert "import numpy as np" in code and "input=" in code
    proc = _run_as_written(code, fmu_path, tmp_path)
    assert proc.returncode == 0, proc.stderr
    m = re.search(r"position at 1.99 s (\S+) m, braking distance (\S+) m, arrested: (\w+)", proc.stdout)
    assert m, proc.stdout
    assert float(m.group(1)) == -20.0  # held at rest by the hoist force
    assert float(m.group(2)) > 1.0 and m.group(3) == "True"
