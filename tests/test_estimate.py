"""estimate / estimate_pose through the bindings: exactness, fixed alpha, known K, fallback,
uncertainty and errors."""

from __future__ import annotations

import numpy as np
import planecam as pc
import pytest
from conftest import project, random_scene, rodrigues, rotation_angle

NAMES = (
    "f", "alpha", "cx", "cy", "k1", "k2", "p1", "p2", "k3", "rx", "ry", "rz", "tx", "ty", "tz",
)  # fmt: skip
ESTIMATED = ("f", "alpha", "rx", "ry", "rz", "tx", "ty", "tz")  # with a known principal point


def test_exact_data_gives_the_truth_and_matches_solve_p4p():
    rng = np.random.default_rng(31)
    for n in (4, 6, 15):
        for _ in range(40):
            sc = random_scene(rng, n)
            e = pc.estimate(sc.obj, sc.img, principal_point=sc.pp)
            s = pc.solve_p4p(sc.obj, sc.img, principal_point=sc.pp)
            assert abs(e.f - sc.f) / sc.f < 1e-9 and abs(e.alpha - sc.alpha) / sc.alpha < 1e-9
            assert rotation_angle(e.R, sc.R) < 1e-8
            assert np.linalg.norm(e.t - sc.t) / np.linalg.norm(sc.t) < 1e-8
            assert abs(e.f - s.f) / s.f < 1e-9
            assert e.start == "linear" and e.converged


def test_estimate_result_shape_and_keys():
    sc = random_scene(np.random.default_rng(32), 10, f=900.0, alpha=1.1, pp=(320.0, 240.0))
    noisy = sc.img + np.random.default_rng(1).normal(0, 0.5, sc.img.shape)
    e = pc.estimate(sc.obj, noisy, principal_point=sc.pp)
    assert tuple(e.std) == NAMES
    assert e.covariance.shape == (15, 15)
    np.testing.assert_allclose(np.sqrt(np.diag(e.covariance)), [e.std[k] for k in NAMES])
    np.testing.assert_allclose(e.covariance, e.covariance.T, rtol=1e-9, atol=1e-18)
    assert all(e.std[k] > 0 for k in ESTIMATED)
    assert all(e.std[k] == 0 for k in NAMES if k not in ESTIMATED)
    assert e.modes == {k: "free" if k in ("f", "alpha") else "fixed" for k in NAMES[:9]}
    assert e.dist.tolist() == [0.0] * 5
    assert (
        e.K.shape == (3, 3) and e.R.shape == (3, 3) and e.t.shape == (3,) and e.rvec.shape == (3,)
    )
    assert e.fy == pytest.approx(e.alpha * e.f)
    assert isinstance(e.warnings, tuple) and e.warnings == ()
    assert e.iterations >= 1 and e.reprojection_error < 1.0
    assert repr(e).startswith("Estimate(f=") and " ± " in repr(e)
    # refine=False returns the linear start.
    e0 = pc.estimate(sc.obj, noisy, principal_point=sc.pp, refine=False)
    s = pc.solve_p4p(sc.obj, noisy, principal_point=sc.pp)
    assert e0.iterations == 0 and e0.f == pytest.approx(s.f, rel=1e-12)
    assert e.reprojection_error <= e0.reprojection_error


def test_fix_alpha_solves_the_plane_parallel_to_the_x_axis():
    K = np.array([[1000.0, 0, 255.5], [0, 800.0, 255.5], [0, 0, 1]])
    R = rodrigues([0.6, 0, 0]) @ rodrigues([0, 0, 0.3])
    obj = np.random.default_rng(2).uniform(-1, 1, (8, 2))
    img = project(K, R, np.array([0.2, -0.1, 6.0]), np.c_[obj, np.zeros(8)])
    with pytest.raises(pc.DegenerateError) as err:
        pc.solve_p4p(obj, img, principal_point=(255.5, 255.5))
    assert err.value.reason == "parallel_to_x_axis"
    # With the principal point given, alpha is free (the paper's model) and undetermined here:
    # the error suggests square pixels.
    with pytest.raises(pc.DegenerateError, match=r'alpha="prior"'):
        pc.estimate(obj, img, principal_point=(255.5, 255.5))
    e = pc.estimate(obj, img, principal_point=(255.5, 255.5), fix_alpha=0.8)
    assert e.f == pytest.approx(1000.0, rel=1e-9) and e.alpha == 0.8
    assert e.start == "fixed_alpha" and e.std["alpha"] == 0.0


def test_estimate_pose_with_known_K():
    rng = np.random.default_rng(33)
    for _ in range(30):
        sc = random_scene(rng, 5, f=1200.0, alpha=0.9, pp=(640.0, 360.0))
        e = pc.estimate_pose(sc.obj, sc.img, sc.K)
        assert rotation_angle(e.R, sc.R) < 1e-8
        assert np.linalg.norm(e.t - sc.t) / np.linalg.norm(sc.t) < 1e-8
        assert e.f == 1200.0 and e.alpha == pytest.approx(0.9) and e.start == "homography"
        assert e.std["f"] == 0.0 and e.std["alpha"] == 0.0
    with pytest.raises(pc.InvalidInputError, match=r"K must be a \(3, 3\) calibration matrix"):
        pc.estimate_pose(sc.obj, sc.img, np.eye(2))
    bad = sc.K.copy()
    bad[0, 1] = 2.0
    with pytest.raises(pc.InvalidInputError, match="skew") as err:
        pc.estimate_pose(sc.obj, sc.img, bad)
    assert err.value.argument == "K"


