//! The plane-to-image homography H of paper eq. (8): s_i (u_i, v_i, 1)^T = H (x_i, y_i, 1)^T.
//!
//! Two estimators, both on Hartley-normalized coordinates (centroid at the origin, RMS distance
//! sqrt 2), so their accuracy does not depend on the units of either point set:
//! - [`homography_4pt`] ([`crate::solvers::homography_4pt`]): the exact closed form for four points (projective bases, no
//!   iteration, no allocation);
//! - [`homography_dlt`] ([`dlt`]): the direct linear transform for N >= 4 points. The 2N x 9 design
//!   matrix is reduced to a 9 x 9 triangle by Givens rotations, one row at a time (no heap
//!   allocation, and no squaring of the condition number as A^T A would do), and the null
//!   vector is the right singular vector of that triangle with the smallest singular value.
//!
//! The returned H is scaled to unit Frobenius norm; its sign is not fixed here.
//!
//! Normalization is in [`normalization`], the diagnosis of degenerate input in [`diagnosis`].

pub mod diagnosis;
pub mod dlt;
pub mod normalization;

use nalgebra::{Matrix3, Vector2, Vector3};

use crate::checks::check_counts;
use crate::error::Result;

pub use crate::solvers::homography_4pt::{homography_4pt, homography_4pt_about};
pub use diagnosis::principal_spread;
pub use dlt::{homography_dlt, homography_dlt_about, homography_dlt_weighted_about, DltFit};
pub use normalization::COLLINEAR_TOL;

/// The homography from N >= 4 correspondences: the exact closed form for N = 4, the
/// normalized DLT otherwise.
pub fn homography(object: &[Vector2<f64>], image: &[Vector2<f64>]) -> Result<Matrix3<f64>> {
    homography_about(object, image, &Vector2::zeros())
}

/// [`homography`] with the pixels taken relative to `image_origin` (see
/// [`homography_4pt_about`]).
pub fn homography_about(
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    image_origin: &Vector2<f64>,
) -> Result<Matrix3<f64>> {
    if let (Ok(o), Ok(i)) = (
        <&[Vector2<f64>; 4]>::try_from(object),
        <&[Vector2<f64>; 4]>::try_from(image),
    ) {
        homography_4pt_about(o, i, image_origin)
    } else {
        homography_dlt_about(object, image, image_origin).map(|fit| fit.h)
    }
}

/// The plane-to-image homography of N >= 4 correspondences, with the same input checks as
/// [`crate::solve::solve_p4p`]: exact for N = 4, normalized DLT otherwise (see the module docs).
pub fn find_homography(object: &[Vector2<f64>], image: &[Vector2<f64>]) -> Result<Matrix3<f64>> {
    check_counts(object, image)?;
    homography(object, image)
}

/// Applies a homography to a plane point; `None` for points mapped to infinity.
pub fn apply(h: &Matrix3<f64>, p: &Vector2<f64>) -> Option<Vector2<f64>> {
    let q = h * Vector3::new(p.x, p.y, 1.0);
    (q.z != 0.0).then(|| Vector2::new(q.x / q.z, q.y / q.z))
}

#[cfg(test)]
mod tests;
