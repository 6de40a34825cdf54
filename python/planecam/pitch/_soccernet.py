"""SoccerNet's camera JSON and its evaluation metric JaC@t.

Both follow sn-calibration (https://github.com/SoccerNet/sn-calibration): ``src/camera.py``
(``Camera.to_json_parameters``, ``from_json_parameters``, ``rotation_matrix_to_pan_tilt_roll``,
``distort``, ``project_point``), ``src/soccerpitch.py`` (``sample_field_points``) and
``src/evaluate_camera.py`` (``get_polylines``, ``distance_to_polyline``,
``evaluate_camera_prediction``) with ``src/evalai_camera.py`` (the challenge server's loop:
960 x 540, mirrored labels, completeness).

SoccerNet's camera: X_cam = R (X - C) with R = (R_z(pan) R_x(tilt) R_z(roll))^T (ZXZ Euler
angles, degrees in the JSON), ``position_meters`` = C; pixels = (fx x'' + cx, fy y'' + cy) with
(x'', y'') OpenCV's full distortion model of the normalised point: ``radial_distortion`` (k1,
k2, k3, k4, k5, k6: numerator and denominator of the rational model),
``tangential_distortion`` (p1, p2), ``thin_prism_distortion`` (s1, s2, s3, s4).

The evaluator reads the camera as it is written and measures it against annotations scaled to
960 x 540, so a camera JSON for the challenge must be expressed at that resolution:
:func:`soccernet_camera` rescales K from `image_size` to ``resolution`` (960 x 540 by default)
by the same factors (W' - 1) / (W - 1), (H' - 1) / (H - 1) the annotations are scaled by.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Union

import numpy as np
import numpy.typing as npt

from .._errors import InvalidInputError
from ._observations import PitchObservations, _load, _size
from ._template import Template
from .soccer import MIRRORED, soccer_pitch

F64 = npt.NDArray[np.float64]

EVAL_SIZE = (960, 540)
"""The resolution at which sn-calibration's evaluator measures distances."""
LINE_SAMPLING = 0.9
"""Metres between the evaluator's samples on straight elements (``sampling_factor=0.9``)."""
CIRCLE_SAMPLING = 0.2
"""Metres between the evaluator's samples on circles (``dist_circles``)."""


def _matrix(value: object, shape: tuple[int, ...], name: str) -> F64:
    try:
        a = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be numbers, got {value!r}", name) from None
    if a.size != math.prod(shape):
        raise InvalidInputError(f"{name} must have shape {shape}, got {a.shape}", name)
    a = a.reshape(shape)
    if not np.isfinite(a).all():
        raise InvalidInputError(f"{name} has a NaN or infinite entry", name)
    return a


def _dist12(dist: object) -> F64:
    """OpenCV's distortion vector (0, 4, 5, 8 or 12 entries) as 12: k1 k2 p1 p2 k3 k4 k5 k6 s1
    s2 s3 s4."""
    if dist is None:
        return np.zeros(12)
    d = _matrix(dist, (np.size(np.asarray(dist)),), "dist")
    if d.size not in (0, 4, 5, 8, 12):
        raise InvalidInputError(
            "dist must have 4, 5, 8 or 12 coefficients in OpenCV's order (k1, k2, p1, p2[, k3[, "
            f"k4, k5, k6[, s1, s2, s3, s4]]]); SoccerNet has no tilted model; got {d.size}",
            "dist",
        )
    out = np.zeros(12)
    out[: d.size] = d
    return out


def _rotation(pan: float, tilt: float, roll: float) -> F64:
    """SoccerNet's world-to-camera R of pan, tilt, roll in radians."""

    def rz(a: float) -> F64:
        return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])

    c, s = math.cos(tilt), math.sin(tilt)
    rx = np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])
    out: F64 = (rz(pan) @ rx @ rz(roll)).T
    return out


