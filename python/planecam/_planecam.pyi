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
    "_calibrate_sequence",
    "_split_shots",
    "DEFAULT_MIN_SHOT_FRAMES",
    "DEFAULT_CENTRE_GATE",
    "DEFAULT_RESIDUAL_GATE",
    "DEFAULT_SEQUENCE_CENTER",
    "DEFAULT_SEQUENCE_DISTORTION",
    "DEFAULT_SEQUENCE_MAX_ITERATIONS",
    "_estimate_batch",
    "_EstimateBatch",
    "_estimate_robust_batch",
    "_EstimateRobustBatch",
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
DEFAULT_MIN_SHOT_FRAMES: int
DEFAULT_CENTRE_GATE: float
DEFAULT_RESIDUAL_GATE: float
DEFAULT_SEQUENCE_CENTER: str
DEFAULT_SEQUENCE_DISTORTION: str
DEFAULT_SEQUENCE_MAX_ITERATIONS: int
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
    """Intrinsics and pose from `solve_p4p`. Immutable."""

    @property
    def f(self) -> float:
        """Focal length in pixels (= fx)."""
    @property
    def alpha(self) -> float:
        """Pixel aspect ratio fy / fx."""
    @property
    def fx(self) -> float:
        """Horizontal focal length in pixels (= f)."""
    @property
    def fy(self) -> float:
        """Vertical focal length in pixels (= alpha f)."""
    @property
    def principal_point(self) -> tuple[float, float]:
        """The principal point (cx, cy) used."""
    @property
    def K(self) -> _F64:
        """The calibration matrix [[f, 0, cx], [0, alpha f, cy], [0, 0, 1]]."""
    @property
    def R(self) -> _F64:
        """World-to-camera rotation (3, 3)."""
    @property
    def t(self) -> _F64:
        """World-to-camera translation (3,)."""
    @property
    def rvec(self) -> _F64:
        """The rotation as an axis-angle vector (OpenCV rvec)."""
    @property
    def H(self) -> _F64:
        """The homography used, plane (x, y, 1) to pixels, unit Frobenius norm."""
    @property
    def reprojection_error(self) -> float:
        """RMS reprojection error over the input points, pixels."""
    @property
    def conditioning(self) -> float:
        """The conditioning kappa of the paper's 2x2 system (eq. 10/11), in [0, 1]: 0 means the
        plane is parallel to a camera axis; relative errors in f grow like 1 / kappa."""
    @property
    def plane_origin(self) -> _F64 | None:
        """For (N, 3) object points: the origin of the fitted plane frame (the centroid); None
        otherwise."""
    @property
    def plane_axes(self) -> _F64 | None:
        """For (N, 3) object points: the plane frame's axes as columns (two in-plane axes, then the
        normal); plane coordinates are axes.T @ (X - origin). None otherwise."""

def solve_p4p(
    object_points: _ArrayLike,
    image_points: _ArrayLike,
    principal_point: _Pair | None = None,
    image_size: _Pair | None = None,
    *,
    degeneracy_tol: float = 1e-06,
    planarity_tol: float = 0.0001,
) -> Solution:
    """Focal length f, aspect ratio alpha = fy / fx and pose (R, t) from N >= 4 coplanar points:
    the paper's linear solver (Hu, Lei & Wu 2001, eqs. 8-10), exact on noise-free data.

    Args:
        object_points: (N, 2) plane coordinates, or (N, 3) coplanar points in any frame (the plane
            is fitted, and R, t are returned in that frame); the same unit on both axes.
        image_points: (N, 2) pixels (origin at the top-left pixel centre, x right, y down).
        principal_point: (cx, cy) in pixels.
        image_size: (w, h) in pixels: the principal point is then ((w - 1) / 2, (h - 1) / 2).
            One of `principal_point` and `image_size` is needed.
        degeneracy_tol: the smallest conditioning kappa of eq. (11), in [0, 1], accepted; below it
            the view is degenerate (default 1e-06).
        planarity_tol: the largest distance of a 3-D object point from the fitted plane, relative
            to the points' RMS spread, in [0, 1] (default 0.0001).

    Returns:
        The `Solution`: f, alpha, K, R, t, rvec, H, the reprojection RMS (px) and kappa.

    Raises:
        InvalidInputError: wrong shapes, NaN or inf, fewer than 4 points, 3-D points not coplanar,
            no principal point.
        DegenerateError: repeated or collinear points, a plane through the camera centre or
            parallel to a camera axis or to the image plane (eq. 11).
        NoRealSolutionError: eq. (10) has no real solution (noise): u = 1/f^2 <= 0 or
            w = 1/(alpha f)^2 <= 0.
    """

