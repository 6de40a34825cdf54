//! The pixel normalization of the closed-form start (q' = (q - c0) / s, Hartley's argument)
//! and the homographies' scaling that weights the views equally.

use nalgebra::{Matrix3, Vector2};

/// Normalization of pixels: q' = (q - c0) / s.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Norm {
    /// The centre c0, pixels.
    pub c0: Vector2<f64>,
    /// The scale s, pixels.
    pub s: f64,
}

impl Norm {
    /// A homography relative to c0 (pixels) into normalized pixels.
    pub(crate) fn apply(&self, hc0: &Matrix3<f64>) -> Matrix3<f64> {
        let mut h = *hc0;
        for j in 0..3 {
            h[(0, j)] /= self.s;
            h[(1, j)] /= self.s;
        }
        h
    }

    /// A normalized homography made relative to a point `pp` (pixels) instead of c0.
    pub(crate) fn relative_to(&self, hn: &Matrix3<f64>, pp: &Vector2<f64>) -> Matrix3<f64> {
        let d = (pp - self.c0) / self.s;
        let mut h = *hn;
        for j in 0..3 {
            h[(0, j)] -= d.x * hn[(2, j)];
            h[(1, j)] -= d.y * hn[(2, j)];
        }
        h
    }
}

/// A homography's first two columns scaled to unit Frobenius norm (the weight of the view).
pub(crate) fn unit_first_columns(h: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    let n = h.fixed_columns::<2>(0).norm();
    (n > 0.0 && n.is_finite()).then(|| h / n)
}

/// The pixel homography of a normalized one, unit Frobenius norm, positive depth.
pub(crate) fn pixel_homography(norm: &Norm, hn: &Matrix3<f64>) -> Matrix3<f64> {
    let mut h = *hn;
    for j in 0..3 {
        h[(0, j)] = hn[(0, j)] * norm.s + norm.c0.x * hn[(2, j)];
        h[(1, j)] = hn[(1, j)] * norm.s + norm.c0.y * hn[(2, j)];
    }
    h / h.norm()
}