def pan_tilt_roll(R: npt.ArrayLike) -> tuple[float, float, float]:
    """SoccerNet's pan, tilt, roll (radians) of a world-to-camera rotation: of the two
    decompositions (tilt and -tilt), the one with the smaller |roll|
    (``rotation_matrix_to_pan_tilt_roll``)."""
    o = np.asarray(R, dtype=np.float64).T
    best: tuple[float, float, float] | None = None
    first = math.acos(float(np.clip(o[2, 2], -1.0, 1.0)))
    for tilt in (first, -first):
        sg = 1.0 if math.sin(tilt) > 0 else -1.0
        pan = math.atan2(sg * o[0, 2], sg * -o[1, 2])
        roll = math.atan2(sg * o[2, 0], sg * o[2, 1])
        if best is None or abs(roll) < abs(best[2]):
            best = (pan, tilt, roll)
    assert best is not None
    return best


def _scale(image_size: tuple[int, int], resolution: tuple[int, int]) -> F64:
    (w, h), (w2, h2) = image_size, resolution
    return np.diag([(w2 - 1) / (w - 1), (h2 - 1) / (h - 1), 1.0])


def soccernet_camera(
    K: npt.ArrayLike,
    R: npt.ArrayLike,
    t: npt.ArrayLike,
    dist: npt.ArrayLike | None = None,
    image_size: tuple[int, int] = EVAL_SIZE,
    *,
    resolution: tuple[int, int] | None = EVAL_SIZE,
) -> dict[str, Any]:
    """The camera (X_cam = R X + t, K and OpenCV's dist in pixels of an image of `image_size`)
    as sn-calibration's ``Camera.to_json_parameters()`` writes it: ``pan_degrees``,
    ``tilt_degrees``, ``roll_degrees`` (:func:`pan_tilt_roll`), ``position_meters`` (the
    centre -R^T t), ``x_focal_length``, ``y_focal_length``, ``principal_point``,
    ``radial_distortion`` (k1, k2, k3, k4, k5, k6), ``tangential_distortion`` (p1, p2),
    ``thin_prism_distortion`` (s1, s2, s3, s4).

    K is rescaled from `image_size` to `resolution` (default 960 x 540, where the evaluator
    measures; None: keep `image_size`) by ((W' - 1) / (W - 1), (H' - 1) / (H - 1)), the
    annotations' scaling. K must have no skew. Raises InvalidInputError for malformed input.
    """
    size = _size(image_size)
    K_ = _matrix(K, (3, 3), "K")
    R_ = _matrix(R, (3, 3), "R")
    t_ = _matrix(t, (3,), "t")
    d = _dist12(dist)
    if K_[0, 1] != 0 or K_[1, 0] != 0 or K_[2, 0] != 0 or K_[2, 1] != 0 or K_[2, 2] != 1:
        raise InvalidInputError(
            "K must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (SoccerNet has no skew)", "K"
        )
    # np.allclose(R R^T, I, atol=1e-6) written out (rtol 1e-5 on |I|): a tenth of its time.
    eye = np.eye(3)
    orthonormal = bool((np.abs(R_ @ R_.T - eye) <= 1e-6 + 1e-5 * eye).all())
    if abs(np.linalg.det(R_) - 1.0) > 1e-6 or not orthonormal:
        raise InvalidInputError("R must be a rotation matrix (orthonormal, det +1)", "R")
    if resolution is not None:
        K_ = _scale(size, _size(resolution)) @ K_
    pan, tilt, roll = pan_tilt_roll(R_)
    centre = -R_.T @ t_
    return {
        "pan_degrees": math.degrees(pan),
        "tilt_degrees": math.degrees(tilt),
        "roll_degrees": math.degrees(roll),
        "position_meters": centre.tolist(),
        "x_focal_length": float(K_[0, 0]),
        "y_focal_length": float(K_[1, 1]),
        "principal_point": [float(K_[0, 2]), float(K_[1, 2])],
        "radial_distortion": [float(v) for v in (d[0], d[1], d[4], d[5], d[6], d[7])],
        "tangential_distortion": [float(d[2]), float(d[3])],
        "thin_prism_distortion": [float(v) for v in d[8:12]],
    }