def _solve_p4p_batch(
    object_points: _ArrayLike,
    image_points: _ArrayLike,
    principal_point: _ArrayLike,
    *,
    degeneracy_tol: float = 1e-06,
    planarity_tol: float = 0.0001,
) -> tuple[_F64, _F64, _F64, _F64, _F64, _F64, npt.NDArray[np.int8]]:
    """(f, alpha, R, t, reprojection_error, conditioning, status) for B problems; see
    ``planecam.solve_p4p_batch``."""

def _calibrate_sequence(
    frames: Sequence[Any],
    image_size: _Pair,
    *,
    center: str | None = None,
    smoothness: Any = None,
    alpha: str | float | None = None,
    alpha_sigma: float | None = None,
    principal_point_sigma: float | None = None,
    distortion: str | None = None,
    sigma: float | None = None,
    max_iterations: int | None = None,
    threads: int | None = None,
    progress: Callable[[int, float], object] | None = None,
) -> dict[str, Any]:
    """The arrays of ``planecam.calibrate_sequence`` as a dict (f, R, t, rvecs, center,
    principal_point, alpha, dist, std, frame_rms, flagged, in_fit, solved_alone, pixel_sigma,
    iterations, converged, warnings)."""

def _split_shots(
    frames: Sequence[Any],
    image_size: _Pair,
    *,
    min_frames: int | None = None,
    alpha: str | float | None = None,
    alpha_sigma: float | None = None,
    principal_point_sigma: float | None = None,
    distortion: str | None = None,
) -> list[tuple[int, int]]:
    """The shots of ``planecam.split_shots`` as (start, stop) pairs."""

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
    degeneracy_tol: float = 1e-06,
    planarity_tol: float = 0.0001,
    threads: int | None = None,
) -> _EstimateBatch:
    """``estimate`` on every frame (a dict of its observation arguments) with shared options;
    see ``planecam.estimate_batch``."""

@final
class _EstimateRobustBatch:
    """The per-frame results of :func:`_estimate_robust_batch` (see
    ``planecam.estimate_robust_batch``)."""

    def __len__(self) -> int: ...
    def frame(self, i: int) -> RobustEstimate:
        """Frame ``i``'s ``RobustEstimate``, or the error its single ``estimate_robust`` call
        raises."""
    def columns(self) -> dict[str, Any]:
        """The columns of ``_EstimateBatch.columns`` and ``n_inliers`` (-1 for failed
        frames)."""

def _estimate_robust_batch(
    frames: Sequence[Any],
    principal_point: _Pair | None = None,
    image_size: _Pair | None = None,
    *,
    alpha: str | float | None = None,
    alpha_sigma: float | None = None,
    threshold: float = 3.0,
    confidence: float = 0.9999,
    max_iterations: int = 100000,
    seed: int | None = None,
    fix_alpha: float | None = None,
    f_range: tuple[float, float] | None = None,
    alpha_range: tuple[float, float] = (0.5, 2.0),
    min_inliers: int | None = 8,
    local_optimization: bool = True,
    sigma: float | None = None,
    refine_iterations: int = 100,
    degeneracy_tol: float = 1e-06,
    planarity_tol: float = 0.0001,
    threads: int | None = None,
) -> _EstimateRobustBatch:
    """``estimate_robust`` on every frame (a dict of its observation arguments) with shared
    options, without scores (``min_inliers=None``: as not given); see
    ``planecam.estimate_robust_batch``."""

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
    planarity_tol: float = 0.0001,
    degeneracy_tol: float = 1e-06,
) -> dict[str, Any]:
    """The calibration of one camera from several views; see ``planecam.calibrate``."""

