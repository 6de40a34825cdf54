"""Type stubs of the compiled extension ``planecam._planecam``."""

from collections.abc import Callable, Sequence
from typing import Any, final

import numpy as np
import numpy.typing as npt

_ArrayLike = npt.ArrayLike
_Pair = Sequence[float] | npt.NDArray[np.floating]
_F64 = npt.NDArray[np.float64]

__all__ = [
    "DEFAULT_DEGENERACY_TOL",
    "DEFAULT_DISTORTION",
    "DEFAULT_PLANARITY_TOL",
    "ALPHA_SIGMA",
    "DISTORTION_SIGMA",
    "PRINCIPAL_POINT_SIGMA_FRACTION",
    "DEFAULT_REFINE",
    "DEFAULT_MAX_ITERATIONS",
    "DEFAULT_ROBUST_THRESHOLD",
    "DEFAULT_ROBUST_CONFIDENCE",
    "DEFAULT_ROBUST_MAX_ITERATIONS",
    "DEFAULT_ROBUST_ALPHA_RANGE",
    "DEFAULT_ROBUST_MIN_INLIERS",
    "DEFAULT_ROBUST_LOCAL_OPTIMIZATION",
    "DEFAULT_ROBUST_REFINE_ITERATIONS",
    "DEFAULT_CALIBRATE_MODEL",
    "DEFAULT_CALIBRATE_UNCERTAINTY",
    "DEFAULT_CALIBRATE_REJECT_OUTLIERS",
    "DEFAULT_CALIBRATE_OUTLIER_THRESHOLD",
    "DEFAULT_CALIBRATE_VIEW_THRESHOLD",
    "DEFAULT_CALIBRATE_MAX_ITERATIONS",
    "DEFAULT_NOISE_LEVEL",
    "DEFAULT_NOISE",
    "DEFAULT_METHOD",
    "Estimate",
    "RobustEstimate",
    "Solution",
    "__version__",
    "estimate",
    "estimate_pose",
    "estimate_robust",
    "experiment",
    "_calibrate",
    "_calibration_start",
    "_solve_p4p_batch",
    "_estimate_batch",
    "_EstimateBatch",
    "MAX_THREADS",
    "homography",
    "monotonic_radius",
    "paper_setup",
    "project_points",
    "rvec_to_rotation",
    "simulate",
    "solve_p4p",
    "undistort_points",
]

DEFAULT_DEGENERACY_TOL: float
DEFAULT_PLANARITY_TOL: float
DEFAULT_DISTORTION: str
ALPHA_SIGMA: float
DISTORTION_SIGMA: list[float]
PRINCIPAL_POINT_SIGMA_FRACTION: float
DEFAULT_REFINE: bool
MAX_THREADS: int
DEFAULT_MAX_ITERATIONS: int
DEFAULT_ROBUST_THRESHOLD: float
DEFAULT_ROBUST_CONFIDENCE: float
DEFAULT_ROBUST_MAX_ITERATIONS: int
DEFAULT_ROBUST_ALPHA_RANGE: tuple[float, float]
DEFAULT_ROBUST_MIN_INLIERS: int
DEFAULT_ROBUST_LOCAL_OPTIMIZATION: bool
DEFAULT_ROBUST_REFINE_ITERATIONS: int
DEFAULT_CALIBRATE_MODEL: str
DEFAULT_CALIBRATE_UNCERTAINTY: str
DEFAULT_CALIBRATE_REJECT_OUTLIERS: bool
DEFAULT_CALIBRATE_OUTLIER_THRESHOLD: float
DEFAULT_CALIBRATE_VIEW_THRESHOLD: float
DEFAULT_CALIBRATE_MAX_ITERATIONS: int
DEFAULT_NOISE_LEVEL: float
DEFAULT_NOISE: str
DEFAULT_METHOD: str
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
) -> tuple[_F64, _F64, _F64, _F64, _F64, _F64, npt.NDArray[np.int8]]:
    """(f, alpha, R, t, reprojection_error, conditioning, status) for B problems; see
    ``planecam.solve_p4p_batch``."""

@final
class _EstimateBatch:
    """The per-frame results of :func:`_estimate_batch` (see ``planecam.estimate_batch``)."""

    def __len__(self) -> int: ...
    def frame(self, i: int) -> Estimate:
        """Frame ``i``'s ``Estimate``, or the error its single ``estimate`` call raises."""
    def columns(self) -> dict[str, Any]:
        """The results as columns (arrays, a dict of std arrays, lists of status and message
        strings)."""

