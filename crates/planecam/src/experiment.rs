//! The paper's simulation experiment (section 5), and options to go beyond it.
//!
//! The paper: f = 1000, alpha = 0.8, a 512 x 512 image; per trial a random plane with 100
//! random points, a random camera pose, and 4 of the points that project inside the image
//! ([`crate::sim::paper_scene`] documents the choices the paper leaves open). Uniform noise
//! in [-a, a] on each image coordinate, a = 0.05, 0.10, ..., 1.0 pixel (we add a = 0); 200
//! independent trials per level; the paper reports the means of f, alpha, the dot products of
//! the estimated and true columns r1, r2, r3 of R, and t (its Figure 2), and notes that at
//! large noise the system of eq. (10) sometimes has no real solution.
//!
//! Reproducibility: trial k of seed s draws its scene from `Rng::new(trial_seed(s, k, 0))` and
//! its noise from `Rng::new(trial_seed(s, k, 1))`. So every noise level sees the **same scenes**,
//! and the same unit noise pattern scaled by the level (common random numbers: the curves
//! differ between levels by the amplitude alone), and no result depends on the order or the
//! thread in which trials run.
//!
//! Statistics ([`LevelStats`]): means and medians are over the trials that were solved; the
//! trials without a real solution (eq. 10) or with a degenerate configuration (eq. 11) are
//! counted, not averaged.

use nalgebra::{Matrix3, Vector2, Vector3};

use crate::camera::Intrinsics;
use crate::error::{Arg, Error, ErrorKind, Result};
use crate::interrupt::{Interrupt, Never, CHECK_INTERVAL};
use crate::sim::{
    check_noise_level, paper_scene, NoiseModel, PaperScene, PaperSceneSpec, Rng, MAX_NOISE_LEVEL,
};
use crate::solve::{solve_p4p, SolveOptions};

/// Trials per noise level in the paper (section 5).
pub const PAPER_TRIALS: usize = 200;

/// The most trials per noise level: the outcomes of a level are kept for its medians (about
/// 50 bytes each), and 10^7 trials take minutes per level.
pub const MAX_TRIALS: usize = 10_000_000;

/// The paper's noise levels, 0.05 to 1.0 pixel in steps of 0.05 (section 5), preceded by 0.
pub fn paper_noise_levels() -> Vec<f64> {
    (0..=20).map(|i| f64::from(i) / 20.0).collect()
}

/// The estimator applied to each trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    /// The paper's linear solver ([`crate::solve::solve_p4p`]: homography, eq. 10, eq. 9).
    Linear,
    /// The maximum-likelihood estimator ([`crate::estimate`]): the linear solution (or the
    /// fallback start when eq. 10 has no real solution) refined by Levenberg-Marquardt.
    Refined,
}

impl Method {
    /// All methods.
    pub const ALL: [Method; 2] = [Method::Linear, Method::Refined];

    /// The method's name as the command line spells it.
    pub fn name(self) -> &'static str {
        match self {
            Method::Linear => "linear",
            Method::Refined => "refined",
        }
    }

    /// The method of a name.
    pub fn from_name(name: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == name)
            .ok_or_else(|| {
                let names: Vec<String> = Self::ALL
                    .iter()
                    .map(|m| format!("'{}'", m.name()))
                    .collect();
                Error::InvalidValue {
                    arg: Arg::Method,
                    problem: format!("must be one of {}; got '{name}'", names.join(", ")),
                }
            })
    }

    /// Intrinsics, rotation and translation estimated from a trial.
    fn solve(self, trial: &Trial) -> Result<(Intrinsics, Matrix3<f64>, Vector3<f64>)> {
        let s = &trial.scene.scene;
        let pp = s.intrinsics.principal_point();
        match self {
            Method::Linear => solve_p4p(
                &s.object,
                &trial.image,
                pp,
                &SolveOptions::default(),
                &Never,
            )
            .map(|r| (r.intrinsics, r.rotation, r.translation)),
            Method::Refined => crate::estimate::estimate(
                &s.object,
                &trial.image,
                pp,
                &crate::estimate::EstimateOptions::default(),
                &Never,
            )
            .map(|r| (r.intrinsics, r.rotation, r.translation)),
        }
    }
}