def _calibration_start(
    object_points: Sequence[_ArrayLike],
    image_points: Sequence[_ArrayLike],
    image_size: _Pair,
    *,
    principal_point: _Pair | None = None,
    fix_alpha: float | None = None,
    planarity_tol: float = 0.0001,
    degeneracy_tol: float = 1e-06,
) -> dict[str, Any]:
    """The closed-form start of a calibration from all views; see
    ``planecam.calibrate_start``."""

def homography(object_points: _ArrayLike, image_points: _ArrayLike) -> _F64:
    """The (3, 3) homography taking plane points (x, y, 1) to pixels: the exact 4-point form
    for N = 4, the normalized DLT for N > 4 (eq. 8). Unit Frobenius norm, sign not fixed.

    Args:
        object_points: (N, 2) plane coordinates.
        image_points: (N, 2) pixels.
    """

@final
class Estimate:
    """Maximum-likelihood intrinsics and pose from `estimate` or `estimate_pose`,
    with uncertainty. Immutable."""

    @property
    def f(self) -> float:
        """Focal length in pixels (= fx)."""
    @property
    def alpha(self) -> float:
        """Pixel aspect ratio fy / fx."""
    @property
    def fx(self) -> float:
        """Horizontal focal length in pixels (= f)."""
    @property
    def fy(self) -> float:
        """Vertical focal length in pixels (= alpha f)."""
    @property
    def principal_point(self) -> tuple[float, float]:
        """The principal point (cx, cy) used."""
    @property
    def K(self) -> _F64:
        """The calibration matrix [[f, 0, cx], [0, alpha f, cy], [0, 0, 1]]."""
    @property
    def R(self) -> _F64:
        """World-to-camera rotation (3, 3)."""
    @property
    def t(self) -> _F64:
        """World-to-camera translation (3,)."""
    @property
    def rvec(self) -> _F64:
        """The rotation as an axis-angle vector (OpenCV rvec)."""
    @property
    def reprojection_error(self) -> float:
        """RMS reprojection error over the input points, pixels."""
    @property
    def dist(self) -> _F64:
        """Distortion coefficients (k1, k2, p1, p2, k3), OpenCV's order (zeros without
        distortion)."""
    @property
    def modes(self) -> dict[str, str]:
        """How each intrinsic was treated: {"f": "free", "cx": "prior", "k3": "fixed", ...}."""
    @property
    def pixel_sigma(self) -> float:
        """The pixel noise (px per coordinate) behind the covariance: the given sigma, or the
        estimate from the residuals; NaN when it could not be estimated."""
    @property
    def std(self) -> dict[str, float]:
        """Standard deviations by name: f, alpha (px, ratio), cx, cy (px), k1, k2, p1, p2, k3, rx,
        ry, rz (rad, about the camera axes), tx, ty, tz (object units). 0 for fixed parameters,
        NaN where undetermined."""
    @property
    def covariance(self) -> _F64:
        """Covariance (15, 15) of (f, alpha, cx, cy, k1, k2, p1, p2, k3, rx, ry, rz, tx, ty, tz),
        the order of `std`."""
    @property
    def iterations(self) -> int:
        """Accepted refinement steps."""
    @property
    def converged(self) -> bool:
        """Whether the refinement met its convergence test."""
    @property
    def start(self) -> str:
        """How the refinement started: "linear", "fixed_alpha", "fallback" or "homography"."""
    @property
    def warnings(self) -> tuple[str, ...]:
        """Things the caller should know (fallback start used, no noise estimate, ...)."""
    @property
    def plane_origin(self) -> _F64 | None:
        """For (N, 3) object points: the origin of the fitted plane frame (the centroid); None
        otherwise."""
    @property
    def plane_axes(self) -> _F64 | None:
        """For (N, 3) object points: the plane frame's axes as columns (two in-plane axes, then the
        normal); plane coordinates are axes.T @ (X - origin). None otherwise."""
    @property
    def element_residuals(self) -> list[dict[str, str | int | float]]:
        """With lines, circles or off_plane: one dict per element, {"kind": "points" | "line" |
        "circle" | "off_plane", "index": its index in its list (0 for points and off_plane),
        "rms": RMS residual in px (points: pixel errors; lines and circles: distances of their
        pixels to the projected curve), "count": points or pixels}; empty otherwise."""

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
    degeneracy_tol: float = 1e-06,
    planarity_tol: float = 0.0001,
    lines: Sequence[tuple[_ArrayLike, _ArrayLike]] | None = None,
    circles: Sequence[tuple[_ArrayLike, float, _ArrayLike]] | None = None,
    off_plane: tuple[_ArrayLike, _ArrayLike] | None = None,
) -> Estimate:
    """The best camera of one view: f, alpha, R, t and, under Gaussian priors, the principal
    point and the lens distortion, from N >= 4 coplanar points (and lines, circles, points off the
    plane). The paper's linear solution (or a feasible fallback) refined by Levenberg-Marquardt to
    the maximum-likelihood (or maximum a posteriori) estimate, with its covariance.

    Args:
        object_points: (N, 2) plane coordinates, or (N, 3) coplanar points in any frame (object
            units); may be None when `lines` are given.
        image_points: (N, 2) pixels (origin at the top-left pixel centre, x right, y down).
        principal_point: (cx, cy) in pixels, for a calibrated or known camera: kept fixed
            (unless `principal_point_sigma` puts it under a prior), and alpha is free.
        image_size: (w, h) in pixels, for a photo from an unknown camera: the principal point is
            under a Gaussian prior centred on ((w - 1) / 2, (h - 1) / 2), alpha under the
            square-pixel prior, k1 under a zero-mean prior.
        alpha: fy / fx: "prior" (square pixels: a log-normal prior with median 1 and
            `alpha_sigma`; the default with `image_size` only), "free" (from the data alone, the
            paper's model; the default with `principal_point`), or a number (alpha fixed there).
        alpha_sigma: std of ln alpha under the prior (None: ALPHA_SIGMA = 0.005).
        principal_point_sigma: std of the principal point's prior per axis, in px; 0 keeps it
            fixed (None: 0.03 of the image diagonal with `image_size` only, fixed with
            `principal_point`).
        distortion: "auto" (k1 under its prior when the points reach 60 % of the half-diagonal
            from the centre, else k1 = 0 with its prior in the covariance), "none", "k1", "k1k2",
            or five known coefficients [k1, k2, p1, p2, k3] kept fixed (None: "auto").
        distortion_sigma: std of the zero-mean priors on (k1, k2) (None: (0.25, 0.5)).
        fix_alpha: the older spelling of `alpha=<number>`.
        refine: False returns the linear start without refinement (default True).
        sigma: the pixel noise in px per coordinate behind the covariance (None: estimated from
            the residuals; with 4 points there is nothing to estimate it from, so pass it).
        max_iterations: the most Levenberg-Marquardt steps, 0 to 10 000 (default 100).
        degeneracy_tol: the smallest conditioning kappa of eq. (11) accepted by the linear
            start, as in `solve_p4p` (default 1e-06).
        planarity_tol: the largest distance of a 3-D object point from the fitted plane, relative
            to the points' RMS spread (default 0.0001).
        lines: `[(segment, pixels), ...]`: `segment` a (2, 2) array of two plane points (object
            units) or (2, 3) of two 3-D points (a goal post), `pixels` (M >= 2, 2) anywhere along
            the line's image (px).
        circles: `[(centre, radius, pixels), ...]`: a circle on the plane (centre (2,), radius > 0
            in object units), `pixels` (M >= 3, 2) on its image (arcs too).
        off_plane: `(X, pixels)`: (K, 3) points off the plane in the plane's frame (z along
            x cross y) and their (K, 2) pixels.

    The start needs 4 points, or plane lines in general position (circles and points off the
    plane enter the refinement only); each curve pixel's residual is its distance in px to the
    projected curve, distortion included (see `Estimate.element_residuals`).

    Returns:
        The `Estimate`: the camera, `std` and `covariance`, `modes` (how each intrinsic was
        treated), `warnings`.

    Raises:
        InvalidInputError: wrong shapes or values, an option out of range.
        DegenerateError: a configuration that fixes no camera (with alpha free: a plane parallel
            to a camera axis; suggests `alpha="prior"`).
    """

