//! The fuzz harness shared by `tests/fuzz.rs` (the fixed-seed run of `cargo test`) and the
//! `cargo fuzz` target `fuzz/fuzz_targets/entry_points.rs`: [`fuzz_one`] decodes bytes into a
//! problem and checks every entry point's answer (a panic is a failure).
#![allow(dead_code)]

use nalgebra::{Matrix3, Vector2, Vector3};
use planecam::batch::{Outputs, PerProblem, Problems};
use planecam::camera::Intrinsics;
use planecam::interrupt::Never;
use planecam::sim::{general_scene, GeneralSceneSpec, Rng};
use planecam::{AlphaModel, Camera, Distortion, DistortionModel, EstimateOptions, SolveOptions};

/// Reads the fuzz input; past its end every read gives zeros.
struct Bytes<'a> {
    data: &'a [u8],
    pos: usize,
}

impl Bytes<'_> {
    fn u8(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }
    fn u64(&mut self) -> u64 {
        (0..8).fold(0, |a, _| (a << 8) | u64::from(self.u8()))
    }
    /// In [0, 1).
    fn unit(&mut self) -> f64 {
        f64::from(u16::from_be_bytes([self.u8(), self.u8()])) / 65536.0
    }
    fn raw_f64(&mut self) -> f64 {
        f64::from_bits(self.u64())
    }
    /// A value a hostile caller might pass: the special ones, huge, tiny, or raw bits.
    fn special(&mut self) -> f64 {
        const SPECIAL: [f64; 12] = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.0,
            -0.0,
            1e308,
            -1e308,
            5e-324,
            1e-300,
            1e40,
            1e30,
            1.0,
        ];
        match self.u8() % 14 {
            k @ 0..=11 => SPECIAL[k as usize],
            12 => self.raw_f64(),
            _ => (self.unit() - 0.5) * 10f64.powi(i32::from(self.u8() % 80) - 40),
        }
    }
}

/// The problem a fuzz input describes.
pub struct Problem {
    pub object: Vec<Vector2<f64>>,
    pub image: Vec<Vector2<f64>>,
    pub pp: Vector2<f64>,
    pub intrinsics: Intrinsics,
    pub solve: SolveOptions,
    pub estimate: EstimateOptions,
    /// A well-posed scene (with changes), not raw bit patterns.
    pub structured: bool,
    /// The object points are the scene's own (centred on the plane's origin).
    pub centred: bool,
    /// The correspondences and the intrinsics are the scene's own (the object points may be
    /// scaled or fewer).
    pub consistent: bool,
}

