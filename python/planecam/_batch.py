"""Many problems in one call: :func:`solve_p4p_batch`, its :class:`BatchResult` and the
per-problem :class:`Status` codes; :func:`estimate_batch` (``estimate`` over many frames) and
its :class:`EstimateBatch` columns; :func:`estimate_robust_batch` (``estimate_robust`` over
many frames) and its :class:`RobustEstimateBatch` columns."""

from __future__ import annotations

import enum
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _planecam
from ._planecam import (
    DEFAULT_DEGENERACY_TOL,
    DEFAULT_MAX_ITERATIONS,
    DEFAULT_PLANARITY_TOL,
    DEFAULT_REFINE,
    DEFAULT_ROBUST_ALPHA_RANGE,
    DEFAULT_ROBUST_CONFIDENCE,
    DEFAULT_ROBUST_LOCAL_OPTIMIZATION,
    DEFAULT_ROBUST_MAX_ITERATIONS,
    DEFAULT_ROBUST_REFINE_ITERATIONS,
    DEFAULT_ROBUST_THRESHOLD,
    Estimate,
    RobustEstimate,
)

__all__ = [
    "BATCH_STATUSES",
    "BatchResult",
    "EstimateBatch",
    "RobustEstimateBatch",
    "Status",
    "estimate_batch",
    "estimate_robust_batch",
    "solve_p4p_batch",
]


class Status(enum.IntEnum):
    """Outcome of one problem of :func:`solve_p4p_batch` (the values of ``BatchResult.status``).

    ``INVALID_INPUT``, ``DEGENERATE`` and ``NO_REAL_SOLUTION`` are the cases in which
    :func:`planecam.solve_p4p` raises ``InvalidInputError``, ``DegenerateError`` and
    ``NoRealSolutionError``. The values are those of the Rust core's ``batch::Status``.
    """

    OK = 0
    INVALID_INPUT = 1
    DEGENERATE = 2
    NO_REAL_SOLUTION = 3


@dataclass(frozen=True)
class BatchResult:
    """Results of :func:`solve_p4p_batch` for B problems, as arrays indexed by problem.

    ``f`` (B,) and ``alpha`` (B,) the intrinsics, ``R`` (B, 3, 3) and ``t`` (B, 3) the pose
    (world to camera, X_cam = R X + t), ``reprojection_error`` (B,) the RMS reprojection error
    in pixels, ``conditioning`` (B,) the eq. (11) conditioning kappa (as ``Solution``),
    ``status`` (B,) int8 :class:`Status` codes and ``ok`` (B,) bool (``status == Status.OK``).
    Rows that failed hold NaN in every float array.
    """

    f: npt.NDArray[np.float64]
    alpha: npt.NDArray[np.float64]
    R: npt.NDArray[np.float64]
    t: npt.NDArray[np.float64]
    reprojection_error: npt.NDArray[np.float64]
    conditioning: npt.NDArray[np.float64]
    status: npt.NDArray[np.int8]
    ok: npt.NDArray[np.bool_]

    def __len__(self) -> int:
        return len(self.f)


def solve_p4p_batch(
    object_points: npt.ArrayLike,
    image_points: npt.ArrayLike,
    principal_point: npt.ArrayLike,
    *,
    degeneracy_tol: float = DEFAULT_DEGENERACY_TOL,
    planarity_tol: float = DEFAULT_PLANARITY_TOL,
) -> BatchResult:
    """`planecam.solve_p4p` for B problems with N points each, in one call.

    Each row's result equals `solve_p4p` on that row bit for bit. A row that fails gets its
    `Status` and NaN results, never an exception; `InvalidInputError` is raised only for arrays
    of the wrong shape (or options out of range). From 4096 problems on, the batch runs on all
    cores with the GIL released.

    Args:
        object_points: (N, 2|3) shared by all problems, or (B, N, 2|3).
        image_points: (B, N, 2) pixels.
        principal_point: (cx, cy) in pixels shared, or (B, 2).
        degeneracy_tol: as in `solve_p4p` (default DEFAULT_DEGENERACY_TOL).
        planarity_tol: as in `solve_p4p` (default DEFAULT_PLANARITY_TOL).

    Returns:
        The `BatchResult`: (B,) f, alpha, reprojection_error, conditioning, ok and status,
        (B, 3, 3) R and (B, 3) t.
    """
    f, alpha, r, t, rms, kappa, status = _planecam._solve_p4p_batch(
        object_points,
        image_points,
        principal_point,
        degeneracy_tol=degeneracy_tol,
        planarity_tol=planarity_tol,
    )
    return BatchResult(
        f=f,
        alpha=alpha,
        R=r,
        t=t,
        reprojection_error=rms,
        conditioning=kappa,
        status=status,
        ok=status == Status.OK,
    )


