//! The start of the single-view refinement: the paper's linear solver (eq. 10 for f and
//! alpha, eq. 9 for the pose), its fixed-alpha variant (both equations of eq. 10 for f alone),
//! and, when eq. (10) has no real solution, the best f on a logarithmic search; for a known
//! lens, on undistorted pixels.

use nalgebra::{Matrix3, Vector2};

use super::options::invalid;
use super::options::EstimateOptions;
use super::result::Start;
use crate::camera::{Camera, Intrinsics};
use crate::degeneracy::classify;
use crate::error::{Arg, Degeneracy, Error, Result};
use crate::homography::homography_about;
use crate::refine::Pose;
use crate::solvers::eq10::fixed_alpha_u;
use crate::solvers::planar_pose::pose_from_homography;
use crate::solvers::solve_from_homography;

/// f for fixed alpha from eq. (10) ([`fixed_alpha_u`]). `Err` for a degenerate system,
/// `Ok(None)` when u <= 0.
fn fixed_alpha_focal(
    hc: &Matrix3<f64>,
    alpha: f64,
    object: &[Vector2<f64>],
    tol: f64,
) -> Result<Option<f64>> {
    let (u, size) = fixed_alpha_u(hc, alpha);
    if !(size > tol) {
        return Err(Error::Degenerate(classify(hc, object, size)));
    }
    Ok((u > 0.0 && u.is_finite()).then(|| 1.0 / u.sqrt()))
}

/// A pinhole camera's intrinsics with the principal point `pp`.
fn pinhole(f: f64, alpha: f64, pp: &Vector2<f64>) -> Intrinsics {
    Intrinsics {
        f,
        alpha,
        cx: pp.x,
        cy: pp.y,
    }
}

/// The best f on a logarithmic search, for a fixed alpha, poses from the homography.
fn search_focal(
    hc: &Matrix3<f64>,
    alpha: f64,
    pp: &Vector2<f64>,
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    hint: Option<f64>,
    range: Option<(f64, f64)>,
) -> Option<(Intrinsics, Pose)> {
    let n = image.len() as f64;
    let radius = (image.iter().map(|q| (q - pp).norm_squared()).sum::<f64>() / n)
        .sqrt()
        .max(1.0);
    // 0.1 to 1000 radii of the points, or the plausible range of a prior on f (a nearly
    // fronto-parallel view fits almost as well with any f, and a search over all of them
    // picks an absurd one).
    let (lo, hi) = range.unwrap_or((0.1 * radius, 1000.0 * radius));
    let grid = (0..=90).map(|k| lo * (hi / lo).powf(k as f64 / 90.0));
    let hint = hint.filter(|f| (lo..=hi).contains(f));
    let mut best: Option<(f64, Intrinsics, Pose)> = None;
    for f in grid.chain(hint) {
        let Some((rotation, translation)) = pose_from_homography(hc, f, alpha, object) else {
            continue;
        };
        let k = pinhole(f, alpha, pp);
        let pose = Pose {
            rotation,
            translation,
        };
        let c = crate::refine::pinhole_cost(&k, &pose, object, image);
        if c.is_finite() && best.as_ref().is_none_or(|(bc, _, _)| c < *bc) {
            best = Some((c, k, pose));
        }
    }
    best.map(|(_, k, p)| (k, p))
}

/// The paper's linear start (or the fixed-alpha one, or the fallback search) from the
/// homography of `image` (pixels, already undistorted if the distortion is known).
pub(crate) fn linear_start(
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    pp: &Vector2<f64>,
    opts: &EstimateOptions,
    warnings: &mut Vec<String>,
) -> Result<(Intrinsics, Pose, Start)> {
    let hc = homography_about(object, image, pp)?;
    // One standard deviation of the prior on f either way.
    let range = opts
        .focal_prior
        .map(|(median, s)| (median * (-s).exp(), median * s.exp()));
    let behind = || {
        Error::Degenerate(Degeneracy::PointsBehindCamera {
            count: object.len(),
        })
    };
    let pose = |(rotation, translation)| Pose {
        rotation,
        translation,
    };
    match opts.alpha.known() {
        Some(alpha) => {
            let f = fixed_alpha_focal(&hc, alpha, object, opts.solve.degeneracy_tol)?;
            match f.and_then(|f| pose_from_homography(&hc, f, alpha, object).map(|p| (f, p))) {
                Some((f, p)) => Ok((pinhole(f, alpha, pp), pose(p), Start::FixedAlpha)),
                None => {
                    warnings.push(format!("eq. (10) with alpha = {alpha} has no positive 1/f^2; started from a search over f"));
                    let (k, p) = search_focal(&hc, alpha, pp, object, image, None, range)
                        .ok_or_else(behind)?;
                    Ok((k, p, Start::Fallback))
                }
            }
        }
        None => match solve_from_homography(&hc, pp, object, opts.solve.degeneracy_tol) {
            Ok(s) => Ok((
                s.intrinsics,
                Pose {
                    rotation: s.rotation,
                    translation: s.translation,
                },
                Start::Linear,
            )),
            Err(Error::NoRealSolution { u, w }) => {
                warnings.push(format!(
                    "the linear solver had no real solution (u = {u:.3e}, w = {w:.3e}); started from the best alpha = 1 solution of eq. (10) and a search over f"
                ));
                let hint = fixed_alpha_focal(&hc, 1.0, object, 0.0).ok().flatten();
                let (k, p) =
                    search_focal(&hc, 1.0, pp, object, image, hint, range).ok_or_else(behind)?;
                Ok((k, p, Start::Fallback))
            }
            Err(e) => Err(e),
        },
    }
}

/// Refuses given distortion coefficients that fold over inside the image.
pub(crate) fn check_fold(camera: &Camera, opts: &EstimateOptions) -> Result<()> {
    let Some((w, h)) = opts.image_size else {
        return Ok(());
    };
    match camera.fold_radius_in_image(w, h) {
        None => Ok(()),
        Some(r) => Err(invalid(
            Arg::Distortion,
            format!(
                "{:?} folds over {r:.0} px from the principal point, inside the {w} x {h} image (the model is not one-to-one there): check the coefficients and their order (k1, k2, p1, p2, k3)",
                camera.distortion.to_array()
            ),
        )),
    }
}

/// Undistorts pixels with a known camera (for the linear start of a known lens).
pub(crate) fn undistort_all(camera: &Camera, image: &[Vector2<f64>]) -> Result<Vec<Vector2<f64>>> {
    image
        .iter()
        .enumerate()
        .map(|(i, q)| camera.undistort_pixel(q, Arg::ImagePoints, i))
        .collect()
}
