"""solve_p4p through the bindings: exact recovery, array-likes, result objects."""

from __future__ import annotations

import numpy as np
import planecam as pc
import pytest
from conftest import project, random_scene, rodrigues, rotation_angle


def check_exact(s: pc.Solution, sc) -> None:
    assert abs(s.f - sc.f) / sc.f < 1e-9
    assert abs(s.alpha - sc.alpha) / sc.alpha < 1e-9
    assert rotation_angle(s.R, sc.R) < 1e-8
    assert np.linalg.norm(s.t - sc.t) / np.linalg.norm(sc.t) < 1e-8


@pytest.mark.parametrize("n", [4, 5, 12, 50])
def test_exact_recovery_on_random_scenes(n):
    rng = np.random.default_rng(n)
    for _ in range(200):
        sc = random_scene(rng, n)
        s = pc.solve_p4p(sc.obj, sc.img, principal_point=sc.pp)
        check_exact(s, sc)
        assert s.reprojection_error < 1e-6
        assert s.conditioning == pytest.approx(sc.kappa(), rel=1e-6)


@pytest.mark.parametrize("n", [4, 9])
def test_3d_points_in_a_random_frame_give_the_pose_in_that_frame(n):
    rng = np.random.default_rng(100 + n)
    for _ in range(100):
        sc = random_scene(rng, n)
        Q = rodrigues(rng.normal(size=3))
        o = rng.uniform(-20, 20, size=3)
        X = np.c_[sc.obj, np.zeros(n)] @ Q.T + o  # world points
        R_w = sc.R @ Q.T
        t_w = sc.t - R_w @ o
        s = pc.solve_p4p(X, sc.img, principal_point=sc.pp)
        assert abs(s.f - sc.f) / sc.f < 1e-9
        assert abs(s.alpha - sc.alpha) < 1e-9 * sc.alpha
        assert rotation_angle(s.R, R_w) < 1e-8
        assert np.linalg.norm(s.t - t_w) / np.linalg.norm(t_w) < 1e-8
        np.testing.assert_allclose(project(s.K, s.R, s.t, X), sc.img, atol=1e-6)
        # The plane frame maps the points to plane coordinates with z = 0.
        local = (X - s.plane_origin) @ s.plane_axes
        assert np.abs(local[:, 2]).max() < 1e-9


def test_result_attributes_are_consistent():
    sc = random_scene(np.random.default_rng(1), 8, f=1200.0, alpha=0.9, pp=(320.0, 240.0))
    s = pc.solve_p4p(sc.obj, sc.img, principal_point=sc.pp)
    assert s.fx == s.f and s.fy == pytest.approx(s.alpha * s.f, rel=1e-15)
    np.testing.assert_allclose(s.K, sc.K, rtol=1e-9)
    assert s.principal_point == (320.0, 240.0)
    np.testing.assert_allclose(rodrigues(s.rvec), s.R, atol=1e-12)
    np.testing.assert_allclose(s.R @ s.R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(s.R) == pytest.approx(1.0, abs=1e-12)
    # H is the homography used: proportional (positively) to K [r1 r2 t], unit norm.
    M = s.K @ np.c_[s.R[:, 0], s.R[:, 1], s.t]
    M /= np.linalg.norm(M)
    np.testing.assert_allclose(s.H, M, atol=1e-12)
    assert np.linalg.norm(s.H) == pytest.approx(1.0)
    for a in (s.K, s.R, s.t, s.rvec, s.H):
        assert a.dtype == np.float64
    assert s.R.shape == (3, 3) and s.t.shape == (3,) and s.rvec.shape == (3,)
    assert s.plane_origin is None and s.plane_axes is None
    r = repr(s)
    assert r.startswith("Solution(f=1200") and "alpha=0.9" in r and "reprojection_error=" in r


def test_results_are_immutable():
    sc = random_scene(np.random.default_rng(2), 4)
    s = pc.solve_p4p(sc.obj, sc.img, principal_point=sc.pp)
    with pytest.raises(AttributeError):
        s.f = 3.0  # type: ignore[misc]
    R = s.R
    R[0, 0] = 99.0
    assert s.R[0, 0] != 99.0


def test_image_size_gives_the_opencv_principal_point():
    w, h = 641, 480
    sc = random_scene(np.random.default_rng(3), 6, pp=((w - 1) / 2, (h - 1) / 2))
    s = pc.solve_p4p(sc.obj, sc.img, image_size=(w, h))
    assert s.principal_point == (320.0, 239.5)
    check_exact(s, sc)


def strided(a: np.ndarray) -> np.ndarray:
    """A non-contiguous view of the same values (every other column of a wider array)."""
    big = np.full((a.shape[0], 2 * a.shape[1]), np.nan)
    big[:, ::2] = a
    return big[:, ::2]


def test_array_likes_are_accepted_and_computed_in_float64():
    sc = random_scene(np.random.default_rng(4), 6, f=800.0, alpha=1.0, pp=(300.0, 200.0))
    obj = np.round(sc.obj * 100)  # integer-valued plane coordinates (scene scaled by 100)
    img = project(sc.K, sc.R, sc.t * 100, np.c_[obj, np.zeros(len(obj))])
    ref = pc.solve_p4p(obj, img, principal_point=sc.pp)
    variants = [
        (obj.tolist(), img.tolist()),
        (tuple(map(tuple, obj)), img),
        (obj.astype(np.int64), img),
        (obj.astype(np.int32), img),
        (np.asfortranarray(obj), np.asfortranarray(img)),
        (strided(obj), strided(img)),
        (obj[::-1][::-1], img[::-1][::-1]),  # negative strides
    ]
    for o, i in variants:
        s = pc.solve_p4p(o, i, principal_point=[300, 200])
        assert s.f == ref.f and s.alpha == ref.alpha
        np.testing.assert_array_equal(s.R, ref.R)
    s32 = pc.solve_p4p(obj.astype(np.float32), img.astype(np.float32), principal_point=sc.pp)
    assert abs(s32.f - ref.f) / ref.f < 1e-3  # float32 input rounds the pixels, then float64


def test_homography_function():
    sc = random_scene(np.random.default_rng(5), 7)
    H = pc.homography(sc.obj, sc.img)
    M = sc.K @ np.c_[sc.R[:, 0], sc.R[:, 1], sc.t]
    M /= np.linalg.norm(M)
    assert min(np.linalg.norm(H - M), np.linalg.norm(H + M)) < 1e-9


def test_the_gil_is_released_for_large_point_sets():
    # Not a timing test: a large solve must give the same answer when run from threads.
    from concurrent.futures import ThreadPoolExecutor

    sc = random_scene(np.random.default_rng(6), 2000, f=1000.0, alpha=1.0, pp=(0.0, 0.0))
    with ThreadPoolExecutor(2) as ex:
        fs = list(
            ex.map(lambda _: pc.solve_p4p(sc.obj, sc.img, principal_point=(0, 0)).f, range(4))
        )
    assert all(f == pytest.approx(1000.0, rel=1e-9) for f in fs)
