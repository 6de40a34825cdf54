"""solve_p4p_batch: shapes, shared and per-problem inputs, status codes, and equality with
solve_p4p row by row."""

from __future__ import annotations

import numpy as np
import planecam as pc
import pytest
from conftest import random_scene


def batch(rng: np.random.Generator, b: int, n: int = 4):
    scenes = [random_scene(rng, n=n) for _ in range(b)]
    obj = np.stack([s.obj for s in scenes])
    img = np.stack([s.img for s in scenes])
    pp = np.array([s.pp for s in scenes])
    return scenes, obj, img, pp


def assert_rows_equal_single(r: pc.BatchResult, obj, img, pp, rows) -> None:
    for i in rows:
        o = obj if obj.ndim == 2 else obj[i]
        p = pp if pp.ndim == 1 else pp[i]
        try:
            s = pc.solve_p4p(o, img[i], principal_point=p)
        except pc.PlanecamError:
            assert not r.ok[i]
            continue
        assert r.status[i] == pc.Status.OK
        assert r.f[i] == s.f and r.alpha[i] == s.alpha
        np.testing.assert_array_equal(r.R[i], s.R)
        np.testing.assert_array_equal(r.t[i], s.t)
        assert r.reprojection_error[i] == s.reprojection_error
        assert r.conditioning[i] == s.conditioning


def test_shapes_and_bitwise_equality_with_single_solves(rng):
    scenes, obj, img, pp = batch(rng, 50)
    r = pc.solve_p4p_batch(obj, img, pp)
    assert len(r) == 50
    assert r.f.shape == r.alpha.shape == r.ok.shape == r.status.shape == (50,)
    assert r.R.shape == (50, 3, 3) and r.t.shape == (50, 3)
    assert r.f.dtype == np.float64 and r.status.dtype == np.int8 and r.ok.dtype == np.bool_
    assert r.ok.all()
    assert_rows_equal_single(r, obj, img, pp, range(50))
    f_true = np.array([s.f for s in scenes])
    assert np.max(np.abs(r.f - f_true) / f_true) < 1e-9


def test_more_points_and_3d_object_points(rng):
    _, obj, img, pp = batch(rng, 10, n=7)
    r = pc.solve_p4p_batch(obj, img, pp)
    assert_rows_equal_single(r, obj, img, pp, range(10))
    frame = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    obj3 = np.concatenate([obj, np.zeros((10, 7, 1))], axis=2) @ frame.T + [1.0, -2.0, 3.0]
    r3 = pc.solve_p4p_batch(obj3, img, pp)
    assert_rows_equal_single(r3, obj3, img, pp, range(10))
    np.testing.assert_allclose(r3.f, r.f, rtol=1e-9)


def test_shared_object_points_and_principal_point(rng):
    s = random_scene(rng, pp=(320.0, 240.0))
    noisy = s.img + rng.normal(scale=0.3, size=(8, 4, 2))
    r = pc.solve_p4p_batch(s.obj, noisy, (320.0, 240.0))
    assert r.f.shape == (8,)
    assert_rows_equal_single(r, s.obj, noisy, np.array([320.0, 240.0]), range(8))
    # The same problems spelled per row give the same numbers.
    per_row = pc.solve_p4p_batch(
        np.broadcast_to(s.obj, (8, 4, 2)), noisy, np.tile([320.0, 240.0], (8, 1))
    )
    np.testing.assert_array_equal(per_row.status, r.status)
    np.testing.assert_array_equal(per_row.f, r.f)


def test_lists_float32_and_strided_views_are_accepted(rng):
    _, obj, img, pp = batch(rng, 6)
    ref = pc.solve_p4p_batch(obj, img, pp)
    wide = np.zeros((6, 4, 4))
    wide[:, :, ::2] = img
    strided = pc.solve_p4p_batch(obj.tolist(), wide[:, :, ::2], list(map(tuple, pp)))
    np.testing.assert_array_equal(strided.f, ref.f)
    single = pc.solve_p4p_batch(obj.astype(np.float32), img, pp)
    assert single.ok.all()


