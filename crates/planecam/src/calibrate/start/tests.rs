//! Tests of the closed-form start (the stacked eq. 10, Zhang's method and the poses).

use super::*;
use crate::calibrate::{prepare_views, ObjectPoints, View};
use crate::rotation::rvec_to_rotation;
use nalgebra::{Matrix3, Vector2, Vector3};

fn board() -> Vec<Vector2<f64>> {
    (0..5)
        .flat_map(|r| (0..6).map(move |c| Vector2::new(c as f64, r as f64)))
        .collect()
}

fn camera() -> Intrinsics {
    Intrinsics {
        f: 820.0,
        alpha: 1.04,
        cx: 331.0,
        cy: 247.5,
    }
}

fn poses() -> Vec<(Matrix3<f64>, Vector3<f64>)> {
    [
        ([0.3, -0.2, 0.1], [-2.5, -2.0, 12.0]),
        ([-0.4, 0.1, -0.2], [-2.0, -1.5, 10.0]),
        ([0.1, 0.45, 1.2], [-1.0, -3.0, 11.0]),
        ([-0.2, -0.5, -0.6], [-3.0, -2.5, 13.0]),
        ([0.5, 0.3, 0.0], [-2.5, -1.0, 9.0]),
    ]
    .iter()
    .map(|(r, t)| {
        (
            rvec_to_rotation(&Vector3::from_row_slice(r)),
            Vector3::from_row_slice(t),
        )
    })
    .collect()
}

fn project(
    k: &Intrinsics,
    r: &Matrix3<f64>,
    t: &Vector3<f64>,
    obj: &[Vector2<f64>],
) -> Vec<Vector2<f64>> {
    obj.iter()
        .map(|p| k.project(&(r * Vector3::new(p.x, p.y, 0.0) + t)).unwrap())
        .collect()
}

fn views(k: &Intrinsics, poses: &[(Matrix3<f64>, Vector3<f64>)]) -> Vec<PlaneView> {
    let obj = board();
    poses
        .iter()
        .map(|(r, t)| PlaneView {
            image: project(k, r, t, &obj),
            object: obj.clone(),
            frame: None,
        })
        .collect()
}

const SIZE: Vector2<f64> = Vector2::new(640.0, 480.0);

fn assert_exact(
    s: &CalibrationStart,
    k: &Intrinsics,
    poses: &[(Matrix3<f64>, Vector3<f64>)],
    tol: f64,
) {
    let e = &s.intrinsics;
    assert!((e.f - k.f).abs() < tol * k.f, "f {} vs {}", e.f, k.f);
    assert!((e.alpha - k.alpha).abs() < tol, "alpha {}", e.alpha);
    assert!((e.cx - k.cx).abs() < tol * k.f, "cx {}", e.cx);
    assert!((e.cy - k.cy).abs() < tol * k.f, "cy {}", e.cy);
    for (got, (r, t)) in s.poses.iter().zip(poses) {
        let (gr, gt) = got.unwrap();
        assert!((gr - r).norm() < tol, "R {}", (gr - r).norm());
        assert!((gt - t).norm() < tol * t.norm(), "t {}", (gt - t).norm());
    }
    assert!(s.view_rms.iter().all(|&e| e < tol * k.f));
    assert!(s.failed.is_empty());
}

#[test]
fn zhang_is_exact_on_noise_free_views() {
    let k = camera();
    let p = poses();
    for n in [3, 4, 5] {
        let s = calibration_start(&views(&k, &p[..n]), SIZE, &StartOptions::default()).unwrap();
        assert_eq!(s.method, StartMethod::Zhang);
        assert_exact(&s, &k, &p[..n], 1e-9);
    }
    let fixed = Intrinsics { alpha: 1.0, ..k };
    let opts = StartOptions {
        fix_alpha: Some(1.0),
        ..Default::default()
    };
    let s = calibration_start(&views(&fixed, &p), SIZE, &opts).unwrap();
    assert_eq!(s.intrinsics.alpha, 1.0);
    assert_exact(&s, &fixed, &p, 1e-9);
}

#[test]
fn stacked_eq10_is_exact_with_the_principal_point_known() {
    let k = camera();
    let p = poses();
    let opts = StartOptions {
        principal_point: Some(k.principal_point()),
        ..Default::default()
    };
    for n in [1, 2, 5] {
        let s = calibration_start(&views(&k, &p[..n]), SIZE, &opts).unwrap();
        assert_eq!(s.method, StartMethod::Eq10);
        assert_exact(&s, &k, &p[..n], 1e-9);
    }
    // One view: the same answer as the paper's single-view solver.
    let v = views(&k, &p[..1]);
    let one = calibration_start(&v, SIZE, &opts).unwrap();
    let paper = crate::solve::solve_p4p(
        &v[0].object,
        &v[0].image,
        k.principal_point(),
        &Default::default(),
        &crate::interrupt::Never,
    )
    .unwrap();
    assert!((one.intrinsics.f - paper.intrinsics.f).abs() < 1e-9 * k.f);
    assert!((one.conditioning - paper.conditioning).abs() < 1e-9);
    let fixed = Intrinsics { alpha: 0.9, ..k };
    let opts = StartOptions {
        fix_alpha: Some(0.9),
        ..opts
    };
    let s = calibration_start(&views(&fixed, &p[..2]), SIZE, &opts).unwrap();
    assert_exact(&s, &fixed, &p[..2], 1e-9);
}

