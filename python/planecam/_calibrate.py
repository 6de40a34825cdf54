"""Calibration of one camera from several views of a plane: the entry points (the closed-form
start :func:`calibrate_start` and the refined :func:`calibrate`). The views' checks live in
:mod:`._calibrate_args`, the result type and its formats (OpenCV, COLMAP, JSON) in
:mod:`._calibration`; their names stay importable from here."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from ._calibrate_args import as_points, check_options, image_size_pair, normalize_views
from ._calibration import (
    INTRINSIC_NAMES,
    Calibration,
    calibration_to_dict,
    colmap_line,
    write_opencv_yaml,
)
from ._errors import InvalidInputError
from ._planecam import (
    DEFAULT_DEGENERACY_TOL,
    DEFAULT_PLANARITY_TOL,
    _calibrate,
    _calibration_start,
)

__all__ = [
    "INTRINSIC_NAMES",
    "MODELS",
    "Calibration",
    "CalibrationStart",
    "as_points",
    "calibrate",
    "calibrate_start",
    "calibration_to_dict",
    "colmap_line",
    "image_size_pair",
    "normalize_views",
    "write_opencv_yaml",
]

F64 = npt.NDArray[np.float64]

#: Distortion models: name -> the distortion coefficients it frees (OpenCV's order).
MODELS: dict[str, tuple[str, ...]] = {
    "none": (),
    "k1": ("k1",),
    "k1k2": ("k1", "k2"),
    "k1k2p1p2": ("k1", "k2", "p1", "p2"),
    "k1k2p1p2k3": ("k1", "k2", "p1", "p2", "k3"),
}


@dataclass(frozen=True)
class CalibrationStart:
    """The closed-form start of a calibration from all views together (no distortion).

    ``method`` is ``"eq10"`` (the paper's eq. 10 stacked over the views, known principal point),
    ``"zhang"`` (the image of the absolute conic, Zhang 2000, principal point estimated) or
    ``"eq10_centre"`` (the conic had no real solution: eq. 10 with the principal point at the
    image centre, as OpenCV starts; ``warnings`` says so).
    ``R`` (V, 3, 3), ``t`` (V, 3), ``rvecs`` (V, 3) are each view's pose (NaN for views that
    failed), ``H`` (V, 3, 3) its homography, ``view_rms`` (V,) its reprojection RMS with this
    start, and ``failed_views`` the views that could not be used, as (index, reason).
    """

    f: float
    alpha: float
    principal_point: tuple[float, float]
    method: str
    conditioning: float
    R: F64
    t: F64
    rvecs: F64
    H: F64
    view_rms: F64
    failed_views: list[tuple[int, str]]
    warnings: list[str] = field(default_factory=list)

    @property
    def K(self) -> F64:
        """The calibration matrix [[f, 0, cx], [0, alpha f, cy], [0, 0, 1]] (pixels)."""
        cx, cy = self.principal_point
        return np.array([[self.f, 0.0, cx], [0.0, self.alpha * self.f, cy], [0.0, 0.0, 1.0]])


def calibrate_start(
    views: Any,
    image_size: Any,
    *,
    principal_point: Any = None,
    fix_alpha: float | None = None,
    planarity_tol: float = DEFAULT_PLANARITY_TOL,
    degeneracy_tol: float = DEFAULT_DEGENERACY_TOL,
) -> CalibrationStart:
    """The closed-form start of :func:`calibrate`: every view's homography, the intrinsics
    from all of them (the paper's eq. 10 stacked over views when ``principal_point`` is given,
    else Zhang's image of the absolute conic, which needs three or more views), and each
    view's pose (eq. 9). Exact on noise-free data; no distortion."""
    objs, imgs = normalize_views(views)
    size = image_size_pair(image_size)
    alpha, pp = check_options(fix_alpha=fix_alpha, principal_point=principal_point)
    d = _calibration_start(
        objs,
        imgs,
        size,
        principal_point=pp,
        fix_alpha=alpha,
        planarity_tol=planarity_tol,
        degeneracy_tol=degeneracy_tol,
    )
    return CalibrationStart(
        f=d["f"],
        alpha=d["alpha"],
        principal_point=d["principal_point"],
        method=d["method"],
        conditioning=d["conditioning"],
        R=d["R"],
        t=d["t"],
        rvecs=d["rvecs"],
        H=d["H"],
        view_rms=d["view_rms"],
        failed_views=[(int(i), str(m)) for i, m in d["failed"]],
        warnings=list(d["warnings"]),
    )


def calibrate(
    views: Any,
    image_size: Any,
    *,
    model: str = "k1k2p1p2",
    principal_point: Any = None,
    alpha: str | float | None = None,
    alpha_sigma: float | None = None,
    fix_alpha: float | None = None,
    uncertainty: str = "larger",
    reject_outliers: bool = False,
    outlier_threshold: float = 5.0,
    view_threshold: float = 2.5,
    max_iterations: int = 100,
    names: Sequence[str] | None = None,
    planarity_tol: float = DEFAULT_PLANARITY_TOL,
    degeneracy_tol: float = DEFAULT_DEGENERACY_TOL,
) -> Calibration:
    """Calibrates one camera (intrinsics and lens distortion) from several views of a plane:
    a closed-form start from all views (`calibrate_start`), the joint Levenberg-Marquardt over
    the shared intrinsics and every pose, bad views and corners flagged, and an uncertainty that
    survives cross-validation.

    Args:
        views: a list of `(object_points, image_points)` pairs (each view may see part of the
            board), or one pair `(object_points, [image_points, ...])` of shared object points;
            object points (N, 2) plane coordinates or (N, 3) coplanar points, image points
            (N, 2) pixels.
        image_size: (width, height) in pixels.
        model: the distortion estimated: "none", "k1", "k1k2", "k1k2p1p2" (OpenCV's default
            minus k3) or "k1k2p1p2k3" (default "k1k2p1p2").
        principal_point: (cx, cy) in pixels, kept fixed (None: estimated; needs 3 views).
        alpha: fy / fx: None or "free" (estimated, as `cv2.calibrateCamera`), "prior" (square
            pixels: a log-normal prior of median 1 and std `alpha_sigma` in ln alpha), or a
            number (fixed).
        alpha_sigma: std of ln alpha under the prior (None: ALPHA_SIGMA = 0.005).
        fix_alpha: the older spelling of `alpha=<number>`, 0.001 to 1000.
        uncertainty: which covariance `std` reports: "larger" (per parameter the larger of the
            two below), "noise" (white pixel noise propagated) or "jackknife" (over views)
            (default "larger").
        reject_outliers: leave out the flagged views and corners and solve again (their
            residuals are still reported) (default False).
        outlier_threshold: a corner is flagged when its residual exceeds this many robust std
            of the other views' residuals (default 5.0).
        view_threshold: a view is flagged when its median residual exceeds this many times the
            views' median (and 5 robust std above it) (default 2.5).
        max_iterations: the most Levenberg-Marquardt steps (default 100).
        names: one label per view, for the output (None: none).
        planarity_tol: the largest distance of a 3-D object point from its view's fitted
            plane, relative to the points' RMS spread (default DEFAULT_PLANARITY_TOL).
        degeneracy_tol: the smallest conditioning kappa of eq. (11) accepted in a view's start
            (default DEFAULT_DEGENERACY_TOL).

    Returns:
        The `Calibration`: K, f, alpha, principal point, dist (always 5), the poses, RMS, the
        per-view RMS and residuals, `std` and `covariance`, flagged and failed views.

    Raises:
        InvalidInputError: naming the view (`"views[2]: object_points has 35 points but
            image_points has 34: ..."`), or too few views.
        DegenerateError: views that all show the board with the same orientation
            (`dependent_views`).
    """
    objs, imgs = normalize_views(views)
    size = image_size_pair(image_size)
    fixed, pp = check_options(
        fix_alpha=fix_alpha,
        principal_point=principal_point,
        model=model,
        names=names,
        n_views=len(imgs),
    )
    if model not in MODELS:
        raise InvalidInputError(
            f"model must be one of {', '.join(MODELS)}; got {model!r}", argument="model"
        )
    d = _calibrate(
        objs,
        imgs,
        size,
        model=model,
        principal_point=pp,
        alpha=alpha,
        alpha_sigma=alpha_sigma,
        fix_alpha=fixed,
        uncertainty=uncertainty,
        reject_outliers=reject_outliers,
        outlier_threshold=outlier_threshold,
        view_threshold=view_threshold,
        max_iterations=max_iterations,
        planarity_tol=planarity_tol,
        degeneracy_tol=degeneracy_tol,
    )
    cov = np.asarray(d["covariance"], dtype=np.float64)
    std = {
        n: math.sqrt(max(float(cov[i, i]), 0.0)) if math.isfinite(cov[i, i]) else math.nan
        for i, n in enumerate(INTRINSIC_NAMES)
    }
    return Calibration(
        f=d["f"],
        alpha=d["alpha"],
        principal_point=tuple(d["principal_point"]),
        dist=d["dist"],
        R=d["R"],
        t=d["t"],
        rvecs=d["rvecs"],
        rms=d["rms"],
        view_rms=d["view_rms"],
        residuals=list(d["residuals"]),
        std=std,
        covariance=cov,
        image_size=size,
        model=model,
        flagged_views=list(d["flagged_views"]),
        flagged_points=[(int(a), int(b)) for a, b in d["flagged_points"]],
        failed_views=[(int(i), str(m)) for i, m in d["failed"]],
        warnings=list(d["warnings"]),
        view_names=list(names) if names is not None else [],
        uncertainty=d["uncertainty"],
        sigma=d["sigma"],
        dof=d["dof"],
        covariance_noise=d["covariance_noise"],
        covariance_jackknife=d["covariance_jackknife"],
        rejected=d["rejected"],
        iterations=d["iterations"],
        converged=d["converged"],
        start=dict(d["start"]),
    )
