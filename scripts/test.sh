#!/usr/bin/env bash
# The one test command: Rust lints and tests, the FMU build, and the pytest suite over the built FMU.
#
#   scripts/test.sh
#
# Creates (or updates) the Python environment .venv with the pinned versions of
# tests/python/requirements.txt (and study/requirements.txt), then runs, stopping at the first
# failure:
#   actionlint .github/workflows/*.yml   (the native Windows/macOS workflow; actionlint from
#                    the PyPI wheel pinned in tests/python/requirements.txt)
#   cargo fmt --all -- --check
#   cargo clippy --workspace --all-targets -- -D warnings
#   cargo test --workspace
#   scripts/fuzz.sh 30  (the fuzz targets of fuzz/, built once with AddressSanitizer in
#                    target/fuzz: the committed corpus and every past crash input replayed,
#                    then each target fuzzed for 30 s; docs/fuzzing.md)
#   cargo bench --workspace --no-run
#   cargo run --release -p fmu -- --no-run --check-docs
#                    (writes target/fmu/TramcarBrake.fmu; fails if docs/variables.md's table
#                     is not the generated one: refresh it with `-- --no-run --docs`)
#   valgrind --leak-check=full --error-exitcode=1 over tests/valgrind/driver.c, a C master that
#                    drives 100 instances of the FMU's binary (needs cc and valgrind), and
#                    tests/valgrind/driver3.c, its FMI 3.0 twin over the FMI 3.0 FMU's binary
#   platforms: scripts/platforms-setup.sh --no-install (what .ci/run, as root, installed), then
#                    the packagers again with `--platforms linux64,win64,darwin64` (those set
#                    up): TramcarBrake.fmu and HoistWinch.fmu with every binary; and the C-ABI
#                    tests built for aarch64-unknown-linux-gnu, run under qemu-aarch64
#   pytest tests/python -q -rs   (test_platforms.py: exports, imports, wine runs of each binary)
#   a summary of the platforms: passed, or SKIPPED with the reason
# Exits non-zero on any failure; a platform whose tools are missing is SKIPPED, not failed.
# First it checks every prerequisite (Debian packages, rustfmt, clippy) at once: installs the
# missing ones when run as root, else stops printing the command that installs them.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
ROOT=$(pwd)
PYTHON=${PYTHON:-python3}
VENV="$ROOT/.venv"
# The suite's pins, plus those of study/ (whose tests live in tests/python/test_study.py).
REQUIREMENTS=("$ROOT/tests/python/requirements.txt")
if [[ -f "$ROOT/study/requirements.txt" ]]; then REQUIREMENTS+=("$ROOT/study/requirements.txt"); fi

step() { printf '\n==> %s\n' "$*"; }

