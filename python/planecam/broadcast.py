"""Simulated broadcast soccer frames: a TV camera high behind the near touch line, no roll, its
visible pitch keypoints with pixel noise.

The geometry follows the camera statistics of real World Cup broadcast frames (SoccerNet's
calibration set): camera centre about 45 m behind the near touch line and 17 m high, f from
about 1460 to 5700 px at 1280 x 720, almost no roll. Such views are the degenerate case of the
paper's eq. (11) (the pitch nearly parallel to the camera's x axis), where the aspect ratio
alpha is not determined by the points.

>>> import planecam as pc
>>> frames = pc.simulate_broadcast(seed=0, n_frames=10)      # doctest: +SKIP
>>> fr = frames[0]
>>> e = pc.estimate(fr.object_points, fr.image_points, image_size=fr.image_size)  # doctest: +SKIP
>>> obs = pc.simulate_pitch_frames(seed=0, n_frames=10)  # the same cameras, lines and circles
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Union

import numpy as np
import numpy.typing as npt

from ._errors import InvalidInputError
from ._planecam import DISTORTION_SIGMA, PRINCIPAL_POINT_SIGMA_FRACTION, project_points
from .pitch import PitchCamera, PitchObservations, Template, soccer_pitch

F64 = npt.NDArray[np.float64]
PrincipalPoint = Union[str, tuple[float, float], npt.NDArray[np.floating]]

CAMERA_BEHIND_TOUCH_LINE = 45.0
"""Mean distance (m) of the camera centre behind the near touch line."""
CAMERA_HEIGHT = 17.0
"""Mean height (m) of the camera centre above the pitch."""
CAMERA_CENTRE_STD = (2.0, 9.0, 3.0)
"""Std (m) of the camera centre along x, y, z of the pitch frame."""
FOCAL_RANGE_1280 = (1460.0, 5700.0)
"""Range (px) of the uniform focal length at an image width of 1280 px (scaled with the width)."""
MAX_ROLL_DEGREES = 1.0
"""Roll is uniform in +- this many degrees."""
MAX_FRAMES = 10**6


@dataclass(frozen=True)
class BroadcastFrame:
    """One simulated broadcast frame and its true camera.

    Conventions as :func:`planecam.project_points`: pixels with the origin at the centre of the
    top-left pixel, x right, y down; X_cam = R X + t with X in the pitch frame (SoccerNet's:
    origin at the centre mark, x along the length, y towards the camera, z down); K =
    [[f, 0, cx], [0, alpha f, cy], [0, 0, 1]]; dist = (k1, k2, p1, p2, k3) as OpenCV's.

    - ``object_points`` (N, 2): the visible keypoints on the pitch plane z = 0 (metres);
    - ``image_points`` (N, 2): their pixels with the noise; ``image_points_exact`` without it
      (the exact projections, all inside the image: 0 <= x <= W - 1, 0 <= y <= H - 1; the noisy
      ones may stray outside by the noise);
    - ``names`` (N,): the keypoints' names in the pitch template;
    - ``centre`` (3,): the camera centre in the pitch frame (its height is ``-centre[2]``);
    - ``pan``, ``tilt``, ``roll``: SoccerNet's angles in degrees (R = (R_pan R_tilt R_roll)^T,
      see :func:`rotation_from_pan_tilt_roll`);
    - ``redraws``: how many camera draws were rejected before this one (fewer than 4 visible
      keypoints, or no four of them in general position).
    """

    object_points: F64
    image_points: F64
    image_points_exact: F64
    names: tuple[str, ...]
    image_size: tuple[int, int]
    K: F64
    dist: F64
    R: F64
    t: F64
    centre: F64
    f: float
    alpha: float
    principal_point: tuple[float, float]
    pan: float
    tilt: float
    roll: float
    redraws: int


def rotation_from_pan_tilt_roll(pan: float, tilt: float, roll: float) -> F64:
    """The world-to-camera rotation R (X_cam = R (X - C)) of SoccerNet's pan, tilt and roll in
    degrees: R = (R_z(pan) R_x(tilt) R_z(roll))^T. Pan = tilt = roll = 0 looks straight down
    (+z of the pitch frame); tilt 90 looks horizontally towards -y (from the main camera's side
    across the pitch) with the image x axis along +x."""
    p, t, r = (math.radians(a) for a in (pan, tilt, roll))

    def rz(a: float) -> F64:
        return np.array(
            [[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0, 0, 1]]
        )

    rx = np.array([[1.0, 0, 0], [0, math.cos(t), -math.sin(t)], [0, math.sin(t), math.cos(t)]])
    out: F64 = (rz(p) @ rx @ rz(r)).T
    return out


def _int(value: object, name: str, lo: int, hi: int | None, what: str) -> int:
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        v = int(value)
        if v >= lo and (hi is None or v <= hi):
            return v
    raise InvalidInputError(f"{name} must be {what}, got {value!r}", name)


def _finite(value: object) -> float | None:
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool):
        v = float(value)
        if math.isfinite(v):
            return v
    return None


def _real(value: object, name: str, positive: bool) -> float:
    v = _finite(value)
    if v is not None and (v > 0 if positive else v >= 0):
        return v
    what = "> 0" if positive else ">= 0"
    raise InvalidInputError(f"{name} must be a finite number {what}, got {value!r}", name)


def in_general_position(points: npt.ArrayLike, tol: float = 1e-6) -> bool:
    """Whether four of the plane points (N, 2) have no three on a line (what a homography
    needs): false exactly when all of them, or all but one, lie on one line (within `tol`
    times their extent)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    n = len(p)
    if n < 4:
        return False
    extent = float(np.ptp(p, axis=0).max())
    if extent == 0.0:
        return False
    i, j = np.triu_indices(n, 1)
    d = p[j] - p[i]
    length = np.hypot(d[:, 0], d[:, 1])
    keep = length > tol * extent
    i, d, length = i[keep], d[keep], length[keep]
    # Distance of every point from the line through each pair.
    rel = p[None, :, :] - p[i][:, None, :]
    dist = np.abs(d[:, None, 0] * rel[:, :, 1] - d[:, None, 1] * rel[:, :, 0]) / length[:, None]
    off = (dist > tol * extent).sum(axis=1)
    return bool(len(off) > 0 and off.min() >= 2)


