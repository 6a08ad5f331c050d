# The multi-platform FMUs on native Windows and macOS (issue 13). Linux builds them (the cross
# builds of scripts/platforms-setup.sh and `--platforms all`); each native runner then runs the
# pytest modules that drive the FMU through fmpy over the very same files, so the win64 DLL and
# both slices of the darwin64 dylib are run where they are meant to run. Not run on this
# project's own CI machines (no such runners there); linted by scripts/test.sh (actionlint).
name: platforms

on:
  push:
  pull_request:
  workflow_dispatch:

permissions:
  contents: read

jobs:
  build:
    runs-on: ubuntu-24.04
    steps:
      - uses: actions/checkout@v4
      - uses: dtolnay/rust-toolchain@stable
      - uses: actions/setup-python@v5
        with:
          python-version: "3.12"
      - name: Set up the cross builds
        run: sudo -E env "PATH=$PATH" bash scripts/platforms-setup.sh --require win64 darwin64
      - name: Build the FMUs with linux64, win64 and darwin64 binaries
        run: |
          cargo run --release -p fmu -- --no-run --platforms all
          cargo run --release -p hoist --bin package-fmu -- --platforms all
      - uses: actions/upload-artifact@v4
        with:
          name: fmus
          path: |
            target/fmu/TramcarBrake.fmu
            target/fmu/HoistWinch.fmu

  native:
    needs: build
    strategy:
      fail-fast: false
      matrix:
        os: [windows-2022, macos-15-intel, macos-15]  # win64, darwin64 x86_64, darwin64 arm64
    runs-on: ${{ matrix.os }}
    steps:
      - uses: actions/checkout@v4
      - uses: actions/download-artifact@v4
        with:
          name: fmus
          path: target/fmu
      - uses: actions/setup-python@v5
        with:
          python-version: "3.12"
      - name: Install the pinned test suite
        run: python -m pip install -r tests/python/requirements.txt
      - name: pytest over the multi-platform FMUs
        run: >
          python -m pytest -q -rs
          tests/python/test_model_description.py tests/python/test_default_scenario.py
          tests/python/test_step_independence.py tests/python/test_refusals.py
          tests/python/test_model_exchange.py tests/python/test_external_force.py
          tests/python/test_platforms.py
