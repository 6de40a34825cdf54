"""Multi-view calibration, the parts before the joint refinement: the closed-form start from
all views, the view layouts and their errors, the output writers, photo detection, the report
figure and the cross-validation harness."""

from __future__ import annotations

import math
import sys
from types import SimpleNamespace

import numpy as np
import planecam as pc
import pytest
from conftest import DATA, EXAMPLES, project, rodrigues
from planecam._calibrate import colmap_line
from planecam._report import coverage_grid, report_figure
from planecam.crossval import cross_validate, split_indices
from planecam.detect import board_points, detect, parse_pattern, read_corners_json

K_TRUE = np.array([[830.0, 0, 327.0], [0, 815.0, 251.0], [0, 0, 1]])
SIZE = (640, 480)


def synthetic_views(n: int, rng: np.random.Generator, K: np.ndarray = K_TRUE):
    board = board_points((7, 5), 0.03)
    views, poses = [], []
    while len(views) < n:
        r = rodrigues(
            rng.uniform(0.2, 0.6) * np.array([np.cos(a := rng.uniform(0, 2 * np.pi)), np.sin(a), 0])
        ) @ rodrigues([0, 0, rng.uniform(-0.5, 0.5)])
        t = np.array([-0.09, -0.06, rng.uniform(0.5, 0.8)])
        img = project(K, r, t, np.c_[board, np.zeros(len(board))])
        if np.all((img >= 0) & (img < SIZE)):
            views.append((board, img))
            poses.append((r, t))
    return views, poses


def test_start_is_exact_on_noise_free_views_in_both_layouts(rng):
    views, poses = synthetic_views(6, rng)
    s = pc.calibrate_start(views, SIZE)
    assert s.method == "zhang" and s.failed_views == []
    assert np.allclose(s.K, K_TRUE, rtol=1e-9, atol=1e-7)
    for (r, t), rr, tt, rv in zip(poses, s.R, s.t, s.rvecs):
        assert np.allclose(rr, r, atol=1e-9) and np.allclose(tt, t, atol=1e-9)
        assert np.allclose(rodrigues(rv), r, atol=1e-9)
    assert np.all(s.view_rms < 1e-7)
    shared = pc.calibrate_start((views[0][0], [q for _, q in views]), SIZE)
    assert np.allclose(shared.K, s.K, rtol=1e-12)
    known = pc.calibrate_start(views[:1], SIZE, principal_point=(327.0, 251.0))
    assert known.method == "eq10"
    assert np.allclose(known.K, K_TRUE, rtol=1e-9)


def test_three_d_coplanar_points_and_partial_boards(rng):
    views, poses = synthetic_views(4, rng)
    q = rodrigues([0.3, -0.8, 0.5])
    o = np.array([0.2, -1.0, 3.0])
    v3 = [(np.c_[b, np.zeros(len(b))] @ q.T + o, img) for b, img in views]
    # A partial board in view 1: every other corner.
    v3[1] = (v3[1][0][::2], v3[1][1][::2])
    s = pc.calibrate_start(v3, SIZE)
    assert np.allclose(s.K, K_TRUE, rtol=1e-9, atol=1e-7)
    for (r, t), rr, tt in zip(poses, s.R, s.t):
        # The user's frame: X_cam = R (Q^T (X - o)) + t.
        assert np.allclose(rr, r @ q.T, atol=1e-9)
        assert np.allclose(tt, t - r @ q.T @ o, atol=1e-8)


def test_bad_input_errors_name_the_view_and_say_what_to_do(rng):
    views, _ = synthetic_views(4, rng)
    with pytest.raises(pc.InvalidInputError, match=r"at least 3 are needed .*principal_point="):
        pc.calibrate_start(views[:2], SIZE)
    with pytest.raises(pc.InvalidInputError, match=r"views\[2\]: object_points has 35 points but"):
        pc.calibrate_start([*views[:2], (views[2][0], views[2][1][:-1]), views[3]], SIZE)
    with pytest.raises(pc.InvalidInputError, match=r"views\[1\]: object_points has 3 point"):
        pc.calibrate_start(
            [views[0], (views[1][0][:3], views[1][1][:3])], SIZE, principal_point=(320, 240)
        )
    with pytest.raises(pc.InvalidInputError, match=r"views\[0\] image_points must be a \(N, 2\)"):
        pc.calibrate_start([(views[0][0], views[0][1].ravel())], SIZE)
    with pytest.raises(pc.InvalidInputError, match="image_size"):
        pc.calibrate_start(views, (0, 480))
    with pytest.raises(pc.InvalidInputError, match="views is empty"):
        pc.calibrate_start([], SIZE)
    bad = views[1][1].copy()
    bad[4, 1] = np.inf
    with pytest.raises(
        pc.InvalidInputError, match=r"views\[1\]: image_points\[4\] is infinite"
    ) as e:
        pc.calibrate_start([views[0], (views[1][0], bad)], SIZE)
    assert e.value.argument == "views"