def _check_args(
    seed: object,
    n_frames: object,
    image_size: object,
    noise: object,
    distortion: object,
    principal_point: object,
    alpha: object,
) -> tuple[int, int, int, int, float, float, tuple[float, float] | None]:
    """The arguments checked: seed, n_frames, width, height, noise, alpha, fixed pp or None."""
    seed_ = _int(seed, "seed", 0, None, "a non-negative integer")
    n = _int(n_frames, "n_frames", 1, MAX_FRAMES, f"an integer from 1 to {MAX_FRAMES}")
    size_what = "(width, height), two integers >= 2"
    if not isinstance(image_size, (tuple, list)) or len(image_size) != 2:
        raise InvalidInputError(f"image_size must be {size_what}, got {image_size!r}", "image_size")
    w, h = (_int(v, "image_size", 2, None, size_what) for v in image_size)
    sigma = _real(noise, "noise", positive=False)
    if not isinstance(distortion, bool):
        raise InvalidInputError(
            f"distortion must be True or False, got {distortion!r}", "distortion"
        )
    alpha_ = _real(alpha, "alpha", positive=True)
    pp_what = "'prior', 'centre' or (cx, cy)"
    pp: tuple[float, float] | None
    if isinstance(principal_point, str):
        if principal_point not in ("prior", "centre"):
            raise InvalidInputError(
                f"principal_point must be {pp_what}, got {principal_point!r}", "principal_point"
            )
        pp = None if principal_point == "prior" else ((w - 1) / 2.0, (h - 1) / 2.0)
    else:
        c = (
            [_finite(v) for v in principal_point]
            if isinstance(principal_point, (tuple, list, np.ndarray)) and len(principal_point) == 2
            else [None]
        )
        cx, cy = (c[0], c[-1])
        if cx is None or cy is None:
            raise InvalidInputError(
                f"principal_point must be {pp_what}, got {principal_point!r}", "principal_point"
            )
        pp = (cx, cy)
    return seed_, n, w, h, sigma, alpha_, pp


