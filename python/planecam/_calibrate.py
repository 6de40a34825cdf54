"""Calibration of one camera from several views of a plane: the views as users give them, the
closed-form start, and the result type with its conversions (OpenCV, COLMAP, JSON)."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from ._errors import InvalidInputError
from ._planecam import (
    DEFAULT_DEGENERACY_TOL,
    DEFAULT_PLANARITY_TOL,
    _calibrate,
    _calibration_start,
)

F64 = npt.NDArray[np.float64]

#: The intrinsic parameters of a calibration, in the order of ``std`` and ``covariance``.
INTRINSIC_NAMES = ("f", "alpha", "cx", "cy", "k1", "k2", "p1", "p2", "k3")

#: Distortion models: name -> the distortion coefficients it frees (OpenCV's order).
MODELS: dict[str, tuple[str, ...]] = {
    "none": (),
    "k1": ("k1",),
    "k1k2": ("k1", "k2"),
    "k1k2p1p2": ("k1", "k2", "p1", "p2"),
    "k1k2p1p2k3": ("k1", "k2", "p1", "p2", "k3"),
}


def _as_points(value: Any, what: str, widths: tuple[int, ...]) -> F64:
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError(
            f"{what} must be an array of numbers; could not convert it", argument="views"
        ) from None
    if a.ndim != 2 or a.shape[1] not in widths:
        shape = "(" + ", ".join(str(d) for d in a.shape) + ("," if a.ndim == 1 else "") + ")"
        cols = " or ".join(f"(N, {w})" for w in widths)
        raise InvalidInputError(f"{what} must be a {cols} array; got shape {shape}", "views")
    return a


def normalize_views(views: Any) -> tuple[list[F64], list[F64]]:
    """The object and image point arrays of each view, from either accepted layout:

    - a sequence of ``(object_points, image_points)`` pairs, one per view (each view may see a
      different subset of the board);
    - one pair ``(object_points, [image_points, ...])``: object points shared by every view.

    Object points are ``(N, 2)`` plane coordinates or ``(N, 3)`` coplanar points; image points
    ``(N, 2)`` pixels.
    """
    if isinstance(views, np.ndarray) or not isinstance(views, Sequence) or isinstance(views, str):
        raise InvalidInputError(
            "views must be a list of (object_points, image_points) pairs, or one pair "
            "(object_points, [image_points, ...]) of object points shared by all views",
            argument="views",
        )
    if len(views) == 0:
        raise InvalidInputError(
            "views is empty: give at least one (object_points, image_points) pair",
            argument="views",
        )
    shared = False
    if len(views) == 2:
        try:
            first = np.asarray(views[0], dtype=np.float64)
            shared = first.ndim == 2 and first.shape[1] in (2, 3) and first.shape[0] != 2
        except (TypeError, ValueError):
            shared = False
        if shared:
            images = views[1]
            if isinstance(images, np.ndarray) and images.ndim == 2:
                shared = False  # a single (object, image) pair written as a 2-list of arrays
    if shared:
        obj = _as_points(views[0], "object_points", (2, 3))
        images = views[1]
        if isinstance(images, np.ndarray) and images.ndim == 3:
            images = list(images)
        if not isinstance(images, Sequence) or len(images) == 0:
            raise InvalidInputError(
                "with shared object points, the second element must be a non-empty list of "
                "(N, 2) image point arrays",
                argument="views",
            )
        imgs = [_as_points(q, f"views[{i}] image_points", (2,)) for i, q in enumerate(images)]
        return [obj] * len(imgs), imgs
    objs: list[F64] = []
    imgs = []
    for i, v in enumerate(views):
        if isinstance(v, str) or not isinstance(v, (Sequence, np.ndarray)) or len(v) != 2:
            raise InvalidInputError(
                f"views[{i}] must be a pair (object_points, image_points)", argument="views"
            )
        objs.append(_as_points(v[0], f"views[{i}] object_points", (2, 3)))
        imgs.append(_as_points(v[1], f"views[{i}] image_points", (2,)))
    return objs, imgs


def _size(image_size: Any) -> tuple[float, float]:
    try:
        w, h = (float(v) for v in image_size)
    except (TypeError, ValueError):
        raise InvalidInputError(
            f"image_size must be a pair (width, height) in pixels; got {image_size!r}",
            argument="image_size",
        ) from None
    if not (math.isfinite(w) and math.isfinite(h) and w > 0 and h > 0):
        raise InvalidInputError(
            f"image_size must be two positive numbers (width, height); got ({w}, {h})",
            argument="image_size",
        )
    return (w, h)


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
    size = _size(image_size)
    d = _calibration_start(
        objs,
        imgs,
        size,
        principal_point=principal_point,
        fix_alpha=fix_alpha,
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
    """Calibrates one camera from several views of a plane.

    ``views``: a list of ``(object_points, image_points)`` pairs, or one pair
    ``(object_points, [image_points, ...])`` of shared object points; object points ``(N, 2)``
    plane coordinates or ``(N, 3)`` coplanar points. ``image_size`` = (width, height).
    ``model``: ``"none"``, ``"k1"``, ``"k1k2"``, ``"k1k2p1p2"`` (default, OpenCV's default
    minus k3) or ``"k1k2p1p2k3"``. ``principal_point=(cx, cy)`` and ``fix_alpha=`` keep those
    fixed. ``uncertainty``: which covariance ``std`` reports, ``"larger"`` (default: per
    parameter the larger of the two below), ``"noise"`` (white pixel noise propagated) or
    ``"jackknife"`` (over views). ``reject_outliers=True`` leaves out the flagged views and
    corners and solves again. ``names`` labels the views in the output.
    """
    objs, imgs = normalize_views(views)
    size = _size(image_size)
    if names is not None and len(names) != len(imgs):
        raise InvalidInputError(
            f"names has {len(names)} entries for {len(imgs)} views", argument="names"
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
        principal_point=principal_point,
        fix_alpha=fix_alpha,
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


def _finite_or_none(x: float) -> float | None:
    return x if math.isfinite(x) else None


@dataclass(frozen=True)
class Calibration:
    """One camera calibrated from several views of a plane.

    Intrinsics ``K``, ``f``, ``alpha`` (= fy / fx), ``principal_point``, ``dist`` (OpenCV's
    (k1, k2, p1, p2, k3), always 5 numbers); per view ``R`` (V, 3, 3), ``t`` (V, 3), ``rvecs``
    (V, 3), ``view_rms`` (V,) and ``residuals`` (list of (N_v, 2), observed minus projected,
    pixels); ``rms`` over all points as OpenCV's; ``std`` (dict over ``INTRINSIC_NAMES``, 0
    for fixed parameters) and ``covariance`` (9, 9) of the intrinsics; ``flagged_views``
    (indices), ``flagged_points`` ((view, point) pairs), ``failed_views`` ((index, reason)),
    ``warnings``. Views that failed have NaN poses and residuals.
    """

    f: float
    alpha: float
    principal_point: tuple[float, float]
    dist: F64
    R: F64
    t: F64
    rvecs: F64
    rms: float
    view_rms: F64
    residuals: list[F64]
    std: dict[str, float]
    covariance: F64
    image_size: tuple[float, float]
    model: str = "k1k2p1p2"
    flagged_views: list[int] = field(default_factory=list)
    flagged_points: list[tuple[int, int]] = field(default_factory=list)
    failed_views: list[tuple[int, str]] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    view_names: list[str] = field(default_factory=list)
    uncertainty: str = ""
    sigma: float = math.nan
    dof: int = 0
    covariance_noise: F64 | None = None
    covariance_jackknife: F64 | None = None
    rejected: bool = False
    iterations: int = 0
    converged: bool = True
    start: dict[str, Any] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)

    def std_of(self, which: str) -> dict[str, float]:
        """The standard deviations of one uncertainty estimate: ``"noise"`` (white pixel
        noise propagated) or ``"jackknife"`` (over views); NaN where it is not available."""
        cov = {"noise": self.covariance_noise, "jackknife": self.covariance_jackknife}[which]
        if cov is None:
            return dict.fromkeys(INTRINSIC_NAMES, math.nan)
        return {n: math.sqrt(max(float(cov[i, i]), 0.0)) for i, n in enumerate(INTRINSIC_NAMES)}

    @property
    def fx(self) -> float:
        return self.f

    @property
    def fy(self) -> float:
        return self.alpha * self.f

    @property
    def K(self) -> F64:
        cx, cy = self.principal_point
        return np.array([[self.f, 0.0, cx], [0.0, self.fy, cy], [0.0, 0.0, 1.0]])

    def to_opencv(self) -> tuple[F64, F64]:
        """``(camera_matrix (3, 3), dist_coeffs (1, 5))`` as ``cv2.calibrateCamera`` returns
        them and every OpenCV function takes them."""
        return self.K, np.asarray(self.dist, dtype=np.float64).reshape(1, 5).copy()

    def colmap(self, model: str | None = None, camera_id: int = 1) -> str:
        """The camera as a line of COLMAP's ``cameras.txt``:
        ``CAMERA_ID MODEL WIDTH HEIGHT PARAMS[]``.

        ``model`` is ``"PINHOLE"`` (fx fy cx cy), ``"SIMPLE_RADIAL"`` (f cx cy k, needs
        alpha = 1 and only k1), ``"OPENCV"`` (fx fy cx cy k1 k2 p1 p2) or ``"FULL_OPENCV"``
        (... k1 k2 p1 p2 k3 k4 k5 k6); by default the smallest one that holds this
        calibration. COLMAP puts the origin at the corner of the top-left pixel, OpenCV at its
        centre: cx and cy are written + 0.5.
        """
        return colmap_line(self, model, camera_id)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary (NaN as null)."""
        return calibration_to_dict(self)

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps(self.to_dict(), indent=indent)


