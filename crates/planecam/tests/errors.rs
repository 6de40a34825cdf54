//! Degenerate configurations (paper section 4, eq. 11 and appendix) and invalid input give the
//! right error, with the right data.

mod common;

use nalgebra::{Matrix3, Rotation3, Vector2, Vector3};
use planecam::camera::Intrinsics;
use planecam::interrupt::Never;
use planecam::sim::{Rng, Scene};
use planecam::{solve_p4p, Arg, Axis, Degeneracy, Error, ErrorKind, SolveOptions};

const CAM: Intrinsics = Intrinsics {
    f: 1000.0,
    alpha: 0.8,
    cx: 255.5,
    cy: 255.5,
};

fn square(n: usize) -> Vec<Vector2<f64>> {
    let mut rng = Rng::new(n as u64);
    let mut v = vec![
        Vector2::new(-1.0, -1.0),
        Vector2::new(1.0, -1.0),
        Vector2::new(1.0, 1.0),
        Vector2::new(-1.0, 1.0),
    ];
    v.extend((4..n).map(|_| Vector2::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0))));
    v
}

fn view(rotation: Matrix3<f64>, t: Vector3<f64>, n: usize) -> Scene {
    Scene::new(CAM, rotation, t, square(n)).expect("points in front")
}

fn solve(s: &Scene) -> planecam::Result<planecam::Solution> {
    solve_p4p(
        &s.object,
        &s.image,
        CAM.principal_point(),
        &SolveOptions::default(),
        &Never,
    )
}

fn rot(axis: Vector3<f64>, angle: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle).into_inner()
}

#[test]
fn a_fronto_parallel_plane_is_degenerate_not_a_huge_focal_length() {
    for n in [4, 9] {
        for spin in [0.0, 0.3, 2.0] {
            let s = view(rot(Vector3::z(), spin), Vector3::new(0.2, -0.1, 5.0), n);
            match solve(&s) {
                Err(Error::Degenerate(d @ Degeneracy::FrontoParallel { conditioning })) => {
                    assert!(conditioning < 1e-10);
                    assert_eq!(d.reason(), "fronto_parallel");
                    assert_eq!(d.axes(), &[Axis::X, Axis::Y]);
                    assert!(d.to_string().contains("tilt the target"));
                }
                other => panic!("n={n} spin={spin}: {other:?}"),
            }
        }
    }
}

#[test]
fn a_plane_parallel_to_one_camera_axis_names_that_axis() {
    // Tilting about the camera x axis keeps the plane parallel to it (normal has r13 = 0).
    let cases = [
        (Vector3::x(), Axis::X, "parallel_to_x_axis"),
        (Vector3::y(), Axis::Y, "parallel_to_y_axis"),
    ];
    for (axis, expect, reason) in cases {
        for n in [4, 7] {
            let r = rot(axis, 0.6) * rot(Vector3::z(), 0.4);
            let s = view(r, Vector3::new(0.1, 0.2, 6.0), n);
            match solve(&s) {
                Err(Error::Degenerate(d @ Degeneracy::ParallelToAxis { axis, .. })) => {
                    assert_eq!(axis, expect, "n={n}");
                    assert_eq!(d.reason(), reason);
                    assert!(d.to_string().contains("square pixels"));
                }
                other => panic!("{axis:?} n={n}: {other:?}"),
            }
        }
    }
    // A plane containing the optical axis direction (r33 = 0), off the camera centre: a floor
    // seen by a camera looking horizontally.
    let n = Vector3::new(0.5_f64.cos(), 0.5_f64.sin(), 0.0);
    let r1 = Vector3::z();
    let r = Matrix3::from_columns(&[r1, n.cross(&r1), n]);
    let s = view(r, n * 2.0 + Vector3::new(0.0, 0.0, 5.0), 6);
    assert!(
        matches!(
            solve(&s),
            Err(Error::Degenerate(Degeneracy::ParallelToAxis {
                axis: Axis::Z,
                ..
            }))
        ),
        "{:?}",
        solve(&s)
    );
}

