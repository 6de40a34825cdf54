"""Many problems in one call: :func:`solve_p4p_batch`, its :class:`BatchResult` and the
per-problem :class:`Status` codes."""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from . import _planecam
from ._planecam import DEFAULT_DEGENERACY_TOL, DEFAULT_PLANARITY_TOL

__all__ = ["BatchResult", "Status", "solve_p4p_batch"]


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
