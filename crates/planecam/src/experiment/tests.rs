//! Tests of the paper's experiment: seeds, trials, statistics and the run loop.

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
