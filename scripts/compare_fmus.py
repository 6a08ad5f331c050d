#!/usr/bin/env python3
"""Compare two builds of the FMUs to the last bit: the default scenario and the 5 x 5
mass/velocity grid of TramcarBrake.fmu (every output at every 10 ms), and the HoistRunaway
co-simulation of the fmpy master (examples/hoist_runaway.py, every recorded column).

    .venv/bin/python scripts/compare_fmus.py BEFORE_DIR AFTER_DIR

Each directory holds TramcarBrake.fmu and HoistRunaway.ssp (as target/fmu/ does). Used to
show that a refactoring changed no result; exits 1 at the first difference.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from fmpy import read_model_description, simulate_fmu

REPO = Path(__file__).resolve().parents[1]


def outputs(fmu: Path) -> list[str]:
    md = read_model_description(str(fmu))
    return [v.name for v in md.modelVariables if v.causality == "output"]


def run(fmu: Path, start_values: dict) -> np.ndarray:
    return simulate_fmu(
        str(fmu), stop_time=10.0, output_interval=0.01, start_values=start_values, output=outputs(fmu)
    )


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    if a.dtype.names != b.dtype.names or a.shape != b.shape:
        return False
    return all(
        np.array_equal(np.ascontiguousarray(a[n]).view(np.uint8), np.ascontiguousarray(b[n]).view(np.uint8))
        for n in a.dtype.names
    )


def main() -> int:
    before, after = (Path(p) for p in sys.argv[1:3])
    cases = [("default scenario", {})]
    cases += [
        (f"{m:.0f} kg, {v:.0f} m/s", {"tramcar.mass": m, "tramcar.initialVelocity": v})
        for m in (1000.0, 2000.0, 3000.0, 4000.0, 5000.0)
        for v in (3.0, 4.0, 5.0, 6.0, 7.0)
    ]
    for name, start in cases:
        a, b = run(before / "TramcarBrake.fmu", start), run(after / "TramcarBrake.fmu", start)
        if not same_bits(a, b):
            print(f"DIFFERENT: {name}")
            return 1
        print(f"identical: {name} ({len(a)} rows x {len(a.dtype.names)} columns)")
    with tempfile.TemporaryDirectory() as tmp:
        csvs = []
        for label, d in (("before", before), ("after", after)):
            csv = Path(tmp) / f"{label}.csv"
            subprocess.run(
                [sys.executable, str(REPO / "examples" / "hoist_runaway.py"), "--ssp", str(d / "HoistRunaway.ssp"),
                 "--csv", str(csv), "--png", str(Path(tmp) / f"{label}.png")],
                check=True, capture_output=True,
            )
            csvs.append(csv.read_text())
        if csvs[0] != csvs[1]:
            print("DIFFERENT: HoistRunaway (examples/hoist_runaway.py CSV)")
            return 1
        print(f"identical: HoistRunaway co-simulation ({csvs[0].count(chr(10))} CSV lines)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