def estimate_pose(
    object_points: _ArrayLike,
    image_points: _ArrayLike,
    K: _ArrayLike,
    dist: _ArrayLike | None = None,
    *,
    refine: bool = True,
    sigma: float | None = None,
    max_iterations: int = 100,
    planarity_tol: float = 0.0001,
) -> Estimate:
    """Pose of a calibrated camera (K and distortion known) from N >= 4 coplanar points; both
    candidates of the planar two-fold ambiguity are refined and the better one is returned.

    Args:
        object_points: (N, 2) plane coordinates or (N, 3) coplanar points (object units).
        image_points: (N, 2) pixels.
        K: the (3, 3) calibration matrix, K[2, 2] = 1.
        dist: distortion (k1, k2, p1, p2, k3), OpenCV's order; None for none.
        refine: False returns the start without refinement (default True).
        sigma: the pixel noise in px per coordinate (None: estimated from the residuals).
        max_iterations: the most Levenberg-Marquardt steps (default 100).
        planarity_tol: the largest distance of a 3-D point from the fitted plane, relative to the
            points' RMS spread (default 0.0001).

    Returns:
        The `Estimate` (intrinsics fixed: their std are 0).
    """

def project_points(
    object_points: _ArrayLike,
    K: _ArrayLike,
    dist: _ArrayLike | None,
    R: _ArrayLike,
    t: _ArrayLike,
) -> _F64:
    """Pixels (N, 2) of object points seen by the camera K with distortion `dist` at pose
    X_cam = R X + t, as `cv2.projectPoints`.

    Args:
        object_points: (N, 3) points, or (N, 2) on the plane z = 0 (object units).
        K: the (3, 3) calibration matrix; K[2, 2] must be 1 (which `cv2.projectPoints` ignores).
        dist: (k1, k2, p1, p2, k3), OpenCV's order; None for none.
        R: the (3, 3) world-to-camera rotation (a rotation: R^T R = I within 1e-6, det +1).
        t: the (3,) world-to-camera translation (object units).

    Raises:
        InvalidInputError: naming the argument: an R that is not a rotation, a t with NaN or inf,
            K[2, 2] != 1, points beyond the radius where the distortion is one-to-one.
    """

