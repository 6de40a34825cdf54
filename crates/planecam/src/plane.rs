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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::rvec_to_rotation;

    #[test]
    fn fit_recovers_the_plane_and_pose_to_world_inverts_the_frame_change() {
        let q = rvec_to_rotation(&Vector3::new(0.4, -1.1, 0.7));
        let o = Vector3::new(3.0, -2.0, 10.0);
        let plane: Vec<Vector2<f64>> = (0..7)
            .map(|k| Vector2::new((k as f64).sin() * 2.0, (k as f64 * 1.7).cos()))
            .collect();
        let world: Vec<Vector3<f64>> = plane
            .iter()
            .map(|p| q * Vector3::new(p.x, p.y, 0.0) + o)
            .collect();
        let frame = PlaneFrame::fit(&world, DEFAULT_PLANARITY_TOL).unwrap();
        assert!((frame.axes.determinant() - 1.0).abs() < 1e-12);
        assert!(frame.axes.column(2).dot(&q.column(2)).abs() > 1.0 - 1e-12);
        // A pose of the plane frame, mapped back, sends each world point where the plane pose does.
        let (rp, tp) = (
            rvec_to_rotation(&Vector3::new(0.1, 0.2, 0.3)),
            Vector3::new(0.5, 0.1, 4.0),
        );
        let (r, t) = frame.pose_to_world(&rp, &tp);
        for x in &world {
            let p = frame.to_plane(x);
            let via_plane = rp * Vector3::new(p.x, p.y, 0.0) + tp;
            assert!((r * x + t - via_plane).norm() < 1e-12);
        }
    }

    #[test]
    fn off_plane_and_collinear_points_are_refused() {
        let mut pts: Vec<Vector3<f64>> = (0..6)
            .map(|k| Vector3::new(k as f64, (k * k) as f64 * 0.1, 0.0))
            .collect();
        pts[2].z = 0.5;
        assert!(matches!(
            PlaneFrame::fit(&pts, 1e-4),
            Err(Error::NotCoplanar { .. })
        ));
        let line: Vec<Vector3<f64>> = (0..5).map(|k| Vector3::new(k as f64, 1.0, 2.0)).collect();
        assert!(matches!(
            PlaneFrame::fit(&line, 1e-4),
            Err(Error::Degenerate(Degeneracy::AllCollinear { .. }))
        ));
        let same = vec![Vector3::new(1.0, 1.0, 1.0); 4];
        assert!(matches!(
            PlaneFrame::fit(&same, 1e-4),
            Err(Error::Degenerate(Degeneracy::RepeatedPoints { .. }))
        ));
    }
}
