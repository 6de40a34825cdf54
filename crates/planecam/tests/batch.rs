//! The batch API: per-problem status codes, NaN rows, and equality with single solves.

mod common;

use nalgebra::Vector2;
use planecam::batch::{Outputs, PerProblem, Problems, PARALLEL_MIN_PROBLEMS};
use planecam::camera::Intrinsics;
use planecam::interrupt::Never;
use planecam::{solve_batch, solve_p4p, SolveOptions, Status};

struct Flat {
    object: Vec<f64>,
    image: Vec<f64>,
    pp: Vec<f64>,
}

/// `count` random 4-point problems, each with its own principal point.
fn problems(count: usize) -> Flat {
    let mut flat = Flat {
        object: vec![],
        image: vec![],
        pp: vec![],
    };
    for k in 0..count {
        let intr = Intrinsics {
            f: 500.0 + k as f64,
            alpha: 1.0 + 0.001 * (k % 7) as f64,
            cx: 320.0 + (k % 5) as f64,
            cy: 240.0 - (k % 3) as f64,
        };
        let s = common::well_posed_scene(k as u64, intr, 4);
        flat.object.extend(s.object.iter().flat_map(|p| [p.x, p.y]));
        flat.image.extend(s.image.iter().flat_map(|p| [p.x, p.y]));
        flat.pp.extend([intr.cx, intr.cy]);
    }
    flat
}

struct Out {
    f: Vec<f64>,
    alpha: Vec<f64>,
    r: Vec<f64>,
    t: Vec<f64>,
    rms: Vec<f64>,
    kappa: Vec<f64>,
    status: Vec<i8>,
}

fn run(p: &Problems<'_>) -> Out {
    let b = p.count;
    let mut o = Out {
        f: vec![0.0; b],
        alpha: vec![0.0; b],
        r: vec![0.0; 9 * b],
        t: vec![0.0; 3 * b],
        rms: vec![0.0; b],
        kappa: vec![0.0; b],
        status: vec![-1; b],
    };
    solve_batch(
        p,
        &SolveOptions::default(),
        Outputs {
            f: &mut o.f,
            alpha: &mut o.alpha,
            rotation: &mut o.r,
            translation: &mut o.t,
            reprojection_error: &mut o.rms,
            conditioning: &mut o.kappa,
            status: &mut o.status,
        },
        &Never,
    )
    .unwrap();
    o
}

fn problems_of(flat: &Flat, count: usize) -> Problems<'_> {
    Problems {
        count,
        points: 4,
        object: PerProblem::Each(&flat.object[..8 * count]),
        object_dim: 2,
        image: &flat.image[..8 * count],
        principal_point: PerProblem::Each(&flat.pp[..2 * count]),
    }
}

fn assert_row_equals_single(flat: &Flat, out: &Out, i: usize) {
    let o: Vec<_> = flat.object[8 * i..8 * i + 8]
        .chunks(2)
        .map(|p| Vector2::new(p[0], p[1]))
        .collect();
    let q: Vec<_> = flat.image[8 * i..8 * i + 8]
        .chunks(2)
        .map(|p| Vector2::new(p[0], p[1]))
        .collect();
    let pp = Vector2::new(flat.pp[2 * i], flat.pp[2 * i + 1]);
    let s = solve_p4p(&o, &q, pp, &SolveOptions::default(), &Never).unwrap();
    assert_eq!(out.status[i], Status::Ok as i8);
    assert_eq!(out.f[i].to_bits(), s.intrinsics.f.to_bits());
    assert_eq!(out.alpha[i].to_bits(), s.intrinsics.alpha.to_bits());
    assert_eq!(out.rms[i].to_bits(), s.reprojection_rms.to_bits());
    assert_eq!(out.kappa[i].to_bits(), s.conditioning.to_bits());
    for r in 0..3 {
        assert_eq!(out.t[3 * i + r].to_bits(), s.translation[r].to_bits());
        for c in 0..3 {
            assert_eq!(
                out.r[9 * i + 3 * r + c].to_bits(),
                s.rotation[(r, c)].to_bits()
            );
        }
    }
}

