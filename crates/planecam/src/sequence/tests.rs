//! Tests of the sequence model: exact recovery on noise-free shots, the frames that cannot be
//! solved alone, a cut, bad input, the Schur / block-tridiagonal solve against a dense one, and
//! the change of variables against finite differences.

use nalgebra::{DMatrix, DVector, Matrix4, Vector2, Vector3, Vector4};

use super::frames::{start_at_centre, Frame, Start};
use super::lm::{frames_data, weighted, Job};
use super::solve::{covariance, solve, Blocks};
use super::system::{
    change_of_variables, frame_blocks, frame_pixel_cost, Mat4S, MatS, Model, State, VecS, NS,
};
use super::*;
use crate::error::Error;
use crate::interrupt::Never;
use crate::observations::{Elements, ObjectPoints, View};
use crate::parallel::Workers;
use crate::refine::{Mode, Modes};
use crate::rotation::{rotation_to_rvec, rvec_to_rotation};
use crate::sim_shots::{shot, Shot, SHOT_IMAGE_SIZE};

const SIZE: (f64, f64) = SHOT_IMAGE_SIZE;

fn views(elements: &[Elements]) -> Vec<View<'_>> {
    elements
        .iter()
        .map(|el| View {
            object: ObjectPoints::Field {
                points: &[],
                elements: el,
            },
            image: &[],
        })
        .collect()
}

fn run(elements: &[Elements], opts: &SequenceOptions) -> crate::error::Result<Sequence> {
    calibrate_sequence(&views(elements), SIZE, opts, &mut |_, _| {}, &Never)
}

#[test]
fn recovers_a_noise_free_shot_exactly() {
    let s = shot(30, Vector3::new(2.0, 80.0, -17.0), 0.0, 1);
    let mut iterations = Vec::new();
    let out = calibrate_sequence(
        &views(&s.elements),
        SIZE,
        &SequenceOptions::default(),
        &mut |i, c| iterations.push((i, c)),
        &Never,
    )
    .unwrap();
    assert!(out.flagged.is_empty(), "{:?}", out.flagged);
    assert!(
        (out.centre - s.centre).norm() < 1e-6,
        "{} vs {}",
        out.centre,
        s.centre
    );
    assert!((out.principal_point - Vector2::new(650.0, 350.0)).norm() < 1e-5);
    assert!((out.distortion.k1 + 0.08).abs() < 1e-8);
    assert!((out.alpha - 1.0).abs() < 1e-9);
    for i in 0..30 {
        assert!(
            (out.f[i] / s.f[i] - 1.0).abs() < 1e-8,
            "frame {i}: f {} vs {}",
            out.f[i],
            s.f[i]
        );
        assert!(rotation_to_rvec(&(out.rotations[i] * s.r[i].transpose())).norm() < 1e-9);
        assert!(out.frame_rms[i] < 1e-6);
    }
    // The progress callback saw the cost fall.
    assert!(!iterations.is_empty());
    // (Within each pass of the fit: the noise estimate reweighs the cost between passes.)
    assert!(iterations
        .windows(2)
        .all(|w| w[1].0 != w[0].0 + 1 || w[1].1 <= w[0].1));
}

#[test]
fn solves_frames_that_cannot_be_solved_alone() {
    let mut s = shot(40, Vector3::new(-3.0, 78.0, -16.0), 0.5, 2);
    // Frames 10 and 25: two lines only (no start of their own).
    for i in [10, 25] {
        s.elements[i].lines.truncate(2);
        s.elements[i].circles.clear();
    }
    let out = run(&s.elements, &SequenceOptions::default()).unwrap();
    for i in [10, 25] {
        assert!(!out.solved_alone[i]);
        assert!(out.in_fit[i], "{:?}", out.flagged);
        assert!(
            (out.f[i] / s.f[i] - 1.0).abs() < 0.02,
            "frame {i}: f {} vs {}",
            out.f[i],
            s.f[i]
        );
        assert!(out.std_f[i].is_finite() && out.std_f[i] > 0.0);
    }
    assert!(out
        .warnings
        .iter()
        .any(|w| w.contains("could not be solved alone")));
}