def colmap_line(c: Calibration, model: str | None = None, camera_id: int = 1) -> str:
    k1, k2, p1, p2, k3 = (float(v) for v in c.dist)
    cx, cy = c.principal_point[0] + 0.5, c.principal_point[1] + 0.5
    if model is None:
        if k1 == k2 == p1 == p2 == k3 == 0.0:
            model = "PINHOLE"
        elif k2 == p1 == p2 == k3 == 0.0 and c.alpha == 1.0:
            model = "SIMPLE_RADIAL"
        elif k3 == 0.0:
            model = "OPENCV"
        else:
            model = "FULL_OPENCV"
    model = model.upper()
    if model == "PINHOLE":
        lost = [n for n, v in zip(("k1", "k2", "p1", "p2", "k3"), c.dist) if v != 0.0]
        params = [c.fx, c.fy, cx, cy]
    elif model == "SIMPLE_RADIAL":
        lost = [n for n, v in zip(("k2", "p1", "p2", "k3"), c.dist[1:]) if v != 0.0]
        if c.alpha != 1.0:
            lost.append(f"alpha = {c.alpha:.6g} (SIMPLE_RADIAL has one focal length)")
        params = [c.f, cx, cy, k1]
    elif model == "OPENCV":
        lost = ["k3"] if k3 != 0.0 else []
        params = [c.fx, c.fy, cx, cy, k1, k2, p1, p2]
    elif model == "FULL_OPENCV":
        lost = []
        params = [c.fx, c.fy, cx, cy, k1, k2, p1, p2, k3, 0.0, 0.0, 0.0]
    else:
        raise InvalidInputError(
            f"model must be PINHOLE, SIMPLE_RADIAL, OPENCV or FULL_OPENCV; got {model!r}",
            argument="model",
        )
    if lost:
        raise InvalidInputError(
            f"COLMAP's {model} model cannot hold this calibration: it has no "
            + ", ".join(lost)
            + "; choose a larger model (OPENCV, FULL_OPENCV) or calibrate with a smaller one",
            argument="model",
        )
    w, h = (int(round(v)) for v in c.image_size)
    return f"{camera_id} {model} {w} {h} " + " ".join(repr(float(p)) for p in params)