#[test]
fn three_d_points_give_poses_in_the_user_frame() {
    let k = camera();
    let p = poses();
    let q = rvec_to_rotation(&Vector3::new(0.7, -0.2, 0.4));
    let o = Vector3::new(1.0, 2.0, -3.0);
    let obj3: Vec<Vector3<f64>> = board()
        .iter()
        .map(|b| q * Vector3::new(b.x, b.y, 0.0) + o)
        .collect();
    let imgs: Vec<Vec<Vector2<f64>>> = p.iter().map(|(r, t)| project(&k, r, t, &board())).collect();
    let given: Vec<View> = imgs
        .iter()
        .map(|img| View {
            object: ObjectPoints::Space(&obj3),
            image: img,
        })
        .collect();
    let pv = prepare_views(&given, 1e-4).unwrap();
    let s = calibration_start(&pv, SIZE, &StartOptions::default()).unwrap();
    assert!((s.intrinsics.f - k.f).abs() < 1e-9 * k.f);
    for (i, (r, t)) in p.iter().enumerate() {
        let (pr, pt) = s.poses[i].unwrap();
        let (ur, ut) = pv[i].pose_to_user(&pr, &pt);
        // The user's frame: X_cam = R_true (Q^T (X - o)) + t_true.
        let (er, et) = (r * q.transpose(), t - r * q.transpose() * o);
        assert!((ur - er).norm() < 1e-9 && (ut - et).norm() < 1e-8 * et.norm());
    }
}

#[test]
fn a_bad_view_is_listed_and_the_rest_calibrate() {
    let k = camera();
    let p = poses();
    let mut v = views(&k, &p);
    // View 2: all points on one line.
    v[2].object = (0..30)
        .map(|i| Vector2::new(i as f64, 2.0 * i as f64))
        .collect();
    let s = calibration_start(&v, SIZE, &StartOptions::default()).unwrap();
    assert_eq!(s.failed.len(), 1);
    assert!(matches!(&s.failed[0], Error::InView { view: 2, .. }));
    assert!(s.poses[2].is_none() && s.view_rms[2].is_nan());
    assert!((s.intrinsics.f - k.f).abs() < 1e-9 * k.f);
    // With only two good views left the principal point cannot be estimated: say how many.
    v[3].object = v[2].object.clone();
    v[4].object = v[2].object.clone();
    let e = calibration_start(&v, SIZE, &StartOptions::default()).unwrap_err();
    assert!(
        matches!(
            e,
            Error::TooFewViews {
                got: 2,
                needed: 3,
                ..
            }
        ),
        "{e}"
    );
    let msg = e.to_string();
    assert!(
        msg.contains("principal_point=") && msg.contains("views[2]"),
        "{msg}"
    );
}

#[test]
fn views_with_one_orientation_are_dependent() {
    let k = camera();
    let r = rvec_to_rotation(&Vector3::new(0.3, -0.2, 0.1));
    let same: Vec<_> = (0..4)
        .map(|i| {
            (
                r,
                Vector3::new(-2.0 + 0.3 * i as f64, -2.0, 10.0 + i as f64),
            )
        })
        .collect();
    let e = calibration_start(&views(&k, &same), SIZE, &StartOptions::default()).unwrap_err();
    assert!(
        matches!(e, Error::Degenerate(Degeneracy::DependentViews { .. })),
        "{e}"
    );
    assert!(e.to_string().contains("tilted about different axes"));
    // Fronto-parallel views with a known principal point: f is not determined.
    let front: Vec<_> = (0..3)
        .map(|i| {
            (
                rvec_to_rotation(&Vector3::new(0.0, 0.0, 0.2 * i as f64)),
                Vector3::new(-2.0, -2.0, 10.0),
            )
        })
        .collect();
    let opts = StartOptions {
        principal_point: Some(k.principal_point()),
        ..Default::default()
    };
    let e = calibration_start(&views(&k, &front), SIZE, &opts).unwrap_err();
    assert!(
        matches!(e, Error::Degenerate(Degeneracy::DependentViews { .. })),
        "{e}"
    );
    let e = calibration_start(&views(&k, &front[..1]), SIZE, &opts).unwrap_err();
    assert_eq!(e.kind(), crate::error::ErrorKind::Degenerate);
}

#[test]
fn bad_options_are_refused() {
    let v = views(&camera(), &poses());
    for opts in [
        StartOptions {
            fix_alpha: Some(0.0),
            ..Default::default()
        },
        StartOptions {
            principal_point: Some(Vector2::new(f64::NAN, 1.0)),
            ..Default::default()
        },
    ] {
        assert_eq!(
            calibration_start(&v, SIZE, &opts).unwrap_err().kind(),
            crate::error::ErrorKind::InvalidInput
        );
    }
    assert!(matches!(
        calibration_start(&v, Vector2::new(0.0, 480.0), &StartOptions::default()),
        Err(Error::InvalidValue {
            arg: Arg::ImageSize,
            ..
        })
    ));
}