#[test]
fn flags_a_cut_to_another_camera_and_frames_without_observations() {
    let a = shot(30, Vector3::new(0.0, 80.0, -17.0), 0.5, 3);
    let b = shot(10, Vector3::new(-40.0, 60.0, -12.0), 0.5, 4);
    let mut elements = a.elements.clone();
    elements.extend(b.elements.iter().cloned());
    elements[5] = Elements::default();
    let out = run(&elements, &SequenceOptions::default()).unwrap();
    let flagged = out.flagged_frames();
    for i in 30..40 {
        assert!(
            flagged.contains(&i),
            "cut frame {i} not flagged: {flagged:?}"
        );
        // Its own camera (when it could be solved alone) is kept; NaN otherwise.
        assert_eq!(out.f[i].is_finite(), out.solved_alone[i]);
        assert!(!out.in_fit[i]);
    }
    assert!(flagged.contains(&5));
    assert!(out.f[5].is_nan() && out.frame_rms[5].is_nan());
    assert_eq!(flagged.len(), 11, "{:?}", out.flagged);
    assert!((out.centre - a.centre).norm() < 0.5);
    // split_shots finds the cut.
    let shots = split_shots(
        &views(&elements),
        SIZE,
        &SequenceOptions::default(),
        DEFAULT_MIN_SHOT_FRAMES,
        &Never,
    )
    .unwrap();
    assert_eq!(shots, vec![0..30, 30..40]);
}

#[test]
fn bad_input_is_a_typed_error_naming_the_frame() {
    let e = run(&[], &SequenceOptions::default()).unwrap_err();
    assert!(e.to_string().starts_with("frames is empty"), "{e}");
    let mut s = shot(5, Vector3::new(0.0, 80.0, -17.0), 0.0, 5);
    s.elements[3].lines[0].pixels[1].x = f64::NAN;
    let e = run(&s.elements, &SequenceOptions::default()).unwrap_err();
    assert!(matches!(e, Error::InFrame { frame: 3, .. }), "{e:?}");
    assert!(
        e.to_string()
            .starts_with("frames[3]: lines[0]: pixel 1 is NaN"),
        "{e}"
    );
    let space = [Vector3::new(0.0, 0.0, 0.0); 4];
    let pix = [Vector2::new(0.0, 0.0); 4];
    let v = [View {
        object: ObjectPoints::Space(&space),
        image: &pix,
    }];
    let e = calibrate_sequence(
        &v,
        SIZE,
        &SequenceOptions::default(),
        &mut |_, _| {},
        &Never,
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("frames[0]: object_points must be (N, 2)"),
        "{e}"
    );
    let none = vec![Elements::default(); 3];
    let e = run(&none, &SequenceOptions::default()).unwrap_err();
    assert!(
        e.to_string().contains("no frame that can be solved alone"),
        "{e}"
    );
    let opts = SequenceOptions {
        smoothness: Smoothness {
            log_f: Some(-1.0),
            rotation_deg: None,
        },
        ..SequenceOptions::default()
    };
    let e = run(&s.elements, &opts).unwrap_err();
    assert!(e.to_string().contains("smoothness[\"log_f\"]"), "{e}");
}

#[test]
fn smoothness_priors_tighten_the_zoom() {
    let s = shot(40, Vector3::new(1.0, 79.0, -17.0), 1.0, 6);
    let plain = run(&s.elements, &SequenceOptions::default()).unwrap();
    let opts = SequenceOptions {
        smoothness: Smoothness {
            log_f: Some(0.01),
            rotation_deg: Some(0.5),
        },
        ..SequenceOptions::default()
    };
    let smooth = run(&s.elements, &opts).unwrap();
    let mean_std = |o: &Sequence| o.std_f.iter().map(|v| v / 40.0).sum::<f64>();
    assert!(
        mean_std(&smooth) < mean_std(&plain),
        "{} vs {}",
        mean_std(&smooth),
        mean_std(&plain)
    );
    let err = |o: &Sequence| (0..40).map(|i| (o.f[i] / s.f[i] - 1.0).abs()).sum::<f64>();
    assert!(err(&smooth) < 1.5 * err(&plain));
}

fn test_model(smooth: bool) -> Model {
    let mut modes = Modes::FIXED;
    modes.0[1] = Mode::LogPrior {
        median: 1.0,
        sigma_log: 0.005,
    };
    modes.0[2] = Mode::Prior {
        mean: 640.0,
        sigma: 40.0,
    };
    modes.0[3] = Mode::Prior {
        mean: 360.0,
        sigma: 40.0,
    };
    modes.0[4] = Mode::Prior {
        mean: 0.0,
        sigma: 0.25,
    };
    let mut estimated = [true; NS];
    for e in 5..9 {
        estimated[2 + e] = false;
    }
    Model {
        estimated,
        modes,
        focal_prior: (1468.6, std::f64::consts::LN_10),
        smooth_log_f: smooth.then_some(0.02),
        smooth_rotation: smooth.then_some(0.01),
    }
}

