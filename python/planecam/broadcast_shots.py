"""Simulated broadcast shots for :func:`planecam.calibrate_sequence`: one camera on a tripod
(a fixed centre, principal point and lens) panning, tilting and zooming smoothly at 25 frames
per second, what it sees of the pitch per frame (the lines and circles of
:func:`planecam.broadcast.pitch_observations`, with annotation noise), some frames with only 2
or 3 elements, and optionally a cut to a second camera (another centre, principal point and
lens) after a given frame. The truth comes with the frames.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ._errors import InvalidInputError
from ._planecam import DISTORTION_SIGMA, PRINCIPAL_POINT_SIGMA_FRACTION
from .broadcast import (
    CAMERA_BEHIND_TOUCH_LINE,
    CAMERA_HEIGHT,
    pitch_observations,
    rotation_from_pan_tilt_roll,
)
from .pitch import PitchCamera, PitchObservations, Template, soccer_pitch

__all__ = ["SimulatedShot", "simulate_shot"]

F64 = npt.NDArray[np.float64]

SHOT_FOCAL_RANGE_1280 = (1700.0, 4200.0)
"""The range (px, at an image width of 1280, scaled with the width) of a shot's zoom."""
SECOND_CAMERA_OFFSET = (35.0, -12.0, -6.0)
"""Where the second camera of a cut stands relative to the first (m, pitch frame)."""


@dataclass(frozen=True, eq=False)
class SimulatedShot:
    """A simulated shot and its truth.

    - ``frames``: per frame its :class:`planecam.pitch.PitchObservations` (``truth`` its true
      camera); :meth:`kwargs` gives them as :func:`planecam.calibrate_sequence` takes them;
    - ``f`` (T,), ``R`` (T, 3, 3), ``t`` (T, 3), ``centre`` (T, 3): the true cameras (X_cam =
      R X + t, centre = -R^T t), ``principal_point`` (T, 2), ``dist`` (T, 5);
    - ``camera`` (T,) int: 0 for the shot's camera, 1 for the second camera after the cut;
    - ``weak`` (T,) bool: the frames reduced to 2 or 3 elements;
    - ``fps``: frames per second.
    """

    frames: tuple[PitchObservations, ...]
    f: F64
    R: F64
    t: F64
    centre: F64
    principal_point: F64
    dist: F64
    camera: npt.NDArray[np.int64]
    weak: npt.NDArray[np.bool_]
    fps: float

    def kwargs(self) -> list[dict[str, object]]:
        """The frames as dicts of ``estimate``'s observations (``estimate_kwargs``)."""
        return [fr.estimate_kwargs() for fr in self.frames]

    def __len__(self) -> int:
        return len(self.frames)


def _smooth(rng: np.random.Generator, n: int, fps: float, periods: tuple[float, float]) -> F64:
    """A smooth trajectory in [-1, 1] over n frames: two sinusoids of random phase with periods
    (seconds) drawn in `periods`, mixed."""
    time = np.arange(n) / fps
    out = np.zeros(n)
    weights = (0.7, 0.3)
    for w in weights:
        period = rng.uniform(*periods)
        out += w * np.sin(2.0 * math.pi * time / period + rng.uniform(0, 2 * math.pi))
    return out / sum(weights)