#[test]
fn the_conditioning_threshold_is_scale_free_and_overridable() {
    // A nearly degenerate tilt: tiny rotation about a diagonal axis.
    let r = rot(Vector3::new(1.0, 1.0, 0.0), 1e-4);
    let s = view(r, Vector3::new(0.0, 0.0, 4.0), 4);
    let kappa = s.true_conditioning();
    assert!(kappa < 1e-6 && kappa > 1e-9, "{kappa}");
    assert!(matches!(solve(&s), Err(Error::Degenerate(_))));
    let loose = SolveOptions {
        degeneracy_tol: 1e-10,
        ..SolveOptions::default()
    };
    let sol = solve_p4p(&s.object, &s.image, CAM.principal_point(), &loose, &Never).unwrap();
    assert!((sol.conditioning - kappa).abs() < 1e-3 * kappa);
    // Rescaling the object points and the pixels (about the principal point) leaves kappa alone.
    let obj: Vec<_> = s.object.iter().map(|p| p * 37.0).collect();
    let img: Vec<_> = s
        .image
        .iter()
        .map(|q| (q - CAM.principal_point()) * 3.0 + CAM.principal_point())
        .collect();
    let sol2 = solve_p4p(&obj, &img, CAM.principal_point(), &loose, &Never).unwrap();
    assert!((sol2.conditioning - sol.conditioning).abs() < 1e-6 * kappa);
}

#[test]
fn collinear_repeated_and_centre_plane_points_are_degenerate() {
    let r = rot(Vector3::new(1.0, 0.5, 0.0), 0.5);
    let t = Vector3::new(0.0, 0.0, 5.0);
    let mut s = view(r, t, 4);
    s.object[2] = (s.object[0] + s.object[1]) * 0.5;
    let s = Scene::new(CAM, r, t, s.object).unwrap();
    match solve(&s) {
        Err(Error::Degenerate(Degeneracy::CollinearTriple {
            arg: Arg::ObjectPoints,
            indices,
        })) => assert_eq!(indices, [0, 1, 2]),
        other => panic!("{other:?}"),
    }
    let mut obj = square(4);
    obj[3] = obj[1];
    let s = Scene::new(CAM, r, t, obj).unwrap();
    assert!(matches!(
        solve(&s),
        Err(Error::Degenerate(Degeneracy::RepeatedPoints {
            arg: Arg::ObjectPoints,
            first: 1,
            second: 3
        }))
    ));
    let line: Vec<_> = (0..8)
        .map(|k| Vector2::new(k as f64 * 0.2 - 0.7, 0.3 * k as f64 - 1.0))
        .collect();
    let s = Scene::new(CAM, r, t, line).unwrap();
    assert!(matches!(
        solve(&s),
        Err(Error::Degenerate(Degeneracy::AllCollinear {
            arg: Arg::ObjectPoints
        }))
    ));
    // The plane through the camera centre: t lies in the plane (n . t = 0 with n = r3).
    let n = r.column(2).into_owned();
    let t_in_plane = Vector3::new(0.0, 0.0, 5.0) - n * n.z * 5.0;
    for count in [4, 8] {
        let obj: Vec<_> = square(count).iter().map(|p| p * 0.5).collect();
        let s = Scene::new(CAM, r, t_in_plane, obj).unwrap();
        assert!(
            matches!(
                solve(&s),
                Err(Error::Degenerate(Degeneracy::PlaneThroughCentre))
            ),
            "{count}: {:?}",
            solve(&s)
        );
    }
}

#[test]
fn swapped_correspondences_put_points_behind_the_camera() {
    let s = view(
        rot(Vector3::new(1.0, 0.5, 0.0), 0.5),
        Vector3::new(0.0, 0.0, 5.0),
        4,
    );
    let mut img = s.image.clone();
    img.swap(1, 2); // a bow tie: no camera sees a convex quad that way
    let e = solve_p4p(
        &s.object,
        &img,
        CAM.principal_point(),
        &SolveOptions::default(),
        &Never,
    )
    .unwrap_err();
    assert!(
        matches!(e, Error::Degenerate(Degeneracy::PointsBehindCamera { count }) if count >= 1),
        "{e:?}"
    );
    assert!(e.to_string().contains("same order"));
}