fn state_of(s: &Shot) -> State {
    let c = &s.camera;
    State {
        centre: s.centre + Vector3::new(0.3, -0.2, 0.1),
        shared: [
            1.001,
            c.intrinsics.cx + 2.0,
            c.intrinsics.cy - 1.0,
            c.distortion.k1 + 0.01,
            0.0,
            0.0,
            0.0,
            0.0,
        ],
        f: s.f.iter().map(|f| f * 1.01).collect(),
        r: s.r
            .iter()
            .map(|r| rvec_to_rotation(&Vector3::new(0.001, -0.002, 0.0005)) * r)
            .collect(),
    }
}

#[test]
fn the_change_of_variables_matches_finite_differences() {
    let s = shot(3, Vector3::new(0.0, 80.0, -17.0), 0.0, 7);
    let state = state_of(&s);
    let model = test_model(false);
    let i = 1;
    let pose = state.pose(i);
    let t = change_of_variables(&pose.rotation, &pose.translation, &model.estimated);
    // T maps a step of the sequence's variables to the engine's increments.
    let h = 1e-6;
    for k in 0..15 {
        let mut dl = Vector4::zeros();
        let mut ds = VecS::zeros();
        if k < 4 {
            dl[k] = h;
        } else {
            ds[k - 4] = h;
        }
        // The engine's parameters (ln f, ln alpha, cx, ..., the rotation increment, t) after a
        // step, by central differences.
        let engine = |sgn: f64| {
            let moved = state.moved(&[i], &[dl * sgn], &(ds * sgn));
            let p = moved.pose(i);
            let mut e = [0.0; 15];
            e[0] = (moved.f[i] / state.f[i]).ln();
            e[1] = (moved.shared[0] / state.shared[0]).ln();
            for (j, value) in e.iter_mut().enumerate().take(9).skip(2) {
                *value = moved.shared[j - 1] - state.shared[j - 1];
            }
            let d = rotation_to_rvec(&(p.rotation * pose.rotation.transpose()));
            e[9..12].copy_from_slice(d.as_slice());
            e[12..15].copy_from_slice((p.translation - pose.translation).as_slice());
            e
        };
        let (plus, minus) = (engine(1.0), engine(-1.0));
        for e in 0..15 {
            let value = plus[e] - minus[e];
            let want = if k >= 4 && !model.estimated[k - 4] {
                0.0
            } else {
                value / (2.0 * h)
            };
            assert!(
                (t[(e, k)] - want).abs() < 1e-5,
                "T[{e}, {k}] = {} vs {want}",
                t[(e, k)]
            );
        }
    }
    // And the gradient of the frame's pixel cost by the sequence's variables is twice T^T g
    // (cost = r^T r).
    let frame = Frame {
        points: Vec::new(),
        image: Vec::new(),
        elements: s.elements[i].clone(),
    };
    let fb = frame_blocks(&frame, &state, i, &model, &[]).unwrap();
    let cost = |st: &State| frame_pixel_cost(&frame, st, i).unwrap();
    let h = 1e-6;
    for k in 0..15 {
        if k >= 4 && !model.estimated[k - 4] {
            continue;
        }
        let step = |sgn: f64| {
            let mut dl = Vector4::zeros();
            let mut ds = VecS::zeros();
            if k < 4 {
                dl[k] = sgn * h;
            } else {
                ds[k - 4] = sgn * h;
            }
            cost(&state.moved(&[i], &[dl], &ds))
        };
        let numeric = (step(1.0) - step(-1.0)) / (2.0 * h);
        let analytic = 2.0 * if k < 4 { fb.g_l[k] } else { fb.g_s[k - 4] };
        assert!(
            (numeric - analytic).abs() <= 1e-4 * analytic.abs().max(1.0),
            "gradient {k}: {numeric} vs {analytic}"
        );
    }
}

