"""License files (issue 16): the repository's LICENSE-MIT and LICENSE-APACHE (the crates are
`MIT OR Apache-2.0`), and the same texts under documentation/licenses/ in each FMU, as the FMI
2.0 standard recommends, also in the copies inside HoistRunaway.ssp."""

from __future__ import annotations

import io
import re
import zipfile

import pytest

from helpers import REPO

FMU_DIR = REPO / "target" / "fmu"
LICENSES = {
    "documentation/licenses/LICENSE-MIT.txt": REPO / "LICENSE-MIT",
    "documentation/licenses/LICENSE-APACHE.txt": REPO / "LICENSE-APACHE",
}


def test_the_repository_has_both_license_files_of_its_declared_license():
    cargo = (REPO / "Cargo.toml").read_text()
    assert re.search(r'^license = "MIT OR Apache-2.0"$', cargo, re.M)
    mit = (REPO / "LICENSE-MIT").read_text()
    apache = (REPO / "LICENSE-APACHE").read_text()
    assert mit.startswith("MIT License\n") and "Permission is hereby granted, free of charge" in mit
    assert "Apache License" in apache and "Version 2.0, January 2004" in apache
    assert "END OF TERMS AND CONDITIONS" in apache


def _fmus():
    fmus = {}
    for name in ("TramcarBrake.fmu", "HoistWinch.fmu"):
        path = FMU_DIR / name
        if not path.is_file():
            pytest.fail(f"{path} does not exist: build it with `cargo run --release -p fmu -- --no-run` "
                        "and `cargo run --release -p hoist --bin package-ssp`", pytrace=False)
        fmus[name] = path.read_bytes()
    ssp = FMU_DIR / "HoistRunaway.ssp"
    if not ssp.is_file():
        pytest.fail(f"{ssp} does not exist: build it with `cargo run --release -p hoist --bin package-ssp`",
                    pytrace=False)
    with zipfile.ZipFile(ssp) as z:
        for name in ("TramcarBrake.fmu", "HoistWinch.fmu"):
            fmus[f"HoistRunaway.ssp:resources/{name}"] = z.read(f"resources/{name}")
    return fmus


@pytest.mark.parametrize("fmu", ["TramcarBrake.fmu", "HoistWinch.fmu", "HoistRunaway.ssp:resources/TramcarBrake.fmu",
                                 "HoistRunaway.ssp:resources/HoistWinch.fmu"])
def test_each_fmu_carries_the_license_texts(fmu):
    data = _fmus()[fmu]
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        names = set(z.namelist())
        for member, source in LICENSES.items():
            assert member in names, f"{fmu} has no {member}: {sorted(names)}"
            assert z.read(member) == source.read_bytes(), f"{fmu}:{member} is not {source.name}"
