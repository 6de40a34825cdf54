//! The maximum-likelihood estimator: exact on exact data, the fixed-alpha and known-K modes,
//! the fallback start, and honest uncertainty.

mod common;

use common::{rel, rotation_angle, well_posed_scene};
use nalgebra::{Matrix3, Rotation3, Unit, Vector2, Vector3};
use planecam::camera::{Camera, Intrinsics};
use planecam::interrupt::Never;
use planecam::sim::{Rng, Scene};
use planecam::{
    estimate, estimate_pose, solve_p4p, AlphaModel, Degeneracy, Error, EstimateOptions,
    SolveOptions, Start,
};

const CAM: Intrinsics = Intrinsics {
    f: 1000.0,
    alpha: 0.8,
    cx: 255.5,
    cy: 255.5,
};

fn noisy(s: &Scene, rng: &mut Rng, sigma: f64) -> Vec<Vector2<f64>> {
    s.image
        .iter()
        .map(|q| q + Vector2::new(rng.normal(), rng.normal()) * sigma)
        .collect()
}

#[test]
fn exact_data_gives_the_truth_and_the_linear_solution() {
    let mut rng = Rng::new(1);
    for k in 0..300u64 {
        let intr = Intrinsics {
            f: rng.uniform(200.0, 5000.0),
            alpha: rng.uniform(0.5, 2.0),
            cx: rng.uniform(0.0, 1000.0),
            cy: rng.uniform(0.0, 1000.0),
        };
        let n = [4, 6, 20][k as usize % 3];
        let s = well_posed_scene(k, intr, n);
        let pp = intr.principal_point();
        let e = estimate(&s.object, &s.image, pp, &EstimateOptions::default(), &Never).unwrap();
        let l = solve_p4p(&s.object, &s.image, pp, &SolveOptions::default(), &Never).unwrap();
        assert!(rel(e.intrinsics.f, intr.f) < 1e-9 && rel(e.intrinsics.alpha, intr.alpha) < 1e-9);
        assert!(rotation_angle(&e.rotation, &s.rotation) < 1e-8);
        assert!((e.translation - s.translation).norm() < 1e-8 * s.translation.norm());
        assert!(rel(e.intrinsics.f, l.intrinsics.f) < 1e-9);
        assert_eq!(e.start, Start::Linear);
        assert!(e.converged);
    }
}

fn tilted_about_x(n: usize) -> Scene {
    let r = Rotation3::from_axis_angle(&Vector3::x_axis(), 0.6)
        * Rotation3::from_axis_angle(&Vector3::z_axis(), 0.3);
    let mut rng = Rng::new(n as u64);
    let obj = (0..n)
        .map(|_| Vector2::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)))
        .collect();
    Scene::new(CAM, r.into_inner(), Vector3::new(0.2, -0.1, 6.0), obj).unwrap()
}

#[test]
fn fix_alpha_recovers_f_where_the_plane_is_parallel_to_the_x_axis() {
    let s = tilted_about_x(8);
    let pp = CAM.principal_point();
    assert!(matches!(
        solve_p4p(&s.object, &s.image, pp, &SolveOptions::default(), &Never),
        Err(Error::Degenerate(Degeneracy::ParallelToAxis { .. }))
    ));
    let e = estimate(&s.object, &s.image, pp, &EstimateOptions::default(), &Never).unwrap_err();
    assert!(e.to_string().contains("alpha=\"prior\""), "{e}");
    let opts = EstimateOptions {
        alpha: AlphaModel::Fixed(0.8),
        ..EstimateOptions::default()
    };
    let e = estimate(&s.object, &s.image, pp, &opts, &Never).unwrap();
    assert!(rel(e.intrinsics.f, 1000.0) < 1e-9, "{}", e.intrinsics.f);
    assert_eq!(e.intrinsics.alpha, 0.8);
    assert_eq!(e.start, Start::FixedAlpha);
    assert!(rotation_angle(&e.rotation, &s.rotation) < 1e-8);
    // alpha is fixed: its variance is exactly zero; f's is finite (with the given sigma).
    let e = estimate(
        &s.object,
        &s.image,
        pp,
        &EstimateOptions {
            sigma: Some(0.5),
            ..opts
        },
        &Never,
    )
    .unwrap();
    assert_eq!(e.std()[1], 0.0);
    assert!(e.std()[0].is_finite() && e.std()[0] > 0.0);
}

