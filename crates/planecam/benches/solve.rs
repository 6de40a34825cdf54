//! Criterion benchmarks of the core: `cargo bench -p planecam`.
//!
//! The inputs are the same seeded random scenes as the property tests (f log-uniform in
//! [100, 10 000], alpha in [0.3, 3], principal point in [-2000, 3000]^2), cycled so that the
//! branch predictor does not learn one problem.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector2;
use planecam::camera::Intrinsics;
use planecam::interrupt::Never;
use planecam::sim::{general_scene, GeneralSceneSpec, Rng, Scene};
use planecam::{
    estimate, estimate_robust, homography, solve_p4p, solvers, DistortionModel, EstimateOptions,
    RobustOptions, SolveOptions,
};
use std::hint::black_box;

const SCENES: usize = 64;

fn scenes(points: usize) -> Vec<(Scene, Vector2<f64>)> {
    let mut rng = Rng::new(points as u64);
    (0..SCENES)
        .map(|_| {
            let intrinsics = Intrinsics {
                f: rng.uniform(100f64.ln(), 10_000f64.ln()).exp(),
                alpha: rng.uniform(0.3, 3.0),
                cx: rng.uniform(-2000.0, 3000.0),
                cy: rng.uniform(-2000.0, 3000.0),
            };
            let spec = GeneralSceneSpec {
                intrinsics,
                points,
                tilt: (0.3, 1.2),
            };
            let s = general_scene(&mut rng, &spec);
            (s, Vector2::new(intrinsics.cx, intrinsics.cy))
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let four = scenes(4);
    let fifty = scenes(50);
    let opts = SolveOptions::default();

    let mut k = 0;
    c.bench_function("homography 4-point", |b| {
        b.iter(|| {
            k = (k + 1) % SCENES;
            let (s, _) = &four[k];
            let o: &[Vector2<f64>; 4] = black_box(&s.object[..]).try_into().unwrap();
            let i: &[Vector2<f64>; 4] = black_box(&s.image[..]).try_into().unwrap();
            homography::homography_4pt(o, i)
        })
    });
    c.bench_function("solve_p4p 4 points", |b| {
        b.iter(|| {
            k = (k + 1) % SCENES;
            let (s, pp) = &four[k];
            solve_p4p(
                black_box(&s.object),
                black_box(&s.image),
                *pp,
                &opts,
                &Never,
            )
        })
    });
    // What the 150 ns target names: H, f, alpha, R, t (no input checks, no
    // reprojection error).
    c.bench_function("4-point core: H, f, alpha, R, t", |b| {
        b.iter(|| {
            k = (k + 1) % SCENES;
            let (s, pp) = &four[k];
            let o: &[Vector2<f64>; 4] = black_box(&s.object[..]).try_into().unwrap();
            let i: &[Vector2<f64>; 4] = black_box(&s.image[..]).try_into().unwrap();
            let hc = homography::homography_4pt_about(o, i, pp).unwrap();
            solvers::solve_from_homography(&hc, pp, o, opts.degeneracy_tol)
        })
    });
    c.bench_function("homography DLT 50 points", |b| {
        b.iter(|| {
            k = (k + 1) % SCENES;
            let (s, _) = &fifty[k];
            homography::homography_dlt(black_box(&s.object), black_box(&s.image))
        })
    });
    c.bench_function("solve_p4p 50 points", |b| {
        b.iter(|| {
            k = (k + 1) % SCENES;
            let (s, pp) = &fifty[k];
            solve_p4p(
                black_box(&s.object),
                black_box(&s.image),
                *pp,
                &opts,
                &Never,
            )
        })
    });
    // The maximum-likelihood estimate iterates only on noisy data: 0.5 px Gaussian noise.
    let mut rng = Rng::new(99);
    let noisy: Vec<Vec<Vector2<f64>>> = fifty
        .iter()
        .map(|(s, _)| {
            s.image
                .iter()
                .map(|q| q + Vector2::new(rng.normal(), rng.normal()) * 0.5)
                .collect()
        })
        .collect();
    let eopts = EstimateOptions::default();
    c.bench_function("estimate (LM) 50 points, 0.5 px noise", |b| {
        b.iter(|| {
            k = (k + 1) % SCENES;
            let (s, pp) = &fifty[k];
            estimate(
                black_box(&s.object),
                black_box(&noisy[k]),
                *pp,
                &eopts,
                &Never,
            )
        })
    });
    // Real-photo model: the principal point under a prior (24 px) and k1 under its prior, with
    // an image size the points fill (so that k1 is estimated).
    let sizes: Vec<EstimateOptions> = fifty
        .iter()
        .map(|(s, pp)| {
            let reach = s.image.iter().map(|q| (q - pp).norm()).fold(0.0, f64::max);
            EstimateOptions {
                principal_point_sigma: 24.0,
                distortion: DistortionModel::K1,
                image_size: Some((1.8 * reach, 1.8 * reach)),
                ..EstimateOptions::default()
            }
        })
        .collect();
    c.bench_function(
        "estimate (LM) 50 points, 0.5 px noise, cx, cy and k1 under priors",
        |b| {
            b.iter(|| {
                k = (k + 1) % SCENES;
                let (s, pp) = &fifty[k];
                estimate(
                    black_box(&s.object),
                    black_box(&noisy[k]),
                    *pp,
                    &sizes[k],
                    &Never,
                )
            })
        },
    );
    // The robust estimator: 1000 points, half of them replaced by pixels uniform over a
    // 1920 x 1080 image, 1 px noise on the others, threshold 4 px.
    let mut rng = Rng::new(7);
    let intrinsics = Intrinsics {
        f: 1500.0,
        alpha: 1.0,
        cx: 959.5,
        cy: 539.5,
    };
    let spec = GeneralSceneSpec {
        intrinsics,
        points: 1000,
        tilt: (0.5, 1.0),
    };
    let s = general_scene(&mut rng, &spec);
    let image: Vec<Vector2<f64>> = s
        .image
        .iter()
        .enumerate()
        .map(|(i, q)| {
            if i % 2 == 0 {
                Vector2::new(rng.uniform(0.0, 1919.0), rng.uniform(0.0, 1079.0))
            } else {
                q + Vector2::new(rng.normal(), rng.normal())
            }
        })
        .collect();
    let pp = intrinsics.principal_point();
    let ropts = RobustOptions {
        threshold: 4.0,
        ..RobustOptions::default()
    };
    let r = estimate_robust(&s.object, &image, pp, None, &ropts, &Never).expect("solvable");
    c.bench_function("estimate_robust 1000 points, 50 % outliers, 1 px", |b| {
        b.iter(|| {
            estimate_robust(
                black_box(&s.object),
                black_box(&image),
                pp,
                None,
                &ropts,
                &Never,
            )
        })
    });
    let (io, ii): (Vec<_>, Vec<_>) = s
        .object
        .iter()
        .zip(&image)
        .zip(&r.inliers)
        .filter(|(_, &keep)| keep)
        .map(|((p, q), _)| (*p, *q))
        .unzip();
    c.bench_function("estimate (LM) on those 500 inliers", |b| {
        b.iter(|| estimate(black_box(&io), black_box(&ii), pp, &eopts, &Never))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
