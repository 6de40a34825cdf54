"""What the page of ``planecam ui`` shows and draws, derived from a solved camera: field of view,
camera position, distance, height and tilt with their std propagated from the estimate's
covariance (:func:`propagate_std`), and the plane's grid and axes projected into the photo
(:func:`plane_grid`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from .._errors import PlanecamError
from .._planecam import monotonic_radius, project_points, rvec_to_rotation, undistort_points

F64 = npt.NDArray[np.float64]

#: Diagonal of a 36 x 24 mm frame, for the 35 mm equivalent focal length.
FULL_FRAME_DIAGONAL_MM = math.hypot(36.0, 24.0)


DIST_NAMES = ("k1", "k2", "p1", "p2", "k3")


def fold_radius(dist: F64, reach: float) -> float:
    """The normalized radius, up to ``reach``, where the radial distortion first folds over
    (``reach`` if it does not), from the core's search (:func:`planecam._planecam.monotonic_radius`)
    over doubling ranges, so that a fold near the centre is found even when ``reach`` is far out
    (points near the camera's horizon): each search samples its range in 2000 steps."""
    coefficients = [float(k) for k in dist]
    limit = min(reach, 1.0)
    while True:
        fold = monotonic_radius(coefficients, limit)
        if fold < limit or limit >= reach:
            return fold
        limit = min(2 * limit, reach)


class PageCamera:
    """f, alpha, principal point, distortion (k1, k2, p1, p2, k3, OpenCV's model) and pose, and
    the quantities the page shows, as functions of them (so that their std can be propagated
    from the estimate's covariance)."""

    def __init__(
        self,
        f: float,
        alpha: float,
        pp: tuple[float, float],
        R: F64,
        t: F64,
        size: Sequence[float],
        dist: F64 | None = None,
    ) -> None:
        self.f, self.alpha, self.pp, self.R, self.t = f, alpha, pp, R, t
        self.w, self.h = float(size[0]), float(size[1])
        self.dist: F64 = np.zeros(5) if dist is None else np.asarray(dist, np.float64)

    @property
    def K(self) -> F64:
        cx, cy = self.pp
        return np.array([[self.f, 0, cx], [0, self.alpha * self.f, cy], [0, 0, 1]], np.float64)

    def perturbed(self, name: str, d: float) -> PageCamera:
        """The camera with one estimated parameter moved by d, in the estimate's convention
        (rx, ry, rz: R -> exp([r]x) R, about the camera axes)."""
        f, alpha, (cx, cy), R, t = self.f, self.alpha, self.pp, self.R, self.t.copy()
        dist = self.dist.copy()
        if name == "f":
            f += d
        elif name == "alpha":
            alpha += d
        elif name in ("cx", "cy"):
            cx, cy = (cx + d, cy) if name == "cx" else (cx, cy + d)
        elif name in DIST_NAMES:
            dist[DIST_NAMES.index(name)] += d
        elif name in ("rx", "ry", "rz"):
            r = [0.0, 0.0, 0.0]
            r["xyz".index(name[1])] = d
            R = rvec_to_rotation(r) @ R
        elif name in ("tx", "ty", "tz"):
            t["xyz".index(name[1])] += d
        else:
            raise KeyError(name)
        return type(self)(f, alpha, (cx, cy), R, t, (self.w, self.h), dist)

    def project(self, X: F64) -> tuple[F64, F64]:
        """Pixels (NaN behind the camera) and depths of plane points (N, 2) or 3-D points
        (N, 3), through the library's camera model (:func:`planecam.project_points`)."""
        X3 = np.c_[X, np.zeros(len(X))] if X.shape[1] == 2 else X
        xc = X3 @ self.R.T + self.t
        z = xc[:, 2]
        uv = np.full((len(X3), 2), np.nan)
        ok = z > 0
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            radius = np.hypot(xc[:, 0], xc[:, 1]) / z  # normalized, before the distortion
        ok &= np.isfinite(radius)
        if ok.any():
            # Beyond the radius where the core's radial model folds over there is no pixel.
            ok &= radius <= fold_radius(self.dist, float(radius[ok].max()))
        try:
            if ok.any():
                uv[ok] = project_points(X3[ok], self.K, self.dist, self.R, self.t)
        except PlanecamError:  # refused as a whole (the core's checks): point by point
            for i in np.flatnonzero(ok):
                try:
                    uv[i] = project_points(X3[i : i + 1], self.K, self.dist, self.R, self.t)[0]
                except PlanecamError:
                    pass
        return uv, z

    def _ray(self, u: float, v: float) -> F64:
        """The unit ray of a pixel (through the lens distortion)."""
        if self.dist.any():
            u, v = (float(c) for c in undistort_points([[u, v]], self.K, self.dist)[0])
        cx, cy = self.pp
        d: F64 = np.array([(u - cx) / self.f, (v - cy) / (self.alpha * self.f), 1.0])
        d /= np.linalg.norm(d)
        return d

    def quantities(self) -> dict[str, float]:
        """What the page shows, as plain numbers (angles in degrees, lengths in object units).

        Field of view: the angle between the rays through opposite image edges (pixel edges at
        -0.5 and w - 0.5, undistorted), exact for any principal point. Camera position
        C = -R^T t in the plane frame (z = x cross y); tilt: angle between the optical axis and
        the plane normal (0 = fronto-parallel)."""
        w, h = self.w, self.h
        cx, cy = self.pp

        def fov(p: tuple[float, float], q: tuple[float, float]) -> float:
            try:
                a, b = self._ray(*p), self._ray(*q)
            except PlanecamError:  # beyond the range of the distortion model: NaN
                return math.nan
            return math.degrees(math.acos(max(-1.0, min(1.0, float(a @ b)))))

        c = -self.R.T @ self.t
        axis = self.R[2]  # the optical axis in the plane frame
        return {
            "f": self.f,
            "alpha": self.alpha,
            "f35": self.f * FULL_FRAME_DIAGONAL_MM / math.hypot(w, h),
            "fov_horizontal": fov((-0.5, cy), (w - 0.5, cy)),
            "fov_vertical": fov((cx, -0.5), (cx, h - 0.5)),
            "fov_diagonal": fov((-0.5, -0.5), (w - 0.5, h - 0.5)),
            "x": float(c[0]),
            "y": float(c[1]),
            "z": float(c[2]),
            "distance": float(np.linalg.norm(c)),
            "height": abs(float(c[2])),
            "tilt": math.degrees(math.acos(min(1.0, abs(float(axis[2]))))),
        }


def propagate_std(cam: PageCamera, std: dict[str, float], cov: F64) -> dict[str, float | None]:
    """First-order std of :meth:`PageCamera.quantities` from the estimate's covariance (its rows in
    the order of ``std``), with central differences of step 1e-6 of each parameter's scale."""
    names = list(std)
    base = cam.quantities()
    if not np.all(np.isfinite(cov)):
        return {k: None for k in base}
    jac = np.zeros((len(base), len(names)))
    for j, name in enumerate(names):
        scale = {"f": cam.f, "cx": cam.f, "cy": cam.f}.get(name, 1.0)
        if name in ("tx", "ty", "tz"):
            scale = float(np.linalg.norm(cam.t))
        d = 1e-6 * scale
        try:
            hi = cam.perturbed(name, d).quantities()
            lo = cam.perturbed(name, -d).quantities()
        except KeyError:  # a parameter the page draws nothing from (distortion)
            continue
        jac[:, j] = [(hi[k] - lo[k]) / (2 * d) for k in base]
    var = np.einsum("ij,jk,ik->i", jac, cov, jac)
    out: dict[str, float | None] = {k: math.sqrt(max(v, 0.0)) for k, v in zip(base, var)}
    out.update({k: std[k] for k in ("f", "alpha") if k in std})  # exactly the estimate's
    return out


def nice_step(span: float) -> float:
    """A 1, 2 or 5 times a power of ten near span / 5 (the grid's spacing)."""
    raw = span / 5
    p = 10 ** math.floor(math.log10(raw))
    return float(max(m * p for m in (1, 2, 5) if m * p <= raw * 1.0000001))


def image_polylines(cam: PageCamera, pts: F64) -> list[list[list[float]]]:
    """Projects a sampled line, split where it leaves the region the page can show (behind or
    near the camera's horizon, or far outside the photo)."""
    uv, z = cam.project(pts)
    w, h = cam.w, cam.h
    zmin = 1e-3 * float(np.linalg.norm(cam.t))
    ok = (
        (z > zmin)
        & np.all(np.isfinite(uv), axis=1)
        & (uv[:, 0] > -2 * w)
        & (uv[:, 0] < 3 * w)
        & (uv[:, 1] > -2 * h)
        & (uv[:, 1] < 3 * h)
    )
    out: list[list[list[float]]] = []
    run: list[list[float]] = []
    for good, p in zip(ok, uv):
        if good:
            run.append([round(float(p[0]), 3), round(float(p[1]), 3)])
        elif run:
            out.append(run)
            run = []
    if len(run) > 1:
        out.append(run)
    return [r for r in out if len(r) > 1]


def plane_grid(cam: PageCamera, obj: F64) -> dict[str, Any]:
    """Grid lines on the plane (a nice spacing, over the points' extent and half an extent
    around it) and the plane frame's axes (two grid steps long), in pixels."""
    lo, hi = obj.min(axis=0), obj.max(axis=0)
    span = float(max(hi - lo))
    step = nice_step(span)
    a = np.floor((lo - span / 2) / step) * step
    b = np.ceil((hi + span / 2) / step) * step
    lines: list[list[list[float]]] = []
    samples = np.linspace(0.0, 1.0, 60)
    for x in np.arange(a[0], b[0] + step / 2, step):
        lines += image_polylines(cam, np.c_[np.full(60, x), a[1] + (b[1] - a[1]) * samples])
    for y in np.arange(a[1], b[1] + step / 2, step):
        lines += image_polylines(cam, np.c_[a[0] + (b[0] - a[0]) * samples, np.full(60, y)])
    ends = 2 * step * np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], np.float64)
    uv, z = cam.project(ends)
    zmin = 1e-3 * float(np.linalg.norm(cam.t))
    pix = [[float(p[0]), float(p[1])] if d > zmin else None for p, d in zip(uv, z)]
    axes = {"length": 2 * step, "origin": pix[0], "x": pix[1], "y": pix[2], "z": pix[3]}
    return {"spacing": step, "lines": lines, "axes": axes}