# ---- Prerequisites, all checked before anything runs: Debian packages libclang-dev (bindgen in
# fmi-sys, a dev-dependency), libtbb12 (libcosim), valgrind, python3-venv, a C compiler (the
# valgrind driver) and a C++ compiler (libFuzzer, the fuzz step); rustfmt and clippy. As root
# they are installed (apt-get, rustup); otherwise the script stops at once with the one
# command that installs them.
prerequisites() {
    apt=() rust=()
    for pkg in libclang-dev libtbb12; do
        dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q 'install ok installed' || apt+=("$pkg")
    done
    command -v valgrind >/dev/null || apt+=(valgrind)
    command -v cc >/dev/null || apt+=(gcc libc6-dev)
    # libfuzzer-sys compiles libFuzzer's C++ sources (the fuzz step below)
    command -v c++ >/dev/null || apt+=(g++)
    "$PYTHON" -c 'import venv, ensurepip' >/dev/null 2>&1 || apt+=(python3-venv)
    cargo fmt --version >/dev/null 2>&1 || rust+=(rustfmt)
    cargo clippy --version >/dev/null 2>&1 || rust+=(clippy)
}
prerequisites
if ((${#apt[@]} + ${#rust[@]})); then
    apt_cmd="apt-get update && apt-get install -y --no-install-recommends ${apt[*]}"
    if [[ $(id -u) -ne 0 ]]; then apt_cmd="sudo sh -c '$apt_cmd'"; fi
    install=()
    ((${#apt[@]})) && install+=("$apt_cmd")
    ((${#rust[@]})) && install+=("rustup component add ${rust[*]}")
    cmd=$(printf ' && %s' "${install[@]}")
    cmd=${cmd# && }
    if [[ $(id -u) -ne 0 ]]; then
        echo "missing prerequisites: $(echo "${apt[*]} ${rust[*]}"); install them with:" >&2
        echo "  $cmd" >&2
        exit 1
    fi
    step "installing the missing prerequisites: $cmd"
    DEBIAN_FRONTEND=noninteractive bash -c "$cmd"
    prerequisites
    if ((${#apt[@]} + ${#rust[@]})); then
        echo "still missing after the installation: $(echo "${apt[*]} ${rust[*]}")" >&2
        exit 1
    fi
fi

# ---- Python environment (pinned; reinstalled only when a requirements file changes)
if [[ ! -x "$VENV/bin/python" ]] || ! "$VENV/bin/python" -c 'import sys' >/dev/null 2>&1; then
    step "creating $VENV"
    rm -rf "$VENV"
    "$PYTHON" -m venv "$VENV"
fi
stamp="$VENV/.requirements.sha256"
want=$(cat "${REQUIREMENTS[@]}" | sha256sum | cut -d' ' -f1)
if [[ ! -f "$stamp" || "$(cat "$stamp")" != "$want" ]]; then
    step "installing ${REQUIREMENTS[*]#"$ROOT/"} into .venv"
    args=()
    for r in "${REQUIREMENTS[@]}"; do args+=(-r "$r"); done
    "$VENV/bin/python" -m pip install --disable-pip-version-check --no-input -q "${args[@]}"
    "$VENV/bin/python" -m pip check
    echo "$want" >"$stamp"
fi

# ---- the workflow of the native Windows and macOS runners (it cannot run here: linted only)
step "actionlint .github/workflows/*.yml"
"$VENV/bin/actionlint" .github/workflows/*.yml

# ---- Rust
step "cargo fmt --all -- --check"
cargo fmt --all -- --check
step "cargo clippy --workspace --all-targets -- -D warnings"
cargo clippy --workspace --all-targets -- -D warnings
step "cargo test --workspace"
cargo test --workspace
step "fuzz: scripts/fuzz.sh 30 (build fuzz/ with ASan in target/fuzz, replay the committed corpus and regressions, fuzz each target 30 s)"
scripts/fuzz.sh 30
step "cargo bench --no-run (the benches compile; timings are never asserted)"
cargo bench --workspace --no-run
step "cargo run --release -p fmu -- --no-run --check-docs"
cargo run --release -p fmu -- --no-run --check-docs
test -f target/fmu/TramcarBrake.fmu || { echo "target/fmu/TramcarBrake.fmu was not written" >&2; exit 1; }
step "cargo run --release -p hoist --bin package-ssp (HoistWinch.fmu and HoistRunaway.ssp)"
cargo run --release -p hoist --bin package-ssp
test -f target/fmu/HoistRunaway.ssp || { echo "target/fmu/HoistRunaway.ssp was not written" >&2; exit 1; }

# ---- valgrind memcheck: a C master over the binary inside the FMU
step "valgrind memcheck: tests/valgrind/driver.c, 100 instances of the FMU's binary"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cc -std=c11 -Wall -Wextra -Werror -O1 -g -o "$work/driver" tests/valgrind/driver.c -ldl -lm
"$VENV/bin/python" -c 'import sys, zipfile; open(sys.argv[2], "wb").write(zipfile.ZipFile(sys.argv[1]).read("binaries/linux64/TramcarBrake.so"))' \
    target/fmu/TramcarBrake.fmu "$work/TramcarBrake.so"
guid=$(grep -o 'guid="[^"]*"' target/fmu/modelDescription.xml | head -n 1 | cut -d'"' -f2)
if ! valgrind --leak-check=full --errors-for-leak-kinds=definite,indirect,possible --error-exitcode=1 \
    "$work/driver" "$work/TramcarBrake.so" "$guid" >"$work/valgrind.log" 2>&1; then
    cat "$work/valgrind.log" >&2
    echo "valgrind memcheck: the driver failed or memcheck found errors (see above)" >&2
    exit 1
fi
grep -E 'driver:|definitely lost|indirectly lost|possibly lost|ERROR SUMMARY' "$work/valgrind.log"
# the FMI 3.0 twin, over the binary of target/fmu/fmi3/TramcarBrake.fmu: it includes the
# standard's FMI 3.0 headers, those shipped with fmi-sys (a dev-dependency: cargo test above
# has fetched it), found where cargo keeps that package
step "valgrind memcheck: tests/valgrind/driver3.c, 100 FMI 3.0 instances (Co-Simulation, early return, Model Exchange)"
fmi3_headers=$(cargo metadata --format-version 1 | "$VENV/bin/python" -c 'import json, os, sys
dirs = [os.path.dirname(p["manifest_path"]) for p in json.load(sys.stdin)["packages"] if p["name"] == "fmi-sys"]
print(os.path.join(sorted(dirs)[-1], "fmi-standard3", "headers") if dirs else "")')
if [[ ! -f "$fmi3_headers/fmi3FunctionTypes.h" ]]; then
    echo "valgrind memcheck: the FMI 3.0 headers of fmi-sys are not at '$fmi3_headers' (cargo metadata)" >&2
    exit 1
fi
cc -std=c11 -Wall -Wextra -Werror -O1 -g -I "$fmi3_headers" -o "$work/driver3" tests/valgrind/driver3.c -ldl -lm
# the binary to $work, the instantiation token of the modelDescription.xml to stdout
token3=$("$VENV/bin/python" -c 'import sys, zipfile, xml.etree.ElementTree as ET
z = zipfile.ZipFile(sys.argv[1])
open(sys.argv[2], "wb").write(z.read("binaries/x86_64-linux/TramcarBrake.so"))
print(ET.fromstring(z.read("modelDescription.xml")).get("instantiationToken"))' \
    target/fmu/fmi3/TramcarBrake.fmu "$work/TramcarBrake3.so")
if ! valgrind --leak-check=full --errors-for-leak-kinds=definite,indirect,possible --error-exitcode=1 \
    "$work/driver3" "$work/TramcarBrake3.so" "$token3" >"$work/valgrind3.log" 2>&1; then
    cat "$work/valgrind3.log" >&2
    echo "valgrind memcheck: driver3 (FMI 3.0) failed or memcheck found errors (see above)" >&2
    exit 1
fi
grep -E 'driver3:|definitely lost|indirectly lost|possibly lost|ERROR SUMMARY' "$work/valgrind3.log"

# ---- other platforms: win64 and darwin64 binaries in the FMUs, aarch64 C-ABI tests under qemu
step "platforms: scripts/platforms-setup.sh --no-install"
bash scripts/platforms-setup.sh --no-install
status_file="${CARGO_TARGET_DIR:-target}/platforms/status"
# the status of one part ("ok" or "SKIPPED <reason>"), empty when it was not looked at
part() {
    if [[ -f "$status_file" ]]; then
        awk -v p="$1" '$1 == p { sub(/^[^ ]+ /, ""); print; exit }' "$status_file"
    fi
    return 0
}
platforms=linux64
for p in win64 darwin64; do
    if [[ "$(part "$p")" == ok ]]; then platforms+=",$p"; fi
done
if [[ "$platforms" != linux64 ]]; then
    t0=$SECONDS
    step "cargo run --release -p fmu -- --no-run --platforms $platforms"
    cargo run --release -p fmu -- --no-run --platforms "$platforms"
    step "cargo run --release -p hoist --bin package-ssp -- --platforms $platforms"
    cargo run --release -p hoist --bin package-ssp -- --platforms "$platforms"
    echo "platforms: the FMUs with $platforms built in $((SECONDS - t0)) s"
fi
qemu_result=""
if [[ "$(part aarch64-linux)" == ok ]]; then
    t0=$SECONDS
    step "aarch64: the C-ABI tests built for aarch64-unknown-linux-gnu, run under qemu-aarch64"
    export CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_LINKER=aarch64-linux-gnu-gcc
    export CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_RUNNER="qemu-aarch64 -L /usr/aarch64-linux-gnu"
    # c_abi_random (hundreds of random call sequences) is left to the native run: under qemu
    # it alone takes minutes
    cargo test --target aarch64-unknown-linux-gnu -p tramcar_brake -p hoist \
        --test c_abi --test c_abi_derivatives --test c_abi_model_exchange \
        --test c_abi_state_table --test c_abi_fmi3_state_table 2>&1 | tee "$work/qemu.log"
    passed=$(grep -Eo 'test result: ok\. [0-9]+ passed' "$work/qemu.log" | awk '{s += $4} END {print s + 0}')
    qemu_result="passed: $passed C-ABI tests under qemu-aarch64 in $((SECONDS - t0)) s"
    unset CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_LINKER CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_RUNNER
fi

summary() {
    step "platforms"
    echo "  linux64        passed (every test above)"
    for p in win64 win64-wine darwin64; do
        local s
        s=$(part "$p")
        if [[ "$s" != ok ]]; then
            printf '  %-14s %s\n' "$p" "${s:-SKIPPED not looked at}"
        elif [[ $status -ne 0 ]]; then
            printf '  %-14s %s\n' "$p" "built; see the pytest result above (test_platforms.py)"
        else
            case "$p" in
            win64) printf '  %-14s %s\n' "$p" "passed: built, exports and imports checked (test_platforms.py)" ;;
            win64-wine) printf '  %-14s %s\n' "$p" "passed: C master and DefaultExperiment under wine bit-identical to linux64" ;;
            darwin64) printf '  %-14s %s\n' "$p" "passed: built and checked (universal, exports, libSystem only, macOS 10.12 / 11.0), not run: nothing here runs Mach-O" ;;
            esac
        fi
    done
    if [[ -n "$qemu_result" ]]; then
        printf '  %-14s %s\n' aarch64-linux "$qemu_result"
    else
        local a
        a=$(part aarch64-linux)
        printf '  %-14s %s\n' aarch64-linux "${a:-SKIPPED not looked at}"
    fi
}

# ---- pytest over the built FMU
step "pytest tests/python -q -rs"
status=0
"$VENV/bin/python" -m pytest tests/python -q -rs || status=$?
if [[ $status -eq 5 ]]; then
    echo "pytest collected no tests from tests/python: that is a failure of the suite" >&2
    exit 1
fi
summary
exit "$status"
