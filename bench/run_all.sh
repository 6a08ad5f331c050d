#!/usr/bin/env bash
# Every measurement of BENCHMARKS.md, in order, on this machine:
#
#   bench/run_all.sh                # about 8 minutes on 2 cores; results in out/bench/ (ignored by git)
#   bench/run_all.sh --regenerate   # the same, and the results replace the committed ones in bench/
#
# 1. the FMU and the cdylib (cargo run --release -p fmu -- --no-run)
# 2. criterion benches of the physics core      -> target/criterion, bench/criterion_summary.py
# 3. the native C-ABI driver                    -> fmi_native.csv
# 4. the accuracy-cost curve                    -> accuracy_cost.csv, accuracy_cost.png
# 5. SciPy and fmpy in one Python process       -> compare_results.json
# 6. the study's run paths (old and fast)       -> study_throughput.json
#
# Python: the repository's one environment .venv (scripts/test.sh creates it; created here with the
# same pinned requirements if it is missing). Timings are only meaningful on a quiet machine: the
# script prints the load average before and after each part; compare ratios taken within one part.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
ROOT=$(pwd)

REGENERATE=0
case "${1:-}" in
    "") ;;
    --regenerate) REGENERATE=1 ;;
    *) echo "usage: bench/run_all.sh [--regenerate]" >&2; exit 2 ;;
esac
if [[ $REGENERATE -eq 1 ]]; then OUT="$ROOT/bench"; else OUT="$ROOT/out/bench"; fi
mkdir -p "$OUT"

step() { printf '\n==> %s   [load %s]\n' "$*" "$(cut -d' ' -f1-3 /proc/loadavg)"; }

VENV="$ROOT/.venv"
if [[ ! -x "$VENV/bin/python" ]]; then
    step "creating $VENV (the pins of tests/python/requirements.txt and study/requirements.txt)"
    python3 -m venv "$VENV"
    "$VENV/bin/python" -m pip install --disable-pip-version-check --no-input -q \
        -r tests/python/requirements.txt -r study/requirements.txt
fi
PY="$VENV/bin/python"

# The two cargo benches write their CSV into bench/; without --regenerate the committed copies are
# put back and the new ones moved to $OUT.
keep=$(mktemp -d)
trap 'rm -rf "$keep"' EXIT
cargo_csv() {  # cargo_csv NAME: after a bench that wrote bench/NAME
    if [[ $REGENERATE -eq 0 ]]; then
        mv "bench/$1" "$OUT/$1"
        if [[ -f "$keep/$1" ]]; then cp "$keep/$1" "bench/$1"; fi
    fi
}
for f in fmi_native.csv accuracy_cost.csv; do
    if [[ -f "bench/$f" ]]; then cp "bench/$f" "$keep/$f"; fi
done

step "cargo run --release -p fmu -- --no-run (FMU and cdylib)"
cargo run --release -p fmu -- --no-run
cargo bench --no-run

step "cargo bench --bench arrest"
cargo bench --bench arrest
python3 bench/criterion_summary.py

step "cargo bench --bench fmi_native"
cargo bench --bench fmi_native
cargo_csv fmi_native.csv

step "cargo bench --bench accuracy_cost"
cargo bench --bench accuracy_cost
cargo_csv accuracy_cost.csv

step "bench/compare.py"
"$PY" bench/compare.py --native-csv "$OUT/fmi_native.csv" --json "$OUT/compare_results.json"
"$PY" bench/accuracy_cost_plot.py --csv "$OUT/accuracy_cost.csv" --compare "$OUT/compare_results.json" \
    --png "$OUT/accuracy_cost.png"

step "bench/study_throughput.py"
"$PY" bench/study_throughput.py --json "$OUT/study_throughput.json"
step "done: results in ${OUT#"$ROOT/"}/"