/// The dense matrix and gradient of the blocks (frames first, then the shared block).
fn dense(b: &Blocks) -> (DMatrix<f64>, DVector<f64>) {
    let n = b.a.len();
    let m = 4 * n + NS;
    let mut h = DMatrix::zeros(m, m);
    let mut g = DVector::zeros(m);
    for k in 0..n {
        h.view_mut((4 * k, 4 * k), (4, 4)).copy_from(&b.a[k]);
        h.view_mut((4 * k, 4 * n), (4, NS)).copy_from(&b.b[k]);
        h.view_mut((4 * n, 4 * k), (NS, 4))
            .copy_from(&b.b[k].transpose());
        g.rows_mut(4 * k, 4).copy_from(&b.g_l[k]);
        if k + 1 < n {
            h.view_mut((4 * k, 4 * k + 4), (4, 4)).copy_from(&b.e[k]);
            h.view_mut((4 * k + 4, 4 * k), (4, 4))
                .copy_from(&b.e[k].transpose());
        }
    }
    h.view_mut((4 * n, 4 * n), (NS, NS)).copy_from(&b.u);
    g.rows_mut(4 * n, NS).copy_from(&b.g_s);
    (h, g)
}

#[test]
fn the_schur_solve_matches_a_dense_solve() {
    let s = shot(6, Vector3::new(0.0, 80.0, -17.0), 0.3, 8);
    let frames: Vec<Frame> = s
        .elements
        .iter()
        .map(|el| Frame {
            points: Vec::new(),
            image: Vec::new(),
            elements: el.clone(),
        })
        .collect();
    let state = state_of(&s);
    for smooth in [false, true] {
        let model = test_model(smooth);
        let active: Vec<usize> = (0..6).collect();
        let workers = Workers::new(1).unwrap();
        let job = Job {
            frames: &frames,
            model: &model,
            workers: &workers,
            interrupt: &Never,
        };
        let data = frames_data(&job, &active, &state, None).unwrap();
        let (blocks, _) = weighted(&data, &active, &state, &model, 1.0);
        let (h, g) = dense(&blocks);
        let lambda = 1e-3;
        let mut hd = h.clone();
        for k in 0..hd.nrows() {
            hd[(k, k)] += lambda * h[(k, k)].max(1e-12);
        }
        let x = hd.clone().cholesky().unwrap().solve(&(-&g));
        let (dl, ds) = solve(&blocks, lambda).unwrap();
        let scale = x.amax();
        for k in 0..6 {
            for j in 0..4 {
                assert!(
                    (dl[k][j] - x[4 * k + j]).abs() <= 1e-8 * scale,
                    "smooth {smooth}: frame {k}"
                );
            }
        }
        for j in 0..NS {
            assert!(
                (ds[j] - x[24 + j]).abs() <= 1e-8 * scale,
                "smooth {smooth}: shared {j}"
            );
        }
        // The covariance blocks against the dense inverse.
        let inv = h.cholesky().unwrap().inverse();
        let (sigma_s, per_frame) = covariance(&blocks).unwrap();
        let rel = |a: f64, b: f64| (a - b).abs() <= 1e-6 * b.abs().max(1e-300);
        for k in 0..6 {
            for (i, j) in [(0, 0), (3, 3), (0, 3), (1, 2)] {
                assert!(
                    rel(per_frame[k][(i, j)], inv[(4 * k + i, 4 * k + j)])
                        || (per_frame[k][(i, j)] - inv[(4 * k + i, 4 * k + j)]).abs() < 1e-12
                );
            }
        }
        for j in 0..NS {
            assert!(rel(sigma_s[(j, j)], inv[(24 + j, 24 + j)]), "shared {j}");
        }
    }
}

#[test]
fn block_types_are_consistent() {
    // A guard on the block sizes the solve assumes.
    let b = Blocks {
        a: vec![Matrix4::identity()],
        e: vec![],
        b: vec![Mat4S::zeros()],
        g_l: vec![Vector4::new(1.0, 2.0, 3.0, 4.0)],
        u: MatS::identity(),
        g_s: VecS::from_element(1.0),
    };
    let (dl, ds) = solve(&b, 0.0).unwrap();
    assert!((dl[0] + Vector4::new(1.0, 2.0, 3.0, 4.0)).norm() < 1e-12);
    assert!((ds + VecS::from_element(1.0)).norm() < 1e-12);
}