def read_soccernet_camera(
    camera: Mapping[str, Any],
    image_size: tuple[int, int] | None = None,
    *,
    resolution: tuple[int, int] | None = EVAL_SIZE,
) -> tuple[F64, F64, F64, F64]:
    """K, R, t, dist of a SoccerNet camera dict (the inverse of :func:`soccernet_camera`): K
    rescaled from `resolution` (the JSON's, 960 x 540 by default) to `image_size` (None: keep
    the JSON's resolution), t = -R C, dist in OpenCV's order with 5 entries (k1, k2, p1, p2,
    k3) when the rational and thin-prism terms are zero, 8 or 12 otherwise. Missing distortion
    fields read as zeros. Raises InvalidInputError naming a missing or malformed field."""
    if not isinstance(camera, Mapping):
        raise InvalidInputError(f"camera must be a dict, got {type(camera).__name__}", "camera")

    def get(key: str, shape: tuple[int, ...], default: object = None) -> F64:
        if key not in camera:
            if default is None:
                raise InvalidInputError(f"camera has no {key!r}", key)
            return np.asarray(default, dtype=np.float64)
        v = camera[key]
        if isinstance(v, bool):
            raise InvalidInputError(f"camera {key!r} must be numbers, got {v!r}", key)
        return _matrix(v, shape, key)

    pan, tilt, roll = (
        math.radians(float(get(f"{a}_degrees", (1,))[0])) for a in ("pan", "tilt", "roll")
    )
    centre = get("position_meters", (3,))
    fx, fy = float(get("x_focal_length", (1,))[0]), float(get("y_focal_length", (1,))[0])
    pp = get("principal_point", (2,))
    radial = get("radial_distortion", (6,), np.zeros(6))
    tangential = get("tangential_distortion", (2,), np.zeros(2))
    prism = get("thin_prism_distortion", (4,), np.zeros(4))
    K = np.array([[fx, 0.0, pp[0]], [0.0, fy, pp[1]], [0.0, 0.0, 1.0]])
    if resolution is not None and image_size is not None:
        K = np.linalg.inv(_scale(_size(image_size), _size(resolution))) @ K
    R = _rotation(pan, tilt, roll)
    t = -R @ centre
    d = np.r_[radial[:2], tangential, radial[2], radial[3:], prism]
    n = 12 if prism.any() else 8 if radial[3:].any() else 5
    return K, R, t, d[:n]


def project_full(points: npt.ArrayLike, K: F64, R: F64, t: F64, dist12: F64) -> F64:
    """(N, 3) homogeneous pixels (x, y, 1) of 3-D points as sn-calibration's
    ``Camera.project_point``: (0, 0, 0) for points with camera depth <= 1e-3."""
    X = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    cam = X @ R.T + t
    ok = cam[:, 2] > 1e-3
    out = np.zeros((len(X), 3))
    if not ok.any():
        return out
    x = cam[ok, 0] / cam[ok, 2]
    y = cam[ok, 1] / cam[ok, 2]
    k1, k2, p1, p2, k3, k4, k5, k6, s1, s2, s3, s4 = dist12
    r2 = x * x + y * y
    radial = (1 + r2 * (k1 + r2 * (k2 + r2 * k3))) / (1 + r2 * (k4 + r2 * (k5 + r2 * k6)))
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x) + s1 * r2 + s2 * r2 * r2
    yd = y * radial + 2 * p2 * x * y + p1 * (r2 + 2 * y * y) + s3 * r2 + s4 * r2 * r2
    out[ok, 0] = K[0, 0] * xd + K[0, 1] * yd + K[0, 2]
    out[ok, 1] = K[1, 1] * yd + K[1, 2]
    out[ok, 2] = 1.0
    return out


