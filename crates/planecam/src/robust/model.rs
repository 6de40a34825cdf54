//! From four correspondences to a camera, rejecting a sample as early as possible.
//!
//! What the paper gives for free: with the principal point known, four coplanar points
//! determine f, alpha, R and t uniquely (eqs. 8-10), so a sample either yields a real,
//! plausible camera with every point in front, or it contains an outlier (or is degenerate).
//! The tests, cheapest first, all before any point is scored:
//!
//! 1. **collinear**: a triangle of the sample, in the plane or in the image, is too thin
//!    (twice its area below [`COLLINEAR_SAMPLE_TOL`] times the squared RMS radius of the four
//!    points): no unique homography (paper, section 4);
//! 2. **behind the camera**, still before the homography: if every point has positive depth
//!    w_i, then det[q_i q_j q_k] = det(H) det[p_i p_j p_k] / (w_i w_j w_k) for every triple
//!    of homogeneous points (third coordinate 1), so the four ratios of image to plane triangle
//!    orientations have one sign. Mixed signs mean no camera sees all four points in front
//!    (the oriented constraint of Chum, Werner & Matas, "Epipolar geometry estimation via
//!    RANSAC benefits from the oriented epipolar constraint", ICPR 2004, for homographies);
//!    a mirrored plane frame flips all four signs alike and passes;
//! 3. **degenerate**: the eq. (11) conditioning is below the tolerance;
//! 4. **no real solution**: eq. (10) gives u = 1/f^2 <= 0 or w = 1/(alpha f)^2 <= 0;
//! 5. **f range**, 6. **alpha range**: the camera is implausible.

use nalgebra::{Matrix3, Vector2};

use crate::camera::Intrinsics;
use crate::error::Error;
use crate::homography::dlt::homography_dlt_weighted_about;
use crate::robust::scoring::Hypothesis;
use crate::solvers::eq10::{eq10_system, fixed_alpha_u};
use crate::solvers::homography_4pt::homography_4pt_about;
use crate::solvers::planar_pose::pose_from_homography;
use crate::solvers::solve_from_homography;

/// Relative area below which a triangle of a sample counts as collinear (twice the area over
/// the squared RMS distance of the four points from their centroid; 2 for a square's corners).
pub const COLLINEAR_SAMPLE_TOL: f64 = 1e-3;

/// Why a sample or a refit gave no hypothesis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rejection {
    Collinear,
    BehindCamera,
    Degenerate,
    NoRealSolution,
    FocalRange,
    AspectRange,
}

/// What a hypothesis must satisfy, and the fixed principal point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plausible {
    pub pp: Vector2<f64>,
    pub f_range: (f64, f64),
    pub alpha_range: (f64, f64),
    pub fix_alpha: Option<f64>,
    pub degeneracy_tol: f64,
}

/// The four triangle determinants of a sample, D[k] omitting point k.
fn triangles(p: &[Vector2<f64>; 4]) -> [f64; 4] {
    let det = |a: usize, b: usize, d: usize| (p[b] - p[a]).perp(&(p[d] - p[a]));
    [det(1, 2, 3), det(0, 2, 3), det(0, 1, 3), det(0, 1, 2)]
}

/// The squared RMS distance of four points from their centroid.
fn spread2(p: &[Vector2<f64>; 4]) -> f64 {
    let c = (p[0] + p[1] + p[2] + p[3]) * 0.25;
    p.iter().map(|q| (q - c).norm_squared()).sum::<f64>() * 0.25
}

/// Tests 1 and 2 on the raw coordinates (no homography yet). The orientation test runs
/// first, as it is the cheaper and refuses most samples with an outlier; a nearly collinear
/// sample may therefore be counted as behind the camera.
pub fn check_sample(object: &[Vector2<f64>; 4], image: &[Vector2<f64>; 4]) -> Option<Rejection> {
    let (dobj, dimg) = (triangles(object), triangles(image));
    // Branch-free: whether each pair of orientations differs, then one test that all agree.
    let differ = |k: usize| u8::from(dobj[k] > 0.0) ^ u8::from(dimg[k] > 0.0);
    let bits = differ(0) | differ(1) << 1 | differ(2) << 2 | differ(3) << 3;
    if bits != 0 && bits != 0b1111 {
        return Some(Rejection::BehindCamera);
    }
    let (to, ti) = (
        COLLINEAR_SAMPLE_TOL * spread2(object),
        COLLINEAR_SAMPLE_TOL * spread2(image),
    );
    if (0..4).any(|k| !(dobj[k].abs() > to && dimg[k].abs() > ti)) {
        return Some(Rejection::Collinear);
    }
    None
}

