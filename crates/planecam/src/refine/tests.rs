use nalgebra::{DMatrix, DVector, Vector2, Vector6};

use super::normal::{apply, assemble};
use super::system::{view_system, Vec9};
use super::*;
use crate::camera::{Distortion, Intrinsics};
use crate::rotation::rvec_to_rotation;
use crate::sim::{general_scene, GeneralSceneSpec, Rng};

const LENS: Distortion = Distortion {
    k1: -0.21,
    k2: 0.08,
    p1: 1e-3,
    p2: -6e-4,
    k3: 0.0,
};

fn camera() -> Camera {
    Camera {
        intrinsics: Intrinsics {
            f: 900.0,
            alpha: 1.1,
            cx: 310.0,
            cy: 215.0,
        },
        distortion: LENS,
    }
}

type Points = Vec<Vec<Vector2<f64>>>;

/// `views` noisy views of a plane by `camera()`, with their true poses.
fn views(count: usize, points: usize, sigma: f64) -> (Points, Points, Vec<Pose>) {
    let cam = camera();
    let mut rng = Rng::new(7);
    let (mut object, mut image, mut poses) = (Vec::new(), Vec::new(), Vec::new());
    for v in 0..count {
        let s = general_scene(
            &mut Rng::new(100 + v as u64),
            &GeneralSceneSpec {
                intrinsics: cam.intrinsics,
                points,
                tilt: (0.3, 0.9),
            },
        );
        let pose = Pose {
            rotation: s.rotation,
            translation: s.translation,
        };
        let img: Vec<_> = s
            .object
            .iter()
            .map(|p| {
                let xc = pose.rotation * nalgebra::Vector3::new(p.x, p.y, 0.0) + pose.translation;
                cam.project(&xc).unwrap() + Vector2::new(rng.normal(), rng.normal()) * sigma
            })
            .collect();
        object.push(s.object);
        image.push(img);
        poses.push(pose);
    }
    (object, image, poses)
}

/// The views of `views()` as the engine takes them.
fn view_data<'a>(object: &'a Points, image: &'a Points) -> Vec<ViewData<'a>> {
    object
        .iter()
        .zip(image)
        .map(|(o, i)| ViewData {
            object: o,
            image: i,
        })
        .collect()
}

fn all_free() -> Modes {
    Modes([Mode::Free; 9])
}

/// Moves camera and poses by a step in the engine's parametrisation (all intrinsics free).
fn moved(
    problem: &Problem<'_>,
    cam: &Camera,
    poses: &[Pose],
    delta: &DVector<f64>,
) -> (Camera, Vec<Pose>) {
    let nc = problem.free.len();
    let dc = Vec9::from_fn(|i, _| if i < nc { delta[i] } else { 0.0 });
    let dp: Vec<Vector6<f64>> = (0..poses.len())
        .map(|v| Vector6::from_fn(|i, _| delta[nc + 6 * v + i]))
        .collect();
    apply(problem, cam, poses, &dc, &dp)
}

#[test]
fn analytic_normal_equations_match_finite_differences() {
    let (object, image, poses) = views(2, 9, 0.5);
    let data = view_data(&object, &image);
    let problem = Problem::new(&data, all_free(), 1.0);
    let cam = camera();
    // The gradient J^T r of each block against central differences of half the cost.
    let n = 9 + 6 * poses.len();
    let half_cost = |d: &DVector<f64>| {
        let (c, p) = moved(&problem, &cam, &poses, d);
        0.5 * problem.pixel_cost(&c, &p).unwrap()
    };
    let mut numeric = DVector::zeros(n);
    for k in 0..n {
        let h = 1e-7;
        let mut e = DVector::zeros(n);
        e[k] = h;
        numeric[k] = (half_cost(&e) - half_cost(&(-&e))) / (2.0 * h);
    }
    for (v, pose) in poses.iter().enumerate() {
        let s = view_system(&problem, &cam, pose, v).unwrap();
        for i in 0..6 {
            let g = s.g_p[i];
            let num = numeric[9 + 6 * v + i];
            assert!(
                (g - num).abs() < 1e-5 * (1.0 + g.abs()),
                "pose {v} param {i}: {g} vs {num}"
            );
        }
    }
    let system = assemble(&problem, &cam, &poses).unwrap();
    for k in 0..9 {
        let (g, num) = (system.g_c[k], numeric[k]);
        assert!(
            (g - num).abs() < 1e-5 * (1.0 + g.abs()),
            "intrinsic {k}: {g} vs {num}"
        );
    }
}

