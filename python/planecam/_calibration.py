"""The result of a calibration (:class:`Calibration`) and the formats it is written in: a
JSON-ready dictionary, a line of COLMAP's ``cameras.txt`` and OpenCV's ``FileStorage`` YAML."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from ._errors import InvalidInputError, InvalidTypeError
from ._serialize import finite_or_none

F64 = npt.NDArray[np.float64]

#: The intrinsic parameters of a calibration, in the order of ``std`` and ``covariance``.
INTRINSIC_NAMES = ("f", "alpha", "cx", "cy", "k1", "k2", "p1", "p2", "k3")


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
        if which not in ("noise", "jackknife"):
            raise (InvalidInputError if isinstance(which, str) else InvalidTypeError)(
                f"which must be 'noise' or 'jackknife'; got {which!r:.40}", argument="which"
            )
        cov = {"noise": self.covariance_noise, "jackknife": self.covariance_jackknife}[which]
        if cov is None:
            return dict.fromkeys(INTRINSIC_NAMES, math.nan)
        return {n: math.sqrt(max(float(cov[i, i]), 0.0)) for i, n in enumerate(INTRINSIC_NAMES)}

    @property
    def fx(self) -> float:
        """Horizontal focal length in pixels (= f)."""
        return self.f

    @property
    def fy(self) -> float:
        """Vertical focal length in pixels (= alpha f)."""
        return self.alpha * self.f

    @property
    def K(self) -> F64:
        """The calibration matrix [[f, 0, cx], [0, alpha f, cy], [0, 0, 1]] (pixels)."""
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
        """`to_dict()` as JSON text, indented by `indent` spaces (default 2; None: one line)."""
        return json.dumps(self.to_dict(), indent=indent)


def colmap_line(c: Calibration, model: str | None = None, camera_id: int = 1) -> str:
    if model is not None and not isinstance(model, str):
        raise InvalidTypeError(
            "model must be PINHOLE, SIMPLE_RADIAL, OPENCV or FULL_OPENCV (a string) or None; "
            f"got {type(model).__name__}",
            argument="model",
        )
    if isinstance(camera_id, bool) or not isinstance(camera_id, (int, np.integer)):
        raise InvalidTypeError(
            f"camera_id must be a whole number; got {type(camera_id).__name__}", "camera_id"
        )
    if not 1 <= camera_id < 2**31:
        raise InvalidInputError(
            f"camera_id must be in [1, 2^31 - 1]; got {camera_id}", argument="camera_id"
        )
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
            return finite_or_none(a)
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


def _yaml_float(x: float) -> str:
    """A float as OpenCV's YAML writes it (``.nan``, ``.inf`` when not finite)."""
    if math.isnan(x):
        return ".nan"
    if math.isinf(x):
        return ".inf" if x > 0 else "-.inf"
    return repr(x)


def write_opencv_yaml(c: Calibration, path: Any) -> None:
    """Writes the calibration as OpenCV's ``FileStorage`` YAML (readable by
    ``cv2.FileStorage(path, cv2.FILE_STORAGE_READ)``): ``image_width``, ``image_height``,
    ``camera_matrix`` (3 x 3), ``distortion_coefficients`` (1 x 5), ``avg_reprojection_error``,
    as OpenCV's calibration sample writes them. No OpenCV needed."""

    def matrix(name: str, m: F64) -> str:
        rows, cols = m.shape
        data = ", ".join(repr(float(v)) for v in m.ravel())
        return (
            f"{name}: !!opencv-matrix\n   rows: {rows}\n   cols: {cols}\n   dt: d\n"
            f"   data: [ {data} ]\n"
        )

    if isinstance(path, bool) or not (isinstance(path, (str, Path)) or hasattr(path, "__fspath__")):
        raise InvalidTypeError(
            f"path must be a file name (str or Path); got {type(path).__name__}", "path"
        )
    if "\x00" in str(path):
        raise InvalidInputError("path holds a NUL character: not a file name", "path")
    k, d = c.to_opencv()
    values = [*k.ravel(), *d.ravel(), c.rms]
    if not all(math.isfinite(float(v)) for v in values[:-1]):
        raise InvalidInputError(
            "the calibration has non-finite intrinsics: OpenCV's YAML cannot hold them",
            argument="calibration",
        )
    w, h = (int(round(v)) for v in c.image_size)
    text = (
        "%YAML:1.0\n---\n"
        f"image_width: {w}\nimage_height: {h}\n"
        + matrix("camera_matrix", k)
        + matrix("distortion_coefficients", d)
        + f"avg_reprojection_error: {_yaml_float(float(c.rms))}\n"
    )
    Path(path).write_text(text)
