//! Coplanar 3-D object points: fit their plane, express them in a plane frame, and bring a pose
//! found in that frame back to the user's frame.

use nalgebra::{Matrix3, Vector2, Vector3};

use crate::error::{Arg, Degeneracy, Error, Result};

/// Default relative tolerance for coplanarity: the largest distance of a point from the
/// best-fit plane, divided by the RMS distance of the points from their centroid.
pub const DEFAULT_PLANARITY_TOL: f64 = 1e-4;

/// An orthonormal frame on the best-fit plane of a point set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneFrame {
    /// The centroid of the points: the origin of the plane frame.
    pub origin: Vector3<f64>,
    /// Columns: the plane's two in-plane axes and its normal (a right-handed rotation).
    pub axes: Matrix3<f64>,
}

impl PlaneFrame {
    /// Fits the plane by the principal axes of the centred points (the normal is the direction
    /// of least spread) and checks that every point lies within `planarity_tol` (relative to
    /// the RMS spread) of it.
    pub fn fit(points: &[Vector3<f64>], planarity_tol: f64) -> Result<Self> {
        let n = points.len() as f64;
        let origin = points.iter().fold(Vector3::zeros(), |a, p| a + p) / n;
        let cov = points.iter().fold(Matrix3::zeros(), |a, p| {
            let d = p - origin;
            a + d * d.transpose()
        }) / n;
        if !cov.iter().all(|v| v.is_finite()) {
            return Err(Error::InvalidValue {
                arg: Arg::ObjectPoints,
                problem: "has coordinates too large to process (overflow)".into(),
            });
        }
        let eig = cov.symmetric_eigen();
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
        let spread2 = cov.trace();
        if !(spread2 > 0.0) {
            let first = 0;
            let second = 1.min(points.len() - 1);
            return Err(Error::Degenerate(Degeneracy::RepeatedPoints {
                arg: Arg::ObjectPoints,
                first,
                second,
            }));
        }
        if eig.eigenvalues[order[1]] <= 1e-20 * spread2 {
            return Err(Error::Degenerate(Degeneracy::AllCollinear {
                arg: Arg::ObjectPoints,
            }));
        }
        let e1: Vector3<f64> = eig.eigenvectors.column(order[0]).into();
        let e2: Vector3<f64> = eig.eigenvectors.column(order[1]).into();
        let e1 = e1.normalize();
        let e2 = (e2 - e1 * e1.dot(&e2)).normalize();
        let e3 = e1.cross(&e2);
        let spread = spread2.sqrt();
        let (index, distance) = points
            .iter()
            .map(|p| e3.dot(&(p - origin)).abs())
            .enumerate()
            .fold(
                (0, 0.0),
                |best, (i, d)| if d > best.1 { (i, d) } else { best },
            );
        let relative = distance / spread;
        if !(relative <= planarity_tol) {
            return Err(Error::NotCoplanar {
                index,
                distance,
                relative,
                tol: planarity_tol,
            });
        }
        Ok(PlaneFrame {
            origin,
            axes: Matrix3::from_columns(&[e1, e2, e3]),
        })
    }

    /// The plane coordinates of a point (its offset from the origin along the two in-plane axes).
    pub fn to_plane(&self, p: &Vector3<f64>) -> Vector2<f64> {
        let d = p - self.origin;
        Vector2::new(self.axes.column(0).dot(&d), self.axes.column(1).dot(&d))
    }

    /// Turns a pose of the plane frame (X_cam = R_p X_plane + t_p) into a pose of the user's
    /// frame (X_cam = R X + t), using X_plane = A^T (X - origin).
    pub fn pose_to_world(
        &self,
        r_plane: &Matrix3<f64>,
        t_plane: &Vector3<f64>,
    ) -> (Matrix3<f64>, Vector3<f64>) {
        let r = r_plane * self.axes.transpose();
        let t = t_plane - r * self.origin;
        (r, t)
    }
}
