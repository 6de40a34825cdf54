"""The fuzzing harness of the Python API (hypothesis): every call returns a valid result
(finite numbers, R a rotation, the points in front of the camera, a finite reprojection error)
or raises a planecam exception (never InternalError, never another class), within a time
limit, over shapes, dtypes, memory layouts, magnitudes and option values.

The normal test run is small and derandomized (a fixed seed: the same examples every run).
The long run of the release checklist raises the example count and draws new examples:

    PLANECAM_FUZZ_EXAMPLES=5000 PLANECAM_FUZZ_RANDOM=1 python -m pytest tests/test_fuzz.py -q

The outcome counts (per function and class) are printed at the end of the pytest run.

The newer surfaces of issue 22 are here too: the corners reader and ``planecam calibrate``
(hostile JSON files), ``calibrate``, ``calibrate_start``, ``cross_validate``, the
``Calibration``'s formats and ``planecam.detect``'s pattern functions (hostile arguments), and
the ``planecam ui`` server under a fuzzing client on 127.0.0.1 (random request lines, headers
and bodies): every answer a well-formed HTTP response with a JSON body and a status below 500,
the server alive, and no traceback on its stderr.

Scale invariance (object units, pixel units) and origin invariance of the linear solver are
property tests here too.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import socket
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import Any, Callable

import numpy as np
import planecam as pc
import pytest
from conftest import random_scene, rodrigues, rotation_angle
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

EXAMPLES = int(os.environ.get("PLANECAM_FUZZ_EXAMPLES", "40"))
SETTINGS = settings(
    max_examples=EXAMPLES,
    derandomize=not os.environ.get("PLANECAM_FUZZ_RANDOM"),
    deadline=None,  # the time limit is TIME_LIMIT below, measured on the call alone
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
TIME_LIMIT = 10.0  # seconds per call: a hang detector, not a benchmark

# Outcomes by (function, class name); printed by the conftest's terminal summary.
OUTCOMES: Counter[tuple[str, str]] = Counter()

EXPECTED_ERRORS = (pc.InvalidInputError, pc.DegenerateError, pc.NoRealSolutionError)


def check_camera(r: Any, obj: np.ndarray, in_front: bool = True) -> None:
    """A valid camera result: finite, positive f and alpha, R a rotation, every object point in
    front of the camera, a finite reprojection error."""
    assert np.isfinite(r.f) and r.f > 0 and np.isfinite(r.alpha) and r.alpha > 0
    R, t = np.asarray(r.R), np.asarray(r.t)
    assert np.all(np.isfinite(R)) and np.all(np.isfinite(t))
    assert np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.linalg.det(R) > 0
    if in_front:
        X = np.c_[obj, np.zeros(len(obj))] if obj.shape[1] == 2 else obj
        assert np.all((X @ R.T + t)[:, 2] > 0), "a point behind the camera"
        assert np.isfinite(r.reprojection_error) and r.reprojection_error >= 0
    K = np.asarray(r.K)
    assert np.all(np.isfinite(K))


def call(name: str, fn: Callable[[], Any]) -> Any:
    """Runs one call; records and returns the result, or records an expected error. Anything
    else (InternalError, another exception class, a hang) fails the test."""
    start = time.monotonic()
    try:
        result = fn()
    except EXPECTED_ERRORS as e:
        assert not isinstance(e, pc.InternalError)
        assert str(e), "an error without a message"
        OUTCOMES[(name, type(e).__name__)] += 1
        result = None
    else:
        OUTCOMES[(name, "ok")] += 1
    elapsed = time.monotonic() - start
    assert elapsed < TIME_LIMIT, f"{name} took {elapsed:.1f} s"
    return result


# ---------------------------------------------------------------------------------------------
# Strategies: a well-posed scene, then hostile changes to it.

DTYPES = ["float64", "float32", "float16", "int64", "int32", "uint8", "complex", "object", "str"]
LAYOUTS = ["c", "fortran", "strided", "reversed", "list", "tuple", "readonly"]


@st.composite
def scenes(draw: st.DrawFn, min_points: int = 4, max_points: int = 12) -> Any:
    seed = draw(st.integers(0, 2**32 - 1))
    n = draw(st.integers(min_points, max_points))
    return random_scene(np.random.default_rng(seed), n)


def layout(a: np.ndarray, how: str) -> Any:
    if how == "fortran":
        return np.asfortranarray(a)
    if how == "strided":
        wide = np.zeros((a.shape[0] * 2, a.shape[1] * 3), a.dtype)
        wide[::2, ::3] = a
        return wide[::2, ::3]
    if how == "reversed":
        return a[::-1][::-1]
    if how == "list":
        return a.tolist()
    if how == "tuple":
        return tuple(map(tuple, a.tolist()))
    if how == "readonly":
        b = a.copy()
        b.flags.writeable = False
        return b
    return np.ascontiguousarray(a)


def cast(a: np.ndarray, dtype: str) -> np.ndarray:
    if dtype == "str":
        return a.astype(str)
    if dtype == "object":
        return a.astype(object)
    with np.errstate(all="ignore"):
        return a.astype(dtype)


@st.composite
def hostile(draw: st.DrawFn, a: np.ndarray, clean: bool) -> Any:
    """`a`, possibly changed: a poisoned value, a scale, a shift, a repeated or collinear
    point, a wrong shape, another dtype or layout; if `clean`, only changes that keep the
    problem well posed (a moderate scale, a layout, float32)."""
    a = np.array(a, dtype=float)
    changes = ["none", "value", "scale", "shift", "repeat", "collinear", "shape", "empty"]
    change = draw(st.sampled_from(["none", "scale"] if clean else changes))
    if change == "value":
        i, j = draw(st.integers(0, len(a) - 1)), draw(st.integers(0, a.shape[1] - 1))
        a[i, j] = draw(
            st.sampled_from(
                [np.nan, np.inf, -np.inf, 1e308, -1e308, 1e40, 5e-324, 0.0, -0.0, 1e-300]
            )
        )
    elif change == "scale":
        a = a * 10.0 ** draw(st.integers(-3, 3) if clean else st.integers(-200, 200))
    elif change == "shift":
        a = a + draw(st.floats(-1e12, 1e12, allow_nan=False))
    elif change == "repeat" and len(a) > 1:
        a[draw(st.integers(1, len(a) - 1))] = a[0]
    elif change == "collinear":
        a[:, -1] = a[:, 0] * draw(st.floats(-3, 3, allow_nan=False))
    elif change == "shape":
        shape = draw(st.sampled_from([(len(a),), (len(a), 1), (len(a), 4), (2, len(a), 2), (3,)]))
        a = np.resize(a, shape)
    elif change == "empty":
        a = a[: draw(st.integers(0, 3))]
    dtype = draw(st.sampled_from(DTYPES[:2] if clean else DTYPES))
    if a.ndim == 2:
        return layout(cast(a, dtype), draw(st.sampled_from(LAYOUTS))), change
    return cast(a, dtype), change


FLOAT_OPTION = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(2**70), 2**70),
    st.sampled_from([None, "1e-6", True, 1j, 10**400, np.float32(1e-3), np.array([1.0])]),
)


def option(clean: bool, valid: st.SearchStrategy[Any]) -> st.SearchStrategy[Any]:
    return valid if clean else st.one_of(valid, FLOAT_OPTION)


@st.composite
def tolerance_options(draw: st.DrawFn, clean: bool) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if draw(st.booleans()):
        out["degeneracy_tol"] = draw(option(clean, st.floats(0, 1e-3)))
    if draw(st.booleans()):
        out["planarity_tol"] = draw(option(clean, st.floats(1e-6, 1)))
    return out


@st.composite
def pixel_pairs(draw: st.DrawFn, pp: tuple[float, float], clean: bool) -> Any:
    valid = st.sampled_from([pp, list(pp), np.array(pp, dtype=np.float64)])
    if clean:
        return draw(valid)
    return draw(
        st.one_of(
            valid,
            st.just(list(pp)),
            st.just(np.array(pp, dtype=np.float32)),
            st.tuples(st.floats(), st.floats()),
            st.sampled_from([(1, 2, 3), "ab", None, (1j, 0), (10**400, 0), np.zeros((2, 1))]),
        )
    )


# ---------------------------------------------------------------------------------------------
# The harness.


@SETTINGS
@given(data=st.data(), scene=scenes(), clean=st.booleans())
def test_fuzz_solve_p4p_and_homography(data: st.DataObject, scene: Any, clean: bool) -> None:
    obj, _ = data.draw(hostile(scene.obj, clean))
    img, _ = data.draw(hostile(scene.img, clean))
    pp = data.draw(pixel_pairs(scene.pp, clean))
    opts = data.draw(tolerance_options(clean))
    r = call("solve_p4p", lambda: pc.solve_p4p(obj, img, principal_point=pp, **opts))
    if r is not None:
        check_camera(r, np.asarray(obj, dtype=float))
        assert 0 <= r.conditioning <= 1 and np.all(np.isfinite(r.H))
    h = call("homography", lambda: pc.homography(obj, img))
    if h is not None:
        assert h.shape == (3, 3) and np.all(np.isfinite(h))
        assert np.linalg.norm(h) == pytest.approx(1.0)


@SETTINGS
@given(data=st.data(), scene=scenes(), clean=st.booleans())
def test_fuzz_estimate(data: st.DataObject, scene: Any, clean: bool) -> None:
    noise = data.draw(st.sampled_from([0.0, 0.1, 1.0]))
    rng = np.random.default_rng(data.draw(st.integers(0, 1000)))
    img = scene.img + rng.normal(0, noise, scene.img.shape)
    fixes = [None, None, scene.alpha, 1.0] + ([] if clean else [1e300, -1.0, 0.0])
    fix = data.draw(st.sampled_from(fixes))
    obj = data.draw(hostile(scene.obj, clean))[0]
    img, _ = data.draw(hostile(img, clean))
    opts: dict[str, Any] = data.draw(tolerance_options(clean))
    if fix is not None:
        opts["fix_alpha"] = fix
    if data.draw(st.booleans()):
        opts["sigma"] = data.draw(option(clean, st.floats(0.01, 5)))
    if data.draw(st.booleans()):
        bad_iterations = st.sampled_from([-1, 10**12, 2.5, True])
        opts["max_iterations"] = data.draw(
            st.integers(0, 300) if clean else st.one_of(st.integers(0, 300), bad_iterations)
        )
    if data.draw(st.booleans()):
        flags = [True, False, np.bool_(True)] + ([] if clean else [1, None])
        opts["refine"] = data.draw(st.sampled_from(flags))
    # Beyond the paper's camera: distortion models and a principal point under a prior.
    if data.draw(st.booleans()):
        models: list[Any] = ["none", "auto", "k1", "k1k2", [0.01, 0, 0, 0, 0]]
        bad_models: list[Any] = ["k3", [0.1, 0.2], [np.nan, 0, 0, 0, 0], 3, [1j, 0, 0, 0, 0]]
        opts["distortion"] = data.draw(st.sampled_from(models + ([] if clean else bad_models)))
    if data.draw(st.booleans()):
        opts["principal_point_sigma"] = data.draw(option(clean, st.floats(0, 50)))
    if data.draw(st.booleans()):
        opts["distortion_sigma"] = data.draw(
            st.sampled_from([(0.25, 0.5), (0.1, 0.1)] + ([] if clean else [(0, 1), "ab", None]))
        )
    e = call("estimate", lambda: pc.estimate(obj, img, principal_point=scene.pp, **opts))
    if e is not None:
        check_camera(e, np.asarray(obj, dtype=float))
    if e is not None:
        c = np.asarray(e.covariance)
        assert c.ndim == 2 and c.shape[0] == c.shape[1]
        assert e.start in ("linear", "fixed_alpha", "fallback")


@SETTINGS
@given(data=st.data(), scene=scenes(), clean=st.booleans())
def test_fuzz_estimate_pose(data: st.DataObject, scene: Any, clean: bool) -> None:
    img, _ = data.draw(hostile(scene.img, clean))
    obj = data.draw(st.sampled_from(["centred", "shifted"]))
    obj = scene.obj if obj == "centred" else scene.obj + data.draw(st.floats(-1e6, 1e6))
    K = scene.K.copy()
    k_changes = ["none", "skew", "negative", "nan", "shape"]
    k_change = data.draw(st.sampled_from(["none"] if clean else k_changes))
    if k_change == "skew":
        K[0, 1] = 1.0
    elif k_change == "negative":
        K[1, 1] = -K[1, 1]
    elif k_change == "nan":
        K[0, 2] = np.nan
    elif k_change == "shape":
        K = K[:2]
    kwargs: dict[str, Any] = {}
    if data.draw(st.booleans()):
        kwargs["refine"] = data.draw(st.sampled_from([True, False] + ([] if clean else [0, "no"])))
    if data.draw(st.booleans()):
        iterations = [0, 1, 50] + ([] if clean else [-5, 10**6])
        kwargs["max_iterations"] = data.draw(st.sampled_from(iterations))
    e = call("estimate_pose", lambda: pc.estimate_pose(obj, img, K, **kwargs))
    if e is not None:
        check_camera(e, obj)
        assert e.start == "homography"


@SETTINGS
@given(data=st.data(), scene=scenes(max_points=8), b=st.integers(0, 6))
def test_fuzz_batch(data: st.DataObject, scene: Any, b: int) -> None:
    img = np.repeat(scene.img[None], b, axis=0)
    for i in range(b):
        change = data.draw(st.sampled_from(["none", "nan", "collinear", "huge", "repeat"]))
        if change == "nan":
            img[i, 0, 0] = np.nan
        elif change == "collinear":
            img[i, :, 1] = img[i, :, 0]
        elif change == "huge":
            img[i] *= 1e200
        elif change == "repeat":
            img[i, 1] = img[i, 0]
    dtype = data.draw(st.sampled_from(["float64", "float64", "float32", "complex", "int32"]))
    images = cast(img, dtype)
    opts = data.draw(tolerance_options(clean=data.draw(st.booleans())))
    r = call("solve_p4p_batch", lambda: pc.solve_p4p_batch(scene.obj, images, scene.pp, **opts))
    if r is None:
        return
    assert len(r) == b
    for i in range(b):
        if r.ok[i]:
            R = r.R[i]
            assert np.allclose(R.T @ R, np.eye(3), atol=1e-9) and r.f[i] > 0
            X = np.c_[scene.obj, np.zeros(len(scene.obj))]
            assert np.all((X @ R.T + r.t[i])[:, 2] > 0)
        else:
            assert np.isnan(r.f[i]) and r.status[i] in (1, 2, 3)


@SETTINGS
@given(
    seed=st.one_of(st.integers(0, 2**64 - 1), st.sampled_from([-1, 2**64, 1.5, "0", None])),
    trial=st.one_of(st.integers(0, 2**64 - 1), st.sampled_from([-1, 2**70, True])),
    level=st.one_of(st.floats(0, 10), st.floats(0, 10), FLOAT_OPTION),
    points=st.one_of(st.integers(4, 100), st.sampled_from([None, 0, 101, 2.0, 10**40])),
    noise=st.sampled_from(["uniform", "gaussian", None, "pink", 3]),
)
def test_fuzz_simulate(seed: Any, trial: Any, level: Any, points: Any, noise: Any) -> None:
    kwargs: dict[str, Any] = {"seed": seed, "trial": trial, "noise_level": level}
    kwargs["points"] = points
    if noise is not None:
        kwargs["noise"] = noise
    s = call("simulate", lambda: pc.simulate(**kwargs))
    if s is not None:
        r = call(
            "solve_p4p (simulated)",
            lambda: pc.solve_p4p(s["object_points"], s["image_points"], s["principal_point"]),
        )
        if r is not None:
            check_camera(r, s["object_points"])


# ---------------------------------------------------------------------------------------------
# Invariance properties (noise-free scenes, the linear solver and the 3-D path).


def same_camera(a: Any, b: Any, rtol: float = 1e-7) -> None:
    assert a.f == pytest.approx(b.f, rel=rtol)
    assert a.alpha == pytest.approx(b.alpha, rel=rtol)
    assert rotation_angle(a.R, b.R) < 10 * rtol


@SETTINGS
@given(scene=scenes(), k=st.integers(-80, 25))
def test_object_units_do_not_change_the_camera(scene: Any, k: int) -> None:
    """Object points in another unit (x 10^k): the same f, alpha and R, t in the new unit."""
    s = 10.0**k
    a = pc.solve_p4p(scene.obj, scene.img, scene.pp)
    b = pc.solve_p4p(scene.obj * s, scene.img, scene.pp)
    same_camera(a, b)
    np.testing.assert_allclose(b.t, a.t * s, rtol=1e-6, atol=1e-9 * s * np.linalg.norm(a.t))
    e = pc.estimate(scene.obj * s, scene.img, scene.pp)
    same_camera(e, a, rtol=1e-6)


@SETTINGS
@given(scene=scenes(), k=st.integers(-3, 6))
def test_pixel_units_scale_the_focal_length(scene: Any, k: int) -> None:
    """Pixels scaled by 10^k about the principal point: f x 10^k, the same alpha, R and t."""
    s = 10.0**k
    pp = np.array(scene.pp)
    a = pc.solve_p4p(scene.obj, scene.img, scene.pp)
    b = pc.solve_p4p(scene.obj, (scene.img - pp) * s + pp, scene.pp)
    assert b.f == pytest.approx(a.f * s, rel=1e-6)
    assert b.alpha == pytest.approx(a.alpha, rel=1e-6)
    assert rotation_angle(a.R, b.R) < 1e-6
    np.testing.assert_allclose(b.t, a.t, rtol=1e-6, atol=1e-9)


@SETTINGS
@given(
    scene=scenes(),
    shift=st.tuples(st.floats(-100, 100), st.floats(-100, 100)),
    three_d=st.booleans(),
)
def test_the_origin_of_the_object_coordinates_does_not_change_the_camera(
    scene: Any, shift: tuple[float, float], three_d: bool
) -> None:
    """solve_p4p with the object points shifted by d (up to 100 target sizes, 2-D or 3-D): the
    same f, alpha and R, and t - R d."""
    a = pc.solve_p4p(scene.obj, scene.img, scene.pp)
    if three_d:
        d = np.array([shift[0], shift[1], 0.5 * shift[0]])
        X = np.c_[scene.obj, np.zeros(len(scene.obj))]
        b = pc.solve_p4p(X + d, scene.img, scene.pp)
    else:
        d = np.array([shift[0], shift[1], 0.0])
        b = pc.solve_p4p(scene.obj + d[:2], scene.img, scene.pp)
    # A far origin costs digits to its own rounding (about |d| / target size of them).
    rtol = 1e-9 * (1 + np.abs(d).max())
    same_camera(a, b, rtol=rtol)
    scale = np.linalg.norm(a.t) + np.abs(d).max()
    np.testing.assert_allclose(b.t, a.t - a.R @ d, atol=rtol * scale)


# ---------------------------------------------------------------------------------------------
# The newer surfaces (issue 22): the corners reader and `planecam calibrate`, the calibration
# API, the page's server.

SMALL = settings(SETTINGS, max_examples=max(EXAMPLES // 2, 10))

JSON_VALUES = st.recursive(
    st.one_of(
        st.none(),
        st.booleans(),
        st.floats(allow_nan=False),
        st.integers(-(2**70), 2**70),
        st.sampled_from([10**400, -(10**400), 0, 1, 640, 480, "64", "", "\x00", "a\nb"]),
        st.text(max_size=8),
    ),
    lambda inner: st.one_of(
        st.lists(inner, max_size=5), st.dictionaries(st.text(max_size=6), inner, max_size=4)
    ),
    max_leaves=12,
)

BOARD = [[float(c), float(r)] for r in range(4) for c in range(5)]


def corners_document(rng: np.random.Generator, n_views: int) -> dict[str, Any]:
    """A valid corners file of ``n_views`` views of a 5 x 4 board by one camera (f = 500,
    512 x 512, square pixels), tilted 20 to 40 degrees, with 0.2 px of noise."""
    obj = np.array(BOARD) - [2, 1.5]
    X = np.c_[obj, np.zeros(len(obj))]
    K = np.array([[500.0, 0, 255.5], [0, 500.0, 255.5], [0, 0, 1]])
    views = {}
    for i in range(n_views):
        axis = rng.normal(size=3)
        R = rodrigues(axis / np.linalg.norm(axis) * np.radians(rng.uniform(20, 40)))
        t = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(10, 14)])
        x = (X @ R.T + t) @ K.T
        img = x[:, :2] / x[:, 2:] + rng.normal(0, 0.2, (len(obj), 2))
        views[f"v{i}"] = {"image_points": img.tolist(), "image_size": [512, 512]}
    return {"object_points": obj.tolist(), "views": views}


@st.composite
def hostile_documents(draw: st.DrawFn) -> bytes:
    """A corners file: valid, or with one value anywhere replaced by a random JSON value, a
    key duplicated, an encoding changed, cut short or nested deeply."""
    rng = np.random.default_rng(draw(st.integers(0, 1000)))
    doc: Any = corners_document(rng, draw(st.integers(1, 5)))
    change = draw(
        st.sampled_from(["none", "none", "value", "value", "duplicate", "encoding", "cut"])
    )
    if change == "value":
        path: list[Any] = []
        node = doc
        while isinstance(node, (dict, list)) and node and draw(st.integers(0, 3)) > 0:
            key = draw(
                st.sampled_from(sorted(node) if isinstance(node, dict) else range(len(node)))
            )
            path.append(key)
            node = node[key]
        replacement = draw(JSON_VALUES)
        if not path:
            doc = replacement
        else:
            parent = doc
            for k in path[:-1]:
                parent = parent[k]
            parent[path[-1]] = replacement
    text = json.dumps(doc)
    if change == "duplicate" and '"v0": ' in text:
        text = text.replace('"v0": ', '"v0": {}, "v0": ', 1)
    data = text.encode()
    if change == "encoding":
        data = draw(
            st.sampled_from(
                [text.encode("utf-16"), b"\xef\xbb\xbf" + data, data + b"\xff", data[:5] + b"\x00"]
            )
        )
    elif change == "cut":
        data = data[: draw(st.integers(0, len(data)))]
    return data


def run_cli(argv: list[str]) -> tuple[int, str]:
    """``planecam ARGV`` in this process: (exit code, stderr)."""
    from planecam.cli import main

    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except SystemExit as e:
            code = int(e.code or 0)
    return code, err.getvalue()


@SMALL
@given(data=hostile_documents())
def test_fuzz_the_corners_reader_and_the_calibrate_command(data: bytes) -> None:
    from planecam.detect import read_corners_json
    from planecam.io import read_problem

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "corners.json"
        path.write_bytes(data)
        got = call("read_corners_json", lambda: read_corners_json(path))
        if got is not None:
            names, objs, imgs, size = got
            assert len(names) == len(set(names)) == len(objs) == len(imgs)
            assert all(o.dtype == np.float64 and o.ndim == 2 for o in objs + imgs)
            assert size is None or (len(size) == 2 and min(size) > 0)
        view = "v0" if b'"v0"' in data else None
        call("read_problem", lambda: read_problem(path, view) if view else read_problem(path))
        start = time.monotonic()
        code, err = run_cli(["calibrate", str(path), "--model", "none"])
        assert time.monotonic() - start < TIME_LIMIT
        OUTCOMES[("planecam calibrate", f"exit {code}")] += 1
        assert code in (0, 2, 3, 4), err
        assert "Traceback" not in err and "internal error" not in err
        assert err == "" or err.count("\n") == 1, err


ARRAYISH = st.sampled_from(
    ["ok", "complex", "masked", "str", "bool", "object", "ragged", "nan", "huge", "1d", "none"]
)


def hostile_points(a: np.ndarray, how: str) -> Any:
    if how == "complex":
        return a + 0j
    if how == "masked":
        return np.ma.masked_array(a, mask=np.zeros_like(a, dtype=bool))
    if how == "str":
        return a.astype(str)
    if how == "bool":
        return a > 0
    if how == "object":
        return a.astype(object)
    if how == "ragged":
        return [list(r) for r in a[:-1]] + [[1.0]]
    if how == "nan":
        b = a.copy()
        b[0, 0] = np.nan
        return b
    if how == "huge":
        return a * 1e40
    if how == "1d":
        return a.ravel()
    if how == "none":
        return None
    return a


@SMALL
@given(
    seed=st.integers(0, 1000),
    n_views=st.integers(0, 5),
    obj_how=st.one_of(st.just("ok"), ARRAYISH),
    img_how=st.one_of(st.just("ok"), ARRAYISH),
    size=st.one_of(
        st.just((512, 512)),
        st.just([512.0, 512.0]),
        st.sampled_from(["64", b"64", 64, (True, True), (512, 512, 3), (0, 512), None, {}]),
        st.tuples(FLOAT_OPTION, FLOAT_OPTION),
    ),
    model=st.sampled_from(["none", "none", "k1", "bogus", ["k1"], 5]),
    fix_alpha=st.one_of(st.none(), st.none(), st.just(1.0), FLOAT_OPTION),
    pp=st.sampled_from([None, None, (255.5, 255.5), (1j, 0), "ab", (np.nan, 0), (1, 2, 3)]),
    clean=st.booleans(),
)
def test_fuzz_the_calibration_api(
    clean: bool,
    seed: int,
    n_views: int,
    obj_how: str,
    img_how: str,
    size: Any,
    model: Any,
    fix_alpha: Any,
    pp: Any,
) -> None:
    if clean:  # a well-posed calibration, valid arguments in another form
        n_views, obj_how, img_how, model, fix_alpha = max(n_views, 3), "ok", "ok", "none", None
        size = size if size in ((512, 512), [512.0, 512.0]) else np.array([512, 512])
        pp = pp if pp in (None, (255.5, 255.5)) else [255.5, 255.5]
    doc = corners_document(np.random.default_rng(seed), max(n_views, 1))
    obj = np.array(doc["object_points"])
    views = [
        (hostile_points(obj, obj_how) if i == 0 else obj, np.array(v["image_points"]))
        for i, v in enumerate(list(doc["views"].values())[:n_views])
    ]
    if views:
        views[-1] = (views[-1][0], hostile_points(views[-1][1], img_how))
    kw = {"principal_point": pp, "fix_alpha": fix_alpha}
    s = call("calibrate_start", lambda: pc.calibrate_start(views, size, **kw))
    if s is not None:
        assert s.f > 0 and np.isfinite(s.f)
    c = call("calibrate", lambda: pc.calibrate(views, size, model=model, **kw))
    if c is not None:
        assert c.f > 0 and np.isfinite(c.f) and np.isfinite(c.rms)
        json.dumps(c.to_dict(), allow_nan=False)
        for which in ("noise", "jackknife", "bogus", None):
            call("Calibration.std_of", lambda: c.std_of(which))  # noqa: B023
        for m in (None, "PINHOLE", "OPENCV", "bogus", 5):
            call("Calibration.colmap", lambda: c.colmap(model=m))  # noqa: B023
        with tempfile.TemporaryDirectory() as d:
            for target in (Path(d) / "c.yaml", None, Path(d) / "no" / "c.yaml", "a\x00b", 3):
                try:
                    call("write_opencv_yaml", lambda: pc.write_opencv_yaml(c, target))  # noqa: B023
                except FileNotFoundError:
                    pass  # a folder that does not exist: the OS's error, as open() gives
    cv_kw = {"sizes": (1,), "splits": 2}
    call("cross_validate", lambda: pc.cross_validate(views, size, model=model, **kw, **cv_kw))


@SMALL
@given(
    text=st.one_of(
        st.text(max_size=12), st.sampled_from(["6x5", "100000x100000", "0x5", "6*5", "x", None, 5])
    ),
    pattern=st.one_of(
        st.tuples(st.integers(-3, 200), st.integers(-3, 200)),
        st.sampled_from([(10**5, 10**5), (6.0, 5), (True, 5), "6x5", None, (6,), (6, 5, 1)]),
    ),
    square=st.one_of(st.floats(), st.sampled_from([1, "1", None, True, 10**400, 1e300])),
    kind=st.sampled_from(["chessboard", "circles", "symmetric_circles", "bogus", None, 3]),
)
def test_fuzz_the_pattern_functions(text: Any, pattern: Any, square: Any, kind: Any) -> None:
    from planecam.detect import board_points, parse_pattern

    got = call("parse_pattern", lambda: parse_pattern(text))
    if got is not None:
        assert 4 <= got[0] * got[1] <= 10_000
    pts = call("board_points", lambda: board_points(pattern, square, kind))
    if pts is not None:
        assert pts.ndim == 2 and pts.shape[1] == 2 and np.all(np.isfinite(pts))
        assert len(pts) <= 10_000


@SMALL
@given(
    scene=scenes(),
    r_change=st.sampled_from(["none", "none", "nan", "zeros", "scaled", "reflection", "sheared"]),
    t_change=st.sampled_from(["none", "none", "nan", "inf", "behind"]),
    k_change=st.sampled_from(["none", "none", "k22", "skew", "negative"]),
    min_inliers=st.one_of(st.none(), st.integers(-2, 20), st.just(10**18)),
)
def test_fuzz_project_points_and_min_inliers(
    scene: Any, r_change: str, t_change: str, k_change: str, min_inliers: Any
) -> None:
    R, t, K = np.array(scene.R, dtype=float), np.array(scene.t, dtype=float), scene.K.copy()
    if r_change == "nan":
        R[1, 2] = np.nan
    elif r_change == "zeros":
        R = np.zeros((3, 3))
    elif r_change == "scaled":
        R = 2 * R
    elif r_change == "reflection":
        R = R @ np.diag([1.0, 1.0, -1.0])
    elif r_change == "sheared":
        R[0, 1] += 1e-3
    if t_change in ("nan", "inf"):
        t[0] = np.nan if t_change == "nan" else np.inf
    elif t_change == "behind":
        t = -t
    if k_change == "k22":
        K = K * 2
    elif k_change == "skew":
        K[0, 1] = 1.0
    elif k_change == "negative":
        K[0, 0] = -K[0, 0]
    q = call("project_points", lambda: pc.project_points(scene.obj, K, None, R, t))
    if q is not None:
        assert r_change == t_change == k_change == "none"
        np.testing.assert_allclose(q, scene.img, rtol=1e-9, atol=1e-6)
    kw = {} if min_inliers is None else {"min_inliers": min_inliers}
    e = call("estimate_robust", lambda: pc.estimate_robust(scene.obj, scene.img, scene.pp, **kw))
    if e is not None:
        assert min_inliers is None or 4 <= min_inliers <= len(scene.obj)
        check_camera(e, scene.obj)


# The page's server under a fuzzing client, on loopback only.

GOOD_SOLVE = {
    "image_points": [[100, 100], [300, 110], [310, 300], [90, 290]],
    "image_size": [640, 480],
    "plane": {"kind": "rectangle", "width": 1, "height": 1},
}


@st.composite
def solve_bodies(draw: st.DrawFn) -> Any:
    """The page's request, with one field (or option) replaced by a random JSON value."""
    req: dict[str, Any] = json.loads(json.dumps(GOOD_SOLVE))
    key = draw(st.sampled_from([*req, "options", "units", "photo", "plane", "none"]))
    if key == "plane" and draw(st.booleans()):
        cols = draw(st.one_of(JSON_VALUES, st.integers(-(2**64), 2**64)))
        req["plane"] = {"kind": "grid", "cols": cols, "rows": 2, "spacing": 1}
    elif key == "options":
        name = draw(
            st.sampled_from(["principal_point", "alpha", "distortion", "sigma", "solver", "cx"])
        )
        req["options"] = {name: draw(JSON_VALUES)}
    elif key != "none":
        req[key] = draw(JSON_VALUES)
    return req


