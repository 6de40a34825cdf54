//! Tests of the rows of lines, circles and points off the plane (`curves.rs`, `scalar.rs`):
//! against a finite-difference Jacobian (as `tests.rs` does for the point rows), the foot
//! point against a dense polyline, and a refinement from these elements alone.

use nalgebra::{DMatrix, DVector, Vector2, Vector3, Vector6};

use super::curves::{foot, Curve};
use super::normal::view_block;
use super::system::Vec9;
use super::*;
use crate::camera::{Distortion, Intrinsics};
use crate::sim::{general_scene, GeneralSceneSpec, Rng};

const STRONG: Distortion = Distortion {
    k1: -0.32,
    k2: 0.11,
    p1: 2e-3,
    p2: -1.5e-3,
    k3: -0.02,
};

fn camera(distortion: Distortion) -> Camera {
    Camera {
        intrinsics: Intrinsics {
            f: 900.0,
            alpha: 1.1,
            cx: 310.0,
            cy: 215.0,
        },
        distortion,
    }
}

fn pose(seed: u64) -> Pose {
    let s = general_scene(
        &mut Rng::new(seed),
        &GeneralSceneSpec {
            intrinsics: camera(Distortion::ZERO).intrinsics,
            points: 4,
            tilt: (0.4, 0.8),
        },
    );
    Pose {
        rotation: s.rotation,
        translation: s.translation,
    }
}

fn v3(x: f64, y: f64, z: f64) -> Vector3<f64> {
    Vector3::new(x, y, z)
}

/// Lines on the plane and one off it, a circle and an arc, points off the plane: pixels
/// sampled on their images, plus `sigma` px of noise.
fn elements(cam: &Camera, pose: &Pose, sigma: f64, seed: u64) -> Elements {
    let mut rng = Rng::new(seed);
    let project = |x: &Vector3<f64>| {
        cam.project(&(pose.rotation * x + pose.translation))
            .unwrap()
    };
    let mut noisy = |q: Vector2<f64>| q + Vector2::new(rng.normal(), rng.normal()) * sigma;
    let segments = [
        (v3(-1.0, -1.0, 0.0), v3(1.0, -0.8, 0.0)),
        (v3(1.0, -0.8, 0.0), v3(0.9, 1.0, 0.0)),
        (v3(0.9, 1.0, 0.0), v3(-1.0, 0.7, 0.0)),
        (v3(-1.0, 0.7, 0.0), v3(-1.0, -1.0, 0.0)),
        (v3(-0.2, -0.2, 0.0), v3(-0.2, -0.2, 0.5)),
    ];
    let lines = segments
        .iter()
        .enumerate()
        .map(|(k, &(a, b))| Line {
            a,
            b,
            pixels: (0..3 + k)
                .map(|i| noisy(project(&(a + (b - a) * (i as f64 / (2 + k) as f64)))))
                .collect(),
        })
        .collect();
    let circles = [
        (Vector2::new(0.1, 0.05), 0.5, 0.0, 6.3, 7),
        (Vector2::new(-0.3, 0.2), 0.3, 0.5, 2.0, 4),
    ]
    .iter()
    .map(|&(centre, radius, from, to, count)| Circle {
        centre,
        radius,
        pixels: (0..count)
            .map(|i| {
                let s = from + (to - from) * i as f64 / count as f64;
                noisy(project(&v3(
                    centre.x + radius * s.cos(),
                    centre.y + radius * s.sin(),
                    0.0,
                )))
            })
            .collect(),
    })
    .collect();
    let off_plane = vec![v3(0.3, -0.4, 0.4), v3(-0.5, 0.5, -0.3)];
    let off_plane_image = off_plane.iter().map(|x| noisy(project(x))).collect();
    Elements {
        lines,
        circles,
        off_plane,
        off_plane_image,
    }
}

/// Every residual of a view's elements: the curve pixels', then the points' off the plane.
fn residual_vector(cam: &Camera, pose: &Pose, el: &Elements) -> DVector<f64> {
    let mut r: Vec<f64> = curve_residuals(cam, pose, el).unwrap().concat();
    for (x, q) in el.off_plane.iter().zip(&el.off_plane_image) {
        let e = cam
            .project(&(pose.rotation * x + pose.translation))
            .unwrap()
            - q;
        r.extend([e.x, e.y]);
    }
    DVector::from_vec(r)
}

