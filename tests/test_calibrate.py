"""planecam.calibrate: exact on noise-free views with distortion, the same minimum as
cv2.calibrateCamera on the real photos, flagged and rejected outliers, honest uncertainty
(fixed seeds), and the ``planecam calibrate`` command."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import planecam as pc
import pytest
from conftest import DATA, EXAMPLES, REFERENCE, rodrigues
from planecam.detect import board_points, read_corners_json

SIZE = (640, 480)
K_TRUE = np.array([[810.0, 0, 324.0], [0, 802.0, 236.0], [0, 0, 1]])
DIST_TRUE = np.array([-0.15, 0.08, 0.0012, -0.0007, 0.0])


def distort_project(K, dist, R, t, obj):
    """OpenCV's projection (cv2.projectPoints' formulas), with numpy."""
    x = np.c_[obj, np.zeros(len(obj))] @ R.T + t
    a, b = x[:, 0] / x[:, 2], x[:, 1] / x[:, 2]
    k1, k2, p1, p2, k3 = dist
    r2 = a * a + b * b
    radial = 1 + k1 * r2 + k2 * r2**2 + k3 * r2**3
    ad = a * radial + 2 * p1 * a * b + p2 * (r2 + 2 * a * a)
    bd = b * radial + p1 * (r2 + 2 * b * b) + 2 * p2 * a * b
    return np.c_[K[0, 0] * ad + K[0, 2], K[1, 1] * bd + K[1, 2]]


def synthetic(n, rng, noise=0.0, K=K_TRUE, dist=DIST_TRUE):
    board = board_points((9, 6), 0.025) - [0.1, 0.0625]
    views, poses = [], []
    while len(views) < n:
        axis = rng.normal(size=3) * [1, 1, 0.3]
        R = rodrigues(axis / np.linalg.norm(axis) * rng.uniform(0.25, 0.7))
        t = np.array([rng.uniform(-0.05, 0.05), rng.uniform(-0.04, 0.04), rng.uniform(0.4, 0.6)])
        q = distort_project(K, dist, R, t, board)
        if np.all((q > 0) & (q < SIZE)):
            views.append((board, q + rng.normal(0, noise, q.shape) if noise else q))
            poses.append((R, t))
    return views, poses


def camera_views(cam):
    names, objs, imgs, size = read_corners_json(DATA / "corners.json")
    return [(o, q) for n, o, q in zip(names, objs, imgs) if n.startswith(cam)], size


def test_exact_on_noise_free_views_with_distortion(rng):
    views, poses = synthetic(6, rng)
    c = pc.calibrate(views, SIZE)
    assert np.allclose(c.K, K_TRUE, rtol=1e-8, atol=1e-6)
    assert np.allclose(c.dist, DIST_TRUE, atol=1e-8)
    assert c.rms < 1e-8 and np.all(c.view_rms < 1e-8)
    for (R, t), r, tt in zip(poses, c.R, c.t):
        assert np.allclose(r, R, atol=1e-9) and np.allclose(tt, t, atol=1e-9)
    assert len(c.residuals) == 6 and c.residuals[0].shape == (54, 2)
    assert set(c.std) == set(pc.INTRINSIC_NAMES) and c.std["k3"] == 0.0
    assert c.covariance.shape == (9, 9) and c.dist.shape == (5,)
    k, d = c.to_opencv()
    assert k.shape == (3, 3) and d.shape == (1, 5)


@pytest.mark.parametrize("model", ["none", "k1", "k1k2", "k1k2p1p2", "k1k2p1p2k3"])
def test_models_free_their_coefficients_only(rng, model):
    views, _ = synthetic(5, rng, noise=0.2)
    c = pc.calibrate(views, SIZE, model=model)
    free = pc.MODELS[model]
    for name, v in zip(pc.INTRINSIC_NAMES[4:], c.dist):
        if name not in free:
            assert v == 0.0 and c.std[name] == 0.0
        else:
            assert c.std[name] > 0
    assert c.model == model


def test_fixed_principal_point_and_alpha(rng):
    views, _ = synthetic(2, rng, noise=0.1)
    c = pc.calibrate(views, SIZE, principal_point=(324.0, 236.0), fix_alpha=802 / 810)
    assert c.principal_point == (324.0, 236.0) and c.alpha == 802 / 810
    assert c.std["cx"] == c.std["cy"] == c.std["alpha"] == 0.0
    assert 0 < c.std["f"] < 10 and abs(c.f - 810) < 4 * c.std["f"]


def test_too_few_views_says_how_many_are_needed(rng):
    views, _ = synthetic(2, rng)
    with pytest.raises(pc.InvalidInputError, match="at least 3 are needed"):
        pc.calibrate(views, SIZE)
    with pytest.raises(pc.InvalidInputError, match="model must be one of"):
        pc.calibrate(views, SIZE, model="fisheye")


@pytest.mark.parametrize("cam", ["left", "right"])
@pytest.mark.parametrize("model,flags", [("k1k2p1p2", "CALIB_FIX_K3"), ("k1k2p1p2k3", None)])
def test_same_minimum_as_opencv_on_the_real_photos(cam, model, flags):
    cv2 = pytest.importorskip("cv2")
    views, size = camera_views(cam)
    obj = [np.c_[np.asarray(o, np.float32), np.zeros(len(o), np.float32)] for o, _ in views]
    img = [np.asarray(q, np.float32).reshape(-1, 1, 2) for _, q in views]
    f = getattr(cv2, flags) if flags else 0
    rms, K, dist, *_ = cv2.calibrateCamera(obj, img, (640, 480), None, None, flags=f)
    c = pc.calibrate(views, size, model=model)
    # The same minimum, or ours lower.
    assert c.rms <= rms * (1 + 1e-6), (c.rms, rms)
    assert abs(c.rms - rms) / rms < 1e-6 or c.rms < rms
    ours = np.array([c.fx, c.fy, *c.principal_point])
    theirs = np.array([K[0, 0], K[1, 1], K[0, 2], K[1, 2]])
    assert np.max(np.abs(ours - theirs)) < 0.05, (ours, theirs)
    fx, fy, cx, cy = REFERENCE[cam]
    if model == "k1k2p1p2k3":
        assert abs(c.fx - fx) < 0.1 and abs(c.principal_point[1] - cy) < 0.1


def test_a_bad_view_and_a_bad_corner_are_flagged_and_rejected(rng):
    views, _ = synthetic(8, rng, noise=0.2)
    b, q = views[3]
    views[3] = (b, q + rng.normal(0, 2.0, q.shape))  # a blurred view
    b, q = views[5]
    q = q.copy()
    q[17] += [6.0, -5.0]  # a misdetected corner
    views[5] = (b, q)
    c = pc.calibrate(views, SIZE)
    assert c.flagged_views == [3]
    assert (5, 17) in c.flagged_points
    assert not c.rejected
    r = pc.calibrate(views, SIZE, reject_outliers=True)
    assert r.rejected and r.flagged_views == [3] and (5, 17) in r.flagged_points
    # The residuals of rejected data are still reported, the statistics are over the rest.
    assert r.view_rms[3] > 1.5 and r.rms < 0.3
    assert abs(r.f - 810) < abs(c.f - 810) + 0.5
    clean = pc.calibrate([v for i, v in enumerate(views) if i != 3], SIZE)
    assert clean.flagged_views == []


def test_an_unsolvable_view_is_listed_and_the_rest_calibrate(rng):
    views, _ = synthetic(5, rng, noise=0.1)
    line = np.c_[np.arange(6.0), np.arange(6.0)] * 0.01
    views.insert(2, (line, line * 1000 + 100))
    c = pc.calibrate(views, SIZE)
    assert [i for i, _ in c.failed_views] == [2]
    assert math.isnan(c.view_rms[2]) and np.all(np.isnan(c.R[2]))
    assert abs(c.f - 810) < 5


def test_noise_std_matches_the_scatter_on_simulated_noise():
    """White noise, a correct model: the noise-propagated std of f is the spread of f over
    repeated noise draws (fixed seed), and the default std is not smaller."""
    rng = np.random.default_rng(3)
    views, _ = synthetic(8, rng)
    fs, stds, defaults = [], [], []
    for _ in range(60):
        noisy = [(b, q + rng.normal(0, 0.5, q.shape)) for b, q in views]
        c = pc.calibrate(noisy, SIZE, uncertainty="noise")
        fs.append(c.f)
        stds.append(c.std["f"])
        defaults.append(pc.calibrate(noisy, SIZE).std["f"])
    ratio = np.std(fs) / np.mean(stds)
    assert 0.75 < ratio < 1.3, ratio
    assert np.all(np.array(defaults) >= np.array(stds) * (1 - 1e-12))


def test_colmap_and_json_of_a_real_calibration(tmp_path):
    views, size = camera_views("left")
    c = pc.calibrate(views, size)
    line = c.colmap()
    assert line.startswith("1 OPENCV 640 480 ")
    params = [float(v) for v in line.split()[4:]]
    assert params[2] == pytest.approx(c.principal_point[0] + 0.5)
    d = json.loads(c.to_json())
    assert d["rms"] == pytest.approx(c.rms) and len(d["views"]) == 18


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "planecam.cli", *args], capture_output=True, text=True
    )


def test_cli_from_corners_json(tmp_path):
    p = run("calibrate", str(DATA / "corners.json"), "--json")
    # The file holds two cameras: calibrating them as one is the user's choice; it runs.
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d["n_views"] == 36 and "std" in d and "flagged_views" in d
    left = tmp_path / "left.json"
    full = json.loads((DATA / "corners.json").read_text())
    full["views"] = {k: v for k, v in full["views"].items() if k.startswith("left")}
    left.write_text(json.dumps(full))
    out = tmp_path / "out"
    p = run("calibrate", str(left), "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert "per-view RMS (worst first)" in p.stdout and "f    " in p.stdout
    for name in ("calibration.json", "calibration.yaml", "cameras.txt", "report.png"):
        assert (out / name).exists(), name
    cv2 = pytest.importorskip("cv2")
    fs = cv2.FileStorage(str(out / "calibration.yaml"), cv2.FILE_STORAGE_READ)
    k = fs.getNode("camera_matrix").mat()
    assert k[0, 0] == pytest.approx(json.loads((out / "calibration.json").read_text())["f"])


def test_cli_cross_validation(tmp_path):
    left = tmp_path / "left.json"
    full = json.loads((DATA / "corners.json").read_text())
    full["views"] = {k: v for k, v in full["views"].items() if k.startswith("right")}
    left.write_text(json.dumps(full))
    p = run("calibrate", str(left), "--cross-validate", "10", "--json")
    assert p.returncode == 0, p.stderr
    cv = json.loads(p.stdout)["cross_validation"]
    assert cv["by_size"]["pooled"]["splits"] == 30
    assert cv["by_size"]["pooled"]["within_2"]["f"] >= 0.8


def test_cli_from_photos_and_its_errors(tmp_path):
    pytest.importorskip("cv2")
    photos = str(EXAMPLES / "chessboard" / "left0[1-5].jpg")
    p = run("calibrate", photos, "--chessboard", "6x5", "--square", "25", "--json")
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d["n_views"] == 5 and d["not_detected"] == []
    p = run("calibrate", photos)
    assert p.returncode == 2 and "--chessboard COLSxROWS" in p.stderr
    p = run("calibrate", photos, "--chessboard", "9x9")
    assert p.returncode == 2 and "found in none of the 5 photos" in p.stderr


def test_a_start_without_real_conic_falls_back_and_still_calibrates():
    """Three real views whose absolute conic has no real solution (noise): the start is
    eq. (10) at the image centre, as OpenCV's, with a warning; the refinement frees it."""
    names, objs, imgs, size = read_corners_json(DATA / "corners.json")
    pick = ["left01.jpg", "left04.jpg", "left05.jpg"]
    views = [(o, q) for n, o, q in zip(names, objs, imgs) if n in pick]
    s = pc.calibrate_start(views, size)
    assert s.method == "eq10_centre" and s.principal_point == (319.5, 239.5)
    assert "no real camera" in s.warnings[0]
    c = pc.calibrate(views, size)
    assert c.start["method"] == "eq10_centre" and any("Zhang" in w for w in c.warnings)
    fx = REFERENCE["left"][0]
    assert abs(c.f - fx) < 3 * c.std["f"], (c.f, c.std["f"])


