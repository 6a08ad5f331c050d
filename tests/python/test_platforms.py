"""The binaries of every platform in TramcarBrake.fmu and HoistWinch.fmu (issue 13).

`cargo run --release -p fmu -- --platforms all` (and the same for the hoist packagers) packs
`binaries/win64/*.dll` and `binaries/darwin64/*.dylib` beside `binaries/linux64/*.so`;
scripts/test.sh does it for the platforms whose tools scripts/platforms-setup.sh found
(target/platforms/status). A platform that is not in the FMU is SKIPPED here with the reason
from that file, never passed; the linux64 tests never depend on the others.

- every binary exports exactly the FMI 2.0 functions (nm, mingw objdump -p, llvm-objdump
  --macho --exports-trie for each slice of the universal dylib);
- the DLL imports only Windows system DLLs that Windows 10 has, no MinGW runtime DLL;
- the dylib is universal (x86_64 + arm64), links only libSystem, and needs macOS 10.12 / 11.0;
- under wine, the C master tests/valgrind/driver.c (built with mingw) gives over the DLL exactly
  the output of the same C master over the linux64 binary: the 100-instance run (result bits,
  every log line) and the DefaultExperiment (every output at every point, bit for bit, which is
  also the reference result extra/TramcarBrake_ref.csv);
- `fmpy validate` and `fmutool -check` find nothing in the multi-platform FMUs.
darwin64 is built and checked, never run: nothing here runs a Mach-O file.

FMI 3.0 (target/fmu/fmi3/*.fmu, written by the same packagers): the same binaries in the FMI 3.0
platform-tuple folders, binaries/x86_64-linux, x86_64-windows, and the universal dylib twice, in
x86_64-darwin and aarch64-darwin. The same checks run over them (exports, imports, slices,
`fmpy validate`, `fmutool -check`), plus: each FMI 3.0 binary is the FMI 2.0 FMU's binary byte
for byte, and under wine the C master tests/wine/scenario3.c runs the DefaultExperiment through
the FMI 3.0 Co-Simulation functions of the DLL (plain steps, and with Event Mode and early
return) with the output of the same master over the x86_64-linux binary, bit for bit, which is
also the reference result extra/TramcarBrake_ref.csv. (fmpy itself is not run under wine: that
needs a Windows Python; .github/workflows/platforms.yml runs fmpy on native Windows.)
"""

from __future__ import annotations

import csv
import io
import os
import re
import shutil
import struct
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from helpers import REPO

TARGET = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
if not TARGET.is_absolute():
    TARGET = REPO / TARGET
FMUS = {
    "TramcarBrake": TARGET / "fmu" / "TramcarBrake.fmu",
    "HoistWinch": TARGET / "fmu" / "HoistWinch.fmu",
}
EXTENSIONS = {"linux64": "so", "win64": "dll", "darwin64": "dylib"}
# FMI 3.0: the same models, the same binaries, in the platform-tuple folders of FMI 3.0; the
# universal dylib is in both macOS folders.
FMUS3 = {
    "TramcarBrake": TARGET / "fmu" / "fmi3" / "TramcarBrake.fmu",
    "HoistWinch": TARGET / "fmu" / "fmi3" / "HoistWinch.fmu",
}
FMI3_FOLDERS = {"linux64": ["x86_64-linux"], "win64": ["x86_64-windows"], "darwin64": ["x86_64-darwin", "aarch64-darwin"]}
# the FMI versions each binary check runs for: the FMU of target/fmu/ and that of target/fmu/fmi3/
FMI_VERSIONS = pytest.mark.parametrize("fmi", [2, 3], ids=["fmi2", "fmi3"])
BUILD3 = "cargo run --release -p fmu -- --no-run --platforms all` and `cargo run --release -p hoist --bin package-fmu -- --platforms all"
WINE = os.environ.get("WINE", "/usr/lib/wine/wine64")
MINGW_GCC = "x86_64-w64-mingw32-gcc"
MINGW_OBJDUMP = "x86_64-w64-mingw32-objdump"
LLVM_OBJDUMP = "llvm-objdump-14"
LLVM_LIPO = "llvm-lipo-14"
BUILD = "scripts/platforms-setup.sh (as root), then `cargo run --release -p fmu -- --platforms all`"