def simulate_broadcast(
    seed: int,
    n_frames: int = 1,
    *,
    image_size: tuple[int, int] = (1280, 720),
    noise: float = 1.0,
    distortion: bool = True,
    principal_point: PrincipalPoint = "prior",
    alpha: float = 1.0,
    pitch: Template | None = None,
) -> list[BroadcastFrame]:
    """`n_frames` simulated broadcast frames, deterministic for a given `seed` (one
    ``numpy.random.default_rng(seed)`` stream, frame after frame).

    Per frame: the camera centre drawn around (0, W/2 + 45, -17) m in the pitch frame (45 m
    behind the near touch line, 17 m high) with std (2, 9, 3) m; f uniform in 1460 to 5700 px
    at an image width of 1280 (scaled with the width); aimed (its optical axis) at a uniformly
    random point of the pitch; roll uniform within +-1 degree; pixels with aspect ratio `alpha`
    (1: square). The principal point, with ``"prior"``, is offset from the image centre
    ((W - 1) / 2, (H - 1) / 2) by a Gaussian of std ``PRINCIPAL_POINT_SIGMA_FRACTION`` (0.03)
    of the image diagonal per coordinate, and with `distortion` k1 is drawn from a Gaussian of
    std ``DISTORTION_SIGMA[0]`` (0.25) (the priors of :func:`planecam.estimate`, as
    ``benchmarks/coverage_sim.py``); ``"centre"`` puts it at the image centre, a pair (cx, cy)
    there. Every draw takes the same random numbers whatever the options, so `noise`,
    `distortion` and `principal_point` change the frames of a seed only where they change
    which draws are kept.

    `pitch` (default: the FIFA pitch, :func:`planecam.pitch.soccer_pitch`; another size or
    field as a :class:`planecam.pitch.Template` centred on its origin with x along its length)
    gives the keypoints on its plane z = 0; the camera stands behind its side y = max. A
    keypoint is visible when it lies in front of the camera, its projection (OpenCV's
    distortion model) falls inside the image, and it lies where the distortion is monotonic (so
    that no point far outside the field of view folds back into the image). Draws with fewer
    than 4 visible keypoints, or without four of them in general position (all, or all but
    one, on one line: no homography), are redrawn (``BroadcastFrame.redraws``). Gaussian noise
    of std `noise` px is added to each coordinate.

    Redrawing shapes the kept frames (measured on 2000 frames of seed 0, 1280 x 720): about
    42 % of the draws are redrawn (27 % with fewer than 4 visible keypoints, 16 % without four
    in general position, e.g. the middle line and one more point), so a kept frame tends to a
    wider view (median f about 2900 px rather than the drawn 3580), a camera about 1 m further
    back, and an aim towards the penalty areas (mean |x| of the aim 34 m rather than 26 m); it
    shows 4 to 20 keypoints, median 11 (5th-95th percentile 5-15).

    Raises InvalidInputError (naming the argument) for a negative or non-finite `noise`,
    `n_frames` outside 1 to 10**6, a bad `image_size`, `seed`, `alpha` or `principal_point`.
    """
    seed_, n, w, h, sigma, alpha_, pp_fixed = _check_args(
        seed, n_frames, image_size, noise, distortion, principal_point, alpha
    )
    if pitch is None:
        pitch = soccer_pitch()
    names, plane = pitch.keypoint_array(planar=True)
    if len(names) < 4:
        raise InvalidInputError("pitch has fewer than 4 keypoints on its plane", "pitch")
    hl, hw = np.abs(plane).max(axis=0)
    pts3 = np.c_[plane, np.zeros(len(plane))]
    centre_mean = np.array([0.0, hw + CAMERA_BEHIND_TOUCH_LINE, -CAMERA_HEIGHT])
    f_lo, f_hi = (v * w / 1280.0 for v in FOCAL_RANGE_1280)
    image_centre = np.array([(w - 1) / 2.0, (h - 1) / 2.0])
    sigma_pp = PRINCIPAL_POINT_SIGMA_FRACTION * math.hypot(w, h)
    rng = np.random.default_rng(seed_)
    frames: list[BroadcastFrame] = []
    redraws = 0
    while len(frames) < n:
        centre = centre_mean + rng.normal(0.0, CAMERA_CENTRE_STD)
        f = float(rng.uniform(f_lo, f_hi))
        aim = np.array([rng.uniform(-hl, hl), rng.uniform(-hw, hw), 0.0])
        roll = float(rng.uniform(-MAX_ROLL_DEGREES, MAX_ROLL_DEGREES))
        pp_offset = rng.normal(0.0, sigma_pp, 2)
        k1 = float(rng.normal(0.0, DISTORTION_SIGMA[0]))
        frame = _frame(
            rng, names, plane, pts3, centre, f, aim, roll, pp_offset, k1, image_centre,
            pp_fixed, distortion, alpha_, sigma, (w, h), redraws,
        )  # fmt: skip
        if frame is None:
            redraws += 1
        else:
            frames.append(frame)
            redraws = 0
    return frames


