//! The views of a calibration ready for the solvers: checked, and brought to plane
//! coordinates (3-D points in their fitted plane frame).

use nalgebra::{Matrix3, Vector2, Vector3};

use crate::checks::check_counts;
use crate::error::{Arg, Error, Result};
use crate::observations::{ObjectPoints, View};
use crate::plane::PlaneFrame;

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

/// Checks one view and brings it to plane coordinates.
fn prepare_view(v: &View<'_>, planarity_tol: f64) -> Result<PlaneView> {
    match v.object {
        ObjectPoints::Field { .. } => Err(crate::observations::elements_not_taken("calibrate")),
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