# FMI 2.0: the functions of both interfaces (fmi2Functions.h), 44 in all.
FMI2_FUNCTIONS = sorted(
    """fmi2GetTypesPlatform fmi2GetVersion fmi2SetDebugLogging fmi2Instantiate fmi2FreeInstance
    fmi2SetupExperiment fmi2EnterInitializationMode fmi2ExitInitializationMode fmi2Terminate
    fmi2Reset fmi2GetReal fmi2GetInteger fmi2GetBoolean fmi2GetString fmi2SetReal fmi2SetInteger
    fmi2SetBoolean fmi2SetString fmi2GetFMUstate fmi2SetFMUstate fmi2FreeFMUstate
    fmi2SerializedFMUstateSize fmi2SerializeFMUstate fmi2DeSerializeFMUstate
    fmi2GetDirectionalDerivative fmi2EnterEventMode fmi2NewDiscreteStates
    fmi2EnterContinuousTimeMode fmi2CompletedIntegratorStep fmi2SetTime
    fmi2SetContinuousStates fmi2GetDerivatives fmi2GetEventIndicators fmi2GetContinuousStates
    fmi2GetNominalsOfContinuousStates fmi2SetRealInputDerivatives fmi2GetRealOutputDerivatives
    fmi2DoStep fmi2CancelStep fmi2GetStatus fmi2GetRealStatus fmi2GetIntegerStatus
    fmi2GetBooleanStatus fmi2GetStringStatus""".split()
)

# What the DLLs may import: Windows system DLLs, all present on Windows 10 (bcryptprimitives'
# ProcessPrng and the synchronization API set's WaitOnAddress are the newest: Windows 10 and 8).
WINDOWS_SYSTEM_DLLS = {
    "kernel32.dll",
    "ntdll.dll",
    "msvcrt.dll",
    "userenv.dll",
    "ws2_32.dll",
    "bcryptprimitives.dll",
    "api-ms-win-core-synch-l1-2-0.dll",
}
MINGW_RUNTIME = re.compile(r"^(libgcc|libwinpthread|libstdc\+\+|libssp|libatomic)", re.I)


def _status() -> dict[str, str | None]:
    """target/platforms/status: part -> None when set up, else the reason it was skipped."""
    path = TARGET / "platforms" / "status"
    parts: dict[str, str | None] = {}
    if path.is_file():
        for line in path.read_text().splitlines():
            name, _, rest = line.partition(" ")
            parts[name] = None if rest == "ok" else rest.removeprefix("SKIPPED ").strip()
    return parts


def _skip_reason(part: str) -> str:
    reason = _status().get(part, "not looked at: run scripts/platforms-setup.sh")
    return f"{part} SKIPPED: {reason}" if reason else f"{part} was set up but not built ({BUILD})"


def _fmu(model: str, fmi: int = 2) -> Path:
    path = (FMUS if fmi == 2 else FMUS3)[model]
    if not path.is_file():
        how = "scripts/test.sh builds it" if fmi == 2 else f"`{BUILD3}` write it"
        pytest.fail(f"{path} does not exist ({how})", pytrace=False)
    return path


def _label(fmu: Path, fmi: int) -> str:
    return fmu.name if fmi == 2 else f"fmi3/{fmu.name}"


def _members(model: str, platform: str, fmi: int) -> list[str]:
    """The archive members of the model's binary for `platform` (FMI 2.0 platform names)."""
    folders = [platform] if fmi == 2 else FMI3_FOLDERS[platform]
    return [f"binaries/{folder}/{model}.{EXTENSIONS[platform]}" for folder in folders]


def _binary(model: str, platform: str, tmp_path: Path, fmi: int = 2) -> Path:
    """The model's binary for `platform`, extracted to tmp_path; skipped when not in the FMU.
    FMI 3.0: the universal dylib must be in both macOS folders, the same file."""
    fmu = _fmu(model, fmi)
    members = _members(model, platform, fmi)
    with zipfile.ZipFile(fmu) as z:
        present = [m for m in members if m in z.namelist()]
        if not present:
            pytest.skip(f"{_label(fmu, fmi)} has no {' or '.join(members)}: {_skip_reason(platform)}")
        assert present == members, f"{fmu}: {present} without {sorted(set(members) - set(present))}"
        data = [z.read(m) for m in members]
    assert all(d == data[0] for d in data), f"{fmu}: {members} are not the same file"
    path = tmp_path / f"{model}.{EXTENSIONS[platform]}"
    path.write_bytes(data[0])
    return path