/// f for a fixed alpha from the homography relative to the principal point
/// ([`fixed_alpha_u`]).
fn fixed_alpha_focal(hc: &Matrix3<f64>, alpha: f64) -> Result<f64, Rejection> {
    let (u, _) = fixed_alpha_u(hc, alpha);
    if !(u > 0.0 && u.is_finite()) {
        return Err(Rejection::NoRealSolution);
    }
    Ok(1.0 / u.sqrt())
}

/// The camera of a homography relative to the principal point (tests 3 to 6).
pub fn camera_from_homography(
    hc: &Matrix3<f64>,
    object: &[Vector2<f64>],
    opts: &Plausible,
) -> Result<Hypothesis, Rejection> {
    let (intrinsics, rotation, translation) = match opts.fix_alpha {
        None => {
            // Eq. (10) and the plausibility of f and alpha first: most refused samples stop
            // here, before the pose (solve_from_homography repeats these few operations).
            let (a, b) = eq10_system(hc);
            let det = a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)];
            let u = (b[0] * a[(1, 1)] - a[(0, 1)] * b[1]) / det;
            let w = (a[(0, 0)] * b[1] - b[0] * a[(1, 0)]) / det;
            if u > 0.0 && w > 0.0 && u.is_finite() && w.is_finite() {
                let (f, alpha) = (1.0 / u.sqrt(), (u / w).sqrt());
                if !(f >= opts.f_range.0 && f <= opts.f_range.1) {
                    return Err(Rejection::FocalRange);
                }
                if !(alpha >= opts.alpha_range.0 && alpha <= opts.alpha_range.1) {
                    return Err(Rejection::AspectRange);
                }
            }
            match solve_from_homography(hc, &opts.pp, object, opts.degeneracy_tol) {
                Ok(s) => (s.intrinsics, s.rotation, s.translation),
                Err(Error::NoRealSolution { .. }) => return Err(Rejection::NoRealSolution),
                Err(Error::Degenerate(crate::error::Degeneracy::PointsBehindCamera { .. })) => {
                    return Err(Rejection::BehindCamera)
                }
                Err(_) => return Err(Rejection::Degenerate),
            }
        }
        Some(alpha) => {
            // With alpha fixed, a plane parallel to a camera x or y axis is fine (f rests on
            // the other equation); only a fronto-parallel view leaves f undetermined.
            let (a, _) = eq10_system(hc);
            if !(a.iter().any(|v| v.abs() > 0.0)) {
                return Err(Rejection::Degenerate);
            }
            let f = fixed_alpha_focal(hc, alpha)?;
            let (r, t) =
                pose_from_homography(hc, f, alpha, object).ok_or(Rejection::BehindCamera)?;
            let k = Intrinsics {
                f,
                alpha,
                cx: opts.pp.x,
                cy: opts.pp.y,
            };
            (k, r, t)
        }
    };
    let (f, alpha) = (intrinsics.f, intrinsics.alpha);
    if !(f >= opts.f_range.0 && f <= opts.f_range.1) {
        return Err(Rejection::FocalRange);
    }
    if opts.fix_alpha.is_none() && !(alpha >= opts.alpha_range.0 && alpha <= opts.alpha_range.1) {
        return Err(Rejection::AspectRange);
    }
    Ok(Hypothesis::new(intrinsics, rotation, translation))
}