def undistort_points(image_points: _ArrayLike, K: _ArrayLike, dist: _ArrayLike | None) -> _F64:
    """Undistorted pixel coordinates (N, 2) of image points, as `cv2.undistortPoints(..., P=K)`
    iterated to full precision.

    Args:
        image_points: (N, 2) pixels.
        K: the (3, 3) calibration matrix.
        dist: (k1, k2, p1, p2, k3), OpenCV's order; None for none.
    """

def rvec_to_rotation(rvec: Sequence[float] | _F64) -> _F64:
    """The rotation matrix (3, 3) of an axis-angle vector (Rodrigues' formula).

    Args:
        rvec: (3,) axis times angle (radians), OpenCV's rvec.
    """

def monotonic_radius(dist: Sequence[float], limit: float) -> float:
    """The largest undistorted normalized radius up to which the radial distortion is one-to-one,
    searched up to `limit` (`limit` itself if it is one-to-one all the way).

    Args:
        dist: (k1, k2, p1, p2, k3), OpenCV's order.
        limit: the largest normalized radius searched (unitless: radius / f).
    """

@final
class RobustEstimate:
    """The maximum-likelihood estimate on the inliers from `estimate_robust`, the
    inliers, and what the sampling did. Immutable."""

    @property
    def f(self) -> float:
        """Focal length in pixels (= fx)."""
    @property
    def alpha(self) -> float:
        """Pixel aspect ratio fy / fx."""
    @property
    def fx(self) -> float:
        """Horizontal focal length in pixels (= f)."""
    @property
    def fy(self) -> float:
        """Vertical focal length in pixels (= alpha f)."""
    @property
    def principal_point(self) -> tuple[float, float]:
        """The principal point (cx, cy) used."""
    @property
    def K(self) -> _F64:
        """The calibration matrix [[f, 0, cx], [0, alpha f, cy], [0, 0, 1]]."""
    @property
    def R(self) -> _F64:
        """World-to-camera rotation (3, 3)."""
    @property
    def t(self) -> _F64:
        """World-to-camera translation (3,)."""
    @property
    def rvec(self) -> _F64:
        """The rotation as an axis-angle vector (OpenCV rvec)."""
    @property
    def reprojection_error(self) -> float:
        """RMS reprojection error over the input points, pixels."""
    @property
    def dist(self) -> _F64:
        """Distortion coefficients (k1, k2, p1, p2, k3), OpenCV's order (zeros without
        distortion)."""
    @property
    def modes(self) -> dict[str, str]:
        """How each intrinsic was treated: {"f": "free", "cx": "prior", "k3": "fixed", ...}."""
    @property
    def pixel_sigma(self) -> float:
        """The pixel noise (px per coordinate) behind the covariance: the given sigma, or the
        estimate from the residuals; NaN when it could not be estimated."""
    @property
    def std(self) -> dict[str, float]:
        """Standard deviations by name: f, alpha (px, ratio), cx, cy (px), k1, k2, p1, p2, k3, rx,
        ry, rz (rad, about the camera axes), tx, ty, tz (object units). 0 for fixed parameters,
        NaN where undetermined."""
    @property
    def covariance(self) -> _F64:
        """Covariance (15, 15) of (f, alpha, cx, cy, k1, k2, p1, p2, k3, rx, ry, rz, tx, ty, tz),
        the order of `std`."""
    @property
    def inliers(self) -> npt.NDArray[np.bool_]:
        """Per input point (with lines or circles: per plane point): True for the inliers the
        final estimate used."""
    @property
    def inlier_lines(self) -> npt.NDArray[np.bool_]:
        """Per line given (empty without lines): True for the lines the final estimate used."""
    @property
    def inlier_circles(self) -> npt.NDArray[np.bool_]:
        """Per circle given (empty without circles): True for the circles the final estimate
        used."""
    @property
    def inlier_off_plane(self) -> npt.NDArray[np.bool_]:
        """Per point off the plane given (empty without off_plane): True for the points the final
        estimate used."""
    @property
    def n_inliers(self) -> int:
        """The number of inliers (with lines or circles: inlier elements of every kind)."""
    @property
    def samples(self) -> int:
        """Samples drawn."""
    @property
    def iterations(self) -> int:
        """Deprecated alias of `samples` (it counts samples, not iterations): emits a
        `DeprecationWarning`."""
    @property
    def rejections(self) -> dict[str, int]:
        """Samples refused before scoring, by cause ("collinear", "behind_camera", "degenerate",
        "no_real_solution", "f_range", "alpha_range"), and "scored"."""
    @property
    def local_optimizations(self) -> int:
        """Local optimizations run (one per so-far-the-best hypothesis)."""
    @property
    def f_range(self) -> tuple[float, float]:
        """The plausible focal range used by the sample tests, pixels."""
    @property
    def refine_iterations(self) -> int:
        """Levenberg-Marquardt steps of the final estimate."""
    @property
    def converged(self) -> bool:
        """Whether the refinement met its convergence test."""
    @property
    def start(self) -> str:
        """How the refinement started: "linear", "fixed_alpha", "fallback" or "homography"."""
    @property
    def warnings(self) -> tuple[str, ...]:
        """Things the caller should know (fallback start used, no noise estimate, ...)."""
    @property
    def plane_origin(self) -> _F64 | None:
        """For (N, 3) object points: the origin of the fitted plane frame (the centroid); None
        otherwise."""
    @property
    def plane_axes(self) -> _F64 | None:
        """For (N, 3) object points: the plane frame's axes as columns (two in-plane axes, then the
        normal); plane coordinates are axes.T @ (X - origin). None otherwise."""