def calibration_to_dict(c: Calibration) -> dict[str, Any]:
    def clean(a: Any) -> Any:
        if isinstance(a, np.ndarray):
            return clean(a.tolist())
        if isinstance(a, (list, tuple)):
            return [clean(x) for x in a]
        if isinstance(a, float):
            return _finite_or_none(a)
        return a

    views = []
    for i in range(len(c.view_rms)):
        entry: dict[str, Any] = {
            "index": i,
            "rms": clean(float(c.view_rms[i])),
            "R": clean(c.R[i]),
            "rvec": clean(c.rvecs[i]),
            "t": clean(c.t[i]),
        }
        if c.view_names:
            entry["name"] = c.view_names[i]
        views.append(entry)
    return {
        "model": c.model,
        "image_size": list(c.image_size),
        "f": c.f,
        "alpha": c.alpha,
        "fx": c.fx,
        "fy": c.fy,
        "principal_point": list(c.principal_point),
        "K": clean(c.K),
        "dist": clean(c.dist),
        "rms": clean(c.rms),
        "std": {k: clean(float(v)) for k, v in c.std.items()},
        "covariance": clean(c.covariance),
        "uncertainty": c.uncertainty,
        "std_noise": {k: clean(v) for k, v in c.std_of("noise").items()},
        "std_jackknife": {k: clean(v) for k, v in c.std_of("jackknife").items()},
        "sigma": clean(float(c.sigma)),
        "dof": c.dof,
        "n_views": len(c.view_rms),
        "n_points": int(sum(len(r) for r in c.residuals)),
        "start": clean(c.start) if c.start else {},
        "iterations": c.iterations,
        "converged": c.converged,
        "rejected": c.rejected,
        "views": views,
        "flagged_views": list(c.flagged_views),
        "flagged_points": [list(p) for p in c.flagged_points],
        "failed_views": [{"index": i, "reason": r} for i, r in c.failed_views],
        "warnings": list(c.warnings),
        **({"extra": clean(c.extra)} if c.extra else {}),
    }


def write_opencv_yaml(c: Calibration, path: Any) -> None:
    """Writes the calibration as OpenCV's ``FileStorage`` YAML (readable by
    ``cv2.FileStorage(path, cv2.FILE_STORAGE_READ)``): ``image_width``, ``image_height``,
    ``camera_matrix`` (3 x 3), ``distortion_coefficients`` (1 x 5), ``avg_reprojection_error``,
    as OpenCV's calibration sample writes them. No OpenCV needed."""
    from pathlib import Path

    def matrix(name: str, m: F64) -> str:
        rows, cols = m.shape
        data = ", ".join(repr(float(v)) for v in m.ravel())
        return (
            f"{name}: !!opencv-matrix\n   rows: {rows}\n   cols: {cols}\n   dt: d\n"
            f"   data: [ {data} ]\n"
        )

    k, d = c.to_opencv()
    w, h = (int(round(v)) for v in c.image_size)
    text = (
        "%YAML:1.0\n---\n"
        f"image_width: {w}\nimage_height: {h}\n"
        + matrix("camera_matrix", k)
        + matrix("distortion_coefficients", d)
        + f"avg_reprojection_error: {float(c.rms)!r}\n"
    )
    Path(path).write_text(text)
