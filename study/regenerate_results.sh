#!/usr/bin/env bash
# Regenerate the committed results in study/results/ (this overwrites tracked files; to try the
# study, write anywhere else, e.g. --out out/study, as study/README.md shows):
#
#   study/regenerate_results.sh
#
# 1. the paper's study, with a 200-sample Monte-Carlo       -> study/results/
# 2. the reliability study of study/reliability_example.toml, 100,000 samples, with --sobol
#                                                            -> study/results/reliability/
#    (its samples.csv, ~25 MB, is not committed: .gitignore)
# 3. the design tool's two examples                        -> study/results/design/, design_6t/
#    (design_6t's reliability checks keep their tables and reports only: .gitignore)
# 4. the same config by importance sampling at the FORM design point (--method is, OpenTURNS)
#                                                            -> study/results/reliability_is/
#
# Needs target/fmu/TramcarBrake.fmu (cargo run --release -p fmu -- --no-run) and the repository's
# .venv (scripts/test.sh creates it, or: python3 -m venv .venv &&
# .venv/bin/pip install -r tests/python/requirements.txt -r study/requirements.txt).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
PY=.venv/bin/python
[[ -x $PY ]] || { echo "no .venv: see study/README.md" >&2; exit 1; }
"$PY" study/paper_study.py --out study/results --samples 200
"$PY" study/reliability.py --config study/reliability_example.toml --samples 100000 --sobol \
    --out study/results/reliability
"$PY" study/design.py --config study/design_example.toml --out study/results/design
"$PY" study/design.py --config study/design_example_6t.toml --out study/results/design_6t
"$PY" study/reliability.py --config study/reliability_example.toml --method is --out study/results/reliability_is
