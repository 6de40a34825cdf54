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
