//! A fixed workload for instruction counting, which unlike wall time does not depend on the
//! load of a shared machine:
//! `valgrind --tool=callgrind target/release/examples/instructions [core|solve] [count]`.

use nalgebra::Vector2;
use planecam::camera::Intrinsics;
use planecam::interrupt::Never;
use planecam::sim::{general_scene, GeneralSceneSpec, Rng};
use planecam::{homography, solve_p4p, solvers, SolveOptions};
use std::hint::black_box;

fn main() {
    let mut args = std::env::args().skip(1);
    let what = args.next().unwrap_or_else(|| "solve".into());
    let count: usize = args.next().map_or(100_000, |a| a.parse().expect("a count"));
    let mut rng = Rng::new(4);
    let scenes: Vec<_> = (0..64)
        .map(|_| {
            let k = Intrinsics {
                f: rng.uniform(500.0, 3000.0),
                alpha: rng.uniform(0.7, 1.4),
                cx: 640.0,
                cy: 360.0,
            };
            general_scene(
                &mut rng,
                &GeneralSceneSpec {
                    intrinsics: k,
                    points: 4,
                    tilt: (0.3, 1.0),
                },
            )
        })
        .collect();
    let opts = SolveOptions::default();
    let pp = Vector2::new(640.0, 360.0);
    let mut sum = 0.0;
    for i in 0..count {
        let s = &scenes[i % 64];
        let o: &[Vector2<f64>; 4] = black_box(&s.object[..]).try_into().unwrap();
        let im: &[Vector2<f64>; 4] = black_box(&s.image[..]).try_into().unwrap();
        sum += match what.as_str() {
            "core" => {
                let hc = homography::homography_4pt_about(o, im, &pp).unwrap();
                solvers::solve_from_homography(&hc, &pp, o, opts.degeneracy_tol)
                    .unwrap()
                    .intrinsics
                    .f
            }
            "homography" => homography::homography_4pt(o, im).unwrap()[(0, 0)],
            _ => solve_p4p(o, im, pp, &opts, &Never).unwrap().intrinsics.f,
        };
    }
    println!("{what}: {count} solves, checksum {sum:.6e}");
}
