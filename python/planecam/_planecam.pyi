"""Type stubs of the compiled extension ``planecam._planecam``."""

from collections.abc import Sequence
from typing import final

import numpy as np
import numpy.typing as npt

_ArrayLike = npt.ArrayLike
_Pair = Sequence[float] | npt.NDArray[np.floating]
_F64 = npt.NDArray[np.float64]

__all__ = [
    "DEFAULT_DEGENERACY_TOL",
    "DEFAULT_PLANARITY_TOL",
    "Solution",
    "__version__",
    "_solve_p4p_batch",
    "homography",
    "solve_p4p",
]

DEFAULT_DEGENERACY_TOL: float
DEFAULT_PLANARITY_TOL: float
__version__: str

@final
class Solution:
    """Intrinsics and pose from :func:`solve_p4p`. Immutable."""

    @property
    def f(self) -> float: ...
    @property
    def alpha(self) -> float: ...
    @property
    def fx(self) -> float: ...
    @property
    def fy(self) -> float: ...
    @property
    def principal_point(self) -> tuple[float, float]: ...
    @property
    def K(self) -> _F64: ...
    @property
    def R(self) -> _F64: ...
    @property
    def t(self) -> _F64: ...
    @property
    def rvec(self) -> _F64: ...
    @property
    def H(self) -> _F64: ...
    @property
    def reprojection_error(self) -> float: ...
    @property
    def conditioning(self) -> float: ...
    @property
    def plane_origin(self) -> _F64 | None: ...
    @property
    def plane_axes(self) -> _F64 | None: ...

def solve_p4p(
    object_points: _ArrayLike,
    image_points: _ArrayLike,
    principal_point: _Pair | None = None,
    image_size: _Pair | None = None,
    *,
    degeneracy_tol: float = ...,
    planarity_tol: float = ...,
) -> Solution:
    """Focal length f, aspect ratio alpha = fy / fx and pose (R, t) from N >= 4 coplanar points.

    object_points: (N, 2) plane coordinates or (N, 3) coplanar points in any frame.
    image_points: (N, 2) pixels (origin at the top-left pixel centre, x right, y down).
    principal_point: (cx, cy); or image_size=(w, h) for ((w - 1) / 2, (h - 1) / 2).
    Raises InvalidInputError, DegenerateError or NoRealSolutionError (all ValueError).
    """

def _solve_p4p_batch(
    object_points: _ArrayLike,
    image_points: _ArrayLike,
    principal_point: _ArrayLike,
    *,
    degeneracy_tol: float = ...,
    planarity_tol: float = ...,
) -> tuple[_F64, _F64, _F64, _F64, npt.NDArray[np.int8]]:
    """(f, alpha, R, t, status) for B problems; see ``planecam.solve_p4p_batch``."""

def homography(object_points: _ArrayLike, image_points: _ArrayLike) -> _F64:
    """The (3, 3) homography taking plane points (x, y, 1) to pixels (unit Frobenius norm)."""
