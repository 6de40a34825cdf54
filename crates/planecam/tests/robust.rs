//! The robust estimator: exact recovery with outliers on noise-free data, inlier statistics
//! with fixed seeds, determinism, mirrored plane frames, 3-D points, PROSAC, bad input.

mod common;

use common::rel;
use nalgebra::{Vector2, Vector3};
use planecam::camera::Intrinsics;
use planecam::interrupt::Never;
use planecam::sim::{general_scene, GeneralSceneSpec, Rng, Scene};
use planecam::{estimate_robust, AlphaModel, Arg, Error, RobustOptions};

/// A scene of `n` points with a fraction `outliers` of them replaced by pixels 15 to 300 px
/// away from their true image (never within 10 px of any model near the truth), plus Gaussian
/// noise `sigma` on the inliers. Returns the scene (exact pixels), the observed pixels and the
/// truth mask.
fn outlier_scene(
    seed: u64,
    n: usize,
    outliers: f64,
    sigma: f64,
) -> (Scene, Vec<Vector2<f64>>, Vec<bool>) {
    let mut rng = Rng::new(seed);
    let intrinsics = Intrinsics {
        f: rng.uniform(600.0, 3000.0),
        alpha: rng.uniform(0.8, 1.25),
        cx: rng.uniform(200.0, 1000.0),
        cy: rng.uniform(200.0, 800.0),
    };
    let spec = GeneralSceneSpec {
        intrinsics,
        points: n,
        tilt: (0.4, 1.1),
    };
    let scene = general_scene(&mut rng, &spec);
    let n_out = (outliers * n as f64).round() as usize;
    let mut truth = vec![true; n];
    let mut image = scene.image.clone();
    for (k, q) in image.iter_mut().enumerate() {
        if k < n_out {
            let angle = rng.uniform(0.0, std::f64::consts::TAU);
            let dist = rng.uniform(15.0, 300.0);
            *q += Vector2::new(angle.cos(), angle.sin()) * dist;
            truth[k] = false;
        } else if sigma > 0.0 {
            *q += Vector2::new(rng.normal(), rng.normal()) * sigma;
        }
    }
    // Spread the outliers over the input order.
    let mut order: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = (rng.next_u64() % (i as u64 + 1)) as usize;
        order.swap(i, j);
    }
    let object = order.iter().map(|&i| scene.object[i]).collect();
    let exact = order.iter().map(|&i| scene.image[i]).collect();
    let image = order.iter().map(|&i| image[i]).collect();
    let truth = order.iter().map(|&i| truth[i]).collect();
    let scene = Scene {
        object,
        image: exact,
        ..scene
    };
    (scene, image, truth)
}

fn pp(s: &Scene) -> Vector2<f64> {
    s.intrinsics.principal_point()
}

#[test]
fn exact_recovery_with_outliers_on_noise_free_data() {
    for (seed, ratio) in [(1u64, 0.2), (2, 0.5), (3, 0.5), (4, 0.7)] {
        let (s, image, truth) = outlier_scene(seed, 200, ratio, 0.0);
        let r = estimate_robust(
            &s.object,
            &image,
            pp(&s),
            None,
            &RobustOptions::default(),
            &Never,
        )
        .unwrap();
        assert_eq!(r.inliers, truth, "seed {seed}");
        assert_eq!(r.n_inliers, truth.iter().filter(|&&b| b).count());
        let e = &r.estimate;
        assert!(
            rel(e.intrinsics.f, s.intrinsics.f) < 1e-9,
            "f {} vs {}",
            e.intrinsics.f,
            s.intrinsics.f
        );
        assert!(rel(e.intrinsics.alpha, s.intrinsics.alpha) < 1e-9);
        assert!(common::rotation_angle(&e.rotation, &s.rotation) < 1e-9);
        assert!((e.translation - s.translation).norm() < 1e-9 * s.translation.norm());
        assert!(r.samples < RobustOptions::default().max_iterations);
        assert!(r.rejections.scored >= 1);
    }
}

#[test]
fn recall_and_precision_with_noise_over_fixed_seeds() {
    // 1 px noise, threshold 4 px, 500 points, 50 % outliers: the inlier sets of 20 seeds.
    let opts = RobustOptions {
        threshold: 4.0,
        ..RobustOptions::default()
    };
    let (mut tp, mut fp, mut fn_) = (0usize, 0usize, 0usize);
    let mut f_err = Vec::new();
    for seed in 0..20u64 {
        let (s, image, truth) = outlier_scene(100 + seed, 500, 0.5, 1.0);
        let r = estimate_robust(&s.object, &image, pp(&s), None, &opts, &Never).unwrap();
        for (&got, &want) in r.inliers.iter().zip(&truth) {
            tp += usize::from(got && want);
            fp += usize::from(got && !want);
            fn_ += usize::from(!got && want);
        }
        f_err.push(rel(r.estimate.intrinsics.f, s.intrinsics.f));
    }
    let recall = tp as f64 / (tp + fn_) as f64;
    let precision = tp as f64 / (tp + fp) as f64;
    assert!(recall > 0.995, "recall {recall}");
    assert!(precision > 0.995, "precision {precision}");
    f_err.sort_by(f64::total_cmp);
    // 250 inliers with 1 px noise: f to a few per cent at worst.
    assert!(f_err[10] < 0.02 && f_err[19] < 0.1, "{f_err:?}");
}

