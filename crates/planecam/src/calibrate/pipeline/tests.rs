//! Tests of the calibration as a whole.

use super::*;
use crate::calibrate::{CalibrationModel, ObjectPoints, Uncertainty};
use crate::camera::{Distortion, Intrinsics};
use crate::error::Error;
use crate::interrupt::Never;
use crate::rotation::rvec_to_rotation;
use nalgebra::Vector3;

fn truth() -> Camera {
    Camera {
        intrinsics: Intrinsics {
            f: 810.0,
            alpha: 0.99,
            cx: 324.0,
            cy: 236.0,
        },
        distortion: Distortion::from_array([-0.15, 0.08, 0.0012, -0.0007, 0.0]),
    }
}

/// The board, its pixels in each view, and the views' poses.
type Scene = (Vec<Vector2<f64>>, Vec<Vec<Vector2<f64>>>, Vec<Pose>);

fn scene(camera: &Camera) -> Scene {
    let board: Vec<Vector2<f64>> = (0..6)
        .flat_map(|r| (0..9).map(move |c| Vector2::new(c as f64 - 4.0, r as f64 - 2.5)))
        .map(|p| p * 0.025)
        .collect();
    let poses: Vec<Pose> = [
        [0.4, -0.2, 0.1],
        [-0.3, 0.35, -0.2],
        [0.2, 0.5, 0.9],
        [-0.45, -0.3, -0.5],
        [0.1, -0.5, 0.3],
    ]
    .iter()
    .enumerate()
    .map(|(k, r)| Pose {
        rotation: rvec_to_rotation(&Vector3::from_row_slice(r)),
        translation: Vector3::new(0.01 * k as f64, -0.01, 0.45 + 0.03 * k as f64),
    })
    .collect();
    let images = poses
        .iter()
        .map(|p| {
            board
                .iter()
                .map(|b| {
                    let x = p.rotation * Vector3::new(b.x, b.y, 0.0) + p.translation;
                    camera.project(&x).unwrap()
                })
                .collect()
        })
        .collect();
    (board, images, poses)
}

/// One view per image of the same board.
fn views_of<'a>(board: &'a [Vector2<f64>], images: &'a [Vec<Vector2<f64>>]) -> Vec<View<'a>> {
    images
        .iter()
        .map(|q| View {
            object: ObjectPoints::Plane(board),
            image: q,
        })
        .collect()
}

#[test]
fn an_interrupt_stops_the_calibration_and_otherwise_changes_nothing() {
    let cam = truth();
    let (board, images, _) = scene(&cam);
    let views = views_of(&board, &images);
    let size = Vector2::new(640.0, 480.0);
    let opts = CalibrateOptions::default();
    // Asked at the first refinement step: stops there.
    let asked = std::cell::Cell::new(0);
    let stop = || {
        asked.set(asked.get() + 1);
        true
    };
    assert_eq!(
        calibrate(&views, size, &opts, &stop).err(),
        Some(Error::Interrupted)
    );
    assert_eq!(asked.get(), 1);
    // Asked and told to go on: the same calibration as without asking.
    let go_on = || {
        asked.set(asked.get() + 1);
        false
    };
    let c = calibrate(&views, size, &opts, &go_on).unwrap();
    assert!(asked.get() > 1);
    assert_eq!(
        c.camera,
        calibrate(&views, size, &opts, &Never).unwrap().camera
    );
}

#[test]
fn exact_on_noise_free_views_with_distortion_and_the_options_hold() {
    let cam = truth();
    let (board, images, poses) = scene(&cam);
    let views = views_of(&board, &images);
    let c = calibrate(
        &views,
        Vector2::new(640.0, 480.0),
        &Default::default(),
        &Never,
    )
    .unwrap();
    let (got, want) = (c.camera.params(), cam.params());
    for k in 0..9 {
        assert!(
            (got[k] - want[k]).abs() < 1e-8 * want[k].abs().max(1.0),
            "{k}"
        );
    }
    assert!(c.rms < 1e-8 && c.converged && c.flagged_views.is_empty());
    assert!(c.flagged_points.is_empty());
    for (p, q) in c.poses.iter().zip(&poses) {
        let p = p.unwrap();
        assert!((p.rotation - q.rotation).norm() < 1e-9);
        assert!((p.translation - q.translation).norm() < 1e-9);
    }
    assert_eq!(c.std()[8], 0.0);
    assert!(c.covariance_jackknife.is_some() && c.covariance_noise.is_some());
    // Fixed principal point and alpha stay exactly as given; the noise-only choice skips
    // the jackknife.
    let opts = CalibrateOptions {
        principal_point: Some(Vector2::new(324.0, 236.0)),
        alpha: crate::estimate::AlphaModel::Fixed(0.99),
        model: CalibrationModel::K1K2P1P2,
        uncertainty: Uncertainty::Noise,
        ..Default::default()
    };
    let c = calibrate(&views[..2], Vector2::new(640.0, 480.0), &opts, &Never).unwrap();
    assert_eq!(
        (
            c.camera.intrinsics.cx,
            c.camera.intrinsics.cy,
            c.camera.intrinsics.alpha
        ),
        (324.0, 236.0, 0.99)
    );
    assert!((c.camera.intrinsics.f - 810.0).abs() < 1e-7);
    assert!(c.covariance_jackknife.is_none());
    assert_eq!(c.std()[1], 0.0);
}

#[test]
fn model_names_and_bad_options() {
    for name in CalibrationModel::NAMES {
        assert_eq!(CalibrationModel::from_name(name).unwrap().name(), name);
    }
    assert!(CalibrationModel::from_name("fisheye")
        .unwrap_err()
        .to_string()
        .contains("k1k2p1p2k3"));
    assert!(Uncertainty::from_name("bootstrap").is_err());
    let (board, images, _) = scene(&truth());
    let views = [View {
        object: ObjectPoints::Plane(&board),
        image: &images[0],
    }];
    let opts = CalibrateOptions {
        outlier_threshold: -1.0,
        ..Default::default()
    };
    assert!(calibrate(&views, Vector2::new(640.0, 480.0), &opts, &Never)
        .unwrap_err()
        .to_string()
        .contains("outlier_threshold"));
    assert!(matches!(
        calibrate(
            &views,
            Vector2::new(640.0, 480.0),
            &Default::default(),
            &Never
        ),
        Err(Error::TooFewViews { needed: 3, .. })
    ));
}