def estimate_robust(
    object_points: _ArrayLike | None = None,
    image_points: _ArrayLike | None = None,
    principal_point: _Pair | None = None,
    image_size: _Pair | None = None,
    *,
    alpha: str | float | None = None,
    alpha_sigma: float | None = None,
    threshold: float = 3.0,
    confidence: float = 0.9999,
    max_iterations: int = 100000,
    seed: int | None = None,
    scores: _ArrayLike | None = None,
    fix_alpha: float | None = None,
    f_range: tuple[float, float] | None = None,
    alpha_range: tuple[float, float] = (0.5, 2.0),
    min_inliers: int = 8,
    local_optimization: bool = True,
    sigma: float | None = None,
    refine_iterations: int = 100,
    degeneracy_tol: float = 1e-06,
    planarity_tol: float = 0.0001,
    lines: Sequence[tuple[_ArrayLike, _ArrayLike]] | None = None,
    circles: Sequence[tuple[_ArrayLike, float, _ArrayLike]] | None = None,
    off_plane: tuple[_ArrayLike, _ArrayLike] | None = None,
) -> RobustEstimate:
    """f, alpha, R, t from N >= 4 coplanar correspondences with outliers: LO-MSAC around the
    paper's 4-point solver (samples refused early when collinear, behind the camera, degenerate,
    without a real solution or implausible), then the maximum-likelihood estimate (`estimate`) on
    the inliers. Deterministic for a given seed.

    Sports fields: `lines`, `circles`, `off_plane` as in `estimate` (with or without points);
    each plane point, line, circle and point off the plane is one element, an inlier or an
    outlier as a whole: samples of 4 points or plane lines (the joint normalised DLT), a line or
    circle scored by the RMS distance of its pixels to the projected curve (inlier below
    `threshold`), circles and points off the plane scored and masked though never sampled. The
    least consensus is `min_inliers` elements capped at max(5, half the elements).

    Args:
        object_points: (N, 2) plane coordinates or (N, 3) coplanar points (object units).
        image_points: (N, 2) pixels.
        principal_point: (cx, cy) in px, as in `estimate`.
        image_size: (w, h) in px, as in `estimate`.
        alpha: as in `estimate`: the square-pixel prior by default with only `image_size`, free
            with `principal_point`, or a number (fixed).
        alpha_sigma: std of ln alpha under the prior (None: ALPHA_SIGMA = 0.005).
        threshold: the inlier threshold on the reprojection error, in px; about 3 to 4 times the
            pixel noise (default 3.0).
        confidence: the probability of having drawn an all-inlier sample at which sampling stops
            (default 0.9999).
        max_iterations: the most samples drawn, at most 10^7 (default 100000).
        seed: the sampler's seed (None: 0).
        scores: (N,) one score per point, higher = better: samples then follow PROSAC's order
            (points only: refused with lines or circles).
        fix_alpha: the older spelling of `alpha=<number>`.
        f_range: (lo, hi) plausible focal lengths in px (None: 0.1 to 100 times the RMS distance
            of the image points from the principal point).
        alpha_range: (lo, hi) plausible aspect ratios of a sample's camera (default (0.5, 2.0)).
        min_inliers: the fewest inliers of an answer; larger than N is an error (default 8,
            lowered to N for fewer points).
        local_optimization: refit every so-far-the-best hypothesis on its inliers (default True).
        sigma: the pixel noise in px of the final estimate (None: from the residuals).
        refine_iterations: the most Levenberg-Marquardt steps of the final estimate (default 100).
        degeneracy_tol: as in `solve_p4p` (default 1e-06).
        planarity_tol: as in `solve_p4p` (default 0.0001).
        lines: as in `estimate`: [(segment, pixels), ...], each line one element.
        circles: as in `estimate`: [(centre, radius, pixels), ...], each circle one element.
        off_plane: as in `estimate`: (X, pixels), each point one element.

    Returns:
        The `RobustEstimate`: the estimate on the inliers, the masks `inliers` (plane points),
        `inlier_lines`, `inlier_circles`, `inlier_off_plane`, `n_inliers`, `samples`,
        `rejections` (refused samples by cause).

    Raises:
        NoModelError: no camera has `min_inliers` inliers within `threshold`.
    """

