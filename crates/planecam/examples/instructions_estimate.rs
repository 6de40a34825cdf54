//! A fixed `estimate` workload (50 points, 0.5 px noise) for instruction counting:
//! `valgrind --tool=callgrind target/release/examples/instructions_estimate [count]`.

use nalgebra::Vector2;
use planecam::camera::Intrinsics;
use planecam::interrupt::Never;
use planecam::sim::{general_scene, GeneralSceneSpec, Rng};
use planecam::{estimate, EstimateOptions};
use std::hint::black_box;

fn main() {
    let count: usize = std::env::args()
        .nth(1)
        .map_or(200, |a| a.parse().expect("a count"));
    let mut rng = Rng::new(4);
    let pp = Vector2::new(640.0, 360.0);
    let scenes: Vec<_> = (0..16)
        .map(|_| {
            let k = Intrinsics {
                f: rng.uniform(500.0, 3000.0),
                alpha: rng.uniform(0.7, 1.4),
                cx: pp.x,
                cy: pp.y,
            };
            let s = general_scene(
                &mut rng,
                &GeneralSceneSpec {
                    intrinsics: k,
                    points: 50,
                    tilt: (0.3, 1.0),
                },
            );
            let noisy: Vec<_> = s
                .image
                .iter()
                .map(|q| q + Vector2::new(rng.normal(), rng.normal()) * 0.5)
                .collect();
            (s.object, noisy)
        })
        .collect();
    let opts = EstimateOptions::default();
    let (mut sum, mut iterations) = (0.0, 0);
    for i in 0..count {
        let (o, im) = &scenes[i % 16];
        let e = estimate(black_box(o), black_box(im), pp, &opts, &Never).unwrap();
        sum += e.intrinsics.f;
        iterations += e.iterations;
    }
    println!("{count} estimates, {iterations} iterations, checksum {sum:.6e}");
}
