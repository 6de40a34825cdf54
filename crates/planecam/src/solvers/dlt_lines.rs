//! The plane-to-image homography H (paper eq. 8) from points and lines together: a normalised
//! direct linear transform, the start of an estimate from sports-field lines.
//!
//! A point (x, y) on the plane and its pixel q give the usual two rows q x (H X) = 0. A line
//! through the plane points A and B is l_p = A x B (homogeneous); its image l_i, fitted to the
//! line's pixels by total least squares (the pixels' principal axis), satisfies
//! l_p ~ H^T l_i, two linear rows in the entries of H: e_k . (H^T l_i) = 0 for an orthonormal
//! basis e_1, e_2 of the complement of l_p.
//!
//! Points and lines are normalised jointly: one similarity T_i on the image side (the centroid
//! and RMS spread of every pixel, of points and of lines), one T_p on the plane side (of the
//! points and the segments' ends); points map by T, lines by T^-T (Dubrofsky & Woodham,
//! "Combining line and point correspondences for homography estimation", ISVC 2008; Zeng,
//! Deng & Hu, "A note on the normalization of line correspondences for homography estimation",
//! 2008). The rows are reduced to a 9 x 9 triangle by Givens rotations and H is the right
//! singular vector of the smallest singular value, as in [`crate::homography`].
//!
//! Each point or line gives two equations and H has eight unknowns: fewer than four is
//! [`Error::TooFewElements`]; four or more that do not fix H (three lines through one point
//! with a fourth, parallel lines, ...) is [`Degeneracy::ElementsNotInGeneralPosition`],
//! decided on the plane side alone (the rank of the rows of the configuration mapped to itself,
//! which is what any exact image of it has). Circles do not enter this start (their image
//! conic fixes nothing linear in H before H is known); they enter the refinement only, as do
//! points off the plane.

use nalgebra::{Matrix2, Matrix3, SMatrix, Vector2, Vector3};

use crate::error::{Arg, Degeneracy, Error, Result};
use crate::homography::dlt::givens_fold;
use crate::homography::DltFit;

/// The least number of points and lines on the plane for the homography.
pub const MIN_ELEMENTS: usize = 4;

/// Relative second-smallest singular value of the configuration's own rows (the plane mapped
/// to itself) below which the points and lines do not fix a homography.
pub const GENERAL_POSITION_TOL: f64 = 1e-8;

/// A line on the plane through the plane points `a` and `b`, with pixels anywhere along its
/// image (at least two distinct ones).
#[derive(Debug, Clone, Copy)]
pub struct LineMatch<'a> {
    pub a: Vector2<f64>,
    pub b: Vector2<f64>,
    pub pixels: &'a [Vector2<f64>],
}

/// A similarity x -> s (x - c) of a point set: its centroid c and the scale bringing the RMS
/// distance from it to sqrt 2 (Hartley). `None` if the points coincide.
fn similarity<'a>(
    points: impl Iterator<Item = &'a Vector2<f64>> + Clone,
) -> Option<(Vector2<f64>, f64)> {
    let n = points.clone().count() as f64;
    let c = points.clone().fold(Vector2::zeros(), |a, p| a + p) / n;
    let rms = (points.map(|p| (p - c).norm_squared()).sum::<f64>() / n).sqrt();
    let s = std::f64::consts::SQRT_2 / rms;
    (rms > 0.0 && s.is_finite()).then_some((c, s))
}

/// The matrix of x -> s (x - c).
fn matrix_of((c, s): (Vector2<f64>, f64)) -> Matrix3<f64> {
    Matrix3::new(s, 0.0, -s * c.x, 0.0, s, -s * c.y, 0.0, 0.0, 1.0)
}

/// The line (a, b, c), a x + b y + c = 0 with a^2 + b^2 = 1, fitted to points by total least
/// squares (through their centroid, along their principal axis); `None` if they coincide.
pub fn fit_line(points: &[Vector2<f64>]) -> Option<Vector3<f64>> {
    let n = points.len() as f64;
    let c = points.iter().fold(Vector2::zeros(), |a, p| a + p) / n;
    let scatter = points.iter().fold(Matrix2::zeros(), |m, p| {
        let d = p - c;
        m + d * d.transpose()
    });
    if !(scatter.trace() > 0.0) {
        return None;
    }
    let eig = scatter.symmetric_eigen();
    let k = if eig.eigenvalues[0] <= eig.eigenvalues[1] {
        0
    } else {
        1
    };
    let normal: Vector2<f64> = eig.eigenvectors.column(k).into();
    Some(Vector3::new(normal.x, normal.y, -normal.dot(&c)))
}

/// Two unit vectors spanning the orthogonal complement of `l` (non-zero).
fn complement(l: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let u = l.normalize();
    let k = (0..3)
        .min_by(|&a, &b| u[a].abs().total_cmp(&u[b].abs()))
        .unwrap_or(0);
    let e1 = u.cross(&Vector3::ith(k, 1.0)).normalize();
    (e1, u.cross(&e1))
}

/// The two rows of a point: q x (H X) = 0 (X = (x, y, 1), q = (u, v) normalised).
fn point_rows(x: &Vector3<f64>, q: &Vector3<f64>) -> [[f64; 9]; 2] {
    let (u, v) = (q.x, q.y);
    [
        [-x.x, -x.y, -1.0, 0.0, 0.0, 0.0, u * x.x, u * x.y, u],
        [0.0, 0.0, 0.0, -x.x, -x.y, -1.0, v * x.x, v * x.y, v],
    ]
}