def _estimate_batch(
    frames: Sequence[Any],
    principal_point: _Pair | None = None,
    image_size: _Pair | None = None,
    *,
    alpha: str | float | None = None,
    alpha_sigma: float | None = None,
    principal_point_sigma: float | None = None,
    distortion: str | Sequence[float] | npt.NDArray[np.floating] | None = None,
    distortion_sigma: tuple[float, float] | None = None,
    fix_alpha: float | None = None,
    refine: bool = True,
    sigma: float | None = None,
    max_iterations: int = 100,
    degeneracy_tol: float = ...,
    planarity_tol: float = ...,
    threads: int | None = None,
) -> _EstimateBatch:
    """``estimate`` on every frame (a dict of its observation arguments) with shared options;
    see ``planecam.estimate_batch``."""

def _calibrate(
    object_points: Sequence[_ArrayLike],
    image_points: Sequence[_ArrayLike],
    image_size: _Pair,
    *,
    model: str = "k1k2p1p2",
    principal_point: _Pair | None = None,
    alpha: str | float | None = None,
    alpha_sigma: float | None = None,
    fix_alpha: float | None = None,
    uncertainty: str = "larger",
    reject_outliers: bool = False,
    outlier_threshold: float = 5.0,
    view_threshold: float = 2.5,
    max_iterations: int = 100,
    planarity_tol: float = ...,
    degeneracy_tol: float = ...,
) -> dict[str, Any]:
    """The calibration of one camera from several views; see ``planecam.calibrate``."""

def _calibration_start(
    object_points: Sequence[_ArrayLike],
    image_points: Sequence[_ArrayLike],
    image_size: _Pair,
    *,
    principal_point: _Pair | None = None,
    fix_alpha: float | None = None,
    planarity_tol: float = ...,
    degeneracy_tol: float = ...,
) -> dict[str, Any]:
    """The closed-form start of a calibration from all views; see
    ``planecam.calibrate_start``."""

def homography(object_points: _ArrayLike, image_points: _ArrayLike) -> _F64:
    """The (3, 3) homography taking plane points (x, y, 1) to pixels (unit Frobenius norm)."""

@final
class Estimate:
    """Maximum-likelihood intrinsics and pose from :func:`estimate` or :func:`estimate_pose`,
    with uncertainty. Immutable."""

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
    def reprojection_error(self) -> float: ...
    @property
    def dist(self) -> _F64: ...
    @property
    def modes(self) -> dict[str, str]: ...
    @property
    def pixel_sigma(self) -> float: ...
    @property
    def std(self) -> dict[str, float]: ...
    @property
    def covariance(self) -> _F64: ...
    @property
    def iterations(self) -> int: ...
    @property
    def converged(self) -> bool: ...
    @property
    def start(self) -> str: ...
    @property
    def warnings(self) -> tuple[str, ...]: ...
    @property
    def plane_origin(self) -> _F64 | None: ...
    @property
    def plane_axes(self) -> _F64 | None: ...
    @property
    def element_residuals(self) -> list[dict[str, str | int | float]]:
        """With ``lines``/``circles``/``off_plane``: one dict per element, ``kind``
        (``"points"``, ``"line"``, ``"circle"``, ``"off_plane"``), ``index`` (in its list; 0 for
        points and off_plane), ``rms`` (px: pixel errors of points, distances of a curve's
        pixels to the projected curve) and ``count`` (points or pixels); else empty."""