def test_bad_rows_get_a_status_and_nan_never_an_exception(rng):
    _, obj, img, pp = batch(rng, 5)
    img[1, 2, 0] = np.nan  # invalid input
    obj[2, 3] = obj[2, 1]  # repeated point
    obj[3] = [[0, 0], [1, 0], [1, 1], [0, 1]]  # fronto-parallel square
    img[3] = 100 + 50 * obj[3]
    img[4] = img[4][::-1]  # points in the wrong order (or no real solution)
    r = pc.solve_p4p_batch(obj, img, pp)
    assert r.status[0] == pc.Status.OK
    assert r.status[1] == pc.Status.INVALID_INPUT
    assert r.status[2] == pc.Status.DEGENERATE
    assert r.status[3] == pc.Status.DEGENERATE
    assert r.status[4] != pc.Status.OK
    np.testing.assert_array_equal(r.ok, r.status == 0)
    for i in range(1, 5):
        assert np.isnan(r.f[i]) and np.isnan(r.alpha[i])
        assert np.isnan(r.R[i]).all() and np.isnan(r.t[i]).all()
        assert np.isnan(r.reprojection_error[i]) and np.isnan(r.conditioning[i])
    assert np.isfinite(r.R[0]).all()
    # The codes match the exceptions solve_p4p raises on the same rows.
    codes = {
        pc.InvalidInputError: pc.Status.INVALID_INPUT,
        pc.DegenerateError: pc.Status.DEGENERATE,
        pc.NoRealSolutionError: pc.Status.NO_REAL_SOLUTION,
    }
    for i in range(1, 5):
        with pytest.raises(pc.PlanecamError) as info:
            pc.solve_p4p(obj[i], img[i], principal_point=pp[i])
        assert r.status[i] == codes[type(info.value)]


def test_no_real_solution_is_reported(rng):
    # A weakly tilted view with noise: some rows have no real f (the paper's failure mode).
    s = random_scene(rng, tilt=(0.02, 0.05), pp=(320.0, 240.0))
    noisy = s.img + rng.normal(scale=2.0, size=(200, 4, 2))
    r = pc.solve_p4p_batch(s.obj, noisy, (320.0, 240.0))
    assert (r.status == pc.Status.NO_REAL_SOLUTION).any()
    assert_rows_equal_single(r, s.obj, noisy, np.array([320.0, 240.0]), range(20))


def test_status_values():
    assert [int(s) for s in pc.Status] == [0, 1, 2, 3]
    assert pc.Status(2) is pc.Status.DEGENERATE


@pytest.mark.parametrize(
    ("kwargs", "argument"),
    [
        ({"image_points": np.zeros((4, 2))}, "image_points"),
        ({"image_points": np.zeros((3, 4, 3))}, "image_points"),
        ({"object_points": np.zeros((3, 4, 4))}, "object_points"),
        ({"object_points": np.zeros((2, 4, 2))}, "object_points"),
        ({"object_points": np.zeros((5, 2))}, "image_points"),
        ({"principal_point": np.zeros(3)}, "principal_point"),
        ({"principal_point": np.zeros((2, 2))}, "principal_point"),
        ({"image_points": "abc"}, "image_points"),
    ],
)
def test_bad_whole_arrays_raise_naming_the_argument(kwargs, argument):
    args = {
        "object_points": np.zeros((4, 2)),
        "image_points": np.zeros((3, 4, 2)),
        "principal_point": (0.0, 0.0),
    }
    args.update(kwargs)
    with pytest.raises(pc.InvalidInputError) as info:
        pc.solve_p4p_batch(**args)
    assert info.value.argument == argument, str(info.value)


def test_bad_options_raise():
    with pytest.raises(pc.InvalidInputError, match="degeneracy_tol"):
        pc.solve_p4p_batch(np.zeros((4, 2)), np.zeros((1, 4, 2)), (0, 0), degeneracy_tol=-1)