#[test]
fn fronto_parallel_stays_degenerate_even_with_fixed_alpha() {
    let obj: Vec<_> = [
        (-1.0, -1.0),
        (1.0, -1.0),
        (1.0, 1.0),
        (-1.0, 1.0),
        (0.2, 0.3),
    ]
    .iter()
    .map(|&(x, y)| Vector2::new(x, y))
    .collect();
    let r = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.4).into_inner();
    let s = Scene::new(CAM, r, Vector3::new(0.0, 0.0, 5.0), obj).unwrap();
    let opts = EstimateOptions {
        alpha: AlphaModel::Fixed(0.8),
        ..EstimateOptions::default()
    };
    let e = estimate(&s.object, &s.image, CAM.principal_point(), &opts, &Never).unwrap_err();
    assert!(
        matches!(e, Error::Degenerate(Degeneracy::FrontoParallel { .. })),
        "{e:?}"
    );
    assert!(e.to_string().contains("estimate_pose"));
}

#[test]
fn estimate_pose_recovers_the_pose_with_known_intrinsics() {
    for k in 0..100u64 {
        let s = well_posed_scene(1000 + k, CAM, 4 + (k as usize % 5));
        let e = estimate_pose(
            &s.object,
            &s.image,
            &Camera::pinhole(CAM),
            &EstimateOptions::default(),
            &Never,
        )
        .unwrap();
        assert!(rotation_angle(&e.rotation, &s.rotation) < 1e-8, "{k}");
        assert!((e.translation - s.translation).norm() < 1e-8 * s.translation.norm());
        assert_eq!(e.intrinsics, CAM);
        assert_eq!(e.start, Start::Homography);
        // Noisy: still close, and the std of f and alpha are zero (they are given).
        let mut rng = Rng::new(k);
        let img = noisy(&s, &mut rng, 0.3);
        let e = estimate_pose(
            &s.object,
            &img,
            &Camera::pinhole(CAM),
            &EstimateOptions {
                sigma: Some(0.3),
                ..Default::default()
            },
            &Never,
        )
        .unwrap();
        assert!(e.std()[..9].iter().all(|v| *v == 0.0));
        assert!(e.std()[9..].iter().all(|v| v.is_finite() && *v > 0.0));
    }
}

#[test]
fn without_a_real_linear_solution_the_fallback_still_answers() {
    let mut rng = Rng::new(77);
    let (mut failed_linear, mut fallback_ok) = (0, 0);
    for k in 0..300u64 {
        let s = planecam::sim::general_scene(
            &mut rng,
            &planecam::sim::GeneralSceneSpec {
                intrinsics: CAM,
                points: 8,
                tilt: (0.1, 1.0),
            },
        );
        let img: Vec<_> = s
            .image
            .iter()
            .map(|q| q + Vector2::new(rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5)))
            .collect();
        let pp = CAM.principal_point();
        if let Err(Error::NoRealSolution { .. }) =
            solve_p4p(&s.object, &img, pp, &SolveOptions::default(), &Never)
        {
            failed_linear += 1;
            let e = estimate(&s.object, &img, pp, &EstimateOptions::default(), &Never).unwrap();
            assert!(
                e.intrinsics.f.is_finite() && e.intrinsics.f > 0.0 && e.intrinsics.alpha > 0.0,
                "{k}"
            );
            assert_eq!(e.start, Start::Fallback);
            assert!(e.warnings.iter().any(|w| w.contains("no real solution")));
            // The refined answer fits the data at the noise level.
            assert!(e.reprojection_rms < 1.5, "{k}: rms {}", e.reprojection_rms);
            fallback_ok += 1;
        }
    }
    eprintln!("linear failed {failed_linear} of 300");
    assert!(failed_linear >= 5, "{failed_linear}");
    assert_eq!(fallback_ok, failed_linear);
}

