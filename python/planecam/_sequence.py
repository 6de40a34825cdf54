"""One camera over a sequence of frames: :func:`calibrate_sequence` and its
:class:`SequenceResult`, and :func:`split_shots`. The model and the numbers are in
``docs/sequences.md``; the math is the Rust core's ``sequence`` module (this module only
wraps its arrays)."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Optional, Union

import numpy as np
import numpy.typing as npt

from . import _planecam
from ._planecam import (
    DEFAULT_MIN_SHOT_FRAMES,
    DEFAULT_SEQUENCE_CENTER,
    DEFAULT_SEQUENCE_DISTORTION,
    DEFAULT_SEQUENCE_MAX_ITERATIONS,
)

__all__ = ["SequenceResult", "calibrate_sequence", "split_shots"]

F64 = npt.NDArray[np.float64]
Frame = Mapping[str, Any]
Smoothness = Optional[Mapping[str, float]]
Alpha = Union[str, float, None]


@dataclass(frozen=True, eq=False)
class SequenceResult:
    """The result of :func:`calibrate_sequence` for T frames.

    Per frame: ``f`` (T,) px, ``K`` (T, 3, 3), ``R`` (T, 3, 3) and ``t`` (T, 3) (world to
    camera, X_cam = R X + t; t = -R center for the frames of the shared fit), ``rvecs`` (T, 3)
    (Rodrigues vectors of R), ``frame_rms`` (T,) px (over the frame's points and curve pixels),
    ``in_fit`` (T,) bool (in the shared fit) and ``solved_alone`` (T,) bool (whether
    :func:`planecam.estimate` solves the frame alone). Shared: ``center`` (3,) in the plane's
    frame, ``principal_point`` (cx, cy), ``alpha``, ``dist`` (5,) (k1, k2, p1, p2, k3).

    ``std``: the standard deviations from the joint covariance, a dict of arrays: ``"f"``
    (T,) px, ``"rotation"`` (T, 3) radians about the camera's x, y, z axes, ``"center"`` (3,),
    ``"principal_point"`` (2,), ``"alpha"`` (a float) and ``"dist"`` (5,) (zero where not
    estimated). The pixel noise they are scaled by is ``pixel_sigma`` (the given ``sigma``, or
    estimated from all residuals).

    ``flagged_frames``: the frames left out of the shared fit (a cut to another camera, a
    replay, wrong annotations, no observations), with the reason of each in ``flagged``
    (frame, reason). A flagged frame that :func:`planecam.estimate` solves alone carries its
    own camera in the per-frame rows; one that cannot be solved at all has NaN rows.
    """

    f: F64
    K: F64
    R: F64
    t: F64
    rvecs: F64
    center: F64
    principal_point: tuple[float, float]
    alpha: float
    dist: F64
    std: dict[str, Any]
    frame_rms: F64
    flagged: tuple[tuple[int, str], ...]
    in_fit: npt.NDArray[np.bool_]
    solved_alone: npt.NDArray[np.bool_]
    pixel_sigma: float
    iterations: int
    converged: bool
    warnings: tuple[str, ...]

    @property
    def flagged_frames(self) -> list[int]:
        """The indices of the flagged frames, in order."""
        return [i for i, _ in self.flagged]

    def __len__(self) -> int:
        return len(self.f)


def calibrate_sequence(
    frames: Sequence[Frame],
    image_size: tuple[float, float],
    *,
    center: str = DEFAULT_SEQUENCE_CENTER,
    smoothness: Smoothness = None,
    alpha: Alpha = None,
    alpha_sigma: float | None = None,
    principal_point_sigma: float | None = None,
    distortion: str = DEFAULT_SEQUENCE_DISTORTION,
    sigma: float | None = None,
    max_iterations: int = DEFAULT_SEQUENCE_MAX_ITERATIONS,
    threads: int | None = None,
    progress: Callable[[int, float], object] | None = None,
) -> SequenceResult:
    """One camera over the frames of a shot: the camera centre, principal point, alpha and
    distortion shared, the rotation and f (the zoom) per frame (``docs/sequences.md``).

    frames: a list of dicts of what :func:`planecam.estimate` takes per frame:
        ``object_points`` / ``image_points`` (plane coordinates (N, 2) and pixels),
        ``lines``, ``circles``, ``off_plane`` (and optionally ``image_size``, which must then
        equal the sequence's). A frame may have few observations (two lines and an arc) or
        none (it is flagged).
    image_size: (width, height) of every frame, px; the principal point's prior is centred on
        the image centre.
    center: ``"shared"`` (the only model: frames with their own centres are independent, solve
        them with :func:`planecam.estimate`).
    smoothness: None (off), or a dict of random-walk priors between consecutive frames:
        ``"log_f"`` the std of ln(f[i+1] / f[i]) (0.01: about 1 % of zoom per frame) and
        ``"rotation"`` the std of each component of the rotation between frames, in degrees.
    alpha, alpha_sigma: as :func:`planecam.estimate` (default: square pixels under the prior of
        std 0.005 in ln alpha).
    principal_point_sigma: the std (px) of the principal point's prior (default: 3 % of the
        image diagonal, as ``estimate``; 0: at the image centre).
    distortion: ``"auto"`` or ``"k1"`` (k1 shared, under its zero-mean prior of std 0.25) or
        ``"none"`` (the pinhole).
    sigma: the pixel noise, px, if known (else estimated from all residuals).
    max_iterations: the limit of the joint refinement's iterations.
    threads: the threads the frames' work runs on (None: all cores; 1: the calling thread).
        The result is the same on any number.
    progress: called as ``progress(iteration, cost)`` after each accepted step (with the GIL;
        an exception it raises stops the fit and is raised).

    Runs without the GIL; Ctrl-C stops it. Raises InvalidInputError naming the frame
    (``frames[3]: lines[0]: pixel 1 is NaN``) for bad input, and for an empty sequence or one
    in which no frame can be solved alone.
    """
    d = _planecam._calibrate_sequence(
        frames,
        image_size,
        center=center,
        smoothness=smoothness,
        alpha=alpha,
        alpha_sigma=alpha_sigma,
        principal_point_sigma=principal_point_sigma,
        distortion=distortion,
        sigma=sigma,
        max_iterations=max_iterations,
        threads=threads,
        progress=progress,
    )
    f = np.asarray(d["f"], dtype=np.float64)
    r = np.asarray(d["R"], dtype=np.float64)
    cx, cy = d["principal_point"]
    k = np.zeros((len(f), 3, 3))
    k[:, 0, 0] = f
    k[:, 1, 1] = d["alpha"] * f
    k[:, 0, 2] = cx
    k[:, 1, 2] = cy
    k[:, 2, 2] = 1.0
    k[~np.isfinite(f)] = np.nan
    return SequenceResult(
        f=f,
        K=k,
        R=r,
        t=np.asarray(d["t"], dtype=np.float64),
        rvecs=np.asarray(d["rvecs"], dtype=np.float64),
        center=np.asarray(d["center"], dtype=np.float64),
        principal_point=(float(cx), float(cy)),
        alpha=float(d["alpha"]),
        dist=np.asarray(d["dist"], dtype=np.float64),
        std=dict(d["std"]),
        frame_rms=np.asarray(d["frame_rms"], dtype=np.float64),
        flagged=tuple((int(i), str(s)) for i, s in d["flagged"]),
        in_fit=np.asarray(d["in_fit"], dtype=bool),
        solved_alone=np.asarray(d["solved_alone"], dtype=bool),
        pixel_sigma=float(d["pixel_sigma"]),
        iterations=int(d["iterations"]),
        converged=bool(d["converged"]),
        warnings=tuple(d["warnings"]),
    )


def split_shots(
    frames: Sequence[Frame],
    image_size: tuple[float, float],
    *,
    min_frames: int = DEFAULT_MIN_SHOT_FRAMES,
    alpha: Alpha = None,
    alpha_sigma: float | None = None,
    principal_point_sigma: float | None = None,
    distortion: str = DEFAULT_SEQUENCE_DISTORTION,
) -> list[range]:
    """The shots of a sequence: consecutive ranges of frame indices that cover every frame
    in order (``frames[s.start:s.stop]`` for each ``s``; ``list(s)`` its indices).

    Each frame is solved alone (:func:`planecam.estimate`, options as
    :func:`calibrate_sequence`); consecutive frames whose camera centres agree (a squared
    Mahalanobis distance under the frame's own covariance of at most 25 from the current shot's
    centre, the median of its last 25 solved frames) form a shot; a run of `min_frames`
    frames that all disagree with it (by at least 10 % of its distance from the plane's origin)
    starts a new one. A single frame
    that disagrees stays in its shot (:func:`calibrate_sequence` flags it), and so do frames
    that cannot be solved alone.
    """
    shots = _planecam._split_shots(
        frames,
        image_size,
        min_frames=min_frames,
        alpha=alpha,
        alpha_sigma=alpha_sigma,
        principal_point_sigma=principal_point_sigma,
        distortion=distortion,
    )
    return [range(a, b) for a, b in shots]