#[test]
fn ninety_per_cent_outliers_still_solve() {
    let (s, image, truth) = outlier_scene(7, 1000, 0.9, 0.5);
    let opts = RobustOptions {
        threshold: 2.0,
        ..RobustOptions::default()
    };
    let r = estimate_robust(&s.object, &image, pp(&s), None, &opts, &Never).unwrap();
    let tp = r
        .inliers
        .iter()
        .zip(&truth)
        .filter(|(&a, &b)| a && b)
        .count();
    assert!(tp as f64 >= 0.95 * 100.0, "{tp} of 100 inliers");
    assert!(rel(r.estimate.intrinsics.f, s.intrinsics.f) < 0.05);
    // Most samples are refused before scoring.
    assert!(r.rejections.scored * 10 < r.samples, "{:?}", r.rejections);
}

#[test]
fn the_same_seed_gives_the_same_bits_and_another_seed_the_same_answer() {
    let (s, image, _) = outlier_scene(11, 300, 0.5, 1.0);
    let opts = RobustOptions::default();
    let a = estimate_robust(&s.object, &image, pp(&s), None, &opts, &Never).unwrap();
    let b = estimate_robust(&s.object, &image, pp(&s), None, &opts, &Never).unwrap();
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
    assert_eq!(
        a.estimate.intrinsics.f.to_bits(),
        b.estimate.intrinsics.f.to_bits()
    );
    let c = estimate_robust(
        &s.object,
        &image,
        pp(&s),
        None,
        &RobustOptions { seed: 5, ..opts },
        &Never,
    )
    .unwrap();
    assert!(rel(c.estimate.intrinsics.f, a.estimate.intrinsics.f) < 1e-6);
}

#[test]
fn a_mirrored_plane_frame_gives_the_same_camera_and_inliers() {
    for seed in 20..25u64 {
        let (s, image, truth) = outlier_scene(seed, 300, 0.5, 0.5);
        let mirrored: Vec<Vector2<f64>> =
            s.object.iter().map(|p| Vector2::new(-p.x, p.y)).collect();
        let opts = RobustOptions::default();
        let a = estimate_robust(&s.object, &image, pp(&s), None, &opts, &Never).unwrap();
        let b = estimate_robust(&mirrored, &image, pp(&s), None, &opts, &Never).unwrap();
        assert_eq!(a.inliers, b.inliers, "seed {seed}");
        assert_eq!(a.inliers, truth, "seed {seed}");
        assert!(rel(a.estimate.intrinsics.f, b.estimate.intrinsics.f) < 1e-8);
        assert!((a.estimate.intrinsics.alpha - b.estimate.intrinsics.alpha).abs() < 1e-8);
    }
}

#[test]
fn three_d_points_in_a_random_frame() {
    let (s, image, truth) = outlier_scene(31, 200, 0.4, 0.0);
    let mut rng = Rng::new(3);
    let q = rng.rotation();
    let o = Vector3::new(1.0, -2.0, 0.5);
    let world: Vec<Vector3<f64>> = s
        .object
        .iter()
        .map(|p| q * Vector3::new(p.x, p.y, 0.0) + o)
        .collect();
    let r = estimate_robust(
        &world,
        &image,
        pp(&s),
        None,
        &RobustOptions::default(),
        &Never,
    )
    .unwrap();
    assert_eq!(r.inliers, truth);
    assert!(rel(r.estimate.intrinsics.f, s.intrinsics.f) < 1e-9);
    let r_world = s.rotation * q.transpose();
    assert!(common::rotation_angle(&r.estimate.rotation, &r_world) < 1e-9);
}

#[test]
fn prosac_scores_find_the_model_in_fewer_samples() {
    let (s, image, truth) = outlier_scene(41, 500, 0.7, 0.5);
    // Scores that rank most inliers first (with a few mistakes).
    let mut rng = Rng::new(9);
    let scores: Vec<f64> = truth
        .iter()
        .map(|&t| if t { 1.0 } else { 0.0 } + rng.uniform(0.0, 0.8))
        .collect();
    let opts = RobustOptions {
        threshold: 2.0,
        ..RobustOptions::default()
    };
    let plain = estimate_robust(&s.object, &image, pp(&s), None, &opts, &Never).unwrap();
    let ranked = estimate_robust(&s.object, &image, pp(&s), Some(&scores), &opts, &Never).unwrap();
    assert_eq!(plain.inliers, ranked.inliers);
    assert!(
        ranked.samples * 5 < plain.samples,
        "{} vs {} samples",
        ranked.samples,
        plain.samples
    );
}

