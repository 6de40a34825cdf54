"""planecam.estimate_robust_batch (issue 19): estimate_robust over many frames, each frame's
result the single call's bit for bit on any number of threads (frames of points with
outliers, broadcast frames with a mislabelled line and a moved circle, bad frames in between),
the options shared, the GIL released, and the errors of bad input."""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
import planecam as pc
import pytest
from test_robust import PP, scene

SIZE = (1280, 720)


def mislabelled(
    o: pc.pitch.PitchObservations, rng: np.random.Generator
) -> tuple[dict[str, Any], int]:
    """A broadcast frame as estimate_robust takes it (image_size included), one plane line
    given another's segment and the first circle, where there is one, moved 11 m (as
    tests/test_robust_lines.py); and the index of the wrong line."""
    kw = {k: v for k, v in o.estimate_kwargs().items() if v is not None}
    lines = list(kw["lines"])
    plane = [i for i, (seg, _) in enumerate(lines) if np.shape(seg) == (2, 2)]
    i, j = rng.choice(plane, 2, replace=False)
    lines[i] = (lines[j][0], lines[i][1])
    kw["lines"] = lines
    if kw.get("circles"):
        circles = list(kw["circles"])
        centre, radius, pixels = circles[0]
        circles[0] = (np.asarray(centre) + [11.0, 0.0], radius, pixels)
        kw["circles"] = circles
    return kw, int(i)


@pytest.fixture(scope="module")
def pitch() -> tuple[list[dict[str, Any]], list[int]]:
    """50 broadcast frames (1 px noise) with 7 or more plane lines, each with a wrong line;
    the wrong lines' indices."""
    rng = np.random.default_rng(19)
    frames, wrong = [], []
    for o in pc.simulate_pitch_frames(0, 200, image_size=SIZE):
        lines = o.estimate_kwargs()["lines"] or []
        if sum(np.shape(seg) == (2, 2) for seg, _ in lines) >= 7:
            frame, i = mislabelled(o, rng)
            frames.append(frame)
            wrong.append(i)
        if len(frames) == 50:
            return frames, wrong
    raise AssertionError("too few frames with 7 plane lines")


@pytest.fixture(scope="module")
def pitch_frames(pitch) -> list[dict[str, Any]]:
    frames: list[dict[str, Any]] = pitch[0]
    return frames


@pytest.fixture(scope="module")
def point_frames() -> list[dict[str, Any]]:
    """20 views of 60 plane points, 30 % of their pixels outliers, 0.5 px noise on the rest."""
    frames = []
    for seed in range(20):
        s = scene(900 + seed, 60, 0.3, 0.5)
        frames.append({"object_points": s["obj"], "image_points": s["img"], "truth": s["truth"]})
    return frames


def points_only(frame: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in frame.items() if k != "truth"}


def single(frame: dict[str, Any], **options: Any) -> pc.RobustEstimate | pc.PlanecamError:
    try:
        return pc.estimate_robust(**{**options, **frame})  # a frame's image_size is the batch's
    except pc.PlanecamError as e:
        return e


STATUS_OF = {
    pc.InvalidInputError: "invalid_input",
    pc.InvalidTypeError: "invalid_input",
    pc.NoModelError: "invalid_input",
    pc.DegenerateError: "degenerate",
    pc.NoRealSolutionError: "no_real_solution",
}


