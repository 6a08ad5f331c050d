#!/usr/bin/env bash
# The one test command: Rust lints and tests, the FMU build, and the pytest suite over the built FMU.
#
#   scripts/test.sh
#
# Creates (or updates) the Python environment .venv with the pinned versions of
# tests/python/requirements.txt (and study/requirements.txt), then runs, stopping at the first
# failure:
#   cargo fmt --all -- --check
#   cargo clippy --workspace --all-targets -- -D warnings
#   cargo test --workspace
#   cargo bench --workspace --no-run
#   cargo run --release -p fmu -- --no-run --check-readme
#                    (writes target/fmu/TramcarBrake.fmu; fails if README.md's variable table
#                     is not the generated one: refresh it with `-- --no-run --readme`)
#   valgrind --leak-check=full --error-exitcode=1 over tests/valgrind/driver.c, a C master that
#                    drives 100 instances of the FMU's binary (needs cc and valgrind)
#   pytest tests/python -q
# First it checks every prerequisite (Debian packages, rustfmt, clippy) at once: installs the
# missing ones when run as root, else stops printing the command that installs them.
# Exits non-zero on any failure.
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
# fmi-sys, a dev-dependency), libtbb12 (libcosim), valgrind, python3-venv and a C compiler (the
# valgrind driver); rustfmt and clippy. As root they are installed (apt-get, rustup); otherwise
# the script stops at once with the one command that installs them.
prerequisites() {
    apt=() rust=()
    for pkg in libclang-dev libtbb12; do
        dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q 'install ok installed' || apt+=("$pkg")
    done
    command -v valgrind >/dev/null || apt+=(valgrind)
    command -v cc >/dev/null || apt+=(gcc libc6-dev)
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

# ---- Rust
step "cargo fmt --all -- --check"
cargo fmt --all -- --check
step "cargo clippy --workspace --all-targets -- -D warnings"
cargo clippy --workspace --all-targets -- -D warnings
step "cargo test --workspace"
cargo test --workspace
step "cargo bench --no-run (the benches compile; timings are never asserted)"
cargo bench --workspace --no-run
step "cargo run --release -p fmu -- --no-run --check-readme"
cargo run --release -p fmu -- --no-run --check-readme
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

# ---- pytest over the built FMU
step "pytest tests/python -q"
status=0
"$VENV/bin/python" -m pytest tests/python -q || status=$?
if [[ $status -eq 5 ]]; then
    echo "pytest collected no tests from tests/python: that is a failure of the suite" >&2
    exit 1
fi
exit "$status"
