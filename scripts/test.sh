#!/usr/bin/env bash
# Installs what the tests need, then runs every check and test: Rust format, lints and tests,
# the Python package (built from this checkout), its linters, the stub check, and pytest.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n== %s\n' "$*"; }

step "install the package with its test and documentation extras (builds the Rust extension)"
python3 -m pip install --quiet --disable-pip-version-check ".[dev,docs]"

step "cargo fmt / clippy"
cargo fmt --all --check
cargo clippy --workspace --all-targets --quiet -- -D warnings
cargo clippy -p planecam --all-targets --features baseline --quiet -- -D warnings

step "cargo test (core crate; no Python needed)"
cargo test --quiet
# The refinement's inner loop also has an AVX2 + FMA build chosen at run time; test the
# baseline build too (on a machine with AVX2 the line above tests the other).
cargo test --quiet -p planecam --features baseline --lib refine

step "python lint, types, stubs"
python3 -m ruff check python tests benchmarks
python3 -m ruff format --check python tests benchmarks
python3 -m mypy
python3 -m mypy.stubtest planecam._planecam

step "the documentation site (mkdocs.yml; any warning fails: dead links, missing anchors)"
site_dir="$(mktemp -d)"
NO_MKDOCS_2_WARNING=1 python3 -m mkdocs build --strict --quiet --site-dir "$site_dir"
rm -rf "$site_dir"

step "chromium for the browser test of planecam ui (tests/test_ui_browser.py)"
if command -v chromium >/dev/null || command -v chromium-browser >/dev/null; then
    echo "found $(command -v chromium || command -v chromium-browser)"
elif [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "installing Debian's chromium with apt-get"
    if ! { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
        --no-install-recommends chromium fonts-liberation >/dev/null; }; then
        echo "could not install chromium: the browser test will be skipped"
        if [ "${CI:-}" = true ]; then exit 1; fi
    fi
else
    echo "no chromium, and apt-get needs root: the browser test will be skipped"
fi

step "pytest"
python3 -m pytest -q tests