def assert_frames_equal_single(
    r: pc.RobustEstimateBatch, frames: list[dict[str, Any]], **options: Any
) -> int:
    """Every frame of `r` equals the single estimate_robust call bit for bit; the number
    failed."""
    failed = 0
    for i, frame in enumerate(frames):
        e = single(frame, **options)
        if isinstance(e, pc.PlanecamError):
            failed += 1
            assert r.status[i] == STATUS_OF[type(e)], (i, r.status[i], e)
            assert r.message[i] == str(e) and not r.ok[i]
            assert np.isnan(r.f[i]) and np.isnan(r.K[i]).all() and np.isnan(r.std["f"][i])
            assert r.n_inliers[i] == -1 and r.iterations[i] == -1
            with pytest.raises(type(e)) as raised:
                r.frame(i)
            assert str(raised.value) == str(e) and raised.value.argument == e.argument
            continue
        assert r.status[i] == "ok" and r.message[i] == "" and r.ok[i], (i, r.message[i])
        assert r.f[i] == e.f and r.alpha[i] == e.alpha and r.rms[i] == e.reprojection_error
        for name, column, value in [
            ("K", r.K, e.K), ("R", r.R, e.R), ("t", r.t, e.t), ("rvecs", r.rvecs, e.rvec),
            ("dist", r.dist, e.dist), ("principal_point", r.principal_point, e.principal_point),
        ]:  # fmt: skip
            np.testing.assert_array_equal(column[i], value, err_msg=f"{name} of frame {i}")
        assert r.pixel_sigma[i] == e.pixel_sigma or np.isnan(e.pixel_sigma)
        assert r.converged[i] == e.converged and r.iterations[i] == e.refine_iterations
        assert r.n_inliers[i] == e.n_inliers
        assert {k: v[i] for k, v in r.std.items()} == pytest.approx(
            e.std, rel=0, abs=0, nan_ok=True
        )
        full = r.frame(i)
        assert type(full) is pc.RobustEstimate and repr(full) == repr(e)
        np.testing.assert_array_equal(full.covariance, e.covariance)
        for mask in ("inliers", "inlier_lines", "inlier_circles", "inlier_off_plane"):
            np.testing.assert_array_equal(getattr(full, mask), getattr(e, mask), err_msg=mask)
        assert full.samples == e.samples and full.rejections == e.rejections
        assert full.local_optimizations == e.local_optimizations and full.f_range == e.f_range
        assert full.warnings == e.warnings
    return failed