#[test]
fn warm_started_foot_points_give_the_cold_blocks() {
    // The blocks at a state with the foot searches started at a nearby state's feet equal the
    // blocks with the searches started from the pixels' back-projections.
    let s = shot(6, Vector3::new(0.0, 80.0, -17.0), 1.0, 8);
    let model = test_model(false);
    let near = state_of(&s);
    for (size, rot) in [(1e-3, 1e-4), (1e-2, 1e-3), (0.1, 1e-2)] {
        let mut far = near.clone();
        far.centre += Vector3::new(size, -size, size) * 10.0;
        far.shared[3] += size * 0.1;
        for (k, r) in far.r.iter_mut().enumerate() {
            *r = rvec_to_rotation(&Vector3::new(rot, -rot * k as f64 * 0.3, rot * 0.5)) * *r;
        }
        for i in 0..6 {
            let frame = Frame {
                points: Vec::new(),
                image: Vec::new(),
                elements: s.elements[i].clone(),
            };
            let from = frame_blocks(&frame, &near, i, &model, &[]).unwrap();
            let cold = frame_blocks(&frame, &far, i, &model, &[]).unwrap();
            let warm = frame_blocks(&frame, &far, i, &model, &from.feet).unwrap();
            let rel = (warm.pixel_cost - cold.pixel_cost).abs() / cold.pixel_cost;
            assert!(
                rel < 1e-9,
                "frame {i}: {} vs {}",
                warm.pixel_cost,
                cold.pixel_cost
            );
        }
    }
}

#[test]
fn the_answer_does_not_depend_on_the_number_of_threads() {
    let s = shot(40, Vector3::new(2.0, 80.0, -17.0), 1.0, 5);
    let on = |threads| {
        run(
            &s.elements,
            &SequenceOptions {
                threads,
                ..SequenceOptions::default()
            },
        )
        .unwrap()
    };
    let one = on(1);
    for threads in [0, 2, 3] {
        let other = on(threads);
        assert_eq!(other.f, one.f, "threads {threads}");
        assert_eq!(other.centre, one.centre, "threads {threads}");
        assert_eq!(other.std_f, one.std_f, "threads {threads}");
        assert_eq!(other.iterations, one.iterations, "threads {threads}");
    }
    let Err(e) = run(
        &s.elements,
        &SequenceOptions {
            threads: crate::parallel::MAX_THREADS + 1,
            ..SequenceOptions::default()
        },
    ) else {
        panic!("accepted too many threads");
    };
    assert!(e.to_string().contains("threads"), "{e}");
}

#[test]
fn a_start_moved_to_the_true_centre_recovers_f_and_the_rotation() {
    // Exact correspondences of a pinhole camera (square pixels, principal point pp): from a
    // start whose rotation and f are off (and from one whose rotation is nonsense, which the
    // ray-aligning rotation replaces), the true f and rotation at the true centre.
    let s = shot(3, Vector3::new(2.0, 80.0, -17.0), 0.0, 4);
    let pp = Vector2::new(639.5, 359.5);
    for i in 0..3 {
        let (f, r) = (s.f[i], s.r[i]);
        let t = -r * s.centre;
        let object: Vec<Vector2<f64>> = (0..12)
            .map(|k| Vector2::new(-40.0 + 7.0 * k as f64, -30.0 + 5.0 * (k % 5) as f64))
            .collect();
        let pixels: Vec<Vector2<f64>> = object
            .iter()
            .map(|x| {
                let y = r * Vector3::new(x.x, x.y, 0.0) + t;
                Vector2::new(f * y.x / y.z + pp.x, f * y.y / y.z + pp.y)
            })
            .collect();
        for (rotation, start_f) in [
            (
                rvec_to_rotation(&Vector3::new(0.02, -0.03, 0.01)) * r,
                f * 1.2,
            ),
            (rvec_to_rotation(&Vector3::new(0.0, 3.0, 0.0)) * r, f * 0.9),
        ] {
            let start = Start {
                f: start_f,
                rotation,
                centre: s.centre + Vector3::new(3.0, -2.0, 1.0),
                centre_cov: None,
                implied: (object.clone(), pixels.clone()),
            };
            let (got_f, got_r) = start_at_centre(&start, &s.centre, (1.0, &pp), f).unwrap();
            assert!(
                (got_f / f - 1.0).abs() < 1e-9,
                "frame {i}: f {got_f} vs {f}"
            );
            let angle = rotation_to_rvec(&(got_r * r.transpose())).norm();
            assert!(angle < 1e-9, "frame {i}: rotation off by {angle} rad");
        }
    }
}
