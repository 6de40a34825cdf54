//! A coverage-free fuzzer of the core's entry points (the equivalent of a `cargo fuzz` target,
//! without its toolchain): bytes are decoded into a problem (a well-posed scene with hostile
//! changes, or raw f64 bit patterns), every entry point is called, and each must return a valid
//! answer (finite, R a rotation, every point in front of the camera, a finite reprojection
//! error) or an error, and never panic.
//!
//! The run: every file of `tests/fuzz-corpus/` is replayed, then `PLANECAM_FUZZ_ITERATIONS`
//! (default 20 000) inputs mutated from them by a fixed-seed generator (`PLANECAM_FUZZ_SEED`
//! to draw others). A failing input is printed in hex: save it in the corpus (see
//! `tests/fuzz-corpus/README.md`) so that it is replayed from then on.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

mod fuzz_harness;
use fuzz_harness::fuzz_one;

/// xorshift64*: the mutation generator (fixed seed: the same inputs every run).
struct Mutator(u64);

impl Mutator {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn mutate(&mut self, seed: &[u8], other: &[u8]) -> Vec<u8> {
        let mut v = seed.to_vec();
        for _ in 0..1 + self.below(4) {
            match self.below(5) {
                0 if !v.is_empty() => {
                    let i = self.below(v.len());
                    v[i] ^= 1 << self.below(8);
                }
                1 if !v.is_empty() => {
                    let i = self.below(v.len());
                    v[i] = self.next() as u8;
                }
                2 => {
                    let i = self.below(v.len() + 1);
                    v.insert(i, self.next() as u8);
                }
                3 if !v.is_empty() => {
                    let i = self.below(v.len());
                    v.remove(i);
                }
                _ => {
                    // Splice: a piece of another corpus entry.
                    let (a, b) = (self.below(other.len() + 1), self.below(other.len() + 1));
                    let (a, b) = (a.min(b), a.max(b));
                    let at = self.below(v.len() + 1);
                    v.splice(at..at, other[a..b].iter().copied());
                }
            }
        }
        v.truncate(512);
        v
    }
}

fn hex(data: &[u8]) -> String {
    data.iter().map(|b| format!("{b:02x}")).collect()
}

#[test]
fn fuzz_the_entry_points() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz-corpus");
    let mut corpus: Vec<(String, Vec<u8>)> = std::fs::read_dir(&dir)
        .expect("the fuzz corpus directory")
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "bin"))
        .map(|p| {
            (
                p.display().to_string(),
                std::fs::read(&p).expect("a corpus file"),
            )
        })
        .collect();
    corpus.sort();
    assert!(corpus.len() >= 8, "the corpus has {} entries", corpus.len());
    let iterations: usize = std::env::var("PLANECAM_FUZZ_ITERATIONS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20_000);
    let seed: u64 = std::env::var("PLANECAM_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0x9E37_79B9_7F4A_7C15);

    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let mut failures: Vec<String> = Vec::new();
    let mut run = |label: &str, data: &[u8]| {
        if let Err(payload) = catch_unwind(AssertUnwindSafe(|| fuzz_one(data))) {
            let message = payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            failures.push(format!("{label}: {message}\n  input {}", hex(data)));
        }
    };
    for (name, data) in &corpus {
        run(name, data);
    }
    let mut m = Mutator(seed | 1);
    for k in 0..iterations {
        let a = &corpus[m.below(corpus.len())].1;
        let b = &corpus[m.below(corpus.len())].1;
        let input = m.mutate(a, b);
        run(&format!("mutation {k}"), &input);
    }
    std::panic::set_hook(hook);
    println!(
        "fuzz: {} corpus entries and {iterations} mutations (seed {seed}), {} failures",
        corpus.len(),
        failures.len()
    );
    for f in &failures {
        eprintln!("{f}");
    }
    assert!(
        failures.is_empty(),
        "{}",
        failures[..failures.len().min(5)].join("\n")
    );
}