#[test]
fn noise_can_leave_eq10_without_a_real_solution_and_the_error_says_so() {
    let mut rng = Rng::new(11);
    let mut seen = 0;
    for _ in 0..400 {
        let r = rot(
            Vector3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), 0.0),
            rng.uniform(0.1, 0.6),
        );
        let s = view(r, Vector3::new(0.0, 0.0, 8.0), 4);
        let img: Vec<_> = s
            .image
            .iter()
            .map(|q| q + Vector2::new(rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0)))
            .collect();
        if let Err(e @ Error::NoRealSolution { u, w }) = solve_p4p(
            &s.object,
            &img,
            CAM.principal_point(),
            &SolveOptions::default(),
            &Never,
        ) {
            assert!(u <= 0.0 || w <= 0.0);
            assert_eq!(e.kind(), ErrorKind::NoRealSolution);
            assert!(e.to_string().contains("no real solution"));
            seen += 1;
        }
    }
    assert!(
        seen > 5,
        "expected some trials without a real solution, saw {seen}"
    );
}

#[test]
fn invalid_input_names_the_argument() {
    let s = view(
        rot(Vector3::x(), 0.3) * rot(Vector3::y(), 0.4),
        Vector3::new(0.0, 0.0, 5.0),
        6,
    );
    let pp = CAM.principal_point();
    let o = SolveOptions::default();
    let e = solve_p4p(&s.object[..3], &s.image[..3], pp, &o, &Never).unwrap_err();
    assert_eq!(
        e,
        Error::TooFewPoints {
            arg: Arg::ObjectPoints,
            got: 3
        }
    );
    assert!(e.to_string().contains("at least 4"));
    let e = solve_p4p(&s.object, &s.image[..5], pp, &o, &Never).unwrap_err();
    assert_eq!(
        e,
        Error::LengthMismatch {
            object: 6,
            image: 5
        }
    );
    let mut img = s.image.clone();
    img[1].y = f64::NAN;
    let e = solve_p4p(&s.object, &img, pp, &o, &Never).unwrap_err();
    assert_eq!(e.to_string(), "image_points[1] is NaN");
    let mut obj = s.object.clone();
    obj[4].x = f64::NEG_INFINITY;
    assert_eq!(
        solve_p4p(&obj, &s.image, pp, &o, &Never)
            .unwrap_err()
            .to_string(),
        "object_points[4] is infinite"
    );
    let e = solve_p4p(&s.object, &s.image, Vector2::new(f64::NAN, 1.0), &o, &Never).unwrap_err();
    assert!(matches!(
        e,
        Error::InvalidValue {
            arg: Arg::PrincipalPoint,
            ..
        }
    ));
    assert_eq!(e.kind(), ErrorKind::InvalidInput);
    let bad = SolveOptions {
        degeneracy_tol: -1.0,
        ..o
    };
    assert!(solve_p4p(&s.object, &s.image, pp, &bad, &Never)
        .unwrap_err()
        .to_string()
        .contains("degeneracy_tol"));
}

#[test]
fn non_coplanar_3d_points_are_refused_with_the_offending_point() {
    let s = view(
        rot(Vector3::x(), 0.3) * rot(Vector3::y(), 0.4),
        Vector3::new(0.0, 0.0, 5.0),
        6,
    );
    let mut world: Vec<Vector3<f64>> = s
        .object
        .iter()
        .map(|p| Vector3::new(p.x, p.y, 0.0))
        .collect();
    world[3].z = 0.05;
    let e = solve_p4p(
        &world,
        &s.image,
        CAM.principal_point(),
        &SolveOptions::default(),
        &Never,
    )
    .unwrap_err();
    match e {
        Error::NotCoplanar {
            index, relative, ..
        } => {
            // The farthest point from the best-fit plane (which the outlier tilts).
            assert!(index < 6);
            assert!(relative > 1e-3);
        }
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("planarity_tol"));
    // A looser tolerance accepts them.
    let loose = SolveOptions {
        planarity_tol: 0.1,
        ..SolveOptions::default()
    };
    assert!(solve_p4p(&world, &s.image, CAM.principal_point(), &loose, &Never).is_ok());
    let line: Vec<_> = (0..5)
        .map(|k| Vector3::new(k as f64, 2.0 * k as f64, 3.0))
        .collect();
    let e = solve_p4p(
        &line,
        &s.image[..5],
        CAM.principal_point(),
        &SolveOptions::default(),
        &Never,
    )
    .unwrap_err();
    assert!(matches!(
        e,
        Error::Degenerate(Degeneracy::AllCollinear {
            arg: Arg::ObjectPoints
        })
    ));
}