/// What the experiment does: the scenes, the trials per level, the seed, the noise and the
/// estimator. [`Default`] is the paper's set-up with seed 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExperimentConfig {
    pub scene: PaperSceneSpec,
    pub trials: usize,
    pub seed: u64,
    pub noise: NoiseModel,
    pub method: Method,
}

impl Default for ExperimentConfig {
    fn default() -> Self {
        ExperimentConfig {
            scene: PaperSceneSpec::default(),
            trials: PAPER_TRIALS,
            seed: 0,
            noise: NoiseModel::Uniform,
            method: Method::Linear,
        }
    }
}

impl ExperimentConfig {
    /// Checks the configuration; errors name the argument.
    pub fn check(&self) -> Result<()> {
        if self.trials == 0 {
            return Err(Error::InvalidValue {
                arg: Arg::Trials,
                problem: "must be at least 1; got 0".into(),
            });
        }
        if self.trials > MAX_TRIALS {
            return Err(Error::InvalidValue {
                arg: Arg::Trials,
                problem: format!("must be at most {MAX_TRIALS}; got {}", self.trials),
            });
        }
        self.scene.check()
    }
}

/// The seed of stream `stream` (0: scene, 1: noise) of trial `trial` (SplitMix64 finalizer of
/// the three, so neighbouring trials and seeds get unrelated streams).
pub fn trial_seed(seed: u64, trial: u64, stream: u64) -> u64 {
    let mix = |mut z: u64| {
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    let index = trial.wrapping_mul(2).wrapping_add(stream).wrapping_add(1);
    mix(mix(seed).wrapping_add(index.wrapping_mul(0x9E37_79B9_7F4A_7C15)))
}

/// The input of one trial: its scene and its noisy pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct Trial {
    /// The scene, with the exact pixels.
    pub scene: PaperScene,
    /// The pixels with noise of the requested level.
    pub image: Vec<Vector2<f64>>,
}

/// Trial `trial` of `config` at noise `level` (amplitude for uniform noise, sigma for Gaussian),
/// exactly as [`run`] generates it.
pub fn trial(config: &ExperimentConfig, trial: u64, level: f64) -> Result<Trial> {
    config.check()?;
    check_noise_level(level)?;
    make_trial(config, trial, level)
}

fn make_trial(config: &ExperimentConfig, trial: u64, level: f64) -> Result<Trial> {
    let scene = paper_scene(
        &mut Rng::new(trial_seed(config.seed, trial, 0)),
        &config.scene,
    )?;
    let noise = config.noise.unit_pattern(
        &mut Rng::new(trial_seed(config.seed, trial, 1)),
        scene.scene.image.len(),
    );
    let image = scene
        .scene
        .image
        .iter()
        .zip(&noise)
        .map(|(p, n)| p + n * level)
        .collect();
    Ok(Trial { scene, image })
}

/// The outcome of one trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome {
    Solved {
        f: f64,
        alpha: f64,
        /// r_i(estimated) . r_i(true) for the columns of R (the paper's accuracy measure).
        dots: [f64; 3],
        /// |t - t_true| / |t_true|.
        t_rel_error: f64,
    },
    /// Eq. (10) gave u <= 0 or w <= 0.
    NoRealSolution,
    /// The configuration was degenerate (eq. 11, or the homography's conditions).
    Degenerate,
}

/// Solves one trial with the configured method and compares with the truth.
pub fn solve_trial(config: &ExperimentConfig, trial: &Trial) -> Result<Outcome> {
    let truth = &trial.scene.scene;
    match config.method.solve(trial) {
        Ok((k, rotation, translation)) => {
            let dot = |i: usize| rotation.column(i).dot(&truth.rotation.column(i));
            Ok(Outcome::Solved {
                f: k.f,
                alpha: k.alpha,
                dots: [dot(0), dot(1), dot(2)],
                t_rel_error: (translation - truth.translation).norm() / truth.translation.norm(),
            })
        }
        Err(e) => match e.kind() {
            ErrorKind::NoRealSolution => Ok(Outcome::NoRealSolution),
            ErrorKind::Degenerate => Ok(Outcome::Degenerate),
            ErrorKind::InvalidInput | ErrorKind::Interrupted => Err(e),
        },
    }
}

