"""Cross-checks against OpenCV (a test-only dependency) on the same exact data."""

from __future__ import annotations

import numpy as np
import planecam as pc
import pytest
from conftest import random_scene, rotation_angle

cv2 = pytest.importorskip("cv2")


def test_focal_lengths_match_initcameramatrix2d():
    """initCameraMatrix2D with aspectRatio=0 solves the paper's system for one view (with the
    principal point at ((w-1)/2, (h-1)/2)); on exact data both agree to OpenCV's float32."""
    rng = np.random.default_rng(21)
    w, h = 1280, 720
    pp = ((w - 1) / 2, (h - 1) / 2)
    worst = 0.0
    for _ in range(100):
        sc = random_scene(
            rng,
            8,
            f=float(rng.uniform(500, 3000)),
            alpha=float(rng.uniform(0.7, 1.4)),
            pp=pp,
            tilt=(0.3, 1.0),
        )
        X = np.c_[sc.obj, np.zeros(len(sc.obj))].astype(np.float32)
        Kcv = cv2.initCameraMatrix2D([X], [sc.img.astype(np.float32)], (w, h), aspectRatio=0)
        s = pc.solve_p4p(sc.obj, sc.img, image_size=(w, h))
        assert Kcv[0, 2] == pytest.approx(s.principal_point[0]) and Kcv[1, 2] == pytest.approx(
            s.principal_point[1]
        )
        for ours, theirs in ((s.fx, Kcv[0, 0]), (s.fy, Kcv[1, 1])):
            worst = max(worst, abs(ours - theirs) / theirs)
        assert abs(s.f - sc.f) / sc.f < 1e-9  # and ours is exact
    assert worst < 1e-4, worst


def test_pose_matches_solvepnp_with_our_intrinsics():
    rng = np.random.default_rng(22)
    for _ in range(50):
        sc = random_scene(rng, 6, f=1000.0, alpha=1.1, pp=(640.0, 360.0), tilt=(0.3, 1.0))
        s = pc.solve_p4p(sc.obj, sc.img, principal_point=sc.pp)
        X = np.c_[sc.obj, np.zeros(len(sc.obj))]
        ok, rvec, tvec = cv2.solvePnP(X, sc.img, s.K, None, flags=cv2.SOLVEPNP_IPPE)
        assert ok
        R, _ = cv2.Rodrigues(rvec)
        assert rotation_angle(R, s.R) < 1e-6
        np.testing.assert_allclose(tvec.ravel(), s.t, rtol=1e-6)
        np.testing.assert_allclose(rvec.ravel(), s.rvec, atol=1e-6)


def test_where_the_system_has_no_real_solution_opencv_returns_a_number_and_we_refuse():
    """OpenCV takes |1/f^2| (a fabs) and so returns a finite focal length when eq. (10) has
    no real solution; planecam raises NoRealSolutionError instead."""
    rng = np.random.default_rng(23)
    w, h = 512, 512
    found = 0
    for _ in range(400):
        sc = random_scene(
            rng, 4, f=1000.0, alpha=0.8, pp=((w - 1) / 2, (h - 1) / 2), tilt=(0.1, 0.5)
        )
        noisy = sc.img + rng.uniform(-1, 1, size=sc.img.shape)
        try:
            pc.solve_p4p(sc.obj, noisy, image_size=(w, h))
        except pc.NoRealSolutionError:
            X = np.c_[sc.obj, np.zeros(4)].astype(np.float32)
            Kcv = cv2.initCameraMatrix2D([X], [noisy.astype(np.float32)], (w, h), aspectRatio=0)
            assert np.isfinite(Kcv[0, 0]) and Kcv[0, 0] > 0
            found += 1
        except pc.PlanecamError:
            pass
    assert found >= 3