def test_an_unusable_view_is_listed_and_the_others_calibrate(rng):
    views, _ = synthetic_views(5, rng)
    line = np.c_[np.arange(10.0), np.arange(10.0)]
    views[3] = (line, line * 10 + 50)
    s = pc.calibrate_start(views, SIZE)
    assert [i for i, _ in s.failed_views] == [3]
    assert "collinear" in s.failed_views[0][1]
    assert np.all(np.isnan(s.R[3])) and math.isnan(s.view_rms[3])
    assert np.allclose(s.K, K_TRUE, rtol=1e-9, atol=1e-7)


def test_views_of_one_orientation_are_degenerate(rng):
    board = board_points((7, 5), 0.03)
    r = rodrigues([0.3, 0.2, 0.1])
    views = [
        (
            board,
            project(
                K_TRUE,
                r,
                np.array([-0.1 + 0.02 * k, -0.06, 0.6 + 0.05 * k]),
                np.c_[board, np.zeros(len(board))],
            ),
        )
        for k in range(4)
    ]
    with pytest.raises(pc.DegenerateError, match="tilted about different axes") as e:
        pc.calibrate_start(views, SIZE)
    assert e.value.reason == "dependent_views"


def test_real_photos_start_near_the_reference(corners):
    from conftest import REFERENCE

    names, objs, imgs, size = read_corners_json(DATA / "corners.json")
    assert size == (640.0, 480.0) and len(names) == 36
    for cam, (fx, fy, cx, cy) in REFERENCE.items():
        views = [(o, q) for n, o, q in zip(names, objs, imgs) if n.startswith(cam)]
        s = pc.calibrate_start(views, size)
        # No distortion in the start: within 2 % of the 18-view calibration with distortion.
        assert abs(s.f - fx) / fx < 0.02 and abs(s.alpha * s.f - fy) / fy < 0.02
        assert abs(s.principal_point[0] - cx) < 15 and abs(s.principal_point[1] - cy) < 10


def calibration(**kw):
    v = 2
    base = dict(
        f=800.0,
        alpha=1.01,
        principal_point=(320.25, 241.5),
        dist=np.array([-0.2, 0.1, 0.001, -0.002, 0.0]),
        R=np.stack([np.eye(3)] * v),
        t=np.array([[0, 0, 1.0], [0.1, 0, 1.2]]),
        rvecs=np.zeros((v, 3)),
        rms=0.25,
        view_rms=np.array([0.2, 0.3]),
        residuals=[np.zeros((4, 2))] * v,
        std=dict.fromkeys(pc.INTRINSIC_NAMES, 0.0),
        covariance=np.zeros((9, 9)),
        image_size=(640.0, 480.0),
    )
    base.update(kw)
    return pc.Calibration(**base)


def test_opencv_yaml_is_read_by_cv2_filestorage(tmp_path):
    cv2 = pytest.importorskip("cv2")
    c = calibration()
    pc.write_opencv_yaml(c, tmp_path / "camera.yaml")
    fs = cv2.FileStorage(str(tmp_path / "camera.yaml"), cv2.FILE_STORAGE_READ)
    assert np.array_equal(fs.getNode("camera_matrix").mat(), c.K)
    assert np.array_equal(fs.getNode("distortion_coefficients").mat(), c.dist.reshape(1, 5))
    assert fs.getNode("image_width").real() == 640 and fs.getNode("image_height").real() == 480
    k, d = c.to_opencv()
    assert k.shape == (3, 3) and d.shape == (1, 5)


def test_colmap_lines_use_colmaps_parameter_order_and_pixel_origin():
    c = calibration()
    assert colmap_line(c) == ("1 OPENCV 640 480 800.0 808.0 320.75 242.0 -0.2 0.1 0.001 -0.002")
    with pytest.raises(pc.InvalidInputError, match="PINHOLE model cannot hold .* k1, k2, p1, p2"):
        c.colmap("PINHOLE")
    pin = calibration(dist=np.zeros(5))
    assert pin.colmap() == "1 PINHOLE 640 480 800.0 808.0 320.75 242.0"
    sr = calibration(alpha=1.0, dist=np.array([-0.1, 0, 0, 0, 0]))
    assert sr.colmap(camera_id=3) == "3 SIMPLE_RADIAL 640 480 800.0 320.75 242.0 -0.1"
    assert calibration(dist=np.array([-0.2, 0.1, 0, 0, 0.01])).colmap().split()[1] == "FULL_OPENCV"


def test_json_has_the_fixed_names_and_no_nan():
    import json

    c = calibration(view_rms=np.array([0.2, np.nan]))
    d = json.loads(c.to_json())
    for key in (
        "K",
        "f",
        "alpha",
        "principal_point",
        "dist",
        "rms",
        "std",
        "covariance",
        "flagged_views",
        "warnings",
        "views",
    ):
        assert key in d
    assert d["views"][1]["rms"] is None and d["dist"] == c.dist.tolist()