def test_alpha_free_by_default_and_the_square_pixel_prior_on_request(rng):
    """calibrate keeps alpha free by default (as cv2.calibrateCamera); alpha="prior" puts it
    under the square-pixel prior: on views of a camera with square pixels the answer is within
    its std of the truth and the std of alpha is below the prior's (the views inform it), a
    tight alpha_sigma gives alpha = 1 to that precision, and a fixed alpha is fixed."""
    K = np.array([[810.0, 0, 324.0], [0, 810.0, 236.0], [0, 0, 1]])
    views, _ = synthetic(6, rng, noise=0.3, K=K)
    free = pc.calibrate(views, SIZE)
    prior = pc.calibrate(views, SIZE, alpha="prior")
    assert free.std["alpha"] > 0 and prior.std["alpha"] > 0
    assert prior.std["alpha"] < pc.ALPHA_SIGMA
    assert abs(prior.alpha - 1.0) < 3 * prior.std["alpha"]
    assert abs(prior.f - 810) < 3 * prior.std["f"]
    tight = pc.calibrate(views, SIZE, alpha="prior", alpha_sigma=1e-6)
    assert abs(tight.alpha - 1.0) < 1e-5 and tight.std["alpha"] < 1e-5
    fixed = pc.calibrate(views, SIZE, alpha=1.0)
    assert fixed.alpha == 1.0 and fixed.std["alpha"] == 0.0
    with pytest.raises(pc.InvalidInputError, match="alpha_sigma"):
        pc.calibrate(views, SIZE, alpha="free", alpha_sigma=0.01)
    with pytest.raises(pc.InvalidInputError, match="alpha"):
        pc.calibrate(views, SIZE, alpha="square")