/// The hypothesis of a minimal sample, or why there is none.
pub fn minimal(
    object: &[Vector2<f64>; 4],
    image: &[Vector2<f64>; 4],
    opts: &Plausible,
) -> Result<Hypothesis, Rejection> {
    if let Some(r) = check_sample(object, image) {
        return Err(r);
    }
    let hc = homography_4pt_about(object, image, &opts.pp).map_err(|_| Rejection::Collinear)?;
    camera_from_homography(&hc, object, opts)
}

/// The hypothesis of a weighted least-squares fit (normalized DLT, then eq. 10) to N >= 4
/// points, for the local optimization.
pub fn weighted(
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    weights: &[f64],
    opts: &Plausible,
) -> Result<Hypothesis, Rejection> {
    let fit = homography_dlt_weighted_about(object, image, Some(weights), &opts.pp)
        .map_err(|_| Rejection::Degenerate)?;
    camera_from_homography(&fit.h, object, opts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::rvec_to_rotation;
    use nalgebra::Vector3;

    fn camera() -> (Intrinsics, Matrix3<f64>, Vector3<f64>) {
        (
            Intrinsics {
                f: 900.0,
                alpha: 1.1,
                cx: 320.0,
                cy: 240.0,
            },
            rvec_to_rotation(&Vector3::new(0.5, -0.3, 0.2)),
            Vector3::new(-0.2, 0.1, 4.0),
        )
    }

    fn opts(k: &Intrinsics) -> Plausible {
        Plausible {
            pp: k.principal_point(),
            f_range: (10.0, 1e5),
            alpha_range: (0.5, 2.0),
            fix_alpha: None,
            degeneracy_tol: 1e-6,
        }
    }

    #[test]
    fn an_exact_sample_gives_its_camera_and_a_mirrored_frame_the_same_intrinsics() {
        let (k, r, t) = camera();
        let o = [
            Vector2::new(0.0, 0.0),
            Vector2::new(1.0, 0.1),
            Vector2::new(0.9, 1.0),
            Vector2::new(-0.1, 0.8),
        ];
        let i = o.map(|p| k.project(&(r * Vector3::new(p.x, p.y, 0.0) + t)).unwrap());
        let h = minimal(&o, &i, &opts(&k)).unwrap();
        assert!((h.intrinsics.f - 900.0).abs() < 1e-8);
        assert!((h.intrinsics.alpha - 1.1).abs() < 1e-11);
        assert!(h.error2(&o[2], &i[2]) < 1e-18);
        let mirrored = o.map(|p| Vector2::new(-p.x, p.y));
        let hm = minimal(&mirrored, &i, &opts(&k)).unwrap();
        assert!((hm.intrinsics.f - 900.0).abs() < 1e-8);
        // A point behind the camera (depth r31 x + r32 y + t3 < 0), projected through it:
        // the orientation test refuses the sample before any homography.
        let n2 = r[(2, 0)].powi(2) + r[(2, 1)].powi(2);
        let pb = Vector2::new(r[(2, 0)], r[(2, 1)]) * (-2.0 * t.z / n2);
        let xb = r * Vector3::new(pb.x, pb.y, 0.0) + t;
        assert!(xb.z < 0.0);
        let (mut ob, mut ib) = (o, i);
        ob[3] = pb;
        ib[3] = k.project(&xb).unwrap();
        assert_eq!(check_sample(&ob, &ib), Some(Rejection::BehindCamera));
        // Nearly collinear points of a valid view: past the orientation test, refused as
        // collinear.
        let mut line = o;
        line[3] = (o[0] + o[1]) * 0.5 + Vector2::new(-1e-6, 1e-5);
        let il = line.map(|p| k.project(&(r * Vector3::new(p.x, p.y, 0.0) + t)).unwrap());
        assert_eq!(check_sample(&line, &il), Some(Rejection::Collinear));
        // A focal range that excludes 900 px.
        let narrow = Plausible {
            f_range: (10.0, 500.0),
            ..opts(&k)
        };
        assert_eq!(minimal(&o, &i, &narrow), Err(Rejection::FocalRange));
        let fixed = Plausible {
            fix_alpha: Some(1.1),
            ..opts(&k)
        };
        let hf = minimal(&o, &i, &fixed).unwrap();
        assert!((hf.intrinsics.f - 900.0).abs() < 1e-8);
    }
}