def _frame(
    rng: np.random.Generator,
    names: tuple[str, ...],
    plane: F64,
    pts3: F64,
    centre: F64,
    f: float,
    aim: F64,
    roll: float,
    pp_offset: F64,
    k1: float,
    image_centre: F64,
    pp_fixed: tuple[float, float] | None,
    distortion: bool,
    alpha: float,
    sigma: float,
    size: tuple[int, int],
    redraws: int,
) -> BroadcastFrame | None:
    if centre[2] >= -1.0:  # at most 1 m above the grass: not a broadcast camera
        return None
    d = aim - centre
    d /= np.linalg.norm(d)
    tilt = math.degrees(math.acos(float(np.clip(d[2], -1.0, 1.0))))
    pan = math.degrees(math.atan2(float(d[0]), float(-d[1])))
    R = rotation_from_pan_tilt_roll(pan, tilt, roll)
    t = -R @ centre
    pp = image_centre + pp_offset if pp_fixed is None else np.array(pp_fixed)
    K = np.array([[f, 0.0, pp[0]], [0.0, alpha * f, pp[1]], [0.0, 0.0, 1.0]])
    dist = np.array([k1 if distortion else 0.0, 0.0, 0.0, 0.0, 0.0])
    cam = pts3 @ R.T + t
    visible = cam[:, 2] > 1e-6 * np.linalg.norm(centre)
    if dist[0] < 0:  # r (1 + k1 r^2) increases only for r^2 < 1 / (3 |k1|)
        r2 = np.full(len(cam), np.inf)
        r2[visible] = (cam[visible, 0] ** 2 + cam[visible, 1] ** 2) / cam[visible, 2] ** 2
        visible &= r2 < 1.0 / (3.0 * -dist[0])
    if visible.sum() < 4:
        return None
    idx = np.flatnonzero(visible)
    px = project_points(plane[idx], K, dist, R, t)
    w, h = size
    inside = (px[:, 0] >= 0) & (px[:, 0] <= w - 1) & (px[:, 1] >= 0) & (px[:, 1] <= h - 1)
    idx, px = idx[inside], px[inside]
    if len(idx) < 4:
        return None
    obj = plane[idx]
    if not in_general_position(obj):
        return None
    img = px + sigma * rng.normal(0.0, 1.0, px.shape)
    return BroadcastFrame(
        object_points=obj,
        image_points=img,
        image_points_exact=px,
        names=tuple(names[i] for i in idx),
        image_size=size,
        K=K,
        dist=dist,
        R=R,
        t=t,
        centre=centre,
        f=f,
        alpha=alpha,
        principal_point=(float(pp[0]), float(pp[1])),
        pan=pan,
        tilt=tilt,
        roll=roll,
        redraws=redraws,
    )