def test_detection_on_the_shipped_photos():
    pytest.importorskip("cv2")
    photos = sorted(EXAMPLES.glob("chessboard/left0[1-3].jpg"))
    assert len(photos) == 3
    d = detect(photos, "6x5", method="classic")
    assert d.failed == [] and d.image_size == (640, 480)
    _, _, imgs, _ = read_corners_json(DATA / "corners.json")
    ref = dict(zip(read_corners_json(DATA / "corners.json")[0], imgs))
    for name, q in d.image_points.items():
        diff = min(np.abs(q - ref[name]).max(), np.abs(q[::-1] - ref[name]).max())
        assert diff < 1.0, (name, diff)
    assert np.array_equal(d.object_points, board_points((6, 5)))
    # A pattern that matches nothing and a file that is not an image are listed, not fatal.
    none = detect(photos[:1], (7, 7))
    assert none.image_points == {} and "no 7x7 chessboard found" in none.failed[0][1]


def test_unreadable_images_are_listed(tmp_path):
    pytest.importorskip("cv2")
    bad = tmp_path / "broken.jpg"
    bad.write_bytes(b"not a jpeg")
    d = detect([bad, EXAMPLES / "chessboard" / "left01.jpg"], "6x5")
    assert d.failed == [("broken.jpg", "could not be read as an image")]
    assert list(d.image_points) == ["left01.jpg"]


def test_missing_opencv_gives_a_clear_message(monkeypatch):
    monkeypatch.setitem(sys.modules, "cv2", None)
    with pytest.raises(ModuleNotFoundError, match=r'pip install "planecam\[detect\]"'):
        detect(EXAMPLES / "chessboard", "6x5")


def test_pattern_parsing():
    assert parse_pattern("6x5") == (6, 5)
    with pytest.raises(pc.InvalidInputError, match="COLSxROWS"):
        parse_pattern("six by five")
    assert board_points((3, 2), 2.0, "circles").tolist() == [
        [0, 0],
        [4, 0],
        [8, 0],
        [2, 2],
        [6, 2],
        [10, 2],
    ]


def test_coverage_grid_and_report_figure(tmp_path):
    full = np.array([[-0.5, -0.5], [639.5, -0.5], [639.5, 479.5], [-0.5, 479.5]])
    left = full * [0.5, 1] + [-0.25, 0]
    g = coverage_grid([full, left], (640, 480), cells=(4, 2))
    assert g.tolist() == [[2, 2, 1, 1], [2, 2, 1, 1]]
    c = calibration(
        residuals=[np.full((4, 2), 0.1), np.full((4, 2), -0.2)],
        flagged_views=[1],
        flagged_points=[(1, 2)],
    )
    report_figure(c, [full, left], tmp_path / "report.png")
    assert (tmp_path / "report.png").stat().st_size > 10_000


def test_cross_validation_of_an_honest_calibrator_covers_95_percent():
    """A calibrator whose values scatter by exactly the std it reports: |z| <= 2 in about
    95 % of the splits, median |z| about 0.67."""
    rng = np.random.default_rng(7)
    views = [(None, None)] * 16

    def honest(vs, size, **_):
        s = 5.0 / math.sqrt(len(vs))
        return SimpleNamespace(
            f=800 + rng.normal(0, s),
            principal_point=(320 + rng.normal(0, s), 240 + rng.normal(0, s)),
            std={"f": s, "cx": s, "cy": s},
        )

    cv = cross_validate(views, SIZE, sizes=(3, 5, 8), splits=400, calibrate=honest)
    within = cv.fraction_within(2.0)
    assert all(0.93 < within[p] < 0.97 for p in ("f", "cx", "cy")), within
    assert all(0.6 < m < 0.75 for m in cv.median_abs().values())
    assert len(cv.size) == 1200 and "| pooled | 1200 |" in cv.table()


def test_splits_are_disjoint_and_sized():
    rng = np.random.default_rng(0)
    for a, b in split_indices(18, 8, 50, rng):
        assert len(a) == len(b) == 8 and not set(a) & set(b)
    with pytest.raises(pc.InvalidInputError, match="at least 20 views"):
        split_indices(18, 10, 1, rng)


def test_circle_grid_detection_on_a_drawn_grid(tmp_path):
    cv2 = pytest.importorskip("cv2")
    pts = board_points((4, 11), 20.0, "circles") + [60, 40]
    img = np.full((480, 640), 255, np.uint8)
    for x, y in pts:
        cv2.circle(img, (round(x), round(y)), 7, 0, -1)
    cv2.imwrite(str(tmp_path / "grid.png"), img)
    d = detect(tmp_path, (4, 11), kind="circles", square=20.0)
    assert d.failed == [] and d.image_size == (640, 480)
    # The centres, in the order of the object points.
    assert np.abs(d.image_points["grid.png"] - pts).max() < 0.05
    assert np.array_equal(d.object_points, board_points((4, 11), 20.0, "circles"))
