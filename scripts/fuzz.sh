#!/usr/bin/env bash
# A coverage-guided run of the core's fuzz target `entry_points` (libFuzzer through cargo-fuzz,
# nightly Rust): every corpus input is replayed, then new inputs are explored for
# PLANECAM_FUZZ_SECONDS (default 60). Any panic or invalid answer fails the run; libFuzzer
# writes the input to crates/planecam/fuzz/artifacts/ (keep it in tests/fuzz-corpus/, see its
# README). Installs cargo-fuzz if it is missing.
set -euo pipefail
cd "$(dirname "$0")/../crates/planecam"

if ! cargo fuzz --version >/dev/null 2>&1; then
    cargo install --quiet --locked cargo-fuzz
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cargo +nightly fuzz run entry_points "$work" tests/fuzz-corpus -- \
    -max_total_time="${PLANECAM_FUZZ_SECONDS:-60}" -max_len=512 -print_final_stats=1