BATCH_STATUSES = ("ok", "invalid_input", "degenerate", "no_real_solution")
"""The values of ``EstimateBatch.status``: ``"ok"``, or the kind of error the single
:func:`planecam.estimate` call raises for that frame (``InvalidInputError``,
``DegenerateError``, ``NoRealSolutionError``)."""


@dataclass(frozen=True, eq=False)
class _FrameColumns:
    """The columns shared by :class:`EstimateBatch` and :class:`RobustEstimateBatch`."""

    f: npt.NDArray[np.float64]
    alpha: npt.NDArray[np.float64]
    K: npt.NDArray[np.float64]
    R: npt.NDArray[np.float64]
    t: npt.NDArray[np.float64]
    rvecs: npt.NDArray[np.float64]
    dist: npt.NDArray[np.float64]
    principal_point: npt.NDArray[np.float64]
    rms: npt.NDArray[np.float64]
    pixel_sigma: npt.NDArray[np.float64]
    converged: npt.NDArray[np.bool_]
    iterations: npt.NDArray[np.int64]
    std: dict[str, npt.NDArray[np.float64]]
    status: npt.NDArray[np.str_]
    message: npt.NDArray[np.str_]
    ok: npt.NDArray[np.bool_]
    _results: Any = field(repr=False)

    def __len__(self) -> int:
        return len(self.f)

    def _frame(self, i: int) -> Any:
        n = len(self)
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not -n <= i < n:
            raise IndexError(f"frame index must be an integer in [-{n}, {n}); got {i!r}")
        return self._results.frame(int(i) % n)


def _columns(results: Any) -> dict[str, Any]:
    """The keyword arguments of :class:`_FrameColumns` from a compiled batch's columns."""
    c = results.columns()
    status = np.array(c.pop("status"), dtype=np.str_)
    c["message"] = np.array(c["message"], dtype=np.str_)
    return dict(c, status=status, ok=status == "ok", _results=results)


@dataclass(frozen=True, eq=False)
class EstimateBatch(_FrameColumns):
    """Results of :func:`estimate_batch` for T frames, as columns indexed by frame.

    ``f``, ``alpha`` (T,); ``K``, ``R`` (T, 3, 3); ``t``, ``rvecs`` (T, 3) (X_cam = R X + t);
    ``dist`` (T, 5) (k1, k2, p1, p2, k3); ``principal_point`` (T, 2); ``rms`` (T,) the RMS
    reprojection error (px, as ``Estimate.reprojection_error``); ``pixel_sigma`` (T,);
    ``converged`` (T,) bool; ``iterations`` (T,) int (-1 for failed frames); ``std`` a dict of
    (T,) arrays under the names of ``Estimate.std`` (f, alpha, cx, cy, k1, ..., tz);
    ``status`` (T,) strings of :data:`BATCH_STATUSES` and ``message`` (T,) the error's message
    ("" when ok); ``ok`` (T,) bool. Failed frames hold NaN in every float column.
    :meth:`frame` gives frame i's full :class:`planecam.Estimate` (or raises its error).
    """

    def frame(self, i: int) -> Estimate:
        """Frame ``i``'s :class:`planecam.Estimate`, equal to ``planecam.estimate(**frames[i],
        ...)``; raises the error that call raises when the frame failed (``status[i]`` says
        which kind)."""
        result: Estimate = self._frame(i)
        return result