def estimate(
    object_points: _ArrayLike | None = None,
    image_points: _ArrayLike | None = None,
    principal_point: _Pair | None = None,
    image_size: _Pair | None = None,
    *,
    alpha: str | float | None = None,
    alpha_sigma: float | None = None,
    principal_point_sigma: float | None = None,
    distortion: str | Sequence[float] | npt.NDArray[np.floating] | None = None,
    distortion_sigma: tuple[float, float] | None = None,
    fix_alpha: float | None = None,
    refine: bool = True,
    sigma: float | None = None,
    max_iterations: int = 100,
    degeneracy_tol: float = ...,
    planarity_tol: float = ...,
    lines: Sequence[tuple[_ArrayLike, _ArrayLike]] | None = None,
    circles: Sequence[tuple[_ArrayLike, float, _ArrayLike]] | None = None,
    off_plane: tuple[_ArrayLike, _ArrayLike] | None = None,
) -> Estimate:
    """f, alpha, R, t and, under Gaussian priors, the principal point and lens distortion, from
    N >= 4 coplanar points: the paper's linear solution (or a feasible fallback) refined by
    Levenberg-Marquardt, with its covariance.

    Sports fields: ``lines=[(segment, pixels), ...]``, ``segment`` a (2, 2) array of two plane
    points (object units) or (2, 3) of two 3-D points (a goal post), ``pixels`` (M >= 2, 2)
    anywhere along the line's image (px); ``circles=[(centre, radius, pixels), ...]``, a circle
    on the plane (centre (2,), radius > 0 in object units), ``pixels`` (M >= 3, 2) on its image
    (arcs too); ``off_plane=(X, pixels)``, (K, 3) points off the plane in the plane's frame (z
    along x cross y) and their (K, 2) pixels. ``object_points``/``image_points`` may then be
    None or given too. The start needs 4 points or plane lines in general position (circles and
    points off the plane enter the refinement only); each curve pixel's residual is its
    distance in px to the projected curve, distortion included. See ``element_residuals``.

    ``alpha`` (fy / fx): ``"prior"``, square pixels under a log-normal prior with median 1 and
    ``alpha_sigma`` (std of ln alpha, default ``ALPHA_SIGMA`` = 0.005), the default when only
    ``image_size`` is given (a photo from an unknown camera); ``"free"``, estimated from the
    data alone (the paper's model), the default when ``principal_point`` is given; or a number,
    alpha fixed there (``fix_alpha=`` is its older spelling)."""

def estimate_pose(
    object_points: _ArrayLike,
    image_points: _ArrayLike,
    K: _ArrayLike,
    dist: _ArrayLike | None = None,
    *,
    refine: bool = True,
    sigma: float | None = None,
    max_iterations: int = 100,
    planarity_tol: float = ...,
) -> Estimate:
    """Pose of a calibrated camera (K and distortion (k1, k2, p1, p2, k3) known) from N >= 4
    coplanar points; both planar-pose candidates are refined and the better one is returned."""

def project_points(
    object_points: _ArrayLike,
    K: _ArrayLike,
    dist: _ArrayLike | None,
    R: _ArrayLike,
    t: _ArrayLike,
) -> _F64:
    """Pixels (N, 2) of object points (N, 3), or (N, 2) on the plane z = 0, seen by the camera
    K with distortion dist (k1, k2, p1, p2, k3; None for none) at pose X_cam = R X + t, as
    cv2.projectPoints. Refused (InvalidInputError naming the argument): an R that is not a
    rotation (NaN, R^T R off I by more than 1e-6, a reflection), a t with NaN or inf, K[2, 2]
    != 1 (which cv2.projectPoints ignores)."""

def undistort_points(image_points: _ArrayLike, K: _ArrayLike, dist: _ArrayLike | None) -> _F64:
    """Undistorted pixel coordinates (N, 2) of image points, as cv2.undistortPoints with P=K,
    iterated to full precision."""

def rvec_to_rotation(rvec: Sequence[float] | _F64) -> _F64:
    """The rotation matrix (3, 3) of an axis-angle vector (Rodrigues' formula)."""

def monotonic_radius(dist: Sequence[float], limit: float) -> float:
    """The largest undistorted normalized radius up to which the radial distortion (k1, k2, p1,
    p2, k3) is one-to-one, searched up to ``limit`` (``limit`` itself if it is one-to-one all
    the way)."""

@final
class RobustEstimate:
    """The maximum-likelihood estimate on the inliers from :func:`estimate_robust`, the
    inliers, and what the sampling did. Immutable."""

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
    def reprojection_error(self) -> float: ...
    @property
    def dist(self) -> _F64: ...
    @property
    def modes(self) -> dict[str, str]: ...
    @property
    def pixel_sigma(self) -> float: ...
    @property
    def std(self) -> dict[str, float]: ...
    @property
    def covariance(self) -> _F64: ...
    @property
    def inliers(self) -> npt.NDArray[np.bool_]: ...
    @property
    def n_inliers(self) -> int: ...
    @property
    def samples(self) -> int: ...
    @property
    def iterations(self) -> int: ...  # deprecated alias of samples (DeprecationWarning)
    @property
    def rejections(self) -> dict[str, int]: ...
    @property
    def local_optimizations(self) -> int: ...
    @property
    def f_range(self) -> tuple[float, float]: ...
    @property
    def refine_iterations(self) -> int: ...
    @property
    def converged(self) -> bool: ...
    @property
    def start(self) -> str: ...
    @property
    def warnings(self) -> tuple[str, ...]: ...
    @property
    def plane_origin(self) -> _F64 | None: ...
    @property
    def plane_axes(self) -> _F64 | None: ...