def test_fallback_start_answers_where_the_linear_solver_has_no_real_solution():
    rng = np.random.default_rng(34)
    linear_failures = answered = 0
    for _ in range(200):
        sc = random_scene(rng, 8, f=1000.0, alpha=0.8, pp=(255.5, 255.5), tilt=(0.1, 1.0))
        noisy = sc.img + rng.uniform(-1.5, 1.5, sc.img.shape)
        try:
            pc.solve_p4p(sc.obj, noisy, principal_point=sc.pp)
            continue
        except pc.NoRealSolutionError:
            linear_failures += 1
        except pc.PlanecamError:
            continue
        e = pc.estimate(sc.obj, noisy, principal_point=sc.pp)
        assert np.isfinite(e.f) and e.f > 0 and e.alpha > 0
        assert e.start == "fallback" and any("no real solution" in w for w in e.warnings)
        answered += 1
    assert linear_failures >= 3 and answered == linear_failures


def test_four_points_need_sigma_for_uncertainty():
    sc = random_scene(np.random.default_rng(35), 4)
    e = pc.estimate(sc.obj, sc.img, principal_point=sc.pp)
    assert all(np.isnan(v) for v in e.std.values())
    assert any("pass sigma" in w for w in e.warnings)
    e = pc.estimate(sc.obj, sc.img, principal_point=sc.pp, sigma=0.5)
    assert all(np.isfinite(e.std[k]) and e.std[k] > 0 for k in ESTIMATED) and e.warnings == ()
    with pytest.raises(pc.InvalidInputError, match="sigma must be a positive finite number"):
        pc.estimate(sc.obj, sc.img, principal_point=sc.pp, sigma=0.0)
    with pytest.raises(pc.InvalidInputError, match="fix_alpha must be a positive"):
        pc.estimate(sc.obj, sc.img, principal_point=sc.pp, fix_alpha=-1.0)


def test_std_statistics_with_a_fixed_seed():
    """20 points, sigma = 0.5 px, 200 draws of one scene: the reported std of f matches the
    spread of the estimates, and the estimates are unbiased to within that spread."""
    rng = np.random.default_rng(36)
    sc = random_scene(rng, 20, f=1000.0, alpha=0.8, pp=(255.5, 255.5), tilt=(0.5, 0.9))
    fs, stds = [], []
    for _ in range(200):
        e = pc.estimate(sc.obj, sc.img + rng.normal(0, 0.5, sc.img.shape), principal_point=sc.pp)
        fs.append(e.f)
        stds.append(e.std["f"])
    rmse = float(np.sqrt(np.mean((np.array(fs) - 1000.0) ** 2)))
    assert 0.75 < np.mean(stds) / rmse < 1.33
    assert abs(np.mean(fs) - 1000.0) < 3 * rmse / np.sqrt(200) + 0.01 * rmse


def _rotation(axis: list[float], angle: float) -> np.ndarray:
    return rodrigues(angle * np.asarray(axis, float))


@pytest.mark.parametrize("eps_deg", [0.5, 8.0])
def test_free_alpha_near_eq11_degenerate_views_warns_and_its_std_covers(eps_deg):
    """A 9 x 7 board tilted about the camera x axis (0.4 to 0.8 rad) and only eps_deg about y:
    close to eq. (11)'s degenerate set, where alpha is weakly determined. With alpha free (the
    default with the principal point given) the 2-sigma interval of alpha still holds the truth
    in 92 to 98 % of 300 draws (seed 0, 0.5 px noise); at 0.5 degree the warning that alpha is
    not determined comes in many views and names alpha="prior", at 8 degrees in none."""
    xs, ys = np.meshgrid(np.linspace(-1, 1, 9), np.linspace(-0.75, 0.75, 7))
    obj = np.c_[xs.ravel(), ys.ravel()]
    K = np.array([[800.0, 0, 319.5], [0, 800.0, 239.5], [0, 0, 1]])
    rng = np.random.default_rng(0)
    hits = warned = 0
    for _ in range(300):
        R = (
            _rotation([1, 0, 0], rng.uniform(0.4, 0.8))
            @ _rotation([0, 1, 0], np.radians(eps_deg) * rng.choice([-1, 1]))
            @ _rotation([0, 0, 1], rng.uniform(-0.2, 0.2))
        )
        t = np.array([rng.normal(0, 0.1), rng.normal(0, 0.1), 3.6])
        img = pc.project_points(obj, K, None, R, t) + rng.normal(0, 0.5, (63, 2))
        e = pc.estimate(obj, img, principal_point=(319.5, 239.5))
        assert e.modes["alpha"] == "free" and e.converged
        hits += abs(e.alpha - 1.0) <= 2 * e.std["alpha"]
        w = [m for m in e.warnings if "does not determine alpha" in m]
        warned += bool(w)
        assert all('alpha="prior"' in m for m in w)
    assert 0.92 <= hits / 300 <= 0.98, hits
    if eps_deg < 1:
        assert warned > 100, warned
    else:
        assert warned == 0