def _tool(name: str, part: str) -> str:
    found = shutil.which(name)
    if not found:
        pytest.skip(f"{name} not found ({_skip_reason(part)})")
    return found


def _run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=600, **kw)
    assert proc.returncode == 0, f"{cmd} exited {proc.returncode}:\n{proc.stdout}\n{proc.stderr}"
    return proc


# The 75 functions of the FMI 3.0 headers: one binary exports both standards (docs/fmi3.md).
FMI3_FUNCTIONS = [
    line
    for line in (REPO / "tests" / "fmi3_functions.txt").read_text(encoding="utf-8").splitlines()
    if line and not line.startswith("#")
]
assert len(FMI3_FUNCTIONS) == 75


def _expected_exports(model: str, tmp_path: Path, fmi: int = 2) -> list[str]:
    """TramcarBrake: the 44 FMI 2.0 and the 75 FMI 3.0 functions. HoistWinch (Co-Simulation
    only): what its linux64 binary exports, which must be FMI 2.0 and FMI 3.0 functions only."""
    if model == "TramcarBrake":
        return sorted(FMI2_FUNCTIONS + FMI3_FUNCTIONS)
    (tmp_path / "linux").mkdir(exist_ok=True)
    names = _elf_exports(_binary(model, "linux64", tmp_path / "linux", fmi))
    allowed = set(FMI2_FUNCTIONS) | set(FMI3_FUNCTIONS)
    assert set(names) <= allowed, set(names) - allowed
    return names


def _elf_exports(path: Path) -> list[str]:
    out = _run([_tool("nm", "linux64"), "-D", "--defined-only", path]).stdout
    return sorted(line.split()[-1] for line in out.splitlines() if line.strip())


def _pe_exports_and_imports(path: Path) -> tuple[list[str], list[str]]:
    out = _run([_tool(MINGW_OBJDUMP, "win64"), "-p", path]).stdout
    imports = re.findall(r"^\s*DLL Name: (\S+)", out, re.M)
    table = out.split("[Ordinal/Name Pointer] Table", 1)
    assert len(table) == 2, f"no export table in {path}:\n{out}"
    exports = re.findall(r"^\s*\[\s*\d+\]\s+(\S+)\s*$", table[1].split("\n\n", 1)[0], re.M)
    return sorted(exports), imports


def _macho(args: list[str], path: Path) -> str:
    return _run([_tool(LLVM_OBJDUMP, "darwin64"), "--macho", *args, path]).stdout