def test_empty_batch(rng):
    r = pc.solve_p4p_batch(np.zeros((4, 2)), np.zeros((0, 4, 2)), (0, 0))
    assert len(r) == 0 and r.R.shape == (0, 3, 3)


def test_the_multithreaded_path_equals_the_single_threaded_one(rng):
    _, obj, img, pp = batch(rng, 64)
    reps = 160  # 10 240 problems: above the threshold (4096) of the parallel path
    big = pc.solve_p4p_batch(
        np.tile(obj, (reps, 1, 1)), np.tile(img, (reps, 1, 1)), np.tile(pp, (reps, 1))
    )
    small = pc.solve_p4p_batch(obj, img, pp)
    for name in ("f", "alpha", "R", "t", "status"):
        got = getattr(big, name).reshape(reps, 64, -1)
        np.testing.assert_array_equal(
            got, np.broadcast_to(getattr(small, name).reshape(1, 64, -1), got.shape)
        )
    assert_rows_equal_single(
        big,
        np.tile(obj, (reps, 1, 1)),
        np.tile(img, (reps, 1, 1)),
        np.tile(pp, (reps, 1)),
        range(0, 64 * reps, 997),
    )


# ---------------------------------------------------------------------------------------------
# estimate_batch: estimate over many frames, frame by frame equal to the single call.

FRAME_KEYS = ("object_points", "image_points", "lines", "circles", "off_plane")
SIZE = (1280, 720)


def frame_dict(obs: pc.pitch.PitchObservations) -> dict[str, object]:
    """A pitch frame as estimate_batch takes it (the observation arguments of estimate)."""
    kwargs = obs.estimate_kwargs()
    return {k: kwargs[k] for k in FRAME_KEYS if kwargs[k] is not None}