MIN_DEPTH = 0.5
"""Elements are clipped to the part at least this many metres in front of the camera."""
_LINE_SAMPLES = 400
_CIRCLE_SAMPLES = 720
_REFINEMENTS = 3
_REFINE_SAMPLES = 33


def _visible_mask(
    pts: F64, K: F64, dist: F64, R: F64, t: F64, size: tuple[int, int]
) -> tuple[npt.NDArray[np.bool_], F64]:
    """Which 3-D points are seen (in front of the camera by MIN_DEPTH, where the distortion is
    monotonic, projected inside the image) and their exact pixels (NaN where not seen)."""
    cam = pts @ R.T + t
    ok = cam[:, 2] > MIN_DEPTH
    if dist[0] < 0:
        r2 = np.full(len(cam), np.inf)
        r2[ok] = (cam[ok, 0] ** 2 + cam[ok, 1] ** 2) / cam[ok, 2] ** 2
        ok &= r2 < 1.0 / (3.0 * -dist[0])
    px = np.full((len(pts), 2), np.nan)
    if ok.any():
        px[ok] = project_points(pts[ok], K, dist, R, t)
    w, h = size
    with np.errstate(invalid="ignore"):
        ok &= (px[:, 0] >= 0) & (px[:, 0] <= w - 1) & (px[:, 1] >= 0) & (px[:, 1] <= h - 1)
    return ok, px


def _longest_run(mask: npt.NDArray[np.bool_]) -> tuple[int, int] | None:
    """The first and last index of the longest run of True."""
    if not mask.any():
        return None
    d = np.diff(np.r_[0, mask.astype(np.int8), 0])
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1
    i = int(np.argmax(ends - starts))
    return int(starts[i]), int(ends[i])


def _visible_segment(
    seg: F64, K: F64, dist: F64, R: F64, t: F64, size: tuple[int, int]
) -> tuple[float, float] | None:
    """The parameters (s0 < s1 in [0, 1]) of the visible part of the segment a + s (b - a)."""
    a, b = seg[0], seg[1]
    s = np.linspace(0.0, 1.0, _LINE_SAMPLES)

    def seen(values: F64) -> npt.NDArray[np.bool_]:
        return _visible_mask(a + values[:, None] * (b - a), K, dist, R, t, size)[0]

    run = _longest_run(seen(s))
    if run is None:
        return None
    i, j = run
    # Each end lies between a seen sample and the unseen one next to it: refine it on a finer
    # grid of that interval, three times (to about 1e-7 of the segment).
    brackets = [(float(s[i]), float(s[i - 1]) if i > 0 else None)]
    brackets.append((float(s[j]), float(s[j + 1]) if j + 1 < len(s) else None))
    ends = []
    for lo, hi in brackets:
        if hi is not None:
            for _ in range(_REFINEMENTS):
                grid = np.linspace(lo, hi, _REFINE_SAMPLES)
                ok = seen(grid)
                k = int(np.argmin(ok)) if not ok.all() else len(grid) - 1
                lo, hi = float(grid[max(k - 1, 0)]), float(grid[k])
        ends.append(lo)
    return ends[0], ends[1]