@dataclass(frozen=True, eq=False)
class RobustEstimateBatch(_FrameColumns):
    """Results of :func:`estimate_robust_batch` for T frames, as columns indexed by frame.

    The columns of :class:`EstimateBatch` (those of the estimate on each frame's inliers; ``rms``
    over the inliers, as ``RobustEstimate.reprojection_error``; ``iterations`` its
    Levenberg-Marquardt steps, ``RobustEstimate.refine_iterations``), and ``n_inliers`` (T,) int,
    the inliers of each frame (``RobustEstimate.n_inliers``: with lines or circles, the inlier
    elements of every kind; -1 for failed frames). :meth:`frame` gives frame i's full
    :class:`planecam.RobustEstimate` (its masks, samples, rejections) or raises its error.
    """

    n_inliers: npt.NDArray[np.int64]

    def frame(self, i: int) -> RobustEstimate:
        """Frame ``i``'s :class:`planecam.RobustEstimate`, equal to
        ``planecam.estimate_robust(**frames[i], ...)``; raises the error that call raises when
        the frame failed (``status[i]`` says which kind; a frame without a model raises
        ``NoModelError``, status ``"invalid_input"``)."""
        result: RobustEstimate = self._frame(i)
        return result


def estimate_batch(
    frames: Sequence[Mapping[str, Any]],
    principal_point: Sequence[float] | npt.NDArray[np.floating] | None = None,
    image_size: Sequence[float] | npt.NDArray[np.floating] | None = None,
    *,
    alpha: str | float | None = None,
    alpha_sigma: float | None = None,
    principal_point_sigma: float | None = None,
    distortion: str | Sequence[float] | npt.NDArray[np.floating] | None = None,
    distortion_sigma: tuple[float, float] | None = None,
    fix_alpha: float | None = None,
    refine: bool = DEFAULT_REFINE,
    sigma: float | None = None,
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
    degeneracy_tol: float = DEFAULT_DEGENERACY_TOL,
    planarity_tol: float = DEFAULT_PLANARITY_TOL,
    threads: int | None = None,
) -> EstimateBatch:
    """:func:`planecam.estimate` on each of T frames with the same options, in one call.

    ``frames``: a list of dicts, each of what ``estimate`` takes as observations:
    ``object_points`` / ``image_points``, ``lines``, ``circles``, ``off_plane`` (any of them
    may be missing or None, as in ``estimate``). The other arguments are ``estimate``'s, shared
    by every frame. ``threads``: None for all cores (rayon's pool), 1 for the calling thread
    only, or a number of threads. The GIL is released while the frames are solved.

    Each frame's result equals the single ``estimate`` call's bit for bit. A frame that fails
    (wrong shape, too few elements, NaN, degenerate, no solution) gets its status and message
    and NaN columns; it never fails the batch. Raised for the batch as a whole
    (``InvalidInputError``, argument ``"frames"`` naming the frame where there is one): an
    empty list, something that is not a list of dicts, a frame key that is not one of the five,
    and invalid options; ``KeyboardInterrupt`` on Ctrl-C (asked between rounds of frames).
    """
    results = _planecam._estimate_batch(
        frames,
        principal_point,
        image_size,
        alpha=alpha,
        alpha_sigma=alpha_sigma,
        principal_point_sigma=principal_point_sigma,
        distortion=distortion,
        distortion_sigma=distortion_sigma,
        fix_alpha=fix_alpha,
        refine=refine,
        sigma=sigma,
        max_iterations=max_iterations,
        degeneracy_tol=degeneracy_tol,
        planarity_tol=planarity_tol,
        threads=threads,
    )
    return EstimateBatch(**_columns(results))