@pytest.fixture(scope="module")
def mixed_frames() -> list[dict[str, object]]:
    """200 simulated broadcast frames of lines and circles, 40 of keypoints, and bad frames
    of several kinds in between."""
    pitch = [frame_dict(o) for o in pc.simulate_pitch_frames(5, 200, image_size=SIZE)]
    points = [
        {"object_points": f.object_points, "image_points": f.image_points}
        for f in pc.simulate_broadcast(6, 40, image_size=SIZE)
    ]
    frames: list[dict[str, object]] = []
    for i, f in enumerate(pitch):
        frames.append(f)
        if i % 5 == 0:
            frames.append(points[i // 5])
    lines = pitch[0]["lines"]
    assert isinstance(lines, list)
    seg, px = lines[0]
    bad: list[dict[str, object]] = [
        {"lines": [(seg, np.where(np.arange(px.size).reshape(px.shape) == 3, np.nan, px))]
         + lines[1:]},  # NaN pixel
        {"lines": [(seg, px[:1])] + lines[1:]},  # a line with one pixel
        {"lines": lines[:2]},  # two lines: too few for a homography
        {"lines": [(seg, px.ravel())] + lines[1:]},  # pixels of the wrong shape
        {"object_points": points[0]["object_points"]},  # image_points missing
        {},  # nothing observed
        {"object_points": np.zeros((4, 2)), "image_points": np.zeros((4, 2))},  # repeated
        {"lines": [(np.zeros((2, 2)), px)] + lines[1:]},  # zero-length segment
    ]  # fmt: skip
    for k, b in enumerate(bad):
        frames.insert(7 + 23 * k, b)
    return frames


def single(frame: dict[str, object], **options: object) -> pc.Estimate | pc.PlanecamError:
    try:
        return pc.estimate(**frame, image_size=SIZE, **options)  # type: ignore[arg-type]
    except pc.PlanecamError as e:
        return e


STATUS_OF = {
    pc.InvalidInputError: "invalid_input",
    pc.InvalidTypeError: "invalid_input",
    pc.DegenerateError: "degenerate",
    pc.NoRealSolutionError: "no_real_solution",
}


def assert_frames_equal_single(r: pc.EstimateBatch, frames, **options) -> int:
    """Every frame of `r` equals the single estimate call bit for bit; the number failed."""
    failed = 0
    for i, frame in enumerate(frames):
        e = single(frame, **options)
        if isinstance(e, pc.PlanecamError):
            failed += 1
            assert r.status[i] == STATUS_OF[type(e)], (i, r.status[i], e)
            assert r.message[i] == str(e) and not r.ok[i]
            assert np.isnan(r.f[i]) and np.isnan(r.K[i]).all() and np.isnan(r.std["f"][i])
            with pytest.raises(type(e)) as raised:
                r.frame(i)
            assert str(raised.value) == str(e)
            continue
        assert r.status[i] == "ok" and r.message[i] == "" and r.ok[i], (i, r.message[i])
        assert r.f[i] == e.f and r.alpha[i] == e.alpha and r.rms[i] == e.reprojection_error
        for name, column, value in [
            ("K", r.K, e.K), ("R", r.R, e.R), ("t", r.t, e.t), ("rvecs", r.rvecs, e.rvec),
            ("dist", r.dist, e.dist), ("principal_point", r.principal_point, e.principal_point),
        ]:  # fmt: skip
            np.testing.assert_array_equal(column[i], value, err_msg=f"{name} of frame {i}")
        assert r.pixel_sigma[i] == e.pixel_sigma or np.isnan(e.pixel_sigma)
        assert r.converged[i] == e.converged and r.iterations[i] == e.iterations
        assert {k: v[i] for k, v in r.std.items()} == pytest.approx(
            e.std, rel=0, abs=0, nan_ok=True
        )
        full = r.frame(i)
        np.testing.assert_array_equal(full.covariance, e.covariance)
        assert full.element_residuals == e.element_residuals and full.warnings == e.warnings
    return failed


def test_estimate_batch_equals_estimate_frame_by_frame(mixed_frames) -> None:
    r = pc.estimate_batch(mixed_frames, image_size=SIZE)
    t = len(mixed_frames)
    assert len(r) == t == 248
    assert r.f.shape == r.rms.shape == r.ok.shape == r.status.shape == (t,)
    assert r.K.shape == r.R.shape == (t, 3, 3) and r.t.shape == r.rvecs.shape == (t, 3)
    assert r.dist.shape == (t, 5) and r.principal_point.shape == (t, 2)
    assert set(r.std) == set(pc.estimate(**mixed_frames[0], image_size=SIZE).std)
    failed = assert_frames_equal_single(r, mixed_frames)
    assert failed >= 8
    assert set(r.status) >= {"ok", "invalid_input", "degenerate"}
    # The bad frames inserted are listed with their reasons.
    assert "lines[0]" in r.message[7] and "image_points" in r.message[7 + 4 * 23]


def test_estimate_batch_is_the_same_on_any_number_of_threads(mixed_frames) -> None:
    frames = mixed_frames[:60]
    one = pc.estimate_batch(frames, image_size=SIZE, threads=1)
    for threads in (2, 3, None):
        r = pc.estimate_batch(frames, image_size=SIZE, threads=threads)
        np.testing.assert_array_equal(r.status, one.status)
        for name in ("f", "alpha", "K", "R", "t", "dist", "rms"):
            np.testing.assert_array_equal(getattr(r, name), getattr(one, name), err_msg=name)


def test_estimate_batch_passes_the_options_to_every_frame(mixed_frames) -> None:
    frames = mixed_frames[:12]
    options = {"alpha": "free", "distortion": "none", "max_iterations": 7}
    r = pc.estimate_batch(frames, image_size=SIZE, **options)  # type: ignore[arg-type]
    assert_frames_equal_single(r, frames, **options)
    known = pc.estimate_batch(frames, principal_point=(640.0, 360.0), alpha=1.0)
    assert (known.alpha[known.ok] == 1.0).all() and (known.principal_point[known.ok] == 640.0).any()
    for i, frame in enumerate(frames):
        try:
            e = pc.estimate(**frame, principal_point=(640.0, 360.0), alpha=1.0)  # type: ignore[arg-type]
        except pc.PlanecamError as err:
            assert not known.ok[i] and known.message[i] == str(err)
        else:
            assert known.f[i] == e.f and known.ok[i]


def test_estimate_batch_frames_given_as_points_only_and_3d_points(rng) -> None:
    scenes = [random_scene(rng, n=8) for _ in range(5)]
    frames = [{"object_points": s.obj, "image_points": s.img} for s in scenes]
    frame3 = np.c_[scenes[0].obj, np.zeros(8)] @ np.linalg.qr(rng.normal(size=(3, 3)))[0].T
    frames.append({"object_points": frame3, "image_points": scenes[0].img})
    r = pc.estimate_batch(frames, principal_point=scenes[0].pp)
    for i, frame in enumerate(frames):
        e = pc.estimate(**frame, principal_point=scenes[0].pp)  # type: ignore[arg-type]
        assert r.f[i] == e.f
        np.testing.assert_array_equal(r.R[i], e.R)
    assert r.frame(-1).plane_axes is not None


@pytest.mark.parametrize(
    ("frames", "match"),
    [
        ([], "frames is empty"),
        ({"lines": []}, "frames must be a list"),
        ("frames", "frames must be a list"),
        (3, "frames must be a list"),
        ([{"lines": []}, [1, 2]], r"frames\[1\]: must be a dict"),
        ([{"lines": []}, {"lines": [], "image_size": (3, 4)}],
         r"frames\[1\]: has the key 'image_size'"),
        ([{"object_point": np.zeros((4, 2))}], r"frames\[0\]: has the key 'object_point'"),
    ],
)  # fmt: skip
def test_estimate_batch_refuses_what_is_not_a_list_of_frame_dicts(frames, match) -> None:
    with pytest.raises(pc.InvalidInputError, match=match) as e:
        pc.estimate_batch(frames, image_size=SIZE)
    assert e.value.argument == "frames"


@pytest.mark.parametrize(
    ("options", "argument"),
    [
        ({"threads": 0}, "threads"),
        ({"threads": -2}, "threads"),
        ({"threads": 1.5}, "threads"),
        ({"threads": True}, "threads"),
        ({"alpha": "square"}, "alpha"),
        ({"max_iterations": -1}, "max_iterations"),
        ({"image_size": (np.nan, 720)}, "image_size"),
        ({"image_size": None}, "principal_point"),
    ],
)
def test_estimate_batch_bad_options_raise_for_the_batch(mixed_frames, options, argument) -> None:
    kwargs = {"image_size": SIZE, **options}
    with pytest.raises(pc.InvalidInputError) as e:
        pc.estimate_batch(mixed_frames[:3], **kwargs)  # type: ignore[arg-type]
    assert e.value.argument == argument


def test_estimate_batch_frame_index(mixed_frames) -> None:
    r = pc.estimate_batch(mixed_frames[:3], image_size=SIZE)
    assert r.frame(-3).f == r.f[0]
    for bad in (3, -4, 1.0, True):
        with pytest.raises(IndexError):
            r.frame(bad)  # type: ignore[arg-type]


def test_estimate_batch_releases_the_gil_while_solving(mixed_frames) -> None:
    """Another Python thread runs while the frames are solved (the GIL is released)."""
    import threading

    ticks = 0
    stop = threading.Event()

    def count() -> None:
        nonlocal ticks
        while not stop.is_set():
            ticks += 1

    frames = [f for f in mixed_frames[:120] if "lines" in f] * 2
    pc.estimate_batch(frames[:5], image_size=SIZE, threads=1)  # warm up
    thread = threading.Thread(target=count)
    thread.start()
    try:
        before = ticks
        pc.estimate_batch(frames, image_size=SIZE, threads=1)
        during = ticks - before
    finally:
        stop.set()
        thread.join()
    # Holding the GIL, the batch would let the counter run only at the interpreter's switch
    # interval (5 ms) at best; released, it counts all along.
    assert during > 10_000