@pytest.fixture(scope="module")
def mixed(pitch_frames, point_frames) -> list[dict[str, Any]]:
    """The broadcast frames with a frame of points after every fifth (with the batch's
    image_size, as the broadcast frames carry theirs), and bad frames in between."""
    frames: list[dict[str, Any]] = []
    for i, f in enumerate(pitch_frames):
        frames.append(f)
        if i % 5 == 0:
            frames.append(points_only(point_frames[i // 5]))
    lines = pitch_frames[0]["lines"]
    seg, px = lines[0]
    bad: list[dict[str, Any]] = [
        {"lines": [(seg, px[:1])] + lines[1:]},  # a line with one pixel
        {"lines": lines[:2]},  # two lines: too few
        {"object_points": np.zeros((6, 2))},  # image_points missing
        {},  # nothing observed
        {"object_points": np.zeros((8, 2)), "image_points": np.zeros((8, 2))},  # no model
        # 300 px of noise: nothing has 8 inliers within 3 px.
        {"object_points": point_frames[0]["object_points"],
         "image_points": np.random.default_rng(3).uniform(0, 1000, (60, 2))},
    ]  # fmt: skip
    for k, b in enumerate(bad):
        frames.insert(3 + 9 * k, b)
    return frames


def test_every_frame_equals_estimate_robust_on_1_2_and_all_threads(mixed) -> None:
    t = len(mixed)
    assert t == 50 + 10 + 6
    runs = {n: pc.estimate_robust_batch(mixed, image_size=SIZE, threads=n) for n in (1, 2, None)}
    for threads, r in runs.items():
        assert len(r) == t and r.f.shape == r.n_inliers.shape == r.status.shape == (t,)
        assert r.K.shape == r.R.shape == (t, 3, 3) and r.dist.shape == (t, 5)
        assert r.n_inliers.dtype == np.int64
        failed = assert_frames_equal_single(r, mixed, image_size=SIZE)
        assert failed == 6, threads
    one = runs[1]
    assert set(one.status) == {"ok", "invalid_input"}
    assert "lines[0]" in one.message[3] and "image_points" in one.message[3 + 2 * 9]
    for k in (4, 5):
        assert one.message[3 + k * 9].startswith("no model found"), one.message[3 + k * 9]
        with pytest.raises(pc.NoModelError) as e:
            one.frame(3 + k * 9)
        assert e.value.best_inliers < e.value.min_inliers == 8


def test_the_outliers_are_found(pitch, point_frames) -> None:
    """The batch is the single call, so it finds what the single call finds: the wrong line
    and the moved circle of each broadcast frame (measured: in all 50 frames, no correct line
    called an outlier; 96 % asked), the outlying pixels of the views of points (measured: all
    360 outliers and all 840 inliers told apart)."""
    pitch_frames, wrong = pitch
    r = pc.estimate_robust_batch(pitch_frames, image_size=SIZE, seed=2)
    assert r.ok.all()
    found = false_outliers = 0
    for i, frame in enumerate(pitch_frames):
        full = r.frame(i)
        circle_found = not frame.get("circles") or not full.inlier_circles[0]
        found += (not full.inlier_lines[wrong[i]]) and circle_found
        false_outliers += int((~np.delete(full.inlier_lines, wrong[i])).sum())
    assert found >= 48 and false_outliers <= 5, (found, false_outliers)
    frames = [points_only(f) for f in point_frames]
    p = pc.estimate_robust_batch(frames, principal_point=PP)
    assert p.ok.all()
    tp = fp = fn = 0
    for i, f in enumerate(point_frames):
        got, truth = p.frame(i).inliers, f["truth"]
        tp += int((got & truth).sum())
        fp += int((got & ~truth).sum())
        fn += int((~got & truth).sum())
    assert (tp, fp, fn) == (840, 0, 0)
    assert (p.n_inliers == 42).all()


def test_the_options_reach_every_frame(mixed, point_frames) -> None:
    frames = mixed[:14]
    options: dict[str, Any] = {
        "seed": 7, "threshold": 2.5, "alpha": "free", "min_inliers": 6, "max_iterations": 500,
        "refine_iterations": 5, "local_optimization": False, "confidence": 0.99,
    }  # fmt: skip
    r = pc.estimate_robust_batch(frames, image_size=SIZE, **options)
    assert assert_frames_equal_single(r, frames, image_size=SIZE, **options) >= 1
    default = pc.estimate_robust_batch(frames, image_size=SIZE)
    assert (r.f[r.ok & default.ok] != default.f[r.ok & default.ok]).any()
    # Known principal point, alpha fixed, f_range and alpha_range, sigma.
    points = [points_only(f) for f in point_frames[:6]]
    known: dict[str, Any] = {
        "alpha": 1.05, "f_range": (500.0, 3000.0), "alpha_range": (0.8, 1.3), "sigma": 0.5,
    }  # fmt: skip
    k = pc.estimate_robust_batch(points, principal_point=PP, **known)
    assert_frames_equal_single(k, points, principal_point=PP, **known)
    assert (k.alpha == 1.05).all()
    # min_inliers above a frame's elements: that frame's error, as the single call's.
    small = [
        points_only(point_frames[0]),
        {k: v[:20] for k, v in points_only(point_frames[1]).items()},
    ]
    m = pc.estimate_robust_batch(small, principal_point=PP, min_inliers=30)
    assert assert_frames_equal_single(m, small, principal_point=PP, min_inliers=30) == 1
    assert m.ok[0] and m.status[1] == "invalid_input" and "min_inliers" in m.message[1]


def test_frames_may_carry_the_batchs_image_size(pitch_frames) -> None:
    frames = pitch_frames[:4]
    with_size = [dict(f, image_size=SIZE) for f in frames]
    with_size[1]["image_size"] = np.array(SIZE, float)
    with_size[2]["image_size"] = None
    a = pc.estimate_robust_batch(with_size, image_size=SIZE)
    b = pc.estimate_robust_batch(frames, image_size=SIZE)
    np.testing.assert_array_equal(a.f, b.f)
    np.testing.assert_array_equal(a.R, b.R)
    for size in ((1920, 1080), "big", (1280,)):
        with pytest.raises(pc.InvalidInputError, match=r"frames\[0\]: has image_size") as e:
            pc.estimate_robust_batch([dict(frames[0], image_size=size)], image_size=SIZE)
        assert e.value.argument == "frames"
    with pytest.raises(pc.InvalidInputError, match=r"not the batch's image_size None"):
        pc.estimate_robust_batch([dict(frames[0], image_size=SIZE)], principal_point=(640, 360))


@pytest.mark.parametrize(
    ("frames", "match"),
    [
        ([], "frames is empty"),
        ({"lines": []}, "frames must be a list"),
        ("frames", "frames must be a list"),
        (None, "frames must be a list"),
        ([{"lines": []}, [1, 2]], r"frames\[1\]: must be a dict of what estimate_robust takes"),
        ([{"lines": []}, {"lines": [], "scores": np.ones(3)}],
         r"frames\[1\]: has the key 'scores', which estimate_robust_batch does not take"),
        ([{"object_point": np.zeros((4, 2))}], r"frames\[0\]: has the key 'object_point'"),
        ([{"lines": [], "seed": 3}], r"frames\[0\]: has the key 'seed'"),
    ],
)  # fmt: skip
def test_what_is_not_a_list_of_frame_dicts_raises_for_the_batch(frames, match) -> None:
    with pytest.raises(pc.InvalidInputError, match=match) as e:
        pc.estimate_robust_batch(frames, image_size=SIZE)
    assert e.value.argument == "frames"


@pytest.mark.parametrize(
    ("options", "argument", "error"),
    [
        ({"threads": 0}, "threads", pc.InvalidInputError),
        ({"threads": 1.5}, "threads", pc.InvalidTypeError),
        ({"threshold": "3"}, "threshold", pc.InvalidTypeError),
        ({"threshold": -1.0}, "threshold", pc.InvalidInputError),
        ({"confidence": 1.5}, "confidence", pc.InvalidInputError),
        ({"max_iterations": 0}, "max_iterations", pc.InvalidInputError),
        ({"seed": 2**64}, "seed", pc.InvalidInputError),
        ({"min_inliers": 3}, "min_inliers", pc.InvalidInputError),
        ({"alpha": "square"}, "alpha", pc.InvalidInputError),
        ({"f_range": (10.0,)}, "f_range", pc.InvalidInputError),
        ({"local_optimization": 1}, "local_optimization", pc.InvalidTypeError),
        ({"refine_iterations": -1}, "refine_iterations", pc.InvalidInputError),
        ({"degeneracy_tol": None}, "degeneracy_tol", pc.InvalidTypeError),
        ({"image_size": (np.nan, 720)}, "image_size", pc.InvalidInputError),
        ({"image_size": None}, "principal_point", pc.InvalidInputError),
    ],
)
def test_bad_options_raise_for_the_batch_as_for_the_single_call(
    mixed, options, argument, error
) -> None:
    kwargs = {"image_size": SIZE, **options}
    with pytest.raises(error) as e:
        pc.estimate_robust_batch(mixed[:3], **kwargs)
    assert e.value.argument == argument
    if argument == "threads":
        return
    with pytest.raises(error) as single_error:
        pc.estimate_robust(**{**mixed[0], **kwargs})
    assert str(e.value) == str(single_error.value)


def test_scores_are_not_an_option(mixed) -> None:
    with pytest.raises(TypeError, match="scores"):
        pc.estimate_robust_batch(mixed[:2], image_size=SIZE, scores=np.ones(3))  # type: ignore[call-arg]
    assert pc.estimate_robust_batch.__doc__ and "scores" in pc.estimate_robust_batch.__doc__


def test_frame_index(mixed) -> None:
    r = pc.estimate_robust_batch(mixed[:3], image_size=SIZE)
    assert r.frame(-3).f == r.f[0] and r.frame(np.int64(1)).n_inliers == r.n_inliers[1]
    for bad in (3, -4, 1.0, True):
        with pytest.raises(IndexError):
            r.frame(bad)  # type: ignore[arg-type]


def test_the_gil_is_released_while_solving(pitch_frames) -> None:
    """Another Python thread runs while the frames are solved (the GIL is released)."""
    ticks = 0
    stop = threading.Event()

    def count() -> None:
        nonlocal ticks
        while not stop.is_set():
            ticks += 1

    frames = pitch_frames * 2
    pc.estimate_robust_batch(frames[:5], image_size=SIZE, threads=1)  # warm up
    thread = threading.Thread(target=count)
    thread.start()
    try:
        before = ticks
        pc.estimate_robust_batch(frames, image_size=SIZE, threads=1)
        during = ticks - before
    finally:
        stop.set()
        thread.join()
    # Holding the GIL, the batch would let the counter run only at the interpreter's switch
    # interval (5 ms) at best; released, it counts all along.
    assert during > 10_000


def test_ctrl_c_stops_the_batch_between_frames() -> None:
    """Pure outliers, 10^6 samples per frame: about 0.1 s a frame, some 20 s for the 200
    frames uninterrupted; on one thread Ctrl-C is asked after every frame."""
    import _thread
    import time

    rng = np.random.default_rng(2)
    frames = [
        {
            "object_points": rng.uniform(-1, 1, (200, 2)),
            "image_points": rng.uniform(0, 511, (200, 2)),
        }
        for _ in range(200)
    ]
    start = time.monotonic()
    timer = threading.Timer(0.2, _thread.interrupt_main)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            pc.estimate_robust_batch(
                frames, principal_point=PP, max_iterations=1_000_000, threads=1
            )
    finally:
        timer.cancel()
    assert time.monotonic() - start < 5.0