/// The statistics of one noise level. Means and medians are over the `solved` trials (NaN if
/// there are none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelStats {
    pub noise: f64,
    pub trials: usize,
    pub solved: usize,
    pub no_real_solution: usize,
    pub degenerate: usize,
    pub f_mean: f64,
    pub f_median: f64,
    pub alpha_mean: f64,
    pub alpha_median: f64,
    pub r1_dot_mean: f64,
    pub r2_dot_mean: f64,
    pub r3_dot_mean: f64,
    pub t_rel_error_mean: f64,
    /// Median of |f - f_true| / f_true.
    pub f_rel_error_median: f64,
    /// Median of |alpha - alpha_true|.
    pub alpha_abs_error_median: f64,
    /// Median of |t - t_true| / |t_true|.
    pub t_rel_error_median: f64,
}

impl LevelStats {
    /// The counts, named as in `experiment.json`.
    pub fn counts(&self) -> [(&'static str, usize); 4] {
        [
            ("trials", self.trials),
            ("solved", self.solved),
            ("no_real_solution", self.no_real_solution),
            ("degenerate", self.degenerate),
        ]
    }

    /// The noise level and the statistics, named as in `experiment.json`.
    pub fn values(&self) -> [(&'static str, f64); 12] {
        [
            ("noise", self.noise),
            ("f_mean", self.f_mean),
            ("f_median", self.f_median),
            ("alpha_mean", self.alpha_mean),
            ("alpha_median", self.alpha_median),
            ("r1_dot_mean", self.r1_dot_mean),
            ("r2_dot_mean", self.r2_dot_mean),
            ("r3_dot_mean", self.r3_dot_mean),
            ("t_rel_error_mean", self.t_rel_error_mean),
            ("f_rel_error_median", self.f_rel_error_median),
            ("alpha_abs_error_median", self.alpha_abs_error_median),
            ("t_rel_error_median", self.t_rel_error_median),
        ]
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    match s.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => s[n / 2],
        n => 0.5 * (s[n / 2 - 1] + s[n / 2]),
    }
}

/// The statistics of a level from the outcomes of its trials.
pub fn level_stats(config: &ExperimentConfig, noise: f64, outcomes: &[Outcome]) -> LevelStats {
    let (f0, a0) = (config.scene.f, config.scene.alpha);
    let mut cols: [Vec<f64>; 7] = Default::default();
    let (mut no_real_solution, mut degenerate) = (0, 0);
    for o in outcomes {
        match *o {
            Outcome::Solved {
                f,
                alpha,
                dots,
                t_rel_error,
            } => {
                for (c, v) in
                    cols.iter_mut()
                        .zip([f, alpha, dots[0], dots[1], dots[2], t_rel_error])
                {
                    c.push(v);
                }
                cols[6].push((f - f0).abs() / f0);
            }
            Outcome::NoRealSolution => no_real_solution += 1,
            Outcome::Degenerate => degenerate += 1,
        }
    }
    let [f, alpha, d1, d2, d3, t, f_rel] = &cols;
    let alpha_err: Vec<f64> = alpha.iter().map(|a| (a - a0).abs()).collect();
    LevelStats {
        noise,
        trials: outcomes.len(),
        solved: f.len(),
        no_real_solution,
        degenerate,
        f_mean: mean(f),
        f_median: median(f),
        alpha_mean: mean(alpha),
        alpha_median: median(alpha),
        r1_dot_mean: mean(d1),
        r2_dot_mean: mean(d2),
        r3_dot_mean: mean(d3),
        t_rel_error_mean: mean(t),
        f_rel_error_median: median(f_rel),
        alpha_abs_error_median: median(&alpha_err),
        t_rel_error_median: median(t),
    }
}

/// The trials of one noise level and their statistics.
pub fn run_level(config: &ExperimentConfig, level: f64) -> Result<LevelStats> {
    config.check()?;
    check_noise_level(level)?;
    let mut monitor = Monitor::new(&Never, |_, _| true, config.trials as u64);
    level_with(config, level, &mut monitor)
}

/// Asks the interrupt and reports progress at most once per [`CHECK_INTERVAL`] of the trials.
struct Monitor<'a, P> {
    interrupt: &'a dyn Interrupt,
    on_progress: P,
    done: u64,
    total: u64,
    next: Option<std::time::Instant>,
}

impl<'a, P: FnMut(u64, u64) -> bool> Monitor<'a, P> {
    fn new(interrupt: &'a dyn Interrupt, on_progress: P, total: u64) -> Self {
        Monitor {
            interrupt,
            on_progress,
            done: 0,
            total,
            next: None,
        }
    }