def pitch_observations(
    camera: PitchCamera,
    pitch: Template,
    rng: np.random.Generator,
    *,
    noise: float = 1.0,
    interior: int = 3,
    circle_points: int = 9,
    min_length: float = 10.0,
) -> PitchObservations:
    """What a camera sees of a field's elements, as an annotator marks them: for each segment
    (on the plane or off it) whose visible part (in front of the camera, where the distortion
    is monotonic, inside the image) spans at least `min_length` px, the two ends of that part
    then `interior` points evenly spaced between them; for each circle or arc seen along at
    least `min_length` px, `circle_points` points evenly spaced along its visible part. Points
    are projected with :func:`planecam.project_points` (so distortion bends lines) and get
    Gaussian noise of std `noise` px per coordinate from `rng`. ``truth`` is `camera`."""
    K, R, t, dist, size = camera.K, camera.R, camera.t, camera.dist, camera.image_size
    lines: list[tuple[str, F64, F64]] = []
    circles: list[tuple[str, F64, float, F64]] = []
    for name, seg in pitch.segments.items():
        part = _visible_segment(seg, K, dist, R, t, size)
        if part is None:
            continue
        s0, s1 = part
        params = np.r_[s0, s1, s0 + (s1 - s0) * np.arange(1, interior + 1) / (interior + 1)]
        pts = seg[0] + params[:, None] * (seg[1] - seg[0])
        px = project_points(pts, K, dist, R, t)
        if float(np.hypot(*(px[1] - px[0]))) < min_length:
            continue
        planar = not seg[:, 2].any()
        lines.append(
            (
                name,
                seg[:, :2].copy() if planar else seg.copy(),
                px + noise * rng.normal(0, 1, px.shape),
            )
        )
    for name, arc in pitch.arcs.items():
        pts = arc.points(_CIRCLE_SAMPLES)
        seen, px_all = _visible_mask(pts, K, dist, R, t, size)
        idx = np.flatnonzero(seen)
        if len(idx) < 3:
            continue
        pick = np.unique(np.round(np.linspace(0, len(idx) - 1, circle_points)).astype(int))
        px = px_all[idx[pick]]
        if len(px) < 3 or float(np.ptp(px, axis=0).max()) < min_length:
            continue
        circles.append(
            (
                name,
                arc.centre[:2].copy(),
                float(arc.radius),
                px + noise * rng.normal(0, 1, px.shape),
            )
        )
    return PitchObservations(tuple(lines), tuple(circles), size, truth=camera)


def simulate_pitch_frames(
    seed: int,
    n_frames: int = 1,
    *,
    image_size: tuple[int, int] = (1280, 720),
    noise: float = 1.0,
    distortion: bool = True,
    principal_point: PrincipalPoint = "prior",
    alpha: float = 1.0,
    pitch: Template | None = None,
    interior: int = 3,
    circle_points: int = 9,
    min_length: float = 10.0,
) -> list[PitchObservations]:
    """Simulated broadcast frames as line, circle and goal observations: the cameras of
    :func:`simulate_broadcast` with the same `seed` and options (so frame i has the camera of
    its frame i), and per frame what :func:`pitch_observations` sees of the `pitch` (default:
    the FIFA pitch): each visible segment's visible ends plus `interior` points between them
    (goal posts and crossbars as 3-D segments), `circle_points` points along each visible
    circle or arc, with Gaussian noise of std `noise` px; the true camera in ``truth``.
    Deterministic per seed: the element noise comes from ``numpy.random.default_rng([seed,
    18])``, frame after frame.

    Measured on 1000 frames of seed 0 at 1280 x 720 (``tests/test_pitch_frames.py``): 2 to
    13 visible lines per frame (goal posts and crossbars included), median 10 (5th-95th
    percentile 5-12); on the pitch plane median 8, and 99.5 % of the frames show at least 4;
    95 % show a circle or arc (63 % one, 31 % two).

    Raises InvalidInputError as :func:`simulate_broadcast`, and for a negative `interior`,
    `circle_points` below 3 or a negative `min_length`.
    """
    interior_ = _int(interior, "interior", 0, None, "an integer >= 0")
    circle_ = _int(circle_points, "circle_points", 3, None, "an integer >= 3")
    min_len = _real(min_length, "min_length", positive=False)
    sigma = _real(noise, "noise", positive=False)
    if pitch is None:
        pitch = soccer_pitch()
    frames = simulate_broadcast(
        seed,
        n_frames,
        image_size=image_size,
        noise=noise,
        distortion=distortion,
        principal_point=principal_point,
        alpha=alpha,
        pitch=pitch,
    )
    rng = np.random.default_rng([int(seed), 18])
    return [
        pitch_observations(
            PitchCamera(fr.K, fr.R, fr.t, fr.dist, fr.image_size),
            pitch,
            rng,
            noise=sigma,
            interior=interior_,
            circle_points=circle_,
            min_length=min_len,
        )
        for fr in frames
    ]