pub fn decode(data: &[u8]) -> Problem {
    let mut b = Bytes { data, pos: 0 };
    let structured = b.u8() % 4 != 0;
    let (mut object, mut image, mut intrinsics);
    if structured {
        intrinsics = Intrinsics {
            f: 100.0 * 10f64.powf(2.0 * b.unit()),
            alpha: 0.3 + 2.7 * b.unit(),
            cx: 1000.0 * (b.unit() - 0.3),
            cy: 1000.0 * (b.unit() - 0.3),
        };
        let spec = GeneralSceneSpec {
            intrinsics,
            points: 4 + usize::from(b.u8() % 24),
            tilt: (0.05 + 0.5 * b.unit(), 1.4),
        };
        let scene = general_scene(&mut Rng::new(b.u64()), &spec);
        object = scene.object;
        image = scene.image;
    } else {
        let n = usize::from(b.u8() % 12);
        object = (0..n)
            .map(|_| Vector2::new(b.raw_f64(), b.raw_f64()))
            .collect();
        image = (0..n)
            .map(|_| Vector2::new(b.raw_f64(), b.raw_f64()))
            .collect();
        intrinsics = Intrinsics {
            f: b.special(),
            alpha: b.special(),
            cx: b.special(),
            cy: b.special(),
        };
    }
    let mut centred = structured;
    let mut consistent = structured;
    // Hostile changes, as many as the input asks for (at most 8).
    for _ in 0..b.u8() % 9 {
        let n = object.len().max(1);
        let i = usize::from(b.u8()) % n;
        let change = b.u8() % 9;
        consistent &= matches!(change, 2 | 6);
        match change {
            0 if !object.is_empty() => object[i].x = b.special(),
            1 if !image.is_empty() => image[i].y = b.special(),
            2 => {
                let s = 10f64.powi(i32::from(b.u8()) - 128);
                object.iter_mut().for_each(|p| *p *= s);
            }
            3 => {
                let d = Vector2::new(b.special(), b.special());
                object.iter_mut().for_each(|p| *p += d);
                centred = false;
            }
            4 if object.len() > 1 => object[i] = object[(i + 1) % object.len()],
            5 => image.iter_mut().for_each(|q| q.y = 2.0 * q.x + 1.0),
            6 => {
                object.truncate(usize::from(b.u8() % 6));
            }
            7 => {
                let s = 10f64.powi(i32::from(b.u8() % 40) - 20);
                image.iter_mut().for_each(|q| *q *= s);
            }
            _ => intrinsics.f = b.special(),
        }
    }
    let option = |b: &mut Bytes<'_>, default: f64| match b.u8() % 8 {
        0 => b.special(),
        1 => b.unit(),
        _ => default,
    };
    let solve = SolveOptions {
        degeneracy_tol: option(&mut b, planecam::DEFAULT_DEGENERACY_TOL),
        planarity_tol: option(&mut b, planecam::DEFAULT_PLANARITY_TOL),
    };
    let alpha = match b.u8() % 8 {
        0 => AlphaModel::Fixed(b.special()),
        1 => AlphaModel::Fixed(intrinsics.alpha),
        2 => AlphaModel::Prior {
            sigma_log: planecam::estimate::DEFAULT_ALPHA_SIGMA,
        },
        3 => AlphaModel::Prior {
            sigma_log: b.special(),
        },
        _ => AlphaModel::Free,
    };
    let refine = b.u8() % 5 != 0;
    let sigma = (b.u8() % 4 == 0).then(|| b.special());
    let max_iterations = match b.u8() % 5 {
        0 => b.u64() as usize,
        1 => usize::from(b.u8()),
        _ => 100,
    };
    // Beyond the paper's camera: the principal point under a prior, distortion, a focal prior.
    let principal_point_sigma = match b.u8() % 6 {
        0 => b.special(),
        1 => 20.0,
        _ => 0.0,
    };
    let distortion = match b.u8() % 6 {
        0 => DistortionModel::Auto,
        1 => DistortionModel::K1,
        2 => DistortionModel::K1K2,
        3 => DistortionModel::Fixed(Distortion {
            k1: b.special(),
            k2: 0.0,
            p1: 0.0,
            p2: 0.0,
            k3: 0.0,
        }),
        _ => DistortionModel::None,
    };
    let image_size = (b.u8() % 3 == 0).then_some((640.0, 480.0));
    let estimate = EstimateOptions {
        alpha,
        refine,
        sigma,
        max_iterations,
        solve,
        principal_point_sigma,
        distortion,
        image_size,
        focal_prior: image_size.map(|(w, h)| planecam::estimate::default_focal_prior(w, h)),
        ..EstimateOptions::default()
    };
    Problem {
        pp: intrinsics.principal_point(),
        object,
        image,
        intrinsics,
        solve,
        estimate,
        structured,
        centred,
        consistent,
    }
}

/// Object points far from unit size (the refinement of a known-K pose loses them, issue 8).
fn scaled(p: &Problem) -> bool {
    let r = p.object.iter().map(|q| q.norm()).fold(0.0, f64::max);
    !(1e-3..=1e3).contains(&r)
}

fn check_camera(
    what: &str,
    k: &Intrinsics,
    r: &Matrix3<f64>,
    t: &Vector3<f64>,
    rms: f64,
    object: &[Vector2<f64>],
    in_front: bool,
) {
    assert!(
        k.f.is_finite() && k.f > 0.0 && k.alpha.is_finite() && k.alpha > 0.0,
        "{what}: f = {}, alpha = {}",
        k.f,
        k.alpha
    );
    assert!(
        r.iter().chain(t.iter()).all(|v| v.is_finite()),
        "{what}: R, t not finite"
    );
    let ortho = (r.transpose() * r - Matrix3::identity()).norm();
    assert!(
        ortho < 1e-9 && r.determinant() > 0.0,
        "{what}: R is not a rotation ({ortho:e})"
    );
    if in_front {
        for p in object {
            let z = (r * Vector3::new(p.x, p.y, 0.0) + t).z;
            assert!(z > 0.0, "{what}: a point behind the camera (z = {z:e})");
        }
        assert!(
            rms.is_finite() && rms >= 0.0,
            "{what}: reprojection error {rms}"
        );
    }
}