@st.composite
def http_requests(draw: st.DrawFn, port: int) -> bytes:
    own = f"127.0.0.1:{port}"
    if draw(st.booleans()):  # a well-formed request of the page, its body hostile or not
        body = json.dumps(draw(solve_bodies())).encode()
        origin = draw(st.sampled_from(["", f"Origin: http://{own}\r\n"]))
        return (
            f"POST /api/solve HTTP/1.1\r\nHost: {own}\r\n{origin}Content-Type: "
            f"application/json\r\nContent-Length: {len(body)}\r\n\r\n"
        ).encode() + body
    method = draw(st.sampled_from(["GET", "POST", "POST", "HEAD", "PUT", "FOO", "", "get"]))
    path = draw(
        st.one_of(
            st.sampled_from(["/", "/api/solve", "/api/solve", "/photo", "/api/config"]),
            st.sampled_from(["/static/app.js", "/static/../x", "/%00", "*", "/a b", ""]),
            st.text(max_size=10).map(lambda t: "/" + t),
        )
    )
    version = draw(st.sampled_from(["HTTP/1.1", "HTTP/1.0", "HTTP/1.1", "HTTP/2.0", "", "HTTP/x"]))
    line = " ".join(p for p in (method, path, version) if p)
    headers = []
    host = draw(st.sampled_from([own, own, own, f"localhost:{port}", "evil.example", None, ""]))
    if host is not None:
        headers.append(f"Host: {host}")
    origin = draw(st.sampled_from([None, None, f"http://{own}", "http://evil.example", "null"]))
    if origin is not None:
        headers.append(f"Origin: {origin}")
    ctype = draw(
        st.sampled_from(["application/json", "application/json; charset=utf-8", "text/plain", None])
    )
    if draw(st.integers(0, 5)):
        headers.append(f"Content-Type: {ctype}")
    kind = draw(st.sampled_from(["good", "mutated", "json", "bytes", "none"]))
    if kind == "good":
        body = json.dumps(GOOD_SOLVE).encode()
    elif kind == "mutated":
        body = json.dumps(draw(solve_bodies())).encode()
    elif kind == "json":
        body = json.dumps(draw(JSON_VALUES)).encode()
    elif kind == "bytes":
        body = draw(st.binary(max_size=64))
    else:
        body = b""
    length = draw(st.sampled_from(["right", "right", "short", "long", "text", "huge", None]))
    if length == "right":
        headers.append(f"Content-Length: {len(body)}")
    elif length == "short":
        headers.append(f"Content-Length: {max(len(body) - 3, 0)}")
    elif length == "long":
        headers.append(f"Content-Length: {len(body) + 10}")
    elif length == "text":
        headers.append(
            "Content-Length: " + draw(st.sampled_from(["abc", "-1", "1e3", " ", "0x10"]))
        )
    elif length == "huge":
        headers.append(f"Content-Length: {10 ** draw(st.integers(7, 40))}")
    extra = draw(st.lists(st.text(max_size=20), max_size=2))
    headers.extend(e.replace("\r", "").replace("\n", "") for e in extra)
    head = line + "\r\n" + "".join(h + "\r\n" for h in headers) + "\r\n"
    return head.encode("utf-8", "surrogateescape") + body


