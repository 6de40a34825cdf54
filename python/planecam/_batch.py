"""Many problems in one call: :func:`solve_p4p_batch`, its :class:`BatchResult` and the
per-problem :class:`Status` codes; :func:`estimate_batch` (``estimate`` over many frames) and
its :class:`EstimateBatch` columns."""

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
    Estimate,
)

__all__ = [
    "BATCH_STATUSES",
    "BatchResult",
    "EstimateBatch",
    "Status",
    "estimate_batch",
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
class EstimateBatch:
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

    def frame(self, i: int) -> Estimate:
        """Frame ``i``'s :class:`planecam.Estimate`, equal to ``planecam.estimate(**frames[i],
        ...)``; raises the error that call raises when the frame failed (``status[i]`` says
        which kind)."""
        n = len(self)
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not -n <= i < n:
            raise IndexError(f"frame index must be an integer in [-{n}, {n}); got {i!r}")
        result: Estimate = self._results.frame(int(i) % n)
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
    c = results.columns()
    status = np.array(c["status"], dtype=np.str_)
    return EstimateBatch(
        f=c["f"],
        alpha=c["alpha"],
        K=c["K"],
        R=c["R"],
        t=c["t"],
        rvecs=c["rvecs"],
        dist=c["dist"],
        principal_point=c["principal_point"],
        rms=c["rms"],
        pixel_sigma=c["pixel_sigma"],
        converged=c["converged"],
        iterations=c["iterations"],
        std=c["std"],
        status=status,
        message=np.array(c["message"], dtype=np.str_),
        ok=status == "ok",
        _results=results,
    )
