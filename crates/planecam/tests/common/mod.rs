//! Helpers shared by the integration tests.
#![allow(dead_code)]

use nalgebra::{Matrix3, Vector3};

/// The angle of the rotation R_a^T R_b, radians.
pub fn rotation_angle(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    let d = a.transpose() * b;
    let w = Vector3::new(
        d[(2, 1)] - d[(1, 2)],
        d[(0, 2)] - d[(2, 0)],
        d[(1, 0)] - d[(0, 1)],
    );
    (0.5 * w.norm()).atan2(0.5 * (d.trace() - 1.0))
}

pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

use nalgebra::Vector2;
use planecam::camera::Intrinsics;
use planecam::sim::{general_scene, GeneralSceneSpec, Rng, Scene};

/// How well a point set fixes a homography, scale-free: for four points the smallest of their
/// triangles over the squared RMS radius of the set (1 for a square), for more the ratio of
/// the principal axes of the spread.
pub fn spread_quality(points: &[Vector2<f64>]) -> f64 {
    let n = points.len() as f64;
    let c = points.iter().fold(Vector2::zeros(), |a, p| a + p) / n;
    if points.len() == 4 {
        let area = |a: usize, b: usize, d: usize| {
            (points[b] - points[a]).perp(&(points[d] - points[a])).abs()
        };
        let areas = [area(1, 2, 3), area(0, 2, 3), area(0, 1, 3), area(0, 1, 2)];
        let r2 = points.iter().map(|p| (p - c).norm_squared()).sum::<f64>() / n;
        return areas.iter().cloned().fold(f64::INFINITY, f64::min) / r2;
    }
    let (thin, thick) = planecam::homography::principal_spread(points);
    (thin / thick).sqrt()
}

/// The RMS distance of points from their centroid.
pub fn radius(points: &[Vector2<f64>]) -> f64 {
    let n = points.len() as f64;
    let c = points.iter().fold(Vector2::zeros(), |a, p| a + p) / n;
    (points.iter().map(|p| (p - c).norm_squared()).sum::<f64>() / n).sqrt()
}

/// A random scene (see `planecam::sim::general_scene`) that is well posed: kappa > 1e-2 (away
/// from the degenerate set of eq. 11), object and image points not nearly collinear, and an
/// image of the target at least 0.05 f in RMS radius. Outside that set the problem itself is
/// ill-conditioned: there we measured that perturbing the pixels by one unit in their last
/// place moves f by as much as the solver's error (up to 4e-9), so no solver can promise 1e-9.
pub fn well_posed_scene(seed: u64, intrinsics: Intrinsics, points: usize) -> Scene {
    let spec = GeneralSceneSpec {
        intrinsics,
        points,
        tilt: (0.15, 1.3),
    };
    let mut rng = Rng::new(seed);
    loop {
        let s = general_scene(&mut rng, &spec);
        if s.true_conditioning() > 1e-2
            && spread_quality(&s.object) > 0.1
            && spread_quality(&s.image) > 0.1
            && radius(&s.image) > 0.05 * intrinsics.f
        {
            return s;
        }
    }
}