def paper_setup() -> dict[str, Any]:
    """The paper's set-up (section 5) and the experiment's defaults: `f`, `alpha`,
    `image_size`, `principal_point`, `plane_points`, `points_per_trial`, `trials`,
    `noise_levels`, `noise`, `method`, and the valid `noise_models` and `methods`.
    """

def simulate(
    seed: int | None = None,
    trial: int | None = None,
    *,
    noise_level: float = 0.0,
    points: int | None = None,
    noise: str = "uniform",
) -> dict[str, Any]:
    """One trial of the paper's experiment (section 5), exactly as `experiment` generates it.

    Args:
        seed: the run's seed (None: 0).
        trial: the trial's index (None: 0).
        noise_level: the noise in px: the amplitude a of uniform noise in [-a, a], or the std of
            Gaussian noise, on each image coordinate, 0 to 1e6 (default 0.0).
        points: points per trial, 4 to 100 (None: 4).
        noise: "uniform" or "gaussian" (default "uniform").

    Returns:
        A dict: `object_points` (N, 2) on the plane z = 0, `image_points` (N, 2) with the noise,
        `image_points_exact`, the truth `f`, `alpha`, `principal_point`, `R`, `t`,
        `conditioning` (eq. 11), `image_size` and `attempts` (scene draws).
    """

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
    """The paper's experiment (section 5) run in Rust: per noise level one dict with `noise`,
    the counts `trials`, `solved`, `no_real_solution`, `degenerate` and the statistics over the
    solved trials (`f_mean`, `f_median`, `alpha_mean`, `alpha_median`, `r1_dot_mean`,
    `r2_dot_mean`, `r3_dot_mean`, `t_rel_error_mean`, `f_rel_error_median`,
    `alpha_abs_error_median`, `t_rel_error_median`).

    Args:
        noise_levels: the noise levels in px (see `simulate`).
        trials: trials per level, at most 10^7 (None: 200).
        seed: the run's seed (None: 0).
        points: points per trial, 4 to 100 (None: 4).
        noise: "uniform" or "gaussian" (default "uniform").
        method: "linear" (the paper's solver) or "refined" (`estimate`) (default "linear").
        progress: `progress(done, total)` is told the trials done and in all, at most every
            50 ms and after each level.

    Ctrl-C stops the run (`KeyboardInterrupt`).
    """