    /// Counts one trial done; asks and reports when the interval has passed.
    fn trial_done(&mut self) -> Result<()> {
        self.done += 1;
        let now = std::time::Instant::now();
        if self.next.is_some_and(|next| now < next) {
            return Ok(());
        }
        self.next = Some(now + CHECK_INTERVAL);
        self.report()
    }

    fn report(&mut self) -> Result<()> {
        crate::interrupt::check(self.interrupt)?;
        if (self.on_progress)(self.done, self.total) {
            Ok(())
        } else {
            Err(Error::Interrupted)
        }
    }
}

fn level_with<P: FnMut(u64, u64) -> bool>(
    config: &ExperimentConfig,
    level: f64,
    monitor: &mut Monitor<'_, P>,
) -> Result<LevelStats> {
    let mut outcomes = Vec::with_capacity(config.trials.min(1 << 20));
    for k in 0..config.trials as u64 {
        outcomes.push(solve_trial(config, &make_trial(config, k, level)?)?);
        monitor.trial_done()?;
    }
    Ok(level_stats(config, level, &outcomes))
}

/// The whole experiment: [`run_level`] for each level, in order, stoppable. All arguments are
/// checked before any trial runs. While the trials run, at most once per [`CHECK_INTERVAL`]
/// (and after each level), `interrupt` is asked and `on_progress(done, total)` told the trials
/// done so far and in all (levels x trials); if the interrupt says stop or `on_progress`
/// returns `false`, the run stops with [`Error::Interrupted`].
pub fn run_with(
    config: &ExperimentConfig,
    levels: &[f64],
    interrupt: &dyn Interrupt,
    on_progress: impl FnMut(u64, u64) -> bool,
) -> Result<Vec<LevelStats>> {
    config.check()?;
    for (i, &level) in levels.iter().enumerate() {
        check_noise_level(level).map_err(|_| Error::InvalidValue {
            arg: Arg::NoiseLevels,
            problem: format!(
                "must all be in [0, {MAX_NOISE_LEVEL:e}] (pixels); noise_levels[{i}] is {level}"
            ),
        })?;
    }
    let total = (config.trials as u64).saturating_mul(levels.len() as u64);
    let mut monitor = Monitor::new(interrupt, on_progress, total);
    let mut out = Vec::with_capacity(levels.len());
    for &level in levels {
        out.push(level_with(config, level, &mut monitor)?);
        monitor.report()?;
    }
    Ok(out)
}

/// The whole experiment, without progress reports.
pub fn run(config: &ExperimentConfig, levels: &[f64]) -> Result<Vec<LevelStats>> {
    run_with(config, levels, &Never, |_, _| true)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small(trials: usize) -> ExperimentConfig {
        ExperimentConfig {
            trials,
            ..ExperimentConfig::default()
        }
    }

    #[test]
    fn zero_noise_is_exact() {
        let s = run_level(&ExperimentConfig::default(), 0.0).unwrap();
        assert_eq!(
            (s.trials, s.solved, s.no_real_solution, s.degenerate),
            (200, 200, 0, 0)
        );
        assert!((s.f_mean / 1000.0 - 1.0).abs() < 1e-9, "{}", s.f_mean);
        assert!((s.f_median / 1000.0 - 1.0).abs() < 1e-9, "{}", s.f_median);
        assert!((s.alpha_mean - 0.8).abs() < 1e-9, "{}", s.alpha_mean);
        assert!((s.alpha_median - 0.8).abs() < 1e-9);
        for d in [s.r1_dot_mean, s.r2_dot_mean, s.r3_dot_mean] {
            assert!((d - 1.0).abs() < 1e-12, "{d}");
        }
        assert!(s.t_rel_error_mean < 1e-9 && s.f_rel_error_median < 1e-11);
    }

    #[test]
    fn scenes_are_shared_across_levels_and_noise_scales_with_the_level() {
        let c = small(5);
        let a = trial(&c, 3, 0.0).unwrap();
        let b = trial(&c, 3, 0.5).unwrap();
        let d = trial(&c, 3, 1.0).unwrap();
        assert_eq!(a.scene, b.scene);
        assert_eq!(a.image, a.scene.scene.image);
        for ((p, q), r) in a.image.iter().zip(&b.image).zip(&d.image) {
            assert!(((q - p) * 2.0 - (r - p)).norm() < 1e-12);
            assert!((q - p).x.abs() <= 0.5 && (q - p).y.abs() <= 0.5);
        }
        assert_ne!(trial(&c, 4, 0.0).unwrap().scene, a.scene);
        let other_seed = ExperimentConfig { seed: 1, ..c };
        assert_ne!(trial(&other_seed, 3, 0.0).unwrap().scene, a.scene);
    }

    #[test]
    fn same_seed_same_numbers_and_error_grows_with_noise() {
        let c = small(200);
        let levels = [0.05, 1.0];
        let a = run(&c, &levels).unwrap();
        assert_eq!(a, run(&c, &levels).unwrap());
        assert!(a[1].f_rel_error_median > 3.0 * a[0].f_rel_error_median);
        assert!(a[1].t_rel_error_median > 3.0 * a[0].t_rel_error_median);
        assert!(a[1].no_real_solution >= a[0].no_real_solution);
        let b = run(&ExperimentConfig { seed: 1, ..c }, &levels).unwrap();
        assert_ne!(a[1].f_mean, b[1].f_mean);
        for s in &a {
            assert_eq!(s.solved + s.no_real_solution + s.degenerate, s.trials);
        }
    }

    #[test]
    fn more_points_and_gaussian_noise_run_on_the_same_code() {
        let c = ExperimentConfig {
            trials: 50,
            scene: PaperSceneSpec {
                points: 20,
                ..PaperSceneSpec::default()
            },
            noise: NoiseModel::Gaussian,
            ..ExperimentConfig::default()
        };
        let s = run(&c, &[0.0, 0.5]).unwrap();
        assert!((s[0].f_mean / 1000.0 - 1.0).abs() < 1e-9);
        let four = run_level(&small(50), 0.5).unwrap();
        assert!(s[1].f_rel_error_median < four.f_rel_error_median);
    }

    #[test]
    fn the_refined_method_answers_every_trial_and_is_exact_without_noise() {
        let c = ExperimentConfig {
            method: Method::Refined,
            ..small(100)
        };
        let zero = run_level(&c, 0.0).unwrap();
        assert_eq!(zero.solved, 100);
        assert!((zero.f_mean - 1000.0).abs() < 1e-6 && (zero.alpha_mean - 0.8).abs() < 1e-9);
        let linear = run_level(&small(100), 1.0).unwrap();
        let refined = run_level(&c, 1.0).unwrap();
        assert!(linear.no_real_solution > 0);
        assert_eq!(refined.no_real_solution, 0);
        assert_eq!(refined.solved + refined.degenerate, 100);
        assert_eq!(Method::from_name("refined").unwrap(), Method::Refined);
    }

    #[test]
    fn bad_arguments_are_named() {
        let e = run(&small(0), &[0.0]).unwrap_err();
        assert_eq!(e.to_string(), "trials must be at least 1; got 0");
        let e = run(&small(1), &[0.0, -1.0]).unwrap_err();
        assert!(e.to_string().ends_with("noise_levels[1] is -1"), "{e}");
        let e = Method::from_name("ml").unwrap_err();
        assert_eq!(
            e.to_string(),
            "method must be one of 'linear', 'refined'; got 'ml'"
        );
        let mut reports = Vec::new();
        let out = run_with(&small(2), &[0.0, 0.1, 0.2], &Never, |done, total| {
            reports.push((done, total));
            done < 4
        });
        assert_eq!(out, Err(Error::Interrupted));
        assert_eq!(reports.first(), Some(&(1, 6)));
        assert_eq!(reports.last(), Some(&(4, 6)));
        let stop = || true;
        assert_eq!(
            run_with(&small(2), &[0.0], &stop, |_, _| true),
            Err(Error::Interrupted)
        );
    }

    #[test]
    fn medians_and_levels() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(&[]).is_nan());
        let l = paper_noise_levels();
        assert_eq!(l.len(), 21);
        assert_eq!((l[0], l[3], l[20]), (0.0, 0.15, 1.0));
    }
}