fn moved(problem: &Problem<'_>, cam: &Camera, pose: &Pose, delta: &DVector<f64>) -> (Camera, Pose) {
    let nc = problem.free.len();
    let dc = Vec9::from_fn(|i, _| if i < nc { delta[i] } else { 0.0 });
    let dp = Vector6::from_fn(|i, _| delta[nc + i]);
    let (c, p) = apply(problem, cam, &[*pose], &dc, &[dp]);
    (c, p[0])
}

#[test]
fn element_rows_are_those_of_the_finite_difference_jacobian() {
    let free = |indices: &[usize]| {
        let mut m = [Mode::Fixed; 9];
        for &i in indices {
            m[i] = Mode::Free;
        }
        Modes(m)
    };
    let cases = [
        (Distortion::ZERO, Modes::FIXED),
        (Distortion::ZERO, free(&[0, 1])),
        (STRONG, free(&[0, 2, 3])),
        (STRONG, Modes([Mode::Free; 9])),
    ];
    for (seed, (lens, modes)) in cases.into_iter().enumerate() {
        let cam = camera(lens);
        let pose = pose(40 + seed as u64);
        let el = [elements(&cam, &pose, 0.7, 3 + seed as u64)];
        // No plane points: the rows are the elements' alone.
        let data = [ViewData {
            object: &[],
            image: &[],
        }];
        let problem = Problem::new(&data, modes, 0.7).with_elements(&el);
        assert_eq!(problem.residuals(), el[0].residuals());
        let nc = problem.free.len();
        let n = nc + 6;
        let r = residual_vector(&cam, &pose, &el[0]);
        assert_eq!(r.len(), problem.residuals());
        let mut jac = DMatrix::zeros(r.len(), n);
        for k in 0..n {
            let h = 1e-6;
            let mut e = DVector::zeros(n);
            e[k] = h;
            let (c1, p1) = moved(&problem, &cam, &pose, &e);
            let (c0, p0) = moved(&problem, &cam, &pose, &(-&e));
            let col =
                (residual_vector(&c1, &p1, &el[0]) - residual_vector(&c0, &p0, &el[0])) / (2.0 * h);
            jac.set_column(k, &col);
        }
        let w = 1.0 / (0.7 * 0.7);
        let (jtj, jtr) = (jac.transpose() * &jac * w, jac.transpose() * &r * w);
        let s = view_block(&problem, &cam, &pose, 0, None).unwrap();
        let analytic = |i: usize, j: usize| match (i < nc, j < nc) {
            (true, true) => s.u[(i, j)],
            (true, false) => s.w[(i, j - nc)],
            (false, true) => s.w[(j, i - nc)],
            (false, false) => s.v[(i - nc, j - nc)],
        };
        let scale = jtj.abs().max();
        for i in 0..n {
            for j in 0..n {
                let (a, b) = (analytic(i, j), jtj[(i, j)]);
                assert!(
                    (a - b).abs() < 1e-6 * scale,
                    "{modes:?}: J^T J ({i}, {j}): {a} vs {b}"
                );
            }
            let g = if i < nc { s.g_c[i] } else { s.g_p[i - nc] };
            assert!(
                (g - jtr[i]).abs() < 1e-6 * (1.0 + jtr.abs().max()),
                "{modes:?}: J^T r {i}: {g} vs {}",
                jtr[i]
            );
        }
        assert!((s.pixel_cost - r.norm_squared()).abs() < 1e-9 * r.norm_squared());
        let cost = problem.pixel_cost(&cam, &[pose]).unwrap();
        assert!((cost - r.norm_squared()).abs() < 1e-9 * cost);
    }
}

