//! Planar pose from a homography when the intrinsics are known (the second half of the paper's
//! eq. 9, used on its own), and the two-fold ambiguity of planar pose. One solver of
//! [`crate::solvers`], beside the paper's full solver ([`super::planar_p4pfa`]).

use nalgebra::{Matrix3, Rotation3, Unit, Vector2, Vector3};

use crate::rotation::nearest_rotation;

/// R and t from a homography `hc` relative to the principal point and known `f`, `alpha`:
/// the columns of K0^-1 H_c, K0 = diag(f, alpha f, 1), are s^-1 (r1 r2 t) (paper eq. 9).
/// They are scaled by the geometric mean of |m1| and |m2|, signed so that the points lie in
/// front of the camera, completed by r3 = r1 x r2 and projected onto the nearest rotation.
///
/// `None` when the points straddle the camera plane (no sign puts them all in front) or the
/// columns vanish.
pub fn pose_from_homography(
    hc: &Matrix3<f64>,
    f: f64,
    alpha: f64,
    object: &[Vector2<f64>],
) -> Option<(Matrix3<f64>, Vector3<f64>)> {
    let fy = alpha * f;
    let col = |j: usize| Vector3::new(hc[(0, j)] / f, hc[(1, j)] / fy, hc[(2, j)]);
    let (m1, m2, m3) = (col(0), col(1), col(2));
    let depth = |p: &Vector2<f64>| hc[(2, 0)] * p.x + hc[(2, 1)] * p.y + hc[(2, 2)];
    let positive = object.iter().filter(|p| depth(p) > 0.0).count();
    if positive != object.len() && positive != 0 {
        return None;
    }
    let side = if positive == 0 { -1.0 } else { 1.0 };
    let scale = side / (m1.norm() * m2.norm()).sqrt();
    if !scale.is_finite() {
        return None;
    }
    let (r1, r2) = (m1 * scale, m2 * scale);
    let r = nearest_rotation(&Matrix3::from_columns(&[r1, r2, r1.cross(&r2)]))?;
    Some((r, m3 * scale))
}

/// The other pose of the planar two-fold ambiguity: the plane turned by 180 degrees about the
/// line of sight through its centroid. Under weak perspective both poses give the same image;
/// under full perspective they differ slightly, and refinement picks the better one.
pub fn flipped_pose(
    r: &Matrix3<f64>,
    t: &Vector3<f64>,
    object: &[Vector2<f64>],
) -> (Matrix3<f64>, Vector3<f64>) {
    let n = object.len() as f64;
    let c = object.iter().fold(Vector2::zeros(), |a, p| a + p) / n;
    let centroid = Vector3::new(c.x, c.y, 0.0);
    let xc = r * centroid + t;
    let flip = Rotation3::from_axis_angle(&Unit::new_normalize(xc), std::f64::consts::PI);
    let r2 = flip.into_inner() * r;
    (r2, xc - r2 * centroid)
}

/// Whether every point of the plane lies in front of the camera (positive depth).
pub fn in_front(r: &Matrix3<f64>, t: &Vector3<f64>, object: &[Vector2<f64>]) -> bool {
    object
        .iter()
        .all(|p| (r * Vector3::new(p.x, p.y, 0.0) + t).z > 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::rvec_to_rotation;

    #[test]
    fn pose_from_an_exact_homography_and_its_flipped_twin() {
        let (f, alpha) = (700.0, 0.9);
        let r = rvec_to_rotation(&Vector3::new(0.3, -0.4, 0.2));
        let t = Vector3::new(0.2, -0.1, 6.0);
        let k0 = Matrix3::from_diagonal(&Vector3::new(f, alpha * f, 1.0));
        let hc = k0 * Matrix3::from_columns(&[r.column(0).into(), r.column(1).into(), t]) * -0.01;
        let pts = [
            Vector2::new(-1.0, -1.0),
            Vector2::new(1.0, -1.0),
            Vector2::new(1.0, 1.0),
            Vector2::new(-1.0, 1.0),
        ];
        let (r2, t2) = pose_from_homography(&hc, f, alpha, &pts).unwrap();
        assert!((r2 - r).norm() < 1e-12 && (t2 - t).norm() < 1e-12);
        assert!(in_front(&r2, &t2, &pts));
        let (rf, tf) = flipped_pose(&r, &t, &pts);
        assert!((rf.transpose() * rf - Matrix3::identity()).norm() < 1e-12);
        // Same centroid position, different plane normal, still in front.
        assert!((rf * Vector3::zeros() + tf - t).norm() < 1e-12);
        assert!((rf.column(2) - r.column(2)).norm() > 1e-3);
        assert!(in_front(&rf, &tf, &pts));
        // Points straddling the camera plane have no pose.
        let straddle = [
            Vector2::new(0.0, 0.0),
            Vector2::new(1e4, 0.0),
            Vector2::new(-1e4, 0.0),
            Vector2::new(0.0, 1e4),
        ];
        assert!(pose_from_homography(&hc, f, alpha, &straddle).is_none());
    }
}