/// The two rows of a line: e_k . (H^T l_i) = sum_jm l_i[j] H[j][m] e_k[m] = 0 for the basis
/// e_1, e_2 of the complement of the plane line l_p.
fn line_rows(lp: &Vector3<f64>, li: &Vector3<f64>) -> [[f64; 9]; 2] {
    let li = li.normalize();
    let (e1, e2) = complement(lp);
    let row = |e: &Vector3<f64>| std::array::from_fn(|k| li[k / 3] * e[k % 3]);
    [row(&e1), row(&e2)]
}

/// The singular values (ascending) and the right singular vector of the smallest of the rows
/// folded into `r`.
fn null_vector(r: &SMatrix<f64, 9, 9>) -> Option<([f64; 9], [f64; 9])> {
    if !r.iter().all(|v| v.is_finite()) {
        return None;
    }
    let svd = r.svd_unordered(false, true);
    let v_t = svd.v_t?;
    let sv = svd.singular_values;
    let mut order: [usize; 9] = std::array::from_fn(|i| i);
    order.sort_by(|&a, &b| sv[a].total_cmp(&sv[b]));
    let h = std::array::from_fn(|k| v_t[(order[0], k)]);
    Some((order.map(|i| sv[i]), h))
}

/// The homography (plane to pixels relative to `image_origin`, unit Frobenius norm, sign not
/// fixed) from point correspondences and lines together (see the module docs). `object` and
/// `image` are paired and of equal length; every line has at least two distinct pixels
/// ([`Error::InvalidElement`] naming it otherwise) and distinct ends.
pub fn homography_points_lines_about(
    object: &[Vector2<f64>],
    image: &[Vector2<f64>],
    lines: &[LineMatch<'_>],
    image_origin: &Vector2<f64>,
) -> Result<DltFit> {
    assert_eq!(object.len(), image.len(), "one pixel per object point");
    let (points, count) = (object.len(), lines.len());
    if points + count < MIN_ELEMENTS {
        return Err(Error::TooFewElements {
            points,
            lines: count,
            needed: MIN_ELEMENTS,
        });
    }
    for (index, l) in lines.iter().enumerate() {
        if !((l.b - l.a).norm() > 0.0) {
            return Err(Error::InvalidElement {
                arg: Arg::Lines,
                index,
                problem: "its segment has zero length: give two distinct points on the line".into(),
            });
        }
    }
    let degenerate = || {
        Error::Degenerate(Degeneracy::ElementsNotInGeneralPosition {
            points,
            lines: count,
        })
    };
    let plane = similarity(object.iter().chain(lines.iter().flat_map(|l| [&l.a, &l.b])))
        .ok_or_else(degenerate)?;
    let pixels = similarity(
        image
            .iter()
            .chain(lines.iter().flat_map(|l| l.pixels.iter())),
    )
    .ok_or_else(degenerate)?;
    let (tp, ti) = (matrix_of(plane), matrix_of(pixels));
    let hom = |p: &Vector2<f64>| Vector3::new(p.x, p.y, 1.0);
    // Lines are formed from normalised points (the plane line from its normalised ends, the
    // image line fitted to normalised pixels): that is T^-T l, up to scale.
    // The configuration's rows twice: against its images, and against itself (the test of
    // general position, on the plane side only).
    let (mut r, mut own) = (SMatrix::<f64, 9, 9>::zeros(), SMatrix::<f64, 9, 9>::zeros());
    for (p, q) in object.iter().zip(image) {
        let (x, y) = (tp * hom(p), ti * hom(q));
        for row in point_rows(&x, &y) {
            givens_fold(&mut r, row);
        }
        for row in point_rows(&x, &x) {
            givens_fold(&mut own, row);
        }
    }
    for (index, l) in lines.iter().enumerate() {
        let normalised: Vec<Vector2<f64>> =
            l.pixels.iter().map(|q| (q - pixels.0) * pixels.1).collect();
        let li = fit_line(&normalised).ok_or_else(|| Error::InvalidElement {
            arg: Arg::Lines,
            index,
            problem: format!(
                "its {} pixel(s) coincide: give at least 2 distinct pixels along the line's image",
                l.pixels.len()
            ),
        })?;
        let lp = (tp * hom(&l.a)).cross(&(tp * hom(&l.b)));
        for row in line_rows(&lp, &li) {
            givens_fold(&mut r, row);
        }
        for row in line_rows(&lp, &lp) {
            givens_fold(&mut own, row);
        }
    }
    let (own_sv, _) = null_vector(&own).ok_or_else(degenerate)?;
    if !(own_sv[1] > GENERAL_POSITION_TOL * own_sv[8]) {
        return Err(degenerate());
    }
    let (sv, h) = null_vector(&r).ok_or_else(degenerate)?;
    if !(sv[1] > crate::homography::COLLINEAR_TOL * sv[8]) {
        return Err(degenerate());
    }
    let hn = Matrix3::from_row_slice(&h);
    // H = T_i'^-1 Hn T_p with T_i' the image similarity about the origin.
    let ti_origin = matrix_of((pixels.0 - image_origin, pixels.1));
    let full = ti_origin.try_inverse().ok_or_else(degenerate)? * hn * tp;
    let norm = full.norm();
    if !(norm > 0.0 && norm.is_finite()) {
        return Err(degenerate());
    }
    Ok(DltFit {
        h: full / norm,
        residual_ratio: sv[0] / sv[8],
        uniqueness_ratio: sv[1] / sv[8],
    })
}

#[cfg(test)]
mod tests;