/// The distance from `q` to a polyline of the projected curve with vertices 1e-3 px apart or
/// closer, near the parameter `s0`.
fn polyline_distance(
    cam: &Camera,
    pose: &Pose,
    curve: &Curve,
    q: &Vector2<f64>,
    s0: f64,
    span: f64,
) -> f64 {
    let at = |s: f64| {
        cam.project(&(pose.rotation * curve.at(s) + pose.translation))
            .unwrap()
    };
    // Coarse search, then a dense polyline around the best vertex.
    let coarse = 4000;
    let step = 2.0 * span / coarse as f64;
    let best = (0..=coarse)
        .map(|k| s0 - span + step * k as f64)
        .min_by(|a, b| (at(*a) - q).norm().total_cmp(&(at(*b) - q).norm()))
        .unwrap();
    let dense = 20_000;
    let fine = 4.0 * step / dense as f64;
    let mut d = f64::INFINITY;
    let mut previous = at(best - 2.0 * step);
    for k in 1..=dense {
        let p = at(best - 2.0 * step + fine * k as f64);
        let e = p - previous;
        let t = ((q - previous).dot(&e) / e.norm_squared()).clamp(0.0, 1.0);
        d = d.min((previous + e * t - q).norm());
        previous = p;
    }
    d
}

#[test]
fn the_foot_point_is_the_nearest_point_of_the_projected_curve_under_strong_distortion() {
    let cam = camera(STRONG);
    let pose = pose(41);
    let curves = [
        (
            Curve::Line {
                a: v3(-1.0, -1.0, 0.0),
                d: v3(2.0, 0.2, 0.0),
            },
            0.5,
            1.5,
        ),
        (
            Curve::Line {
                a: v3(-0.2, -0.2, 0.0),
                d: v3(0.0, 0.0, 0.5),
            },
            0.5,
            1.0,
        ),
        (
            Curve::Circle {
                c: Vector2::new(0.1, 0.05),
                r: 0.5,
            },
            1.0,
            3.2,
        ),
    ];
    let mut rng = Rng::new(5);
    for (curve, s_mid, span) in curves {
        for k in 0..12 {
            let s = s_mid - span * 0.6 + span * 1.2 * k as f64 / 11.0;
            let on = cam
                .project(&(pose.rotation * curve.at(s) + pose.translation))
                .unwrap();
            // Exact pixels lie on the curve; pixels off it by a few px are at their distance.
            let f = foot(&cam, &pose, &curve, &on).unwrap();
            assert!(f.residual.abs() < 1e-9, "{curve:?} at {s}: {}", f.residual);
            let q = on + Vector2::new(rng.normal(), rng.normal()) * 3.0;
            let f = foot(&cam, &pose, &curve, &q).unwrap();
            let d = polyline_distance(&cam, &pose, &curve, &q, s, span);
            assert!(
                (f.residual.abs() - d).abs() < 1e-9,
                "{curve:?} at {s}: {} vs {d}",
                f.residual
            );
        }
    }
}

#[test]
fn lines_circles_and_off_plane_points_alone_recover_an_exact_camera() {
    for lens in [Distortion::ZERO, STRONG] {
        let truth = camera(lens);
        let pose = pose(42);
        let el = [elements(&truth, &pose, 0.0, 9)];
        let data = [ViewData {
            object: &[],
            image: &[],
        }];
        let mut modes = Modes::FIXED;
        modes.0[0] = Mode::Free;
        modes.0[1] = Mode::Free;
        let problem = Problem::new(&data, modes, 1.0).with_elements(&el);
        let mut start = truth;
        start.intrinsics.f *= 1.04;
        start.intrinsics.alpha *= 0.98;
        let start_pose = Pose {
            rotation: crate::rotation::rvec_to_rotation(&v3(0.01, -0.02, 0.01)) * pose.rotation,
            translation: pose.translation * 1.02,
        };
        let out = refine(&problem, &start, &[start_pose], 100);
        assert!(out.converged);
        assert!(
            (out.camera.intrinsics.f / truth.intrinsics.f - 1.0).abs() < 1e-9,
            "{lens:?}"
        );
        assert!((out.camera.intrinsics.alpha / truth.intrinsics.alpha - 1.0).abs() < 1e-9);
        assert!(
            (out.poses[0].translation - pose.translation).norm() < 1e-9 * pose.translation.norm()
        );
        assert!(out.pixel_cost < 1e-16, "{}", out.pixel_cost);
        assert!(out.covariance(&problem).is_some());
    }
}