def sample_polylines(
    pitch: Template, line_step: float = LINE_SAMPLING, circle_step: float = CIRCLE_SAMPLING
) -> dict[str, F64]:
    """Each element's points (N, 3) as sn-calibration's ``SoccerPitch.sample_field_points``:
    a segment from its start every `line_step` metres (int(L / step - 1) points) then its end;
    a full circle from angle 0 every `circle_step` metres of arc (int(2 pi r / step) points, the
    closing point left out); an arc from its start every `circle_step` then its end."""
    out: dict[str, F64] = {}
    for name, arc in pitch.arcs.items():
        span = arc.end - arc.start
        n = int(arc.radius * span / circle_step)
        dangle = circle_step / arc.radius
        if arc.is_circle:
            a = arc.start + dangle * np.arange(n)
        else:
            a = np.r_[arc.start + dangle * np.arange(n + 1), arc.end]
        p = np.zeros((len(a), 3))
        p[:, 0] = arc.centre[0] + arc.radius * np.cos(a)
        p[:, 1] = arc.centre[1] + arc.radius * np.sin(a)
        out[name] = p
    for name, seg in pitch.segments.items():
        start, end = seg[0], seg[1]
        length = float(np.linalg.norm(end - start))
        n = max(int(length / line_step - 1), 0)
        v = (end - start) / length
        steps = start + line_step * np.arange(1, n + 1)[:, None] * v
        out[name] = np.vstack([start, steps, end])
    return out


_SIDES = np.array([[1.0, 0, 0], [1.0, 0, 0], [0, 1.0, 0], [0, 1.0, 0]])


def _border(ext: F64, prev: F64, w: int, h: int) -> F64 | None:
    """Where the image line through two projected points meets the image border, nearest to
    `ext` (``get_polylines``); None when it meets none within the image."""
    line = np.cross(ext, prev)
    sides = _SIDES.copy()
    sides[1, 2], sides[3, 2] = -w + 1, -h + 1
    best: F64 | None = None
    best_d = math.inf
    with np.errstate(divide="ignore", invalid="ignore"):
        for side in sides:
            q = np.cross(line, side)
            q = q / q[2]
            if 0 <= q[0] < w and 0 <= q[1] < h:
                d = float(np.sqrt(np.sum((q - ext) ** 2)))
                if d < best_d:
                    best, best_d = q, d
    return best


def project_polylines(
    K: F64, R: F64, t: F64, dist12: F64, size: tuple[int, int], polylines: Mapping[str, F64]
) -> dict[str, F64]:
    """The projected polylines (N, 2) of the elements seen in an image of `size`, as
    sn-calibration's ``get_polylines``: the projected samples inside the image, plus the points
    where the polyline enters or leaves it."""
    w, h = size
    out: dict[str, F64] = {}
    for name, pts in polylines.items():
        ext = project_full(pts, K, R, t, dist12)
        valid = np.flatnonzero(ext[:, 2] >= 1e-5)
        if len(valid) == 0:
            continue
        e = ext[valid]
        inside = (e[:, 0] >= 0) & (e[:, 0] < w) & (e[:, 1] >= 0) & (e[:, 1] < h)
        before = np.r_[False, inside[:-1]]
        change = np.flatnonzero(inside != before)
        result: list[F64] = []
        last = 0
        for j in change:
            result.append(e[last:j, :2][inside[last:j]])
            entering = inside[j]
            if not entering or valid[j] > 0:
                prev = e[j - 1] if j > 0 else np.zeros(3)
                b = _border(e[j], prev, w, h)
                if b is not None:
                    result.append(b[None, :2])
            last = int(j)
        result.append(e[last:, :2][inside[last:]])
        poly = np.vstack(result) if result else np.zeros((0, 2))
        if len(poly):
            out[name] = poly
    return out