def simulate_shot(
    seed: int,
    n_frames: int = 250,
    *,
    image_size: tuple[int, int] = (1280, 720),
    noise: float = 1.0,
    distortion: bool = True,
    cut_after: int | None = None,
    weak_fraction: float = 0.08,
    fps: float = 25.0,
    pitch: Template | None = None,
) -> SimulatedShot:
    """A simulated shot of `n_frames` frames at `fps` frames per second (deterministic per
    `seed`, one ``numpy.random.default_rng(seed)`` stream).

    The camera stands at a fixed centre drawn as :func:`planecam.simulate_broadcast`'s (about
    45 m behind the near touch line, 17 m high), with one principal point (offset from the image
    centre by a Gaussian of std 3 % of the diagonal) and, with `distortion`, one k1 (std 0.25).
    Its aim point moves smoothly over the pitch (x within +-35 m, y within +-15 m; periods of 6
    to 20 s), its zoom smoothly in :data:`SHOT_FOCAL_RANGE_1280` (periods 5 to 15 s), its roll
    stays within +-0.5 degree. Per frame :func:`planecam.broadcast.pitch_observations` (noise
    `noise` px per coordinate, 3 interior points per line, 9 per circle). A share
    `weak_fraction` of the frames (drawn at random) keep only 2 or 3 of their elements (two
    lines and an arc or three lines where they have them): frames that cannot be solved alone.
    With `cut_after` = k the frames after frame k come from a second camera (centre moved by
    :data:`SECOND_CAMERA_OFFSET`, its own principal point and k1).

    Raises InvalidInputError for `n_frames` outside 1 to 100000, `cut_after` outside 0 to
    n_frames - 2, a `weak_fraction` outside [0, 1] or a non-positive `fps`.
    """
    if not (isinstance(n_frames, int) and 1 <= n_frames <= 100_000):
        raise InvalidInputError(
            f"n_frames must be an integer in 1 to 100000; got {n_frames!r}", "n_frames"
        )
    if cut_after is not None and not (
        isinstance(cut_after, int) and 0 <= cut_after <= n_frames - 2
    ):
        raise InvalidInputError(
            f"cut_after must be None or a frame index in 0 to n_frames - 2; got {cut_after!r}",
            "cut_after",
        )
    if not 0.0 <= weak_fraction <= 1.0:
        raise InvalidInputError(
            f"weak_fraction must be in [0, 1]; got {weak_fraction!r}", "weak_fraction"
        )
    if not (math.isfinite(fps) and fps > 0):
        raise InvalidInputError(f"fps must be a positive number; got {fps!r}", "fps")
    if pitch is None:
        pitch = soccer_pitch()
    w, h = image_size
    rng = np.random.default_rng(seed)
    hw = float(np.abs(pitch.keypoint_array(planar=True)[1]).max(axis=0)[1])
    diag = math.hypot(w, h)

    def camera_setup() -> tuple[F64, F64, float]:
        pp = np.array([(w - 1) / 2.0, (h - 1) / 2.0]) + rng.normal(
            0.0, PRINCIPAL_POINT_SIGMA_FRACTION * diag, 2
        )
        k1 = float(rng.normal(0.0, DISTORTION_SIGMA[0])) if distortion else 0.0
        # Keep the lens monotonic over the image (as simulate_broadcast's frames).
        k1 = max(k1, -0.3)
        return pp, np.array([k1, 0.0, 0.0, 0.0, 0.0]), float(rng.uniform(-0.5, 0.5))

    centre0 = np.array([0.0, hw + CAMERA_BEHIND_TOUCH_LINE, -CAMERA_HEIGHT]) + rng.normal(
        0.0, (2.0, 4.0, 2.0)
    )
    cameras = [(centre0, *camera_setup())]
    if cut_after is not None:
        cameras.append((centre0 + np.array(SECOND_CAMERA_OFFSET), *camera_setup()))
    aim_x = 35.0 * _smooth(rng, n_frames, fps, (6.0, 20.0))
    aim_y = 15.0 * _smooth(rng, n_frames, fps, (6.0, 20.0))
    f_lo, f_hi = (v * w / 1280.0 for v in SHOT_FOCAL_RANGE_1280)
    zoom = 0.5 * (1.0 + _smooth(rng, n_frames, fps, (5.0, 15.0)))
    f_all = np.exp(np.log(f_lo) + zoom * (np.log(f_hi) - np.log(f_lo)))
    weak = rng.uniform(size=n_frames) < weak_fraction
    obs_rng = np.random.default_rng([int(seed), 19])
    frames: list[PitchObservations] = []
    rs, ts, cs, pps, dists, which = [], [], [], [], [], []
    for i in range(n_frames):
        cam = 1 if cut_after is not None and i > cut_after else 0
        centre, pp, dist, roll = cameras[cam]
        aim = np.array([aim_x[i], aim_y[i], 0.0])
        d = (aim - centre) / np.linalg.norm(aim - centre)
        tilt = math.degrees(math.acos(float(np.clip(d[2], -1.0, 1.0))))
        pan = math.degrees(math.atan2(float(d[0]), float(-d[1])))
        r = rotation_from_pan_tilt_roll(pan, tilt, roll)
        t = -r @ centre
        f = float(f_all[i])
        k = np.array([[f, 0.0, pp[0]], [0.0, f, pp[1]], [0.0, 0.0, 1.0]])
        obs = pitch_observations(PitchCamera(k, r, t, dist, (w, h)), pitch, obs_rng, noise=noise)
        if weak[i]:
            plane_lines = [ln for ln in obs.lines if ln[1].shape == (2, 2)]
            if obs.circles and len(plane_lines) >= 2:
                obs = PitchObservations(
                    tuple(plane_lines[:2]), obs.circles[:1], obs.image_size, truth=obs.truth
                )
            else:
                obs = PitchObservations(tuple(plane_lines[:3]), (), obs.image_size, truth=obs.truth)
        frames.append(obs)
        rs.append(r)
        ts.append(t)
        cs.append(centre)
        pps.append(pp)
        dists.append(dist)
        which.append(cam)
    return SimulatedShot(
        frames=tuple(frames),
        f=f_all.copy(),
        R=np.array(rs),
        t=np.array(ts),
        centre=np.array(cs),
        principal_point=np.array(pps),
        dist=np.array(dists),
        camera=np.array(which, dtype=np.int64),
        weak=weak,
        fps=float(fps),
    )