/// Runs every entry point on the problem of `data`; panics (caught by the caller) on an
/// invalid answer.
pub fn fuzz_one(data: &[u8]) {
    let p = decode(data);
    let lift = |o: &[Vector2<f64>]| -> Vec<Vector3<f64>> {
        o.iter().map(|q| Vector3::new(q.x, q.y, 0.0)).collect()
    };
    if let Ok(s) = planecam::solve_p4p(&p.object, &p.image, p.pp, &p.solve, &Never) {
        let k = &s.intrinsics;
        check_camera(
            "solve_p4p",
            k,
            &s.rotation,
            &s.translation,
            s.reprojection_rms,
            &p.object,
            true,
        );
        assert!((0.0..=1.0).contains(&s.conditioning));
    }
    if let Ok(s) = planecam::solve_p4p(&lift(&p.object), &p.image, p.pp, &p.solve, &Never) {
        let k = &s.intrinsics;
        check_camera(
            "solve_p4p_3d",
            k,
            &s.rotation,
            &s.translation,
            s.reprojection_rms,
            &p.object,
            true,
        );
    }
    if let Ok(h) = planecam::find_homography(&p.object, &p.image) {
        assert!(h.iter().all(|v| v.is_finite()), "homography not finite");
    }
    // `estimate` answers with a valid camera or a typed error everywhere, on correspondences
    // that fit no camera too (the corpus's found-*.bin inputs once returned alpha = 0, or
    // points behind the camera with alpha fixed).
    if let Ok(e) = planecam::estimate(&p.object, &p.image, p.pp, &p.estimate, &Never) {
        let k = &e.intrinsics;
        check_camera(
            "estimate",
            k,
            &e.rotation,
            &e.translation,
            e.reprojection_rms,
            &p.object,
            true,
        );
    }
    // The intrinsics as a caller gets them from a matrix (planecam.estimate_pose validates K
    // with `Intrinsics::from_k`; the core's estimate_pose takes them as they are).
    let known = Intrinsics::from_k(&p.intrinsics.k()).map(|intrinsics| Camera {
        intrinsics,
        distortion: Distortion::ZERO,
    });
    if let Ok(e) =
        known.and_then(|c| planecam::estimate_pose(&p.object, &p.image, &c, &p.estimate, &Never))
    {
        {
            let k = &e.intrinsics;
            check_camera(
                "estimate_pose",
                k,
                &e.rotation,
                &e.translation,
                e.reprojection_rms,
                &p.object,
                true,
            );
        }
    }
    // The batch: the problem three times, rows equal to the single solve bit for bit.
    let n = p.object.len();
    let flat = |v: &[Vector2<f64>]| v.iter().flat_map(|q| [q.x, q.y]).collect::<Vec<f64>>();
    let (object, one_image) = (flat(&p.object), flat(&p.image));
    if one_image.len() == object.len() {
        let image: Vec<f64> = one_image.repeat(3);
        let problems = Problems {
            count: 3,
            points: n,
            object: PerProblem::Shared(&object),
            object_dim: 2,
            image: &image,
            principal_point: PerProblem::Shared(&[p.pp.x, p.pp.y]),
        };
        let (mut f, mut alpha, mut rot, mut tr) = ([0.0; 3], [0.0; 3], [0.0; 27], [0.0; 9]);
        let (mut rms, mut kappa, mut status) = ([0.0; 3], [0.0; 3], [0i8; 3]);
        let out = Outputs {
            f: &mut f,
            alpha: &mut alpha,
            rotation: &mut rot,
            translation: &mut tr,
            reprojection_error: &mut rms,
            conditioning: &mut kappa,
            status: &mut status,
        };
        if planecam::solve_batch(&problems, &p.solve, out, &Never).is_ok() {
            let single = planecam::solve_p4p(&p.object, &p.image, p.pp, &p.solve, &Never);
            for i in 0..3 {
                match &single {
                    Ok(s) => assert_eq!(f[i].to_bits(), s.intrinsics.f.to_bits(), "batch row {i}"),
                    Err(_) => assert!(f[i].is_nan() && status[i] != 0, "batch row {i}"),
                }
            }
        }
    }
}
