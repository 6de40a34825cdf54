//! libFuzzer target: every entry point of the core on one decoded problem (see
//! tests/fuzz_harness/mod.rs); a panic or an invalid answer is a crash.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "../../tests/fuzz_harness/mod.rs"]
mod fuzz_harness;

fuzz_target!(|data: &[u8]| fuzz_harness::fuzz_one(data));
