"""A machine with only a Rust toolchain builds every workspace member (issue 16, item 1).

The FMI 2.0 C types of `fmi-sys` are generated with bindgen, which needs libclang at build
time. `fmi-sys` is therefore only a dev-dependency (the layer checks its own C types against it
in its tests); no normal or build dependency of any workspace member may pull in bindgen,
clang-sys or fmi-sys.
"""

from __future__ import annotations

import shutil
import subprocess

import pytest

from helpers import REPO

FORBIDDEN = ("bindgen", "clang-sys", "fmi-sys")


def test_no_workspace_member_needs_libclang_to_build():
    cargo = shutil.which("cargo")
    if cargo is None:
        pytest.fail("cargo is not on PATH: the test command runs with the Rust toolchain", pytrace=False)
    tree = subprocess.run(
        [cargo, "tree", "--workspace", "--locked", "-e", "normal,build", "--prefix", "none"],
        cwd=REPO,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    crates = {line.split()[0] for line in tree.splitlines() if line.strip()}
    assert "tramcar_brake" in crates and "fmi-layer" in crates, "cargo tree listed the workspace"
    found = sorted(c for c in crates if c in FORBIDDEN)
    assert not found, f"normal/build dependencies that need libclang: {found}"
    # and the dev-dependency tree still has fmi-sys (the checks of the C types against it)
    dev = subprocess.run(
        [cargo, "tree", "--workspace", "--locked", "-e", "dev", "--prefix", "none", "-i", "fmi-sys"],
        cwd=REPO,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    assert "fmi-sys" in dev
