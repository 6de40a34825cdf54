"""planecam.estimate_robust: exact recovery with outliers, statistics with fixed seeds,
determinism, mirrored plane frames, 3-D points, the command line, and every bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import planecam as pc
import pytest
from conftest import EXAMPLES
from planecam.cli import main

W, H = 1920, 1080
PP = ((W - 1) / 2, (H - 1) / 2)


def rodrigues(v: np.ndarray) -> np.ndarray:
    theta = float(np.linalg.norm(v))
    k = v / theta
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(theta) * kx + (1 - math.cos(theta)) * kx @ kx


def scene(seed: int, n: int, ratio: float, sigma: float) -> dict:
    """n plane points seen by a camera (f in [900, 2000], alpha in [0.9, 1.2]); a fraction
    `ratio` of the pixels moved 20 to 400 px from their true image; Gaussian noise `sigma` on
    the others."""
    rng = np.random.default_rng(seed)
    f, alpha = rng.uniform(900, 2000), rng.uniform(0.9, 1.2)
    axis = rng.normal(size=3)
    axis[2] = 0
    r = rodrigues(rng.uniform(0.5, 1.0) * axis / np.linalg.norm(axis))
    t = np.array([0.1, -0.1, rng.uniform(3, 5)])
    obj = rng.uniform(-1, 1, size=(n, 2))
    xc = np.c_[obj, np.zeros(n)] @ r.T + t
    img = np.c_[f * xc[:, 0] / xc[:, 2] + PP[0], alpha * f * xc[:, 1] / xc[:, 2] + PP[1]]
    truth = np.ones(n, bool)
    out = rng.permutation(n)[: int(round(ratio * n))]
    truth[out] = False
    noisy = img + rng.normal(0, sigma, img.shape) * (sigma > 0)
    angle = rng.uniform(0, 2 * np.pi, len(out))
    noisy[out] = (
        img[out] + rng.uniform(20, 400, (len(out), 1)) * np.c_[np.cos(angle), np.sin(angle)]
    )
    return {"obj": obj, "img": noisy, "truth": truth, "f": f, "alpha": alpha, "R": r, "t": t}


def test_exact_recovery_with_half_outliers_and_the_result_attributes():
    s = scene(1, 300, 0.5, 0.0)
    e = pc.estimate_robust(s["obj"], s["img"], principal_point=PP)
    assert abs(e.f - s["f"]) < 1e-9 * s["f"] and abs(e.alpha - s["alpha"]) < 1e-9
    np.testing.assert_allclose(e.R, s["R"], atol=1e-9)
    np.testing.assert_allclose(e.t, s["t"], rtol=1e-9)
    assert e.inliers.dtype == np.bool_ and e.inliers.shape == (300,)
    np.testing.assert_array_equal(e.inliers, s["truth"])
    assert e.n_inliers == 150 and 0 < e.iterations < 100_000
    assert set(e.rejections) == {
        "collinear",
        "behind_camera",
        "degenerate",
        "no_real_solution",
        "f_range",
        "alpha_range",
        "scored",
    }
    assert e.rejections["scored"] >= 1 and e.local_optimizations >= 1
    assert list(e.std) == list(pc.estimate(s["obj"], s["img"], principal_point=PP).std)
    assert e.covariance.shape == (15, 15) and e.start == "linear" and e.converged
    assert e.modes["cx"] == "fixed" and e.dist.tolist() == [0.0] * 5
    assert e.K[0, 0] == e.f and e.principal_point == PP
    assert repr(e).startswith("RobustEstimate(f=") and "n_inliers=150 of 300" in repr(e)


def test_recall_precision_and_f_against_estimate_on_the_true_inliers():
    tp = fp = fn = 0
    ratios = []
    for seed in range(10):
        s = scene(100 + seed, 400, 0.5, 1.0)
        e = pc.estimate_robust(s["obj"], s["img"], principal_point=PP, threshold=4.0)
        inl, truth = e.inliers, s["truth"]
        tp += int((inl & truth).sum())
        fp += int((inl & ~truth).sum())
        fn += int((~inl & truth).sum())
        ref = pc.estimate(s["obj"][truth], s["img"][truth], principal_point=PP)
        ratios.append((abs(e.f - s["f"]) + 1e-12) / (abs(ref.f - s["f"]) + 1e-12))
    assert tp / (tp + fn) > 0.995 and tp / (tp + fp) > 0.995
    # The same points (or nearly): the same f as the maximum-likelihood estimate on the truth.
    assert np.median(ratios) < 1.1, ratios


def test_same_seed_same_bits_and_a_mirrored_frame_the_same_camera():
    s = scene(7, 300, 0.6, 0.5)
    a = pc.estimate_robust(s["obj"], s["img"], principal_point=PP, seed=3)
    b = pc.estimate_robust(s["obj"], s["img"], principal_point=PP, seed=3)
    assert a.f.hex() == b.f.hex() and a.iterations == b.iterations
    np.testing.assert_array_equal(a.R, b.R)
    np.testing.assert_array_equal(a.covariance, b.covariance)
    m = pc.estimate_robust(s["obj"] * [-1.0, 1.0], s["img"], principal_point=PP, seed=3)
    np.testing.assert_array_equal(m.inliers, a.inliers)
    assert abs(m.f - a.f) < 1e-8 * a.f and abs(m.alpha - a.alpha) < 1e-8


def test_three_d_points_scores_and_fix_alpha():
    s = scene(11, 200, 0.4, 0.0)
    obj3 = np.c_[s["obj"], np.zeros(200)] @ rodrigues(np.array([0.3, -0.2, 0.5])).T + [1, 2, 3]
    e3 = pc.estimate_robust(obj3, s["img"], principal_point=PP)
    np.testing.assert_array_equal(e3.inliers, s["truth"])
    assert abs(e3.f - s["f"]) < 1e-9 * s["f"] and e3.plane_origin is not None
    scores = s["truth"] + np.random.default_rng(0).uniform(0, 0.5, 200)
    ranked = pc.estimate_robust(s["obj"], s["img"], principal_point=PP, scores=scores)
    np.testing.assert_array_equal(ranked.inliers, s["truth"])
    fixed = pc.estimate_robust(s["obj"], s["img"], principal_point=PP, fix_alpha=s["alpha"])
    assert abs(fixed.f - s["f"]) < 1e-9 * s["f"] and fixed.alpha == s["alpha"]
    assert fixed.std["alpha"] == 0


def test_all_outliers_raise_no_model_error_with_the_counts():
    rng = np.random.default_rng(5)
    obj = rng.uniform(-1, 1, (300, 2))
    img = np.c_[rng.uniform(0, W, 300), rng.uniform(0, H, 300)]
    with pytest.raises(pc.NoModelError) as info:
        pc.estimate_robust(obj, img, image_size=(W, H), max_iterations=20_000)
    err = info.value
    assert isinstance(err, pc.InvalidInputError) and isinstance(err, ValueError)
    assert "no model found" in str(err) and "20000 samples" in str(err)
    assert err.iterations == 20_000 and err.min_inliers == 8 and err.best_inliers < 8
    assert err.rejections["behind_camera"] > 0 and sum(err.rejections.values()) == 20_000


@pytest.mark.parametrize(
    ("kwargs", "argument", "text"),
    [
        ({"threshold": 0.0}, "threshold", "threshold must be a positive finite number"),
        ({"threshold": -1.0}, "threshold", "threshold must be a positive finite number"),
        ({"threshold": math.nan}, "threshold", "threshold must be a positive finite number"),
        ({"confidence": 1.0}, "confidence", "confidence must be a probability"),
        ({"max_iterations": 0}, "max_iterations", "max_iterations must be at least 1"),
        ({"scores": np.ones(5)}, "scores", "scores must have one score per point (50)"),
        ({"scores": np.ones((50, 2))}, "scores", "scores must be an (N,) array"),
        ({"f_range": (500.0, 100.0)}, "f_range", "f_range must be two finite numbers"),
        ({"alpha_range": (0.0, 2.0)}, "alpha_range", "alpha_range must be two finite numbers"),
        ({"seed": -1}, "seed", "seed must be an integer"),
    ],
)
def test_bad_options_raise_invalid_input_naming_the_argument(kwargs, argument, text):
    s = scene(2, 50, 0.2, 0.0)
    with pytest.raises(pc.InvalidInputError) as info:
        pc.estimate_robust(s["obj"], s["img"], principal_point=PP, **kwargs)
    assert info.value.argument == argument
    assert str(info.value).startswith(text), str(info.value)


def test_bad_points_raise_invalid_input():
    s = scene(3, 50, 0.2, 0.0)
    img = s["img"].copy()
    img[6, 1] = np.nan
    with pytest.raises(pc.InvalidInputError, match=r"^image_points\[6\] is NaN$"):
        pc.estimate_robust(s["obj"], img, principal_point=PP)
    with pytest.raises(pc.InvalidInputError, match="at least 4 are needed"):
        pc.estimate_robust(s["obj"][:3], s["img"][:3], principal_point=PP)
    scores = np.ones(50)
    scores[9] = np.inf
    with pytest.raises(pc.InvalidInputError, match=r"^scores\[9\] is infinite$"):
        pc.estimate_robust(s["obj"], s["img"], principal_point=PP, scores=scores)
    with pytest.raises(pc.InvalidInputError, match="principal_point"):
        pc.estimate_robust(s["obj"], s["img"])


def test_cli_robust_finds_the_corrupted_corners(tmp_path, capsys):
    problem = json.loads((EXAMPLES / "left13.json").read_text())
    pts = np.array(problem["image_points"], float)
    pts[[3, 17]] += [[60.0, -45.0], [-80.0, 30.0]]
    problem["image_points"] = pts.tolist()
    path = tmp_path / "corrupted.json"
    path.write_text(json.dumps(problem))
    assert main(["solve", str(path), "--robust", "--threshold", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["n_inliers"] == 28 and not out["inliers"][3] and not out["inliers"][17]
    assert out["method"].startswith("robust") and out["rejections"]["scored"] >= 1
    clean = pc.estimate(
        np.delete(np.array(problem["object_points"], float), [3, 17], axis=0),
        np.delete(pts, [3, 17], axis=0),
        image_size=problem["image_size"],
    )
    assert out["f"] == pytest.approx(clean.f, rel=1e-12)
    assert main(["solve", str(path), "--robust"]) == 0
    assert "robust: 28 inliers" in capsys.readouterr().out
    assert main(["solve", str(path), "--robust", "--linear"]) == 2


def test_fewer_points_than_min_inliers_is_said_not_silent():
    """With 6 points and the default min_inliers = 8 the search needs every point an inlier;
    the result says so instead of lowering min_inliers without a word."""
    s = scene(3, 6, 0.0, 0.0)
    r = pc.estimate_robust(s["obj"], s["img"], principal_point=PP)
    assert r.n_inliers == 6
    assert any("fewer than min_inliers = 8" in w for w in r.warnings), r.warnings
    s = scene(3, 20, 0.0, 0.0)
    r = pc.estimate_robust(s["obj"], s["img"], principal_point=PP)
    assert not any("min_inliers" in w for w in r.warnings), r.warnings