#[test]
fn mixed_rows_get_their_status_and_nan_results() {
    let mut flat = problems(6);
    // Row 1: a NaN pixel. Row 2: a repeated object point. Row 4: fronto-parallel square.
    flat.image[8 + 3] = f64::NAN;
    flat.object[16 + 2] = flat.object[16];
    flat.object[16 + 3] = flat.object[17];
    let square = [0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0];
    flat.object[32..40].copy_from_slice(&square);
    for (k, v) in square.iter().enumerate() {
        flat.image[32 + k] = 100.0 + 50.0 * v;
    }
    let out = run(&problems_of(&flat, 6));
    let want = [
        Status::Ok,
        Status::InvalidInput,
        Status::Degenerate,
        Status::Ok,
        Status::Degenerate,
        Status::Ok,
    ];
    for (i, w) in want.iter().enumerate() {
        assert_eq!(out.status[i], *w as i8, "row {i}");
        let failed = *w != Status::Ok;
        let values = [out.f[i], out.alpha[i], out.rms[i], out.kappa[i]]
            .into_iter()
            .chain(out.r[9 * i..9 * i + 9].iter().copied())
            .chain(out.t[3 * i..3 * i + 3].iter().copied());
        for v in values {
            assert_eq!(v.is_nan(), failed, "row {i}");
        }
        if !failed {
            assert_row_equals_single(&flat, &out, i);
        }
    }
}

#[test]
fn shared_inputs_and_3d_points_match_single_solves() {
    let flat = problems(3);
    // Shared object points and principal point: row 0's, applied to every row's pixels.
    let p = Problems {
        count: 3,
        points: 4,
        object: PerProblem::Shared(&flat.object[..8]),
        object_dim: 2,
        image: &flat.image,
        principal_point: PerProblem::Shared(&flat.pp[..2]),
    };
    let out = run(&p);
    let opts = SolveOptions::default();
    for i in 0..3 {
        let single = p.solve(i, &opts);
        assert_eq!(out.status[i], Status::from(&single) as i8);
        if let Ok(s) = single {
            assert_eq!(out.f[i].to_bits(), s.intrinsics.f.to_bits());
        }
    }
    // 3-D object points on the plane z = 0 give the plane-coordinate pose.
    let space: Vec<f64> = flat
        .object
        .chunks(2)
        .flat_map(|p| [p[0], p[1], 0.0])
        .collect();
    let p3 = Problems {
        object: PerProblem::Each(&space),
        object_dim: 3,
        ..problems_of(&flat, 3)
    };
    let out3 = run(&p3);
    let out2 = run(&problems_of(&flat, 3));
    for i in 0..3 {
        assert_eq!(out3.status[i], 0);
        assert!(common::rel(out3.f[i], out2.f[i]) < 1e-9);
    }
}

#[test]
fn the_parallel_path_equals_the_serial_one() {
    let count = PARALLEL_MIN_PROBLEMS + 1500;
    let base = problems(97);
    // Repeat the 97 problems to fill a batch above the threshold.
    let rep = |v: &[f64], per: usize| -> Vec<f64> {
        (0..count)
            .flat_map(|i| v[(i % 97) * per..(i % 97 + 1) * per].to_vec())
            .collect()
    };
    let flat = Flat {
        object: rep(&base.object, 8),
        image: rep(&base.image, 8),
        pp: rep(&base.pp, 2),
    };
    let big = run(&problems_of(&flat, count));
    let small = run(&problems_of(&base, 97));
    for i in 0..count {
        let j = i % 97;
        assert_eq!(big.status[i], small.status[j]);
        assert_eq!(big.f[i].to_bits(), small.f[j].to_bits());
        assert_eq!(big.r[9 * i + 4].to_bits(), small.r[9 * j + 4].to_bits());
    }
    for i in (0..count).step_by(613) {
        assert_row_equals_single(&flat, &big, i);
    }
}
