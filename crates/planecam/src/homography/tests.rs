//! Tests of the homography estimators.

use super::diagnosis::first_repeat;
use super::*;
use crate::error::{Arg, Degeneracy, Error};

fn same_up_to_sign(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    (a - b).norm().min((a + b).norm())
}

fn example() -> (Matrix3<f64>, Vec<Vector2<f64>>) {
    let h = Matrix3::new(800.0, 40.0, 300.0, -20.0, 700.0, 250.0, 0.05, -0.02, 1.0);
    let pts = vec![
        Vector2::new(0.0, 0.0),
        Vector2::new(1.0, 0.1),
        Vector2::new(0.9, 1.2),
        Vector2::new(-0.2, 0.8),
        Vector2::new(0.5, 0.4),
        Vector2::new(0.3, -0.3),
    ];
    (h / h.norm(), pts)
}

#[test]
fn four_point_and_dlt_recover_a_known_homography() {
    let (h, pts) = example();
    let img: Vec<_> = pts.iter().map(|p| apply(&h, p).unwrap()).collect();
    let o4: [Vector2<f64>; 4] = pts[..4].try_into().unwrap();
    let i4: [Vector2<f64>; 4] = img[..4].try_into().unwrap();
    let h4 = homography_4pt(&o4, &i4).unwrap();
    let hd4 = homography_dlt(&pts[..4], &img[..4]).unwrap();
    let hd6 = homography_dlt(&pts, &img).unwrap();
    assert!(
        same_up_to_sign(&h4, &h) < 1e-13,
        "{}",
        same_up_to_sign(&h4, &h)
    );
    assert!(same_up_to_sign(&hd4.h, &h) < 1e-13);
    assert!(same_up_to_sign(&hd6.h, &h) < 1e-13);
    assert!(hd6.residual_ratio < 1e-13);
    assert!(hd6.uniqueness_ratio > 1e-3);
}

#[test]
fn collinear_and_repeated_points_are_reported() {
    let (h, pts) = example();
    let mut o: [Vector2<f64>; 4] = pts[..4].try_into().unwrap();
    o[3] = (o[0] + o[1]) * 0.5;
    let i = o.map(|p| apply(&h, &p).unwrap());
    match homography_4pt(&o, &i) {
        Err(Error::Degenerate(Degeneracy::CollinearTriple {
            arg: Arg::ObjectPoints,
            indices,
        })) => {
            assert_eq!(indices, [0, 1, 3])
        }
        other => panic!("{other:?}"),
    }
    o[3] = o[1];
    let i = o.map(|p| apply(&h, &p).unwrap());
    assert!(matches!(
        homography_4pt(&o, &i),
        Err(Error::Degenerate(Degeneracy::RepeatedPoints {
            arg: Arg::ObjectPoints,
            first: 1,
            second: 3
        }))
    ));
    let line: Vec<_> = (0..6)
        .map(|k| Vector2::new(k as f64, 2.0 * k as f64))
        .collect();
    let img: Vec<_> = line.iter().map(|p| apply(&h, p).unwrap()).collect();
    assert!(matches!(
        homography_dlt(&line, &img),
        Err(Error::Degenerate(Degeneracy::AllCollinear {
            arg: Arg::ObjectPoints
        }))
    ));
}

#[test]
fn the_first_repeat_is_found_in_linear_time_as_the_pairwise_search_would() {
    let pairwise = |q: &[Vector2<f64>], tol: f64| {
        (1..q.len()).find_map(|j| {
            (0..j)
                .find(|&i| (q[i] - q[j]).norm() <= tol)
                .map(|i| (i, j))
        })
    };
    let mut rng = 12345u64;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    for trial in 0..200 {
        let n = 2 + trial % 40;
        // Points on a coarse lattice of spacing 0.6 tol: neighbours at 0.6, 0.85 and 1.2 tol.
        let tol = 1e-12;
        let q: Vec<_> = (0..n)
            .map(|_| {
                Vector2::new(
                    (next() * 12.0).floor() * 0.6 * tol,
                    (next() * 12.0).floor() * 0.6 * tol,
                )
            })
            .collect();
        assert_eq!(first_repeat(&q, tol), pairwise(&q, tol), "{q:?}");
    }
    let line: Vec<_> = (0..100_000)
        .map(|k| Vector2::new(k as f64 * 1e-5, 0.0))
        .collect();
    assert_eq!(first_repeat(&line, 1e-12), None);
}

#[test]
fn collinear_images_of_a_general_quad_mean_the_plane_passes_through_the_centre() {
    let (_, pts) = example();
    let o: [Vector2<f64>; 4] = pts[..4].try_into().unwrap();
    let i = o.map(|p| Vector2::new(10.0 + 3.0 * p.x + p.y, 20.0 + 6.0 * p.x + 2.0 * p.y));
    assert!(matches!(
        homography_4pt(&o, &i),
        Err(Error::Degenerate(Degeneracy::PlaneThroughCentre))
    ));
}
