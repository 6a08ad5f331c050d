"""The front page and the manual say what is true: the variable table of docs/variables.md is the
generated one (not a hand-made copy that can drift), and every code block that README.md or a
page of docs/ marks runnable runs as written and prints what the page shows (docs/testing.md,
"The examples in the docs are run")."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from docs_blocks import all_blocks, runnable_blocks
from helpers import REPO

BEGIN = "<!-- variables:begin -->"
END = "<!-- variables:end -->"


VARIABLES_PAGE = REPO / "docs" / "variables.md"


def table_section() -> str:
    text = VARIABLES_PAGE.read_text(encoding="utf-8")
    assert text.count(BEGIN) == 1 and text.count(END) == 1, "docs/variables.md must have one variables section"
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


def test_variable_table_matches_the_model_description(model_description):
    """Row for row, the table of docs/variables.md says what modelDescription.xml says.

    (That it is byte for byte the packager's table is checked by scripts/test.sh with
    `cargo run --release -p fmu -- --no-run --check-docs`.)
    """
    lines = [line for line in table_section().splitlines() if line.strip()]
    assert len(lines) >= 2, "the variable table has not been generated: run the packager with --docs"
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
    assert "scripts/run.sh" in text and "cargo run --release -p fmu" in text
    assert "scripts/test.sh" in text
    assert "cargo run --release -p fmu" in (REPO / "scripts" / "run.sh").read_text()


def test_variable_table_is_not_left_in_the_readme():
    assert BEGIN not in (REPO / "README.md").read_text(encoding="utf-8")


def test_markers_are_well_formed():
    """Every `<!-- runnable -->` / `<!-- output -->` marker stands before a code block, runnable
    blocks are python, sh or lua, and every output block belongs to a runnable block."""
    blocks, problems = all_blocks()
    assert not problems, "\n".join(problems)
    assert blocks


def test_the_front_page_and_the_fmpy_page_have_runnable_examples_with_output():
    """The examples the issue asks to keep running are marked (a page that loses its markers
    would silently stop being tested)."""
    by_page: dict[str, list] = {}
    for b in runnable_blocks():
        by_page.setdefault(b.page, []).append(b)
    assert [b.lang for b in by_page.get("README.md", [])] == ["python"], by_page.get("README.md")
    assert all(b.expected for b in by_page["README.md"])
    assert len(by_page.get("docs/using-fmpy.md", [])) >= 3
    assert any(b.lang == "sh" for b in runnable_blocks())
    assert "docs/using-openmodelica.md" not in by_page  # OMSimulator is not a tool of the suite
    # the front page's figure is what docs/using-fmpy.md's default_run.py writes (and the
    # runnable-block test checks that it writes it)
    assert "](docs/default_run.png)" in (REPO / "README.md").read_text(encoding="utf-8")
    assert (REPO / "docs" / "default_run.png").is_file()
    assert _block_with("docs/using-fmpy.md", 'savefig("default_run.png"')


def _clone_root(tmp_path: Path) -> Path:
    """A scratch directory that stands for the root of a clone: every top-level entry of the
    repository linked into it (target/, .venv, examples/, ...), so that a block's relative paths
    resolve as in a clone and the files it writes land here, not in the repository."""
    root = tmp_path / "clone"
    root.mkdir()
    for entry in REPO.iterdir():
        if entry.name != ".git":
            (root / entry.name).symlink_to(entry)
    return root


def _run_block(block, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    if block.lang == "python":
        script = cwd / f"block_{block.line}.py"
        script.write_text(block.code, encoding="utf-8")
        venv_python = Path(".venv") / "bin" / "python"  # relative to the clone's root, as the docs say
        cmd = [str(venv_python) if (cwd / venv_python).exists() else sys.executable, script.name]
    elif block.lang == "sh":
        cmd = ["bash", "-euo", "pipefail", "-c", block.code]
    else:  # lua
        omsimulator = shutil.which("OMSimulator")
        if omsimulator is None:
            pytest.skip(f"{block.id}: OMSimulator is not on PATH (not a tool of the test command)")
        script = cwd / f"block_{block.line}.lua"
        script.write_text(block.code, encoding="utf-8")
        cmd = [omsimulator, script.name]
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=300, env=env)


def _lines(text: str) -> list[str]:
    return [line.rstrip() for line in text.strip("\n").splitlines()]


@pytest.mark.parametrize("block", runnable_blocks(), ids=lambda b: b.id)
def test_runnable_block_runs_as_written(block, fmu_path, tmp_path):
    """The block run as the page says, from the root of a clone (`_clone_root`) in which the
    FMUs have been built; when the page shows its output, stdout is that output, line for line."""
    cwd = _clone_root(tmp_path)
    proc = _run_block(block, cwd)
    assert proc.returncode == 0, f"{block.id} failed:\n{proc.stdout}\n{proc.stderr}"
    if block.expected is not None:
        assert _lines(proc.stdout) == _lines(block.expected), f"{block.id} printed:\n{proc.stdout}"
    for figure in re.findall(r'savefig\("([^"]+)"', block.code):  # the figure the page says it writes
        png = cwd / figure
        assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", f"{block.id}: no {figure}"
        assert png.stat().st_size > 10_000, f"{block.id}: {figure} is nearly empty"


def _block_with(page: str, needle: str):
    found = [b for b in runnable_blocks() if b.page == page and needle in b.code]
    assert len(found) == 1, (page, needle, found)
    return found[0]


def _run_as_written(code: str, fmu_path, cwd):
    """The snippet saved as a file and run as the page says, from a directory that is not the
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


def test_fmpy_examples_run_from_any_directory_with_the_fmu_as_argument(fmu_path, tmp_path):
    """docs/using-fmpy.md: the examples take the FMU's path as their argument and run from any
    directory (`python3 release.py path/to/TramcarBrake.fmu`); the install line's pins are the
    suite's. (release.py stands for the others: the same two lines pick the FMU.)"""
    text = (REPO / "docs" / "using-fmpy.md").read_text(encoding="utf-8")
    assert "python3 -m pip install fmpy==0.3.32 matplotlib==3.11.2" in text
    pins = (REPO / "tests" / "python" / "requirements.txt").read_text()
    assert "fmpy==0.3.32" in pins and "matplotlib==3.11.2" in pins  # the install line's versions
    pick = 'fmu = sys.argv[1] if len(sys.argv) > 1 else "target/fmu/TramcarBrake.fmu"'
    scripts = [b for b in runnable_blocks() if b.page == "docs/using-fmpy.md"]
    assert len(scripts) == 3 and all(pick in b.code for b in scripts)
    block = _block_with("docs/using-fmpy.md", "input=hoist")
    proc = _run_as_written(block.code, fmu_path, tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert _lines(proc.stdout) == _lines(block.expected), proc.stdout
