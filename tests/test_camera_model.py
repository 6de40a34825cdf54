"""The camera model (OpenCV's distortion) and `estimate` on real-camera models: OpenCV
cross-checks, exact recovery, the principal point under a prior, coverage in simulation and on
the real photos, and the errors on bad input."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import cv2
import numpy as np
import planecam as pc
import pytest
from conftest import DATA, REFERENCE, rodrigues, rotation_angle

ROOT = Path(__file__).resolve().parents[1]
LENS = np.array([-0.28, 0.09, 1.2e-3, -8e-4, -0.01])


def benchmark(name: str):  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def random_camera(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    f = rng.uniform(400, 2000)
    K = np.array(
        [
            [f, 0, rng.uniform(250, 390)],
            [0, f * rng.uniform(0.9, 1.1), rng.uniform(190, 290)],
            [0, 0, 1],
        ]
    )
    dist = LENS * rng.uniform(0.2, 1.2, 5)
    return K, dist


def test_project_points_equals_opencv_to_1e9_px(rng):
    for _ in range(50):
        K, dist = random_camera(rng)
        R = rodrigues(rng.normal(0, 0.5, 3))
        t = np.array([rng.normal(0, 0.3), rng.normal(0, 0.3), rng.uniform(3, 6)])
        obj = rng.uniform(-1, 1, (30, 3))
        ours = pc.project_points(obj, K, dist, R, t)
        theirs, _ = cv2.projectPoints(obj, cv2.Rodrigues(R)[0], t, K, dist)
        assert np.abs(ours - theirs.reshape(-1, 2)).max() < 1e-9
        # (N, 2) object points lie on z = 0; no distortion is the pinhole model.
        flat = pc.project_points(obj[:, :2], K, None, R, t)
        pin, _ = cv2.projectPoints(np.c_[obj[:, :2], np.zeros(30)], cv2.Rodrigues(R)[0], t, K, None)
        assert np.abs(flat - pin.reshape(-1, 2)).max() < 1e-9


def test_undistort_points_equals_opencv_converged_and_inverts_projection(rng):
    criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 1000, 1e-300)
    for _ in range(50):
        K, dist = random_camera(rng)
        pixels = rng.uniform([0, 0], [640, 480], (40, 2))
        ours = pc.undistort_points(pixels, K, dist)
        theirs = cv2.undistortPoints(pixels.reshape(-1, 1, 2), K, dist, None, None, K, criteria)
        assert np.abs(ours - theirs.reshape(-1, 2)).max() < 1e-9
        # Distorting the undistorted pixels gives the pixels back.
        norm = np.c_[(ours - K[:2, 2]) / np.diag(K)[:2], np.ones(len(ours))]
        back = pc.project_points(norm, K, dist, np.eye(3), np.zeros(3))
        assert np.abs(back - pixels).max() < 1e-9


def test_fold_over_and_bad_coefficients_are_typed_errors():
    K = np.array([[500.0, 0, 320], [0, 500, 240], [0, 0, 1]])
    folding = [-0.5, 0, 0, 0, 0]  # r (1 - 0.5 r^2) peaks at r = 0.816
    with pytest.raises(pc.InvalidInputError, match=r"object_points\[1\] projects beyond") as e:
        pc.project_points([[0, 0, 1], [0.9, 0, 1]], K, folding, np.eye(3), np.zeros(3))
    assert e.value.argument == "object_points"
    with pytest.raises(pc.InvalidInputError, match=r"image_points\[0\].*one-to-one") as e:
        pc.undistort_points([[320 + 0.7 * 500, 240]], K, folding)
    assert e.value.argument == "image_points"
    for bad in ([0.1, 0.2], [0.1, 0, 0, 0, np.nan], "k1"):
        with pytest.raises(pc.InvalidInputError) as e:
            pc.undistort_points([[1.0, 2.0]], K, bad)
        assert e.value.argument == "dist"
    with pytest.raises(pc.InvalidInputError, match="not in front of the camera"):
        pc.project_points([[0, 0, -1.0]], K, None, np.eye(3), np.zeros(3))


def board(n: int = 9, m: int = 7) -> np.ndarray:
    xs, ys = np.meshgrid(np.linspace(-1, 1, n), np.linspace(-0.75, 0.75, m))
    return np.c_[xs.ravel(), ys.ravel()]


def wide_view(rng: np.random.Generator, pp=(331.0, 259.0), dist=None, tilt=0.6):  # type: ignore[no-untyped-def]
    """A 9 x 7 board filling about 70 % of a 640 x 480 image of an f = 800 camera."""
    K = np.array([[800.0, 0, pp[0]], [0, 800.0, pp[1]], [0, 0, 1]])
    phi = rng.uniform(0, 2 * np.pi)
    R = rodrigues(tilt * np.array([np.cos(phi), np.sin(phi), 0])) @ rodrigues(
        [0, 0, rng.uniform(-3, 3)]
    )
    t = np.array([0.05, -0.05, 3.6])
    obj = board()
    return K, R, t, obj, pc.project_points(obj, K, dist, R, t)


def test_principal_point_given_and_no_distortion_reproduce_planecam_0_1():
    """The 60 cases of tests/data/estimate_v0_1.json (0.1's estimate, known principal point):
    the same minimum. Both stop where the cost no longer changes at rounding level; measured
    worst |df| / f = 8.8e-8 and |df| / std(f) = 2.5e-7, 47 of 60 within 1e-9 relative."""
    cases = json.loads((DATA / "estimate_v0_1.json").read_text())["cases"]
    within = 0
    for c in cases:
        e = pc.estimate(
            c["object_points"], c["image_points"], principal_point=c["principal_point"],
            distortion="none", **c["options"],
        )  # fmt: skip
        df = abs(e.f - c["f"])
        assert df <= 1e-6 * c["std"]["f"] and df <= 2e-7 * c["f"]
        within += df <= 1e-9 * c["f"]
        assert abs(e.alpha - c["alpha"]) <= 1e-6 * max(c["std"]["alpha"], 1e-300) + 1e-12
        assert rotation_angle(e.R, np.array(c["R"])) < 1e-6
        for k, v in c["std"].items():
            assert e.std[k] == pytest.approx(v, rel=1e-5, abs=1e-12)
        assert e.start == c["start"] and e.modes["cx"] == "fixed" and e.modes["k1"] == "fixed"
    assert within >= 40


def test_known_distortion_and_estimated_k1_recover_exact_data(rng):
    K, R, t, obj, img = wide_view(rng, dist=LENS)
    e = pc.estimate(obj, img, principal_point=K[:2, 2], distortion=LENS)
    assert abs(e.f - 800) / 800 < 1e-9 and rotation_angle(e.R, R) < 1e-9
    assert e.dist.tolist() == LENS.tolist() and e.modes["k1"] == "fixed"
    k1_only = np.array([-0.2, 0, 0, 0, 0])
    K, R, t, obj, img = wide_view(rng, dist=k1_only)
    e = pc.estimate(obj, img, principal_point=K[:2, 2], image_size=(640, 480), distortion="k1")
    assert e.modes["k1"] == "prior" and e.modes["k2"] == "fixed"
    assert abs(e.f - 800) / 800 < 1e-7 and abs(e.dist[0] + 0.2) < 1e-7, (e.f, e.dist)
    # The calibrated camera's pose, with the plane coordinates' origin far away.
    for shift in (0.0, 100.0, 1e4):
        p = pc.estimate_pose(obj + shift, img, K, k1_only)
        assert rotation_angle(p.R, R) < 1e-8 and p.reprojection_error < 1e-6
        assert np.allclose(p.t, t - R @ [shift, shift, 0], rtol=1e-8, atol=1e-8 * shift)


def test_estimate_pose_does_not_depend_on_the_origin_of_plane_coordinates():
    # The example of issue 9: 0.1 returned every point behind the camera for o + 100.
    o = np.array([[-0.08, -0.12], [-0.4, 0.84], [0.56, -0.78], [0.99, 0.76]])
    i = np.array([[733.3, 931.4], [860.2, 1009.8], [629.2, 794.0], [789.0, 777.0]])
    K = np.array([[566.0, 0, 718], [0, 1120, 951], [0, 0, 1]])
    base = pc.estimate_pose(o, i, K)
    for shift in (100.0, 1e4, 1e6):
        e = pc.estimate_pose(o + shift, i, K)
        assert e.reprojection_error == pytest.approx(base.reprojection_error, rel=1e-6)
        assert rotation_angle(e.R, base.R) < 1e-7
        a = pc.estimate(o + shift, i, principal_point=(718, 951), fix_alpha=1120 / 566)
        b = pc.estimate(o, i, principal_point=(718, 951), fix_alpha=1120 / 566)
        assert a.f == pytest.approx(b.f, rel=1e-7)


def test_image_size_alone_puts_the_principal_point_under_a_prior(rng):
    K, R, t, obj, img = wide_view(rng, tilt=0.5)
    noisy = img + np.random.default_rng(3).normal(0, 0.3, img.shape)
    known = pc.estimate(obj, noisy, principal_point=K[:2, 2], distortion="none")
    prior = pc.estimate(obj, noisy, image_size=(640, 480), distortion="none", alpha="free")
    assert known.std["cx"] == 0 and known.modes["cx"] == "fixed"
    assert prior.modes["cx"] == prior.modes["cy"] == "prior"
    sigma = pc.PRINCIPAL_POINT_SIGMA_FRACTION * np.hypot(640, 480)
    # One plane view says nothing about the principal point: its std is the prior's, and the
    # std of f grows to include it.
    assert prior.std["cx"] == pytest.approx(sigma, rel=1e-3)
    assert prior.std["f"] > 2 * known.std["f"]
    # With square pixels (the default for image_size alone) the view's two constraints on the
    # image of the absolute conic also bear on the principal point: its std drops below the
    # prior's.
    square = pc.estimate(obj, noisy, image_size=(640, 480), distortion="none")
    assert square.modes["alpha"] == "prior" and square.std["cx"] < 0.999 * sigma
    fixed = pc.estimate(
        obj, noisy, image_size=(640, 480), distortion="none", principal_point_sigma=0
    )
    assert fixed.std["cx"] == 0 and fixed.principal_point == (319.5, 239.5)
    # Four points: no noise estimate, but the warning says what the prior alone implies.
    e = pc.estimate(obj[[0, 8, 62, 54]], noisy[[0, 8, 62, 54]], image_size=(640, 480))
    assert all(np.isnan(v) for v in e.std.values())
    assert any("priors alone" in w and "std(f) =" in w for w in e.warnings)


def test_distortion_is_kept_fixed_with_a_warning_when_the_points_do_not_allow_it(rng):
    K, R, t, obj, img = wide_view(rng)
    centre = np.abs(obj).max(axis=1) < 0.3  # the middle of the board only
    e = pc.estimate(obj[centre], img[centre], image_size=(640, 480), sigma=0.5, distortion="k1")
    # Not estimated (k1 stays 0) but its prior uncertainty is in the covariance.
    assert e.modes["k1"] == "prior" and e.dist[0] == 0
    assert e.std["k1"] == pytest.approx(pc.DISTORTION_SIGMA[0], rel=0.05)
    assert any("distortion not estimated" in w for w in e.warnings)
    none = pc.estimate(
        obj[centre], img[centre], image_size=(640, 480), sigma=0.5, distortion="none"
    )
    assert none.f == e.f and none.std["f"] < e.std["f"] and none.std["k1"] == 0
    # The default ("auto") does the same silently.
    e = pc.estimate(obj[centre], img[centre], image_size=(640, 480), sigma=0.5)
    assert e.modes["k1"] == "prior" and e.dist[0] == 0 and e.warnings == ()
    e = pc.estimate(obj, img, image_size=(640, 480), sigma=0.5)
    assert e.modes["k1"] == "prior" and not any("kept fixed" in w for w in e.warnings)


def test_nearly_fronto_parallel_views_say_f_is_undetermined(rng):
    K, R, t, obj, img = wide_view(rng, tilt=0.02)
    e = pc.estimate(
        obj, img + np.random.default_rng(1).normal(0, 0.5, img.shape), image_size=(640, 480)
    )
    assert e.std["f"] > e.f
    assert any("does not determine f" in w for w in e.warnings)


def test_bad_options_are_typed_errors_naming_the_argument(rng):
    K, R, t, obj, img = wide_view(rng)
    cases = [
        ({"distortion": "k3"}, "distortion", "must be"),
        ({"distortion": [0.1, 0.2]}, "distortion", "five numbers"),
        ({"distortion": [np.nan, 0, 0, 0, 0]}, "distortion", "finite"),
        ({"principal_point_sigma": -1.0}, "principal_point_sigma", ">= 0"),
        ({"principal_point_sigma": float("nan")}, "principal_point_sigma", ">= 0"),
        ({"distortion_sigma": (0.0, 1.0)}, "distortion_sigma", "positive"),
        ({"distortion": [-3.0, 0, 0, 0, 0]}, "distortion", "folds over"),
        ({"max_iterations": 10**6}, "max_iterations", r"in \[0, 10000\]"),
    ]
    for options, argument, text in cases:
        with pytest.raises(pc.InvalidInputError, match=text) as e:
            pc.estimate(obj, img, image_size=(640, 480), **options)
        assert e.value.argument == argument, options


def test_simulated_coverage_of_the_2_sigma_interval():
    """benchmarks/coverage_sim.py at 300 draws (seed 0): principal point and k1 drawn from the
    priors, and a webcam-like fixed offset of 4 % of the diagonal."""
    sim = benchmark("coverage_sim")
    for setup in ("prior", "webcam"):
        r = sim.run(300, 0, setup)
        assert 0.92 <= r["coverage_f"] <= 0.99, (setup, r)
        assert 0.90 <= min(r["coverage_cx"], r["coverage_cy"], r["coverage_k1"]), (setup, r)
        before = sim.run(300, 0, setup, before=True)
        assert before["coverage_f"] < 0.5 and r["f_rel_error_median"] < before["f_rel_error_median"]


def test_coverage_with_alpha_drawn_from_the_square_pixel_prior():
    """The floor of the square-pixels issue: 1000 draws (seed 0) with the principal point, k1
    and alpha drawn from the priors, image size only: the 2-sigma intervals of f, alpha, cx
    and cy each hold the truth in 93 to 97 % of the draws."""
    r = benchmark("coverage_sim").run(1000, 0, "prior")
    for name in ("f", "alpha", "cx", "cy"):
        assert 0.93 <= r[f"coverage_{name}"] <= 0.97, (name, r)


def test_real_photos_coverage_and_error_not_worse_than_without_distortion():
    """The webcams of tests/data, one view at a time, image size only. With alpha free (the
    paper's model) modelling distortion does not raise the f error; the default, square pixels
    under the prior, meets the floors of the square-pixels issue: median f error at most 10 %,
    2-sigma coverage at least 90 % per camera."""
    real = benchmark("real_photos")
    corners = json.loads((DATA / "corners.json").read_text())
    for cam in ("left", "right"):
        assert real.REFERENCE_FX[cam] == REFERENCE[cam][0]
        free = {"image_size": (640, 480), "alpha": "free"}
        after = real.evaluate(corners, cam, free)
        none = real.evaluate(corners, cam, {**free, "distortion": "none"})
        before = real.evaluate(corners, cam, real.SETTINGS["before (0.1 model)"])
        assert after["answered"] == 18 and after["coverage_2sigma"] >= 0.9, after
        assert after["f_rel_error_median"] <= none["f_rel_error_median"] + 1e-12
        assert after["f_rel_error_median"] <= before["f_rel_error_median"]
        assert before["coverage_2sigma"] <= 0.5
        square = real.evaluate(corners, cam, {"image_size": (640, 480)})
        assert square["answered"] == 18 and square["coverage_2sigma"] >= 0.9, square
        assert square["f_rel_error_median"] <= 0.10, square
        assert square["f_rel_error_median"] < 0.5 * after["f_rel_error_median"], (square, after)