def estimate_robust_batch(
    frames: Sequence[Mapping[str, Any]],
    principal_point: Sequence[float] | npt.NDArray[np.floating] | None = None,
    image_size: Sequence[float] | npt.NDArray[np.floating] | None = None,
    *,
    alpha: str | float | None = None,
    alpha_sigma: float | None = None,
    threshold: float = DEFAULT_ROBUST_THRESHOLD,
    confidence: float = DEFAULT_ROBUST_CONFIDENCE,
    max_iterations: int = DEFAULT_ROBUST_MAX_ITERATIONS,
    seed: int | None = None,
    fix_alpha: float | None = None,
    f_range: tuple[float, float] | None = None,
    alpha_range: tuple[float, float] = DEFAULT_ROBUST_ALPHA_RANGE,
    min_inliers: int | None = None,
    local_optimization: bool = DEFAULT_ROBUST_LOCAL_OPTIMIZATION,
    sigma: float | None = None,
    refine_iterations: int = DEFAULT_ROBUST_REFINE_ITERATIONS,
    degeneracy_tol: float = DEFAULT_DEGENERACY_TOL,
    planarity_tol: float = DEFAULT_PLANARITY_TOL,
    threads: int | None = None,
) -> RobustEstimateBatch:
    """:func:`planecam.estimate_robust` on each of T frames with the same options, in one call.

    Each frame's result equals the single ``estimate_robust`` call's bit for bit (the same
    sampling from the same seed; only the scheduling differs). A frame that fails (wrong shape,
    too few elements, NaN, degenerate, no model found) gets its status and message and NaN
    columns; it never fails the batch. Raised for the batch as a whole (``InvalidInputError``,
    argument ``"frames"`` naming the frame where there is one): an empty list, something that
    is not a list of dicts, a frame key that is not one of the six, a frame's ``image_size``
    other than the batch's, and invalid options (argument named as in ``estimate_robust``);
    ``KeyboardInterrupt`` on Ctrl-C (asked between rounds of frames). The GIL is released while
    the frames are solved.

    ``scores`` (PROSAC's per-point order) is not an option: the batch samples every frame
    without scores (call ``estimate_robust`` per frame to use them).

    Args:
        frames: a list of dicts, each of what ``estimate_robust`` takes as observations:
            ``object_points`` / ``image_points``, ``lines``, ``circles``, ``off_plane`` (any
            may be missing or None), and optionally ``image_size``, which must then equal the
            batch's (so that ``PitchObservations.estimate_kwargs()`` can be passed as it is).
        principal_point: (cx, cy) in px shared by every frame, as in ``estimate_robust``.
        image_size: (w, h) in px shared by every frame, as in ``estimate_robust``.
        alpha: as in ``estimate_robust``.
        alpha_sigma: as in ``estimate_robust``.
        threshold: the inlier threshold in px, as in ``estimate_robust`` (default
            DEFAULT_ROBUST_THRESHOLD).
        confidence: as in ``estimate_robust`` (default DEFAULT_ROBUST_CONFIDENCE).
        max_iterations: the most samples drawn per frame (default
            DEFAULT_ROBUST_MAX_ITERATIONS).
        seed: the sampler's seed, the same for every frame (None: 0).
        fix_alpha: the older spelling of ``alpha=<number>``.
        f_range: as in ``estimate_robust`` (None: from each frame's image points).
        alpha_range: as in ``estimate_robust`` (default DEFAULT_ROBUST_ALPHA_RANGE).
        min_inliers: the fewest inliers of an answer, as in ``estimate_robust``: None (as
            ``estimate_robust`` without it) for DEFAULT_ROBUST_MIN_INLIERS, lowered to a frame's
            count for smaller frames; a number larger than a frame's correspondences (with
            lines, circles or off_plane: elements) is that frame's error.
        local_optimization: as in ``estimate_robust`` (default
            DEFAULT_ROBUST_LOCAL_OPTIMIZATION).
        sigma: as in ``estimate_robust``.
        refine_iterations: as in ``estimate_robust`` (default
            DEFAULT_ROBUST_REFINE_ITERATIONS).
        degeneracy_tol: as in ``solve_p4p`` (default DEFAULT_DEGENERACY_TOL).
        planarity_tol: as in ``solve_p4p`` (default DEFAULT_PLANARITY_TOL).
        threads: None for all cores (rayon's pool), 1 for the calling thread only, or a
            number of threads.

    Returns:
        The :class:`RobustEstimateBatch`: the columns of :class:`EstimateBatch` with
        ``n_inliers``; ``frame(i)`` the whole ``RobustEstimate``.
    """
    results = _planecam._estimate_robust_batch(
        frames,
        principal_point,
        image_size,
        alpha=alpha,
        alpha_sigma=alpha_sigma,
        threshold=threshold,
        confidence=confidence,
        max_iterations=max_iterations,
        seed=seed,
        fix_alpha=fix_alpha,
        f_range=f_range,
        alpha_range=alpha_range,
        min_inliers=min_inliers,
        local_optimization=local_optimization,
        sigma=sigma,
        refine_iterations=refine_iterations,
        degeneracy_tol=degeneracy_tol,
        planarity_tol=planarity_tol,
        threads=threads,
    )
    return RobustEstimateBatch(**_columns(results))