@pytest.fixture(scope="module")
def work(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("platforms")


# The binary checks use Debian's tools (binutils, mingw, LLVM 14, wine): on Linux only. On the
# native Windows and macOS runners (.github/workflows/platforms.yml) the other test modules
# run the binaries themselves through fmpy.
debian_tools = pytest.mark.skipif(
    sys.platform != "linux", reason="the binary checks use Debian's tools: on Linux only"
)


@debian_tools
@FMI_VERSIONS
@pytest.mark.parametrize("model", FMUS)
def test_linux64_exports_exactly_the_fmi_functions_and_needs_glibc_2_34(model, fmi, tmp_path):
    path = _binary(model, "linux64", tmp_path, fmi)
    assert _elf_exports(path) == _expected_exports(model, tmp_path, fmi)
    # the platform table of docs/platforms.md: glibc 2.34 or later (the newest symbol version imported)
    versions = re.findall(r"GLIBC_(\d+)\.(\d+)", _run([_tool("objdump", "linux64"), "-T", path]).stdout)
    assert max((int(a), int(b)) for a, b in versions) <= (2, 34), sorted(set(versions))


@debian_tools
@FMI_VERSIONS
@pytest.mark.parametrize("model", FMUS)
def test_win64_exports_exactly_the_fmi_functions_and_needs_no_mingw_runtime(model, fmi, tmp_path):
    dll = _binary(model, "win64", tmp_path, fmi)
    exports, imports = _pe_exports_and_imports(dll)
    assert exports == _expected_exports(model, tmp_path, fmi)
    assert not [d for d in imports if MINGW_RUNTIME.match(d)], f"MinGW runtime DLLs imported: {imports}"
    assert {d.lower() for d in imports} <= WINDOWS_SYSTEM_DLLS, (
        f"imports beyond the Windows system DLLs known to be on Windows 10: {imports} "
        "(check them, then update WINDOWS_SYSTEM_DLLS and the platform table of docs/platforms.md)"
    )


@debian_tools
@FMI_VERSIONS
@pytest.mark.parametrize("model", FMUS)
def test_darwin64_is_universal_links_only_libsystem_and_exports_exactly_the_fmi_functions(model, fmi, tmp_path):
    dylib = _binary(model, "darwin64", tmp_path, fmi)  # FMI 3.0: x86_64-darwin = aarch64-darwin
    archs = _run([_tool(LLVM_LIPO, "darwin64"), "-archs", dylib]).stdout.split()
    assert sorted(archs) == ["arm64", "x86_64"], archs
    expected = _expected_exports(model, tmp_path, fmi)
    minimum = {"x86_64": "10.12", "arm64": "11.0"}
    for arch in archs:
        trie = _macho(["--arch", arch, "--exports-trie"], dylib)
        exports = sorted(m.removeprefix("_") for m in re.findall(r"^0x[0-9A-Fa-f]+\s+(\S+)", trie, re.M))
        assert exports == expected, f"{arch}: {exports}"
        used = _macho(["--arch", arch, "--dylibs-used"], dylib).splitlines()[1:]
        libs = [line.split(" (")[0].strip() for line in used if line.strip()]
        assert libs == [f"@rpath/{model}.dylib", "/usr/lib/libSystem.B.dylib"], f"{arch}: {libs}"
        headers = _macho(["--arch", arch, "--private-headers"], dylib)
        versions = re.findall(r"(?:minos|cmd LC_VERSION_MIN_MACOSX\n\s+cmdsize \d+\n\s+version) (\S+)", headers)
        assert versions == [minimum[arch]], f"{arch}: minimum macOS {versions}"


@pytest.mark.parametrize("platform", EXTENSIONS)
@pytest.mark.parametrize("model", FMUS)
def test_fmi3_fmu_carries_the_fmi2_fmus_binary(model, platform, tmp_path):
    """One binary, both standards (docs/fmi3.md): the FMI 3.0 FMU's binary of each platform
    is the FMI 2.0 FMU's, byte for byte (so the checks above hold for both; and an FMI 3.0 FMU
    with a platform the FMI 2.0 one lacks, or the other way round, is a stale build)."""
    (tmp_path / "2").mkdir()
    (tmp_path / "3").mkdir()
    with zipfile.ZipFile(_fmu(model)) as z2, zipfile.ZipFile(_fmu(model, 3)) as z3:
        in2 = _members(model, platform, 2)[0] in z2.namelist()
        in3 = [m in z3.namelist() for m in _members(model, platform, 3)]
    assert [in2] * len(in3) == in3, (
        f"{platform}: in {model}.fmu {in2}, in fmi3/{model}.fmu {in3}: build both with the same "
        f"--platforms (`{BUILD3}`)"
    )
    fmi2 = _binary(model, platform, tmp_path / "2")
    fmi3 = _binary(model, platform, tmp_path / "3", 3)
    assert fmi3.read_bytes() == fmi2.read_bytes(), f"{platform}: the FMI 3.0 binary is not the FMI 2.0 one"


# ---- win64 under wine: the C master over the DLL and over the linux64 binary


@pytest.fixture(scope="module")
def wine_masters(work) -> dict[str, Path]:
    """driver (native), driver.exe and the test-only ProcessPrng stub (mingw), in `work`."""
    with zipfile.ZipFile(_fmu("TramcarBrake")) as z:
        if "binaries/win64/TramcarBrake.dll" not in z.namelist():
            pytest.skip(f"TramcarBrake.fmu has no win64 binary: {_skip_reason('win64')}")
    if not (os.access(WINE, os.X_OK) and shutil.which(MINGW_GCC)):
        pytest.skip(f"{WINE} or {MINGW_GCC} missing: {_skip_reason('win64-wine')}")
    driver = REPO / "tests" / "valgrind" / "driver.c"
    flags = ["-std=c11", "-Wall", "-Wextra", "-Werror", "-O1"]
    _run(["cc", *flags, "-o", work / "driver", driver, "-ldl", "-lm"])
    _run([MINGW_GCC, *flags, "-o", work / "driver.exe", driver])
    stub = REPO / "tests" / "wine"
    _run([MINGW_GCC, "-O1", "-Wall", "-Wextra", "-Werror", "-shared", "-o", work / "bcryptprimitives.dll",
          stub / "bcryptprimitives.c", stub / "bcryptprimitives.def", "-lbcrypt"])
    _binary("TramcarBrake", "win64", work)
    _binary("TramcarBrake", "linux64", work)
    return {"native": work / "driver", "exe": work / "driver.exe", "dll": work / "TramcarBrake.dll",
            "so": work / "TramcarBrake.so"}


def _guid() -> str:
    with zipfile.ZipFile(_fmu("TramcarBrake")) as z:
        xml = z.read("modelDescription.xml").decode()
    return re.search(r'guid="([^"]+)"', xml).group(1)


def _wine_env() -> dict[str, str]:
    env = dict(os.environ, WINEDEBUG="-all", DRIVER_VERBOSE="1")
    env["WINEPREFIX"] = str(TARGET / "platforms" / "wine")
    return env


def _both(masters: dict[str, Path], *args: str) -> tuple[subprocess.CompletedProcess, subprocess.CompletedProcess]:
    env = _wine_env()
    native = _run([masters["native"], masters["so"], _guid(), *args], env=env)
    wine = _run([WINE, masters["exe"], masters["dll"], _guid(), *args], env=env, cwd=masters["exe"].parent)
    return native, wine


def _lines(text: str) -> list[str]:
    """The lines of a program's output; under wine without its own messages ("wine: created the
    configuration directory ..." on the first run in a new WINEPREFIX)."""
    return [line for line in text.replace("\r\n", "\n").splitlines() if not line.startswith("wine: ")]


@debian_tools
def test_win64_c_master_under_wine_matches_linux_bit_for_bit(wine_masters):
    native, wine = _both(wine_masters)
    summary = _lines(native.stdout)
    assert len(summary) == 1 and "0 failures" in summary[0], native.stdout
    assert _lines(wine.stdout) == summary
    logged = int(re.search(r"(\d+) messages logged", summary[0]).group(1))
    assert len(_lines(native.stderr)) == logged > 1000

    # FMU-state handles are addresses (0x...): they differ from run to run, on Linux too
    def masked(text: str) -> list[str]:
        return [re.sub(r"0x[0-9a-fA-F]+", "0x_", line) for line in _lines(text)]

    assert masked(wine.stderr) == masked(native.stderr), "the log lines differ under wine"
    print(summary[0])


@debian_tools
def test_win64_default_scenario_under_wine_matches_linux_and_the_reference(wine_masters):
    """The DefaultExperiment: 1001 points x 17 outputs, bit for bit. (The physics takes sin, cos,
    exp and atan2 from the pure-Rust libm crate, not from the platform's C library, whose last
    bits differ: msvcrt once gave the car velocity at t = 2.04 s 1 ulp apart.)"""
    native, wine = _both(wine_masters, "scenario")
    rows = _lines(native.stdout)
    assert rows[-1].startswith("driver: scenario") and "0 failures" in rows[-1], rows[-1]
    wine_rows = _lines(wine.stdout)
    assert len(wine_rows) == len(rows), wine_rows[-1]
    apart = [
        (native_row, wine_row) for native_row, wine_row in zip(rows, wine_rows) if native_row != wine_row
    ]
    assert not apart, f"{len(apart)} of {len(rows)} rows differ, first: {apart[0]}"
    print(rows[-1], f"; all {17 * (len(rows) - 1)} values bit-identical")
    # and the reference result the packager computed through the linux64 binary (Rust importer)
    with zipfile.ZipFile(_fmu("TramcarBrake")) as z:
        reference = list(csv.reader(io.StringIO(z.read("extra/TramcarBrake_ref.csv").decode())))[1:]
    assert len(reference) == len(rows) - 1 == 1001
    for ref, row in zip(reference, rows):
        cells = row.split(",")
        bits = [struct.unpack(">d", bytes.fromhex(c))[0] if len(c) == 16 else float(c) for c in cells]
        assert bits == [float(x) for x in ref], f"t = {ref[0]}"


# ---- FMI 3.0 win64 under wine: tests/wine/scenario3.c over the DLL and the x86_64-linux binary


@pytest.fixture(scope="module")
def wine_masters3(work) -> dict[str, Path]:
    """scenario3 (native), scenario3.exe and the ProcessPrng stub (mingw), and the FMI 3.0
    FMU's x86_64-windows and x86_64-linux binaries, in `work`/fmi3."""
    fmu = _fmu("TramcarBrake", 3)
    with zipfile.ZipFile(fmu) as z:
        if "binaries/x86_64-windows/TramcarBrake.dll" not in z.namelist():
            pytest.skip(f"fmi3/TramcarBrake.fmu has no x86_64-windows binary: {_skip_reason('win64')}")
    if not (os.access(WINE, os.X_OK) and shutil.which(MINGW_GCC)):
        pytest.skip(f"{WINE} or {MINGW_GCC} missing: {_skip_reason('win64-wine')}")
    d = work / "fmi3"
    d.mkdir(exist_ok=True)
    master = REPO / "tests" / "wine" / "scenario3.c"
    flags = ["-std=c11", "-Wall", "-Wextra", "-Werror", "-O1"]
    _run(["cc", *flags, "-o", d / "scenario3", master, "-ldl"])
    _run([MINGW_GCC, *flags, "-o", d / "scenario3.exe", master])
    stub = REPO / "tests" / "wine"
    _run([MINGW_GCC, "-O1", "-Wall", "-Wextra", "-Werror", "-shared", "-o", d / "bcryptprimitives.dll",
          stub / "bcryptprimitives.c", stub / "bcryptprimitives.def", "-lbcrypt"])
    _binary("TramcarBrake", "win64", d, 3)
    _binary("TramcarBrake", "linux64", d, 3)
    with zipfile.ZipFile(fmu) as z:
        token = re.search(r'instantiationToken="([^"]+)"', z.read("modelDescription.xml").decode()).group(1)
    return {"native": d / "scenario3", "exe": d / "scenario3.exe", "dll": d / "TramcarBrake.dll",
            "so": d / "TramcarBrake.so", "token": token}


def _both3(masters: dict, *args: str) -> tuple[list[str], list[str]]:
    env = _wine_env()
    native = _run([masters["native"], masters["so"], masters["token"], *args], env=env)
    wine = _run([WINE, masters["exe"], masters["dll"], masters["token"], *args], env=env,
                cwd=masters["exe"].parent)
    return _lines(native.stdout), _lines(wine.stdout)


@debian_tools
def test_fmi3_win64_default_scenario_under_wine_matches_linux_and_the_reference(wine_masters3):
    """The DefaultExperiment through fmi3InstantiateCoSimulation / fmi3DoStep (no Event Mode,
    no early return) of the DLL under wine: 1001 points x 17 outputs, bit for bit those of the
    x86_64-linux binary, which are the FMI 2.0 reference result extra/TramcarBrake_ref.csv."""
    rows, wine_rows = _both3(wine_masters3)
    assert rows[-1].startswith("scenario3: plain steps") and rows[-1].endswith(" 0 failures"), rows[-1]
    assert len(wine_rows) == len(rows) == 1002, wine_rows[-1:]
    apart = [(a, b) for a, b in zip(rows, wine_rows) if a != b]
    assert not apart, f"{len(apart)} of {len(rows)} rows differ, first: {apart[0]}"
    print(rows[-1], f"; all {17 * (len(rows) - 1)} values bit-identical")
    with zipfile.ZipFile(_fmu("TramcarBrake", 3)) as z:
        reference = list(csv.reader(io.StringIO(z.read("extra/TramcarBrake_ref.csv").decode())))[1:]
    assert len(reference) == len(rows) - 1
    for ref, row in zip(reference, rows):
        cells = row.split(",")
        values = [struct.unpack(">d", bytes.fromhex(c))[0] if len(c) == 16 else float(c) for c in cells]
        assert values == [float(x) for x in ref], f"t = {ref[0]}"


@debian_tools
def test_fmi3_win64_early_return_under_wine_matches_linux(wine_masters3):
    """The same run with eventModeUsed and earlyReturnAllowed: the steps return at the same
    model events (lastSuccessfulTime bit for bit), each handled in Event Mode, and every output
    at every communication point is the x86_64-linux binary's, bit for bit; the braking
    distance is the plain run's."""
    rows, wine_rows = _both3(wine_masters3, "early")
    assert rows[-1].startswith("scenario3: early return") and rows[-1].endswith(" 0 failures"), rows[-1]
    returns = [r for r in rows if r.startswith("early ")]
    assert returns, rows[-1]
    assert int(re.search(r"(\d+) early returns", rows[-1]).group(1)) == len(returns)
    apart = [(a, b) for a, b in zip(rows, wine_rows) if a != b]
    assert len(wine_rows) == len(rows) and not apart, f"{len(apart)} rows differ, first: {apart[:1]}"
    distance = re.search(r"braking distance (\w+)", rows[-1]).group(1)
    with zipfile.ZipFile(_fmu("TramcarBrake", 3)) as z:
        reference = list(csv.reader(io.StringIO(z.read("extra/TramcarBrake_ref.csv").decode())))
    final = float(reference[-1][reference[0].index("brakingDistance")])
    assert struct.unpack(">d", bytes.fromhex(distance))[0] == final
    print(rows[-1], "; early returns at", [struct.unpack(">d", bytes.fromhex(r.split()[1]))[0] for r in returns])


# ---- fmpy validate and fmutool -check over the multi-platform FMUs


def _multi_platform(model: str, fmi: int = 2) -> Path:
    path = _fmu(model, fmi)
    with zipfile.ZipFile(path) as z:
        platforms = sorted({n.split("/")[1] for n in z.namelist() if n.startswith("binaries/")})
    if platforms == (["linux64"] if fmi == 2 else ["x86_64-linux"]):
        reasons = "; ".join(_skip_reason(p) for p in ("win64", "darwin64"))
        pytest.skip(f"{_label(path, fmi)} carries {platforms[0]} only: {reasons}")
    return path


@FMI_VERSIONS
@pytest.mark.parametrize("model", FMUS)
def test_multi_platform_fmu_passes_fmpy_validate(model, fmi):
    from fmpy.validation import validate_fmu

    problems = validate_fmu(str(_multi_platform(model, fmi)))
    assert problems == [], "\n".join(problems)


@FMI_VERSIONS
@pytest.mark.parametrize("model", FMUS)
def test_multi_platform_fmu_passes_fmutool_check(model, fmi):
    fmutool = Path(sys.executable).with_name("fmutool")
    cmd = [str(fmutool)] if fmutool.exists() else [sys.executable, "-m", "fmu_manipulation_toolbox.cli.fmutool"]
    proc = subprocess.run(cmd + ["-input", str(_multi_platform(model, fmi)), "-check"],
                          capture_output=True, text=True, timeout=120)
    output = re.sub(r"\x1b\[[0-9;]*m", "", proc.stdout + proc.stderr)
    errors = [line for line in output.splitlines() if re.match(r"\s*(ERROR|CRITICAL)\b", line)]
    assert proc.returncode == 0 and errors == [], output
    assert f"compliant with FMI-{fmi}.0" in output, output


@FMI_VERSIONS
@pytest.mark.parametrize("model", FMUS)
def test_documentation_lists_the_platforms_packed(model, fmi):
    with zipfile.ZipFile(_fmu(model, fmi)) as z:
        names = z.namelist()
        html = z.read("documentation/index.html").decode()
    for platform in EXTENSIONS:
        for member in _members(model, platform, fmi):
            assert (member in html) == (member in names), f"{member}: in the FMU {member in names}"
