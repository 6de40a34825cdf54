//! Property tests: on noise-free scenes the solver is exact (to rounding), for N = 4 and
//! N > 4, principal points anywhere, f from 100 to 10 000 px, alpha from 0.3 to 3.

mod common;

use common::{rel, rotation_angle, well_posed_scene};
use nalgebra::{Matrix3, Vector2, Vector3};
use planecam::camera::Intrinsics;
use planecam::homography::{homography_4pt, homography_dlt};
use planecam::interrupt::Never;
use planecam::sim::{Rng, Scene};
use planecam::{solve_p4p, SolveOptions};
use proptest::prelude::*;

fn scene(seed: u64, f: f64, alpha: f64, cx: f64, cy: f64, points: usize) -> Scene {
    well_posed_scene(seed, Intrinsics { f, alpha, cx, cy }, points)
}

fn check_exact(
    s: &Scene,
    got_f: f64,
    got_alpha: f64,
    got_r: &Matrix3<f64>,
    got_t: &Vector3<f64>,
) -> Result<(), TestCaseError> {
    let c = &s.intrinsics;
    prop_assert!(rel(got_f, c.f) < 1e-9, "f {} vs {}", got_f, c.f);
    prop_assert!(
        rel(got_alpha, c.alpha) < 1e-9,
        "alpha {} vs {}",
        got_alpha,
        c.alpha
    );
    let ang = rotation_angle(got_r, &s.rotation);
    prop_assert!(ang < 1e-8, "rotation off by {} rad", ang);
    let terr = (got_t - s.translation).norm() / s.translation.norm();
    prop_assert!(terr < 1e-8, "t relative error {}", terr);
    Ok(())
}

fn params() -> impl Strategy<Value = (u64, f64, f64, f64, f64)> {
    (
        any::<u64>(),
        100.0..10_000.0f64,
        0.3..3.0f64,
        -2000.0..3000.0f64,
        -2000.0..3000.0f64,
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn exact_recovery_plane_coordinates((seed, f, alpha, cx, cy) in params(), n in prop_oneof![Just(4usize), 5usize..40]) {
        let s = scene(seed, f, alpha, cx, cy, n);
        let sol = solve_p4p(&s.object, &s.image, Vector2::new(cx, cy), &SolveOptions::default(), &Never).unwrap();
        check_exact(&s, sol.intrinsics.f, sol.intrinsics.alpha, &sol.rotation, &sol.translation)?;
        prop_assert!(sol.reprojection_rms < 1e-6 * f.max(cx.abs()).max(cy.abs()) * 1e-3);
        prop_assert!(rel(sol.conditioning, s.true_conditioning()) < 1e-6);
        prop_assert!((sol.rotation.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn exact_recovery_3d_points_in_a_random_frame((seed, f, alpha, cx, cy) in params(), n in prop_oneof![Just(4usize), 5usize..40], frame_seed in any::<u64>()) {
        let s = scene(seed, f, alpha, cx, cy, n);
        // A random world frame: X = Q [x, y, 0] + o, so X_cam = R Q^T (X - o) + t.
        let mut rng = Rng::new(frame_seed);
        let q = rng.rotation();
        // The frame origin within a few target sizes: world coordinates far from the target carry
        // rounding of eps |o| relative to its size, and at |o| ~ 50 that alone moves f by up to
        // 2e-9 for four points (measured), however the plane is then fitted.
        let o = Vector3::new(rng.uniform(-5.0, 5.0), rng.uniform(-5.0, 5.0), rng.uniform(-5.0, 5.0));
        let world: Vec<Vector3<f64>> = s.object.iter().map(|p| q * Vector3::new(p.x, p.y, 0.0) + o).collect();
        let r_world = s.rotation * q.transpose();
        let t_world = s.translation - r_world * o;
        let sol = solve_p4p(&world, &s.image, Vector2::new(cx, cy), &SolveOptions::default(), &Never).unwrap();
        prop_assert!(rel(sol.intrinsics.f, f) < 1e-9);
        prop_assert!(rel(sol.intrinsics.alpha, alpha) < 1e-9);
        prop_assert!(rotation_angle(&sol.rotation, &r_world) < 1e-8);
        prop_assert!((sol.translation - t_world).norm() / t_world.norm() < 1e-8);
        // The pose holds for the points as given.
        for (x, uv) in world.iter().zip(&s.image) {
            let p = sol.intrinsics.project(&(sol.rotation * x + sol.translation)).unwrap();
            prop_assert!((p - uv).norm() < 1e-6 * f);
        }
    }

    #[test]
    fn four_point_homography_agrees_with_the_dlt((seed, f, alpha, cx, cy) in params()) {
        let s = scene(seed, f, alpha, cx, cy, 4);
        let o: [Vector2<f64>; 4] = s.object[..].try_into().unwrap();
        let i: [Vector2<f64>; 4] = s.image[..].try_into().unwrap();
        let h4 = homography_4pt(&o, &i).unwrap();
        let hd = homography_dlt(&s.object, &s.image).unwrap().h;
        // Compare in coordinates where both point sets have centroid 0 and unit spread, so that
        // the comparison does not depend on pixel offsets or units.
        let (to, ti) = (normalizer(&s.object), normalizer(&s.image));
        let unit = |h: Matrix3<f64>| { let m = ti * h * to.try_inverse().unwrap(); m / m.norm() };
        let (a, b) = (unit(h4), unit(hd));
        let d = (a - b).norm().min((a + b).norm());
        prop_assert!(d < 1e-12, "4-point and DLT homographies differ by {}", d);
    }
}

#[test]
fn the_pose_is_world_to_camera_with_points_in_front() {
    let s = scene(3, 800.0, 0.9, 320.0, 240.0, 12);
    let sol = solve_p4p(
        &s.object,
        &s.image,
        Vector2::new(320.0, 240.0),
        &SolveOptions::default(),
        &Never,
    )
    .unwrap();
    for p in &s.object {
        let xc = sol.rotation * Vector3::new(p.x, p.y, 0.0) + sol.translation;
        assert!(xc.z > 0.0);
    }
    let h = sol.homography;
    let kr = sol.k()
        * Matrix3::from_columns(&[
            sol.rotation.column(0).into(),
            sol.rotation.column(1).into(),
            sol.translation,
        ]);
    // H = s K (r1 r2 t) with s > 0.
    let ratio = h[(2, 2)] / kr[(2, 2)];
    assert!(ratio > 0.0);
    assert!((h - kr * ratio).norm() < 1e-12);
}

/// The similarity that moves a point set's centroid to 0 and its RMS radius to 1.
fn normalizer(p: &[Vector2<f64>]) -> Matrix3<f64> {
    let n = p.len() as f64;
    let c = p.iter().fold(Vector2::zeros(), |a, q| a + q) / n;
    let r = (p.iter().map(|q| (q - c).norm_squared()).sum::<f64>() / n).sqrt();
    Matrix3::new(
        1.0 / r,
        0.0,
        -c.x / r,
        0.0,
        1.0 / r,
        -c.y / r,
        0.0,
        0.0,
        1.0,
    )
}
