#!/usr/bin/env bash
# Build and run the fuzz targets of fuzz/ (cargo-fuzz layout; libFuzzer through libfuzzer-sys)
# with AddressSanitizer and sanitizer coverage, on stable Rust (see docs/fuzzing.md).
#
#   scripts/fuzz.sh SECONDS [TARGET...]   build; replay fuzz/corpus and fuzz/regressions (every
#                                         past crash input) once; then fuzz each TARGET
#                                         (default: all) for SECONDS seconds
#   scripts/fuzz.sh 0                     build and replay only
#
# The flags are those `cargo fuzz build` sets; -Zsanitizer and -Cpasses=sancov-module are
# unstable options, which stable rustc accepts with RUSTC_BOOTSTRAP=1. An explicit --target
# keeps build scripts and proc macros uninstrumented. Everything is built under target/fuzz
# (incremental); new corpus entries go to target/fuzz/corpus/TARGET (the committed corpus
# stays as it is), a crash input to target/fuzz/artifacts/TARGET/ (copy it into
# fuzz/regressions/TARGET/ once it is fixed, so that every later run replays it).
# Exits non-zero on any crash, leak, timeout or oracle failure. Prints exec/s per target.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
seconds=${1:?usage: scripts/fuzz.sh SECONDS [TARGET...]}
shift
targets=("$@")
((${#targets[@]})) || targets=(serialized_state call_program)

triple=x86_64-unknown-linux-gnu
out=target/fuzz
export RUSTC_BOOTSTRAP=1
export RUSTFLAGS="-Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4 \
-Cllvm-args=-sanitizer-coverage-inline-8bit-counters -Cllvm-args=-sanitizer-coverage-pc-table \
-Cllvm-args=-sanitizer-coverage-trace-compares --cfg fuzzing -Zsanitizer=address \
-Cdebug-assertions -Coverflow-checks"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}

echo "fuzz: building ${targets[*]} (release, ASan, sancov) in $out"
cargo build --quiet --manifest-path fuzz/Cargo.toml --release --target "$triple" \
    --target-dir "$out" --bins
bin=$out/$triple/release

for t in "${targets[@]}"; do
    mkdir -p "fuzz/corpus/$t" "fuzz/regressions/$t" "$out/corpus/$t" "$out/artifacts/$t"
    echo "fuzz: $t: replaying fuzz/corpus/$t and fuzz/regressions/$t"
    "$bin/$t" -runs=0 -timeout=10 "fuzz/corpus/$t" "fuzz/regressions/$t" 2>"$out/$t.replay.log" ||
        { cat "$out/$t.replay.log" >&2; echo "fuzz: $t: a committed input fails" >&2; exit 1; }
    grep -E "^#[0-9]+[[:space:]]+(INITED|DONE)" "$out/$t.replay.log" | tail -1 || true
done

((seconds > 0)) || exit 0
for t in "${targets[@]}"; do
    echo "fuzz: $t: fuzzing for $seconds s"
    "$bin/$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
        -artifact_prefix="$out/artifacts/$t/" "$out/corpus/$t" "fuzz/corpus/$t" \
        "fuzz/regressions/$t" 2>"$out/$t.log" ||
        { tail -60 "$out/$t.log" >&2; echo "fuzz: $t: crash, input in $out/artifacts/$t/" >&2; exit 1; }
    runs=$(grep -E "^stat::number_of_executed_units" "$out/$t.log" | awk '{print $2}')
    rate=$(grep -E "^stat::average_exec_per_sec" "$out/$t.log" | awk '{print $2}')
    cov=$(grep -E "^#[0-9]+[[:space:]]+DONE" "$out/$t.log" | sed -E 's/.*cov: ([0-9]+).*/\1/' | tail -1)
    echo "fuzz: $t: ${runs:-?} executions in $seconds s, ${rate:-?} exec/s, coverage ${cov:-?} edges, no crash"
done