def distance_to_polyline(points: npt.ArrayLike, polyline: F64) -> F64:
    """The distance of each point (G, 2) to the polyline (N, 2), as sn-calibration's
    ``distance_to_polyline``: per segment the perpendicular distance where the foot falls
    strictly inside it, else the nearer end; a one-point polyline: the distance to it."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(polyline) == 1:
        out1: F64 = np.hypot(*(p - polyline[0]).T)
        return out1
    a, b = polyline[:-1], polyline[1:]
    v = b - a
    rel = p[:, None, :] - a[None, :, :]
    vv = (v * v).sum(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = (rel * v[None]).sum(axis=2) / vv[None]
        perp = np.abs(rel[:, :, 0] * v[None, :, 1] - rel[:, :, 1] * v[None, :, 0]) / np.sqrt(vv)
    da = np.hypot(rel[:, :, 0], rel[:, :, 1])
    db = np.hypot(p[:, None, 0] - b[None, :, 0], p[:, None, 1] - b[None, :, 1])
    inner = (k > 0) & (k < 1)
    d = np.where(inner, perp, np.minimum(da, db))
    out: F64 = d.min(axis=1)
    return out


@dataclass(frozen=True)
class JacResult:
    """One frame's JaC@t (sn-calibration's ``evaluate_camera_prediction``, the better of the
    labels as given and mirrored).

    ``value`` = tp / (tp + fp + fn) (0 when all three are 0); ``classes``: name -> "TP" (every
    annotated point within t px of the projected element), "FP" (projected but not annotated,
    or some annotated point farther than t), "FN" (annotated but not projected into the
    image); ``distances``: name -> each annotated point's distance (px at 960 x 540) for the
    classes both annotated and projected; ``mirrored``: whether the mirrored labels scored
    better (names in ``classes`` are then the mirrored ones)."""

    value: float
    tp: int
    fp: int
    fn: int
    mirrored: bool
    classes: Mapping[str, str]
    distances: Mapping[str, F64]

    def __float__(self) -> float:
        return self.value


def _confusion(
    projected: Mapping[str, F64], truth: Mapping[str, F64], threshold: float
) -> tuple[int, int, int, dict[str, str], dict[str, F64]]:
    tp = fp = fn = 0
    classes: dict[str, str] = {}
    dists: dict[str, F64] = {}
    for name in projected:
        if name not in truth:
            classes[name] = "FP"
            fp += 1
    for name, pts in truth.items():
        if name not in projected:
            classes[name] = "FN"
            fn += 1
            continue
        d = distance_to_polyline(pts, projected[name])
        dists[name] = d
        if bool((d < threshold).all()):
            classes[name] = "TP"
            tp += 1
        else:
            classes[name] = "FP"
            fp += 1
    return tp, fp, fn, classes, dists


AnnotationLike = Union[PitchObservations, Mapping[str, Any], str]


def _annotation_points(annotation: Any, size: tuple[int, int]) -> dict[str, F64]:
    """The annotated points per class scaled to `size` (as ``scale_points``)."""
    if isinstance(annotation, PitchObservations):
        w, h = annotation.image_size
        pairs = [(n, px) for n, _, px in annotation.lines]
        pairs += [(c[0], c[3]) for c in annotation.circles]
        s = np.array([(size[0] - 1) / (w - 1), (size[1] - 1) / (h - 1)])
        return {n: px * s for n, px in pairs if len(px)}
    data = _load(annotation)
    out: dict[str, F64] = {}
    for name, pts in data.items():
        if not isinstance(pts, Sequence) or isinstance(pts, (str, bytes)):
            raise InvalidInputError(f"element {name!r}: expected a list of points", str(name))
        try:
            a = np.array([[p["x"], p["y"]] for p in pts], dtype=np.float64).reshape(-1, 2)
        except (TypeError, KeyError, ValueError):
            raise InvalidInputError(
                f"element {name!r}: expected {{'x': ..., 'y': ...}} points", str(name)
            ) from None
        if len(a):
            out[str(name)] = a * (np.array(size) - 1)
    return out


def jac(
    annotation: AnnotationLike,
    K: npt.ArrayLike,
    R: npt.ArrayLike,
    t: npt.ArrayLike,
    dist: npt.ArrayLike | None = None,
    image_size: tuple[int, int] = EVAL_SIZE,
    threshold: float = 5.0,
    *,
    pitch: Template | None = None,
    mirror: Mapping[str, str] | None = None,
) -> JacResult:
    """JaC@`threshold` of one frame as sn-calibration's evaluator computes it.

    The camera (K, R, t, OpenCV's dist; pixels of `image_size`) is rescaled to 960 x 540 (the
    factors of :func:`soccernet_camera`), the `pitch` template's elements (default: the FIFA
    pitch) are sampled every 0.9 m (lines) and 0.2 m (circles), projected with SoccerNet's
    camera model and cut to the image; each annotated class is then a TP if all of its points
    (scaled to 960 x 540) lie strictly within `threshold` px of its projected polyline, else an
    FP; projected classes not annotated are FPs, annotated classes not projected FNs;
    JaC = TP / (TP + FP + FN). The same with the labels mirrored (`mirror`, default SoccerNet's
    half-turn map :data:`planecam.pitch.soccer.MIRRORED`), the better kept (the mirrored one
    only when strictly better: the value is the evaluator's, which keeps the mirrored labels
    on a tie).

    `annotation`: a SoccerNet annotation (path or parsed dict, normalised coordinates; every
    class in it counts, so ``"Line unknown"`` is always an FN, as in the evaluator) or
    :class:`PitchObservations` (its lines and circles, in pixels of its image size).
    """
    size = _size(image_size)
    K_ = _matrix(K, (3, 3), "K")
    R_ = _matrix(R, (3, 3), "R")
    t_ = _matrix(t, (3,), "t")
    d = _dist12(dist)
    if isinstance(threshold, bool) or not isinstance(threshold, (int, float)) or threshold <= 0:
        raise InvalidInputError(f"threshold must be a number > 0, got {threshold!r}", "threshold")
    K_eval = _scale(size, EVAL_SIZE) @ K_
    polylines = _polylines(pitch)
    projected = project_polylines(K_eval, R_, t_, d, EVAL_SIZE, polylines)
    truth = _annotation_points(annotation, EVAL_SIZE)
    mirror_map = MIRRORED if mirror is None else mirror
    first = _confusion(projected, truth, float(threshold))
    mirrored_truth = {mirror_map.get(k, k): v for k, v in truth.items()}
    second = _confusion(projected, mirrored_truth, float(threshold))

    def score(c: tuple[int, int, int, Any, Any]) -> float:
        n = c[0] + c[1] + c[2]
        return c[0] / n if n else 0.0

    # The evaluator keeps the mirrored labels on a tie; the value is the same, and the labels as
    # given are kept here so that a symmetric frame does not read as mirrored.
    use_second = score(second) > score(first)
    tp, fp, fn, classes, dists = second if use_second else first
    return JacResult(
        score(second if use_second else first),
        tp,
        fp,
        fn,
        use_second,
        MappingProxyType(classes),
        MappingProxyType(dists),
    )


_POLYLINE_CACHE: dict[int, tuple[Template, dict[str, F64]]] = {}


def _polylines(pitch: Template | None) -> dict[str, F64]:
    if pitch is None:
        if -1 not in _POLYLINE_CACHE:
            p = soccer_pitch()
            _POLYLINE_CACHE[-1] = (p, sample_polylines(p))
        return _POLYLINE_CACHE[-1][1]
    key = id(pitch)
    hit = _POLYLINE_CACHE.get(key)
    if hit is None or hit[0] is not pitch:
        hit = (pitch, sample_polylines(pitch))
        _POLYLINE_CACHE[key] = hit
    return hit[1]


@dataclass(frozen=True)
class JacSummary:
    """The challenge's summary over frames (``evalai_camera.evaluate``): ``completeness`` (the
    share of frames with a camera), ``mean_jac`` (over the frames with one), ``score`` =
    completeness x mean_jac, ``n_frames``."""

    completeness: float
    mean_jac: float
    score: float
    n_frames: int


def jac_summary(values: Sequence[float | JacResult | None]) -> JacSummary:
    """The summary of per-frame JaC values, None for a frame without a camera."""
    n = len(values)
    got = [float(v) for v in values if v is not None]
    completeness = len(got) / n if n else 0.0
    mean = float(np.mean(got)) if got else 0.0
    return JacSummary(completeness, mean, completeness * mean, n)
