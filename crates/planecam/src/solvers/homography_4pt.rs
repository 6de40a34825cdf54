//! The exact homography of four correspondences (paper eq. 8 with N = 4): projective bases, no
//! iteration, no allocation. The minimal solver of the robust estimator and the solver of
//! [`crate::solve::solve_p4p`] for four points.

use nalgebra::{Matrix3, Vector2, Vector3};

use crate::error::{Error, Result};
use crate::homography::diagnosis::diagnose;
use crate::homography::normalization::{
    denormalize, hartley, normalized, unit_frobenius, COLLINEAR_TOL,
};

/// The determinants of the four triples of four homogeneous points, D[k] omitting point k.
/// The points have third coordinate 1, so det [a b c] = (b - a) x (c - a) (twice the area).
fn triple_dets(p: &[Vector3<f64>; 4]) -> [f64; 4] {
    let det = |a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>| {
        (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x)
    };
    [
        det(&p[1], &p[2], &p[3]),
        det(&p[0], &p[2], &p[3]),
        det(&p[0], &p[1], &p[3]),
        det(&p[0], &p[1], &p[2]),
    ]
}

/// The matrix taking the canonical projective basis e1, e2, e3, (1, 1, 1) to the four points,
/// up to scale: [D0 p0, -D1 p1, D2 p2] (Cramer's rule for [p0 p1 p2] l = p3).
fn basis_matrix(p: &[Vector3<f64>; 4], d: &[f64; 4]) -> Matrix3<f64> {
    Matrix3::from_columns(&[p[0] * d[0], p[1] * (-d[1]), p[2] * d[2]])
}

/// Exact homography from four correspondences, no three points collinear in either set.
///
/// Both point sets are normalized, each is mapped from the canonical projective basis, and
/// H = B_image B_object^-1 (with the adjugate in place of the inverse: H is defined up to scale).
pub fn homography_4pt(
    object: &[Vector2<f64>; 4],
    image: &[Vector2<f64>; 4],
) -> Result<Matrix3<f64>> {
    homography_4pt_about(object, image, &Vector2::zeros())
}

/// [`homography_4pt`] with the pixels taken relative to `image_origin` (H maps to q - origin).
///
/// Use it to get H relative to the principal point: the offset is applied to the
/// normalization, so no precision is lost to cancellation between H's rows as happens when
/// T(-pp) is applied to a pixel homography afterwards.
pub fn homography_4pt_about(
    object: &[Vector2<f64>; 4],
    image: &[Vector2<f64>; 4],
    image_origin: &Vector2<f64>,
) -> Result<Matrix3<f64>> {
    let fail = || Error::Degenerate(diagnose(object, image));
    let (co, so) = hartley(object).ok_or_else(fail)?;
    let (ci, si) = hartley(image).ok_or_else(fail)?;
    let po = object.map(|p| normalized(&p, &co, so));
    let pi = image.map(|p| normalized(&p, &ci, si));
    let (dobj, dimg) = (triple_dets(&po), triple_dets(&pi));
    if dobj
        .iter()
        .chain(dimg.iter())
        .any(|d| d.abs() <= COLLINEAR_TOL)
    {
        return Err(fail());
    }
    let bo = basis_matrix(&po, &dobj);
    let bi = basis_matrix(&pi, &dimg);
    // adj(B) = det(B) B^-1; for a 3x3 matrix adj(B)^T has the cross products of columns as rows.
    let (b0, b1, b2) = (bo.column(0), bo.column(1), bo.column(2));
    let adj = Matrix3::from_rows(&[
        b1.cross(&b2).transpose(),
        b2.cross(&b0).transpose(),
        b0.cross(&b1).transpose(),
    ]);
    let hn = bi * adj;
    unit_frobenius(denormalize(&hn, &co, so, &(ci - image_origin), si)).ok_or_else(fail)
}