def exchange(port: int, request: bytes) -> bytes:
    with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
        s.sendall(request)
        s.shutdown(socket.SHUT_WR)  # the server sees the end of what the client sends
        out = b""
        while chunk := s.recv(65536):
            out += chunk
    return out


def check_http_answer(request: bytes, answer: bytes) -> None:
    head, sep, body = answer.partition(b"\r\n\r\n")
    assert sep, f"not an HTTP response: {answer[:200]!r} to {request[:200]!r}"
    lines = head.decode("latin-1").split("\r\n")
    proto, status, *_ = lines[0].split(" ", 2)
    assert proto in ("HTTP/1.0", "HTTP/1.1") and status.isdigit(), lines[0]
    fields = dict(ln.split(": ", 1) for ln in lines[1:])
    code = int(status)
    assert code < 500, (code, body[:300], request[:300])
    OUTCOMES[("planecam ui", f"HTTP {code}")] += 1
    if code == 204 or request.startswith(b"HEAD "):
        return
    assert int(fields["Content-Length"]) == len(body)
    if code != 200 or fields["Content-Type"].startswith("application/json"):
        assert fields["Content-Type"].startswith("application/json"), (code, fields)
        json.loads(body)


def test_fuzz_the_page_server_on_loopback(monkeypatch: pytest.MonkeyPatch) -> None:
    from planecam.ui import server

    monkeypatch.setattr(server.Handler, "timeout", 0.5)
    monkeypatch.setattr(server, "REQUEST_DEADLINE", 2.0)
    photo = Path(__file__).parent.parent / "examples" / "chessboard" / "left13.jpg"
    stderr = io.StringIO()
    monkeypatch.setattr(sys, "stderr", stderr)
    srv = server.start(photo=photo, quiet=False)
    port = srv.server_address[1]
    assert srv.server_address[0] == "127.0.0.1"

    @settings(SETTINGS, max_examples=max(3 * EXAMPLES, 60))
    @given(data=st.data())
    def one(data: st.DataObject) -> None:
        request = data.draw(http_requests(port))
        start = time.monotonic()
        answer = exchange(port, request)
        assert time.monotonic() - start < TIME_LIMIT
        if answer == b"" and not request.strip(b"\r\n"):
            return  # nothing sent, nothing answered
        check_http_answer(request, answer)

    try:
        one()
        # Found by the random runs: an empty request line before headers (closed silently).
        for request in (b"\r\nHost: x\r\n\r\n", b"\r\n\r\n"):
            check_http_answer(request, exchange(port, request))
        # The server is still alive and answers the page.
        answer = exchange(
            port, f"GET /api/config HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n\r\n".encode()
        )
        assert answer.startswith(b"HTTP/1.0 200")
    finally:
        srv.shutdown()
        srv.server_close()
    log = stderr.getvalue()
    assert "Traceback" not in log, log[-3000:]
    assert "internal error" not in log, log[-3000:]


def test_the_harness_saw_every_outcome() -> None:
    """The fixed-seed run reaches successes and each expected error class (else the strategies
    have drifted and the harness tests less than it claims)."""
    if not OUTCOMES:
        pytest.skip("run with the fuzz tests")
    classes = {c for (_, c) in OUTCOMES}
    assert {"ok", "InvalidInputError", "InvalidTypeError", "DegenerateError"} <= classes