/// The residuals (projected minus observed, x then y per point) of every view.
fn residual_vector(data: &[ViewData<'_>], cam: &Camera, poses: &[Pose]) -> DVector<f64> {
    let mut r = Vec::new();
    for (v, pose) in data.iter().zip(poses) {
        for (p, q) in v.object.iter().zip(v.image) {
            let xc = pose.rotation * nalgebra::Vector3::new(p.x, p.y, 0.0) + pose.translation;
            let e = cam.project(&xc).unwrap() - q;
            r.extend([e.x, e.y]);
        }
    }
    DVector::from_vec(r)
}

#[test]
fn each_view_block_is_that_of_the_finite_difference_jacobian() {
    // Every path of the accumulation (the pinhole rows, the rows with distortion, any subset
    // of estimated intrinsics, a point count that is not a multiple of the lanes) against
    // J^T J and J^T r from a central-difference Jacobian of the residuals.
    let (object, image, poses) = views(1, 11, 0.5);
    let data = view_data(&object, &image);
    let pinhole = Camera::pinhole(camera().intrinsics);
    let free = |indices: &[usize]| {
        let mut m = [Mode::Fixed; 9];
        for &i in indices {
            m[i] = Mode::Free;
        }
        Modes(m)
    };
    let cases: [(&Camera, Modes); 7] = [
        (&pinhole, Modes::FIXED),
        (&pinhole, free(&[0, 1])),
        (&pinhole, free(&[0, 2, 3])),
        (&pinhole, free(&[1, 4, 6])),
        (&camera(), free(&[0, 1])),
        (&camera(), free(&[3, 5, 8])),
        (&camera(), all_free()),
    ];
    for (cam, modes) in cases {
        let problem = Problem::new(&data, modes, 0.7);
        let nc = problem.free.len();
        let n = nc + 6;
        let m = 2 * data[0].object.len();
        let mut jac = DMatrix::zeros(m, n);
        for k in 0..n {
            let h = 1e-6;
            let mut e = DVector::zeros(n);
            e[k] = h;
            let (c1, p1) = moved(&problem, cam, &poses, &e);
            let (c0, p0) = moved(&problem, cam, &poses, &(-&e));
            let col =
                (residual_vector(&data, &c1, &p1) - residual_vector(&data, &c0, &p0)) / (2.0 * h);
            jac.set_column(k, &col);
        }
        let r = residual_vector(&data, cam, &poses);
        let w = 1.0 / (0.7 * 0.7);
        let jtj = jac.transpose() * &jac * w;
        let jtr = jac.transpose() * &r * w;
        let s = view_system(&problem, cam, &poses[0], 0).unwrap();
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
    }
}

#[test]
fn schur_covariance_equals_the_dense_inverse() {
    let (object, image, poses) = views(3, 12, 0.5);
    let data = view_data(&object, &image);
    let mut modes = Modes([Mode::Free; 9]);
    modes.0[8] = Mode::Fixed; // k3
    modes.0[2] = Mode::Prior {
        mean: 300.0,
        sigma: 20.0,
    };
    let problem = Problem::new(&data, modes, 0.5);
    let cam = camera();
    let cov = covariance(&problem, &cam, &poses).unwrap();
    // Dense information matrix from the blocks.
    let system = assemble(&problem, &cam, &poses).unwrap();
    let nc = problem.free.len();
    let n = nc + 6 * poses.len();
    let mut info = DMatrix::zeros(n, n);
    for a in 0..nc {
        for b in 0..nc {
            info[(a, b)] = system.u[(a, b)];
        }
    }
    for (v, s) in system.views.iter().enumerate() {
        let o = nc + 6 * v;
        for i in 0..6 {
            for j in 0..6 {
                info[(o + i, o + j)] = s.v[(i, j)];
            }
            for a in 0..nc {
                info[(a, o + i)] = s.w[(a, i)];
                info[(o + i, a)] = s.w[(a, i)];
            }
        }
    }
    let dense = info.try_inverse().unwrap();
    let free = problem.free.indices();
    let params = cam.params();
    let jac = |k: usize| if free[k] < 2 { params[free[k]] } else { 1.0 };
    for a in 0..nc {
        for b in 0..nc {
            let want = dense[(a, b)] * jac(a) * jac(b);
            let got = cov.intrinsics[(free[a], free[b])];
            assert!(
                (got - want).abs() <= 1e-9 * want.abs().max(1e-12),
                "({a},{b}): {got} vs {want}"
            );
        }
    }
    for v in 0..poses.len() {
        let o = nc + 6 * v;
        for i in 0..6 {
            for j in 0..6 {
                let (got, want) = (cov.poses[v][(i, j)], dense[(o + i, o + j)]);
                assert!(
                    (got - want).abs() <= 1e-8 * want.abs().max(1e-14),
                    "pose {v}"
                );
            }
            for a in 0..nc {
                let (got, want) = (cov.cross[v][(free[a], i)], dense[(a, o + i)] * jac(a));
                assert!(
                    (got - want).abs() <= 1e-8 * want.abs().max(1e-14),
                    "cross {v}"
                );
            }
        }
    }
    assert_eq!(cov.intrinsics[(8, 8)], 0.0);
}

#[test]
fn refinement_recovers_an_exact_camera_from_a_perturbed_start() {
    let (object, image, poses) = views(4, 20, 0.0);
    let data = view_data(&object, &image);
    let mut modes = all_free();
    modes.0[8] = Mode::Fixed;
    let problem = Problem::new(&data, modes, 1.0);
    let truth = camera();
    let mut start = truth;
    start.intrinsics.f *= 1.05;
    start.intrinsics.cx += 8.0;
    start.intrinsics.cy -= 5.0;
    start.distortion = Distortion::ZERO;
    let start_poses: Vec<Pose> = poses
        .iter()
        .map(|p| Pose {
            rotation: rvec_to_rotation(&nalgebra::Vector3::new(0.01, -0.02, 0.01)) * p.rotation,
            translation: p.translation * 1.03,
        })
        .collect();
    let out = refine(&problem, &start, &start_poses, 200);
    assert!(out.converged);
    let (got, want) = (out.camera.params(), truth.params());
    for k in 0..8 {
        assert!(
            (got[k] - want[k]).abs() < 1e-7 * want[k].abs().max(1.0),
            "param {k}: {} vs {}",
            got[k],
            want[k]
        );
    }
    assert!(out.pixel_cost < 1e-16, "{}", out.pixel_cost);
    // Fixed parameters stay put; a pose-only problem keeps every intrinsic.
    let pose_only = Problem::new(&data, Modes::FIXED, 1.0);
    let out = refine(&pose_only, &start, &start_poses, 50);
    assert_eq!(out.camera, start);
}

#[test]
fn the_std_tolerance_stops_within_that_part_of_the_std_and_keeps_exact_data_exact() {
    let mut modes = all_free();
    modes.0[8] = Mode::Fixed;
    let truth = camera();
    let mut start = truth;
    start.intrinsics.f *= 1.05;
    start.intrinsics.cx += 8.0;
    start.distortion = Distortion::ZERO;
    for sigma in [0.0, 0.5] {
        let (object, image, poses) = views(6, 30, sigma);
        let data = view_data(&object, &image);
        let exact = Problem::new(&data, modes, 1.0);
        let tolerant = Problem::new(&data, modes, 1.0).with_std_tolerance(1e-3);
        let full = refine(&exact, &start, &poses, 200);
        let early = refine(&tolerant, &start, &poses, 200);
        assert!(full.converged && early.converged);
        assert!(early.iterations <= full.iterations);
        let (a, b) = (early.camera.params(), full.camera.params());
        if sigma == 0.0 {
            for k in 0..8 {
                assert!(
                    (a[k] - b[k]).abs() < 1e-7 * b[k].abs().max(1.0),
                    "param {k}"
                );
            }
            assert!(early.pixel_cost < 1e-16, "{}", early.pixel_cost);
        } else {
            // Within the tolerance of the std (the noise estimated from the residuals).
            let dof = exact.residuals() as f64 - (8 + 6 * poses.len()) as f64;
            let cov = covariance(&exact, &full.camera, &full.poses)
                .unwrap()
                .scaled(full.pixel_cost / dof);
            for k in 0..8 {
                let std = cov.intrinsics[(k, k)].sqrt();
                assert!(
                    (a[k] - b[k]).abs() <= 1e-3 * std,
                    "param {k}: {} vs {} (std {std})",
                    a[k],
                    b[k]
                );
            }
        }
    }
}