#[test]
fn fixed_alpha_solves_a_plane_parallel_to_a_camera_axis() {
    // Tilted about the camera x axis only: eq. (11) is degenerate for free alpha.
    let k = Intrinsics {
        f: 1200.0,
        alpha: 1.0,
        cx: 640.0,
        cy: 360.0,
    };
    let r = planecam::rotation::rvec_to_rotation(&Vector3::new(0.7, 0.0, 0.0));
    let t = Vector3::new(0.1, -0.2, 4.0);
    let mut rng = Rng::new(5);
    let object: Vec<Vector2<f64>> = (0..150)
        .map(|_| Vector2::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)))
        .collect();
    let s = Scene::new(k, r, t, object).unwrap();
    let mut image = s.image.clone();
    for q in image.iter_mut().step_by(3) {
        *q += Vector2::new(rng.uniform(30.0, 200.0), rng.uniform(-200.0, -30.0));
    }
    let free = estimate_robust(
        &s.object,
        &image,
        pp(&s),
        None,
        &RobustOptions::default(),
        &Never,
    );
    assert!(
        matches!(
            free,
            Err(Error::NoModelFound { .. }) | Err(Error::Degenerate(_))
        ),
        "{free:?}"
    );
    let mut opts = RobustOptions::default();
    opts.estimate.alpha = AlphaModel::Fixed(1.0);
    let fixed = estimate_robust(&s.object, &image, pp(&s), None, &opts, &Never).unwrap();
    assert_eq!(fixed.n_inliers, 100);
    assert!(rel(fixed.estimate.intrinsics.f, 1200.0) < 1e-9);
}

#[test]
fn bad_input_gives_typed_errors() {
    let (s, image, _) = outlier_scene(51, 50, 0.2, 0.0);
    let p = pp(&s);
    let opts = RobustOptions::default();
    // All outliers: pixels unrelated to the plane points.
    let mut rng = Rng::new(1);
    let noise: Vec<Vector2<f64>> = (0..200)
        .map(|_| Vector2::new(rng.uniform(0.0, 1920.0), rng.uniform(0.0, 1080.0)))
        .collect();
    let plane: Vec<Vector2<f64>> = (0..200)
        .map(|_| Vector2::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)))
        .collect();
    match estimate_robust(
        &plane,
        &noise,
        Vector2::new(959.5, 539.5),
        None,
        &opts,
        &Never,
    ) {
        Err(e @ Error::NoModelFound { .. }) => {
            let m = e.to_string();
            assert!(
                m.contains("no model found")
                    && m.contains("samples")
                    && m.contains("behind_camera"),
                "{m}"
            );
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        estimate_robust(&s.object[..3], &image[..3], p, None, &opts, &Never),
        Err(Error::TooFewPoints { got: 3, .. })
    ));
    let mut nan = image.clone();
    nan[7].y = f64::NAN;
    let e = estimate_robust(&s.object, &nan, p, None, &opts, &Never).unwrap_err();
    assert_eq!(e.to_string(), "image_points[7] is NaN");
    for t in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = estimate_robust(
            &s.object,
            &image,
            p,
            None,
            &RobustOptions {
                threshold: t,
                ..opts
            },
            &Never,
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                Error::InvalidValue {
                    arg: Arg::Threshold,
                    ..
                }
            ),
            "{e:?}"
        );
        assert!(e.to_string().starts_with("threshold must be a positive"));
    }
    for c in [0.0, 1.0, f64::NAN] {
        let e = estimate_robust(
            &s.object,
            &image,
            p,
            None,
            &RobustOptions {
                confidence: c,
                ..opts
            },
            &Never,
        )
        .unwrap_err();
        assert!(matches!(
            e,
            Error::InvalidValue {
                arg: Arg::Confidence,
                ..
            }
        ));
    }
    let e = estimate_robust(&s.object, &image, p, Some(&[1.0; 3]), &opts, &Never).unwrap_err();
    assert!(matches!(
        e,
        Error::InvalidValue {
            arg: Arg::Scores,
            ..
        }
    ));
    let mut sc = vec![1.0; 50];
    sc[4] = f64::NAN;
    let e = estimate_robust(&s.object, &image, p, Some(&sc), &opts, &Never).unwrap_err();
    assert_eq!(e.to_string(), "scores[4] is NaN");
    let e = estimate_robust(
        &s.object,
        &image,
        p,
        None,
        &RobustOptions {
            f_range: Some((100.0, 10.0)),
            ..opts
        },
        &Never,
    )
    .unwrap_err();
    assert!(matches!(
        e,
        Error::InvalidValue {
            arg: Arg::FRange,
            ..
        }
    ));
}