#[test]
fn four_points_have_no_noise_estimate_unless_sigma_is_given() {
    let s = well_posed_scene(5, CAM, 4);
    let e = estimate(
        &s.object,
        &s.image,
        CAM.principal_point(),
        &EstimateOptions::default(),
        &Never,
    )
    .unwrap();
    assert!(e.std().iter().all(|v| v.is_nan()));
    assert!(e.warnings.iter().any(|w| w.contains("pass sigma")));
    let e = estimate(
        &s.object,
        &s.image,
        CAM.principal_point(),
        &EstimateOptions {
            sigma: Some(1.0),
            ..Default::default()
        },
        &Never,
    )
    .unwrap();
    // f, alpha and the pose are estimated; the principal point and distortion are fixed.
    let std = e.std();
    assert!([0, 1, 9, 10, 11, 12, 13, 14]
        .iter()
        .all(|&i| std[i].is_finite() && std[i] > 0.0));
    assert!((2..9).all(|i| std[i] == 0.0));
    // Four points with 1 px noise leave alpha (free, the paper's model) uncertain to 38 %: the
    // one warning says so.
    assert!(std[1] > 0.05 * e.intrinsics.alpha);
    assert_eq!(e.warnings.len(), 1, "{:?}", e.warnings);
    assert!(e.warnings[0].contains("does not determine alpha"));
    let bad = EstimateOptions {
        sigma: Some(-1.0),
        ..Default::default()
    };
    assert!(
        estimate(&s.object, &s.image, CAM.principal_point(), &bad, &Never)
            .unwrap_err()
            .to_string()
            .contains("sigma")
    );
}

#[test]
fn reported_std_matches_the_spread_of_estimates() {
    // 20 points, sigma 0.5 px: the mean reported std of f is close to the RMS error of f.
    let s = well_posed_scene(42, CAM, 20);
    let mut rng = Rng::new(3);
    let (mut se, mut sstd, draws) = (0.0, 0.0, 300);
    for _ in 0..draws {
        let img = noisy(&s, &mut rng, 0.5);
        let e = estimate(
            &s.object,
            &img,
            CAM.principal_point(),
            &EstimateOptions::default(),
            &Never,
        )
        .unwrap();
        se += (e.intrinsics.f - CAM.f).powi(2);
        sstd += e.std()[0];
    }
    let (rmse, mean_std) = ((se / draws as f64).sqrt(), sstd / draws as f64);
    eprintln!("std {mean_std} vs rmse {rmse}");
    assert!(
        (mean_std / rmse - 1.0).abs() < 0.25,
        "std {mean_std} vs rmse {rmse}"
    );
}

#[test]
fn three_d_input_gives_the_same_intrinsics_and_a_consistent_covariance() {
    let s = well_posed_scene(8, CAM, 12);
    let mut rng = Rng::new(4);
    let img = noisy(&s, &mut rng, 0.5);
    let q = Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(1.0, 2.0, 3.0)), 0.9)
        .into_inner();
    let o = Vector3::new(5.0, -3.0, 10.0);
    let world: Vec<_> = s
        .object
        .iter()
        .map(|p| q * Vector3::new(p.x, p.y, 0.0) + o)
        .collect();
    let pp = CAM.principal_point();
    let e2 = estimate(&s.object, &img, pp, &EstimateOptions::default(), &Never).unwrap();
    let e3 = estimate(&world, &img, pp, &EstimateOptions::default(), &Never).unwrap();
    assert!(rel(e3.intrinsics.f, e2.intrinsics.f) < 1e-8);
    assert!(rel(e3.std()[0], e2.std()[0]) < 1e-6);
    // Rotation angles are about camera axes: the same in both frames.
    for i in 9..12 {
        assert!(rel(e3.std()[i], e2.std()[i]) < 1e-6);
    }
    let m: Matrix3<f64> = e3.rotation * q;
    assert!(rotation_angle(&m, &e2.rotation) < 1e-8);
    // Monte Carlo check of the world-frame translation std (loose).
    let mut tz = Vec::new();
    for _ in 0..200 {
        let img = noisy(&s, &mut rng, 0.5);
        tz.push(
            estimate(&world, &img, pp, &EstimateOptions::default(), &Never)
                .unwrap()
                .translation,
        );
    }
    let mean = tz.iter().fold(Vector3::zeros(), |a, t| a + t) / tz.len() as f64;
    let sd = (tz.iter().map(|t| (t - mean).x.powi(2)).sum::<f64>() / tz.len() as f64).sqrt();
    assert!(
        (e3.std()[12] / sd - 1.0).abs() < 0.3,
        "{} vs {}",
        e3.std()[12],
        sd
    );
}
