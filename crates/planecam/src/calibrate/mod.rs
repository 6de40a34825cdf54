//! Calibration of one camera from several views of a plane (beyond the paper).
//!
//! This module holds what comes before the joint refinement: the views as the user gives them
//! (2-D plane coordinates or 3-D coplanar points, one point set per view or shared), their
//! checks, and the closed-form start from all views together ([`linear`]):
//!
//! 1. one homography per view ([`crate::homography`]);
//! 2. the intrinsics from all of them: the paper's eq. (10) stacked over the views when the
//!    principal point is known, and with three or more views the image of the absolute conic
//!    with the principal point free (Zhang 2000, "A flexible new technique for camera
//!    calibration", IEEE TPAMI 22(11), eqs. 8-9 and appendix B, with zero skew);
//! 3. each view's pose from its homography (the paper's eq. 9, [`crate::solvers::planar_pose`]).
//!
//! A view whose homography or pose cannot be found (collinear points, an inconsistent order)
//! does not stop the others: it is listed in [`Start::failed`] with its error. Input that is
//! wrong (mismatched lengths, fewer than 4 points, NaN, 3-D points off their plane) is an
//! error naming the view ([`Error::InView`]).

pub mod linear;

use nalgebra::{Matrix3, Vector2, Vector3};

use crate::checks::check_counts;
use crate::error::{Arg, Error, Result};
pub use crate::observations::{ObjectPoints, View};
use crate::plane::PlaneFrame;

pub mod solve;

pub use linear::{linear_start, Start, StartMethod, StartOptions};
pub use solve::{
    calibrate, calibrate_interruptible, CalibrateOptions, Calibration, Model, Uncertainty,
};

/// One view ready for the solvers: plane coordinates (for 3-D input, those of the view's fitted
/// plane frame), pixels, and that frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaneView {
    pub object: Vec<Vector2<f64>>,
    pub image: Vec<Vector2<f64>>,
    /// For 3-D input: the fitted plane (plane coordinates = A^T (X - origin)).
    pub frame: Option<PlaneFrame>,
}

impl PlaneView {
    /// A pose of the plane frame (X_cam = R x_plane + t) in the frame of the points as given.
    pub fn pose_to_user(
        &self,
        rotation: &Matrix3<f64>,
        translation: &Vector3<f64>,
    ) -> (Matrix3<f64>, Vector3<f64>) {
        match &self.frame {
            Some(frame) => frame.pose_to_world(rotation, translation),
            None => (*rotation, *translation),
        }
    }
}

/// Checks every view and brings it to plane coordinates. Errors name the view: one image
/// point per object point, at least 4 points, finite coordinates, 3-D points within
/// `planarity_tol` of their plane (relative to their spread, as [`PlaneFrame::fit`]).
pub fn prepare_views(views: &[View<'_>], planarity_tol: f64) -> Result<Vec<PlaneView>> {
    if !(planarity_tol.is_finite() && planarity_tol >= 0.0) {
        return Err(Error::InvalidValue {
            arg: Arg::Options,
            problem: format!("planarity_tol must be a finite number >= 0; got {planarity_tol}"),
        });
    }
    if views.is_empty() {
        return Err(Error::TooFewViews {
            got: 0,
            needed: 1,
            why: "to calibrate: give a list of (object_points, image_points) views".into(),
        });
    }
    views
        .iter()
        .enumerate()
        .map(|(i, v)| prepare_view(v, planarity_tol).map_err(|e| e.in_view(i)))
        .collect()
}

fn prepare_view(v: &View<'_>, planarity_tol: f64) -> Result<PlaneView> {
    match v.object {
        ObjectPoints::Plane(object) => {
            check_counts(object, v.image)?;
            Ok(PlaneView {
                object: object.to_vec(),
                image: v.image.to_vec(),
                frame: None,
            })
        }
        ObjectPoints::Space(object) => {
            check_counts(object, v.image)?;
            let frame = PlaneFrame::fit(object, planarity_tol)?;
            Ok(PlaneView {
                object: object.iter().map(|p| frame.to_plane(p)).collect(),
                image: v.image.to_vec(),
                frame: Some(frame),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::{Degeneracy, ErrorKind};

    fn square() -> Vec<Vector2<f64>> {
        vec![
            Vector2::new(0.0, 0.0),
            Vector2::new(1.0, 0.0),
            Vector2::new(1.0, 1.0),
            Vector2::new(0.0, 1.0),
        ]
    }

    #[test]
    fn bad_views_are_errors_that_name_the_view() {
        let obj = square();
        let img: Vec<_> = obj.iter().map(|p| p * 100.0).collect();
        let short = &img[..3];
        let views = [
            View {
                object: ObjectPoints::Plane(&obj),
                image: &img,
            },
            View {
                object: ObjectPoints::Plane(&obj),
                image: short,
            },
        ];
        let e = prepare_views(&views, 1e-4).unwrap_err();
        assert_eq!(
            e,
            Error::LengthMismatch {
                object: 4,
                image: 3
            }
            .in_view(1)
        );
        assert!(e.to_string().starts_with("views[1]: object_points has 4"));
        assert_eq!(e.kind(), ErrorKind::InvalidInput);

        let three = [View {
            object: ObjectPoints::Plane(&obj[..3]),
            image: short,
        }; 1];
        let e = prepare_views(&three, 1e-4).unwrap_err();
        assert!(matches!(
            e.innermost(),
            Error::TooFewPoints {
                arg: Arg::ObjectPoints,
                got: 3
            }
        ));
        assert_eq!(
            e.to_string(),
            "views[0]: object_points has 3 point(s); at least 4 are needed"
        );

        let mut nan = img.clone();
        nan[2].y = f64::NAN;
        let e = prepare_views(
            &[View {
                object: ObjectPoints::Plane(&obj),
                image: &nan,
            }],
            1e-4,
        )
        .unwrap_err();
        assert_eq!(e.to_string(), "views[0]: image_points[2] is NaN");

        let line: Vec<Vector3<f64>> = (0..5).map(|k| Vector3::new(k as f64, 0.0, 1.0)).collect();
        let img5: Vec<_> = (0..5).map(|k| Vector2::new(k as f64, 0.0)).collect();
        let e = prepare_views(
            &[View {
                object: ObjectPoints::Space(&line),
                image: &img5,
            }],
            1e-4,
        )
        .unwrap_err();
        assert_eq!(e.kind(), ErrorKind::Degenerate);
        assert!(matches!(
            e.innermost(),
            Error::Degenerate(Degeneracy::AllCollinear { .. })
        ));
        assert!(matches!(
            prepare_views(&[], 1e-4),
            Err(Error::TooFewViews { got: 0, .. })
        ));
    }
}