def estimate_robust(
    object_points: _ArrayLike,
    image_points: _ArrayLike,
    principal_point: _Pair | None = None,
    image_size: _Pair | None = None,
    *,
    alpha: str | float | None = None,
    alpha_sigma: float | None = None,
    threshold: float = ...,
    confidence: float = ...,
    max_iterations: int = ...,
    seed: int | None = None,
    scores: _ArrayLike | None = None,
    fix_alpha: float | None = None,
    f_range: tuple[float, float] | None = None,
    alpha_range: tuple[float, float] = ...,
    min_inliers: int = ...,
    local_optimization: bool = True,
    sigma: float | None = None,
    refine_iterations: int = 100,
    degeneracy_tol: float = ...,
    planarity_tol: float = ...,
) -> RobustEstimate:
    """f, alpha (``alpha=`` as in :func:`estimate`: the square-pixel prior by default with only
    ``image_size``, free with ``principal_point``, or fixed), R, t from N >= 4 coplanar
    correspondences with outliers: LO-MSAC around the paper's 4-point solver (samples refused
    early when collinear, behind the camera, degenerate, without a real solution or
    implausible), then the maximum-likelihood estimate on the inliers. Deterministic for a given
    seed (default 0). Defaults: threshold 3.0 px, confidence 0.9999, max_iterations 100000,
    alpha_range (0.5, 2.0), min_inliers 8, f_range 0.1 to 100 times the RMS distance of the
    image points from the principal point. Raises NoModelError when no camera has min_inliers
    inliers within threshold pixels; a min_inliers given larger than N is an InvalidInputError
    (the default 8 is lowered to N)."""

def paper_setup() -> dict[str, Any]:
    """The paper's set-up (section 5) and the experiment's defaults: ``f``, ``alpha``,
    ``image_size``, ``principal_point``, ``plane_points``, ``points_per_trial``, ``trials``,
    ``noise_levels``, ``noise``, ``method``, and the valid ``noise_models`` and ``methods``."""

def simulate(
    seed: int | None = None,
    trial: int | None = None,
    *,
    noise_level: float = 0.0,
    points: int | None = None,
    noise: str = "uniform",
) -> dict[str, Any]:
    """Trial ``trial`` (default 0) of the paper's experiment for ``seed`` (default 0), exactly
    as :func:`experiment` generates it: ``object_points`` (N, 2) on the plane z = 0,
    ``image_points`` (N, 2) with noise of level ``noise_level``, ``image_points_exact``, the
    truth ``f``, ``alpha``, ``principal_point``, ``R``, ``t``, ``conditioning`` (eq. 11), and
    ``image_size`` and ``attempts`` (scene draws). ``points`` defaults to 4."""

def experiment(
    noise_levels: Sequence[float],
    *,
    trials: int | None = None,
    seed: int | None = None,
    points: int | None = None,
    noise: str = "uniform",
    method: str = "linear",
    progress: Callable[[int, int], object] | None = None,
) -> list[dict[str, Any]]:
    """The paper's experiment (section 5) run in Rust: per noise level one dict with
    ``noise``, the counts ``trials``, ``solved``, ``no_real_solution``, ``degenerate`` and the
    statistics over the solved trials (``f_mean``, ``f_median``, ``alpha_mean``,
    ``alpha_median``, ``r1_dot_mean``, ``r2_dot_mean``, ``r3_dot_mean``, ``t_rel_error_mean``,
    ``f_rel_error_median``, ``alpha_abs_error_median``, ``t_rel_error_median``). Defaults: 200
    trials, seed 0, 4 points. ``progress(done, total)`` is told the trials done and in all, at
    most every 50 ms and after each level; Ctrl-C stops the run (``KeyboardInterrupt``)."""
