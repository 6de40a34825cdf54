//! Worst-case errors of the paper's solver on noise-free random scenes (the numbers quoted in
//! the README). `cargo run --release --example accuracy -- [scenes]`.
//!
//! Scenes as in the property tests: f log-uniform in [100, 10 000], alpha uniform in [0.3, 3],
//! principal point uniform in [-2000, 3000]^2, tilt in [0.15, 1.3] rad, kappa > 1e-2, point
//! sets not nearly collinear, image radius > 0.05 f (see `tests/common/mod.rs`).

#[path = "../tests/common/mod.rs"]
mod common;

use nalgebra::Vector2;
use planecam::camera::Intrinsics;
use planecam::interrupt::Never;
use planecam::sim::Rng;
use planecam::{solve_p4p, SolveOptions};

fn main() {
    let scenes: usize = std::env::args()
        .nth(1)
        .map_or(100_000, |a| a.parse().expect("a number of scenes"));
    println!("{scenes} noise-free scenes per point count");
    println!(
        "{:>4} {:>12} {:>12} {:>12} {:>12}",
        "N", "f rel", "alpha rel", "R rad", "t rel"
    );
    for n in [4usize, 5, 10, 30, 100] {
        let mut rng = Rng::new(n as u64);
        let mut worst = [0.0f64; 4];
        for k in 0..scenes {
            let intr = Intrinsics {
                f: (rng.uniform(100f64.ln(), 10_000f64.ln())).exp(),
                alpha: rng.uniform(0.3, 3.0),
                cx: rng.uniform(-2000.0, 3000.0),
                cy: rng.uniform(-2000.0, 3000.0),
            };
            let s = common::well_posed_scene(k as u64 ^ (n as u64) << 40, intr, n);
            let sol = solve_p4p(
                &s.object,
                &s.image,
                Vector2::new(intr.cx, intr.cy),
                &SolveOptions::default(),
                &Never,
            )
            .expect("well-posed scenes solve");
            let errs = [
                common::rel(sol.intrinsics.f, intr.f),
                common::rel(sol.intrinsics.alpha, intr.alpha),
                common::rotation_angle(&sol.rotation, &s.rotation),
                (sol.translation - s.translation).norm() / s.translation.norm(),
            ];
            for (w, e) in worst.iter_mut().zip(errs) {
                *w = w.max(e);
            }
        }
        println!(
            "{n:>4} {:>12.2e} {:>12.2e} {:>12.2e} {:>12.2e}",
            worst[0], worst[1], worst[2], worst[3]
        );
    }
}
