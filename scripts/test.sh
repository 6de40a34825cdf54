#!/usr/bin/env bash
# Installs what the tests need, then runs every check and test: Rust format, lints and tests,
# the Python package (built from this checkout), its linters, the stub check, and pytest.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n== %s\n' "$*"; }

step "install the package with its test extras (builds the Rust extension)"
python3 -m pip install --quiet --disable-pip-version-check ".[dev]"

step "cargo fmt / clippy"
cargo fmt --all --check
cargo clippy --workspace --all-targets --quiet -- -D warnings

step "cargo test (core crate; no Python needed)"
cargo test --quiet

step "python lint, types, stubs"
python3 -m ruff check python tests benchmarks
python3 -m ruff format --check python tests benchmarks
python3 -m mypy
python3 -m mypy.stubtest planecam._planecam

step "pytest"
python3 -m pytest -q tests
