"""The JSON API behind ``planecam ui``: a click-on-a-photo request in, a camera and what to draw
back on the photo out. Pure functions, no HTTP: the server (:mod:`planecam.ui.server`) only
moves JSON in and out of :func:`solve`.

A request (``POST /api/solve``)::

    {"image_points": [[u, v], ...],                 # pixels, as clicked, in order
     "image_size": [width, height],                 # of the photo, pixels
     "plane": {"kind": "rectangle", "width": W, "height": H}
            | {"kind": "grid", "cols": C, "rows": R, "spacing": S}
            | {"kind": "points", "object_points": [[x, y], ...]},
     "units": "m",                                  # a label; m, cm, mm, in, ft scale Blender
     "options": {...},                              # see estimate_kwargs
     "photo": "name.jpg"}                           # optional, for the exports

The rectangle's corners are (0, 0), (W, 0), (W, H), (0, H) in click order; a grid's points are
(i S, j S) row by row (i = 0 .. C-1 along x first), and may be clicked only in part.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from .._errors import InvalidInputError, PlanecamError
from .._planecam import (
    Estimate,
    Solution,
    estimate,
    project_points,
    solve_p4p,
    undistort_points,
)
from .._serialize import solution_to_dict

F64 = npt.NDArray[np.float64]

#: Metres per unit for the unit labels the page offers (others are taken as 1 Blender unit).
METRES_PER_UNIT = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254, "ft": 0.3048}

#: Diagonal of a 36 x 24 mm frame, for the 35 mm equivalent focal length.
FULL_FRAME_DIAGONAL_MM = math.hypot(36.0, 24.0)

MAX_POINTS = 10_000

#: Below this eq. (11) conditioning the page warns that f is poorly determined (on the real
#: photos of tests/data, views above 0.05 give f within 10 % of the calibration).
WEAK_CONDITIONING = 0.05


# --- request parsing ---------------------------------------------------------------------------


def _number(value: Any, name: str, *, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InvalidInputError(f"{name} must be a number; got {value!r}", argument=name)
    x = float(value)
    if not math.isfinite(x) or (positive and x <= 0):
        kind = "a positive number" if positive else "a finite number"
        raise InvalidInputError(f"{name} must be {kind}; got {value!r}", argument=name)
    return x


def _count(value: Any, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise InvalidInputError(f"{name} must be a whole number >= 1; got {value!r}", argument=name)
    return value


def _pairs(value: Any, name: str) -> F64:
    if not isinstance(value, list) or len(value) > MAX_POINTS:
        raise InvalidInputError(f"{name} must be a list of [x, y] pairs", argument=name)
    rows = []
    for i, p in enumerate(value):
        if not isinstance(p, list) or len(p) != 2:
            raise InvalidInputError(f"{name}[{i}] must be a pair [x, y]; got {p!r}", argument=name)
        rows.append([_number(p[0], f"{name}[{i}][0]"), _number(p[1], f"{name}[{i}][1]")])
    return np.array(rows, dtype=np.float64).reshape(-1, 2)


def object_points(plane: Any, n: int) -> F64:
    """Plane coordinates of the first ``n`` clicked points for a plane description."""
    if not isinstance(plane, dict):
        raise InvalidInputError("plane must be an object with a 'kind'", argument="plane")
    kind = plane.get("kind")
    if kind == "rectangle":
        w = _number(plane.get("width"), "plane.width", positive=True)
        h = _number(plane.get("height"), "plane.height", positive=True)
        if n != 4:
            raise InvalidInputError(
                f"a rectangle needs its 4 corners, in order around it; {n} points are placed",
                argument="image_points",
            )
        return np.array([[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]])
    if kind == "grid":
        cols = _count(plane.get("cols"), "plane.cols")
        rows = _count(plane.get("rows"), "plane.rows")
        s = _number(plane.get("spacing"), "plane.spacing", positive=True)
        if n > cols * rows:
            raise InvalidInputError(
                f"a {cols} x {rows} grid has {cols * rows} points; {n} are placed",
                argument="image_points",
            )
        k = np.arange(n)
        grid: F64 = np.c_[(k % cols) * s, (k // cols) * s].astype(np.float64)
        return grid
    if kind == "points":
        pts = plane.get("object_points")
        if isinstance(pts, list):
            for i, p in enumerate(pts[:n]):
                if p is None or (isinstance(p, list) and any(c is None for c in p)):
                    raise InvalidInputError(
                        f"point {i + 1} has no plane coordinates: fill in its x and y",
                        argument="object_points",
                    )
        obj = _pairs(pts, "object_points")
        if len(obj) < n:
            raise InvalidInputError(
                f"{n} points are placed but only {len(obj)} have plane coordinates",
                argument="object_points",
            )
        return obj[:n]
    raise InvalidInputError(
        f"plane.kind must be 'rectangle', 'grid' or 'points'; got {kind!r}", argument="plane"
    )


def estimate_kwargs(options: dict[str, Any], image_size: tuple[float, float]) -> dict[str, Any]:
    """The page's options as keyword arguments of :func:`planecam.estimate`: the one place
    where the page's controls meet the library (which checks the values and says what is
    wrong). The image size is always passed, as by ``planecam solve``. ``options``, all
    optional:

    - ``principal_point``: ``"centre_prior"`` (default, as ``estimate`` given the image size:
      the image centre as a prior of std ``principal_point_sigma`` px, or the library's default
      of 0.03 of the diagonal), ``"centre"`` (fixed at ``((w - 1) / 2, (h - 1) / 2)``) or
      ``"known"`` (``cx``, ``cy``, fixed, or under a prior of ``principal_point_sigma``);
    - ``fix_alpha`` (bool): alpha = 1, f alone estimated;
    - ``distortion``: ``"auto"`` (default, the library's), ``"none"``, ``"k1"``, ``"k1k2"``;
    - ``sigma``: the pixel noise of the clicks, for the std (else from the residuals).
    """
    kw: dict[str, Any] = {"image_size": image_size}  # also sets the prior on f, as the CLI
    mode = options.get("principal_point", "centre_prior")
    if mode == "centre":
        kw["principal_point"] = ((image_size[0] - 1) / 2, (image_size[1] - 1) / 2)
    elif mode == "known":
        kw["principal_point"] = (_number(options.get("cx"), "cx"), _number(options.get("cy"), "cy"))
    elif mode != "centre_prior":
        raise InvalidInputError(
            f"principal_point must be 'centre', 'centre_prior' or 'known'; got {mode!r}",
            argument="principal_point",
        )
    if mode != "centre" and options.get("principal_point_sigma") is not None:
        kw["principal_point_sigma"] = _number(
            options["principal_point_sigma"], "principal_point_sigma (the prior's std, px)"
        )
    if options.get("fix_alpha"):
        kw["fix_alpha"] = 1.0
    kw["distortion"] = options.get("distortion", "auto")
    if options.get("sigma") is not None:
        kw["sigma"] = _number(options["sigma"], "sigma (click precision, px)", positive=True)
    return kw


# --- geometry of the answer --------------------------------------------------------------------


def _exp_so3(r: Sequence[float]) -> F64:
    """Rotation exp([r]x) (Rodrigues' formula)."""
    v = np.asarray(r, dtype=np.float64)
    theta = float(np.linalg.norm(v))
    kx: F64 = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    if theta < 1e-12:
        first_order: F64 = np.eye(3) + kx
        return first_order
    kx /= theta
    rot: F64 = np.eye(3) + math.sin(theta) * kx + (1 - math.cos(theta)) * (kx @ kx)
    return rot


DIST_NAMES = ("k1", "k2", "p1", "p2", "k3")


class Camera:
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

    def perturbed(self, name: str, d: float) -> Camera:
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
            R = _exp_so3(r) @ R
        elif name in ("tx", "ty", "tz"):
            t["xyz".index(name[1])] += d
        else:
            raise KeyError(name)
        return Camera(f, alpha, (cx, cy), R, t, (self.w, self.h), dist)

    def project(self, X: F64) -> tuple[F64, F64]:
        """Pixels (NaN behind the camera) and depths of plane points (N, 2) or 3-D points
        (N, 3), through the library's camera model (:func:`planecam.project_points`)."""
        X3 = np.c_[X, np.zeros(len(X))] if X.shape[1] == 2 else X
        xc = X3 @ self.R.T + self.t
        z = xc[:, 2]
        uv = np.full((len(X3), 2), np.nan)
        ok = z > 0
        with np.errstate(divide="ignore", invalid="ignore"):
            r2 = ((xc[:, :2] / z[:, None]) ** 2).sum(axis=1)
        k1, k2, _, _, k3 = self.dist
        # Where the radial model folds over (d r_distorted / d r <= 0) there is no pixel.
        ok &= 1 + 3 * k1 * r2 + 5 * k2 * r2**2 + 7 * k3 * r2**3 > 0
        try:
            if ok.any():
                uv[ok] = project_points(X3[ok], self.K, self.dist, self.R, self.t)
        except PlanecamError:  # folded by the tangential terms: point by point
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


def propagate_std(cam: Camera, std: dict[str, float], cov: F64) -> dict[str, float | None]:
    """First-order std of :meth:`Camera.quantities` from the estimate's covariance (its rows in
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


def _polylines(cam: Camera, pts: F64) -> list[list[list[float]]]:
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


def plane_grid(cam: Camera, obj: F64) -> dict[str, Any]:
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
        lines += _polylines(cam, np.c_[np.full(60, x), a[1] + (b[1] - a[1]) * samples])
    for y in np.arange(a[1], b[1] + step / 2, step):
        lines += _polylines(cam, np.c_[a[0] + (b[0] - a[0]) * samples, np.full(60, y)])
    ends = 2 * step * np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], np.float64)
    uv, z = cam.project(ends)
    zmin = 1e-3 * float(np.linalg.norm(cam.t))
    pix = [[float(p[0]), float(p[1])] if d > zmin else None for p, d in zip(uv, z)]
    axes = {"length": 2 * step, "origin": pix[0], "x": pix[1], "y": pix[2], "z": pix[3]}
    return {"spacing": step, "lines": lines, "axes": axes}


# --- exports -----------------------------------------------------------------------------------


def solve_input(
    obj: F64,
    img: F64,
    image_size: tuple[float, float],
    kw: dict[str, Any],
    photo: str,
    linear: bool = False,
) -> dict[str, Any]:
    """The ``planecam solve`` JSON input of these points (as clicked), with the command line
    that reproduces the page's options in its comment."""
    flags = {
        "principal_point_sigma": "--principal-point-sigma",
        "distortion": "--distortion",
        "fix_alpha": "--fix-alpha",
        "sigma": "--sigma",
    }
    command = (
        "planecam solve FILE"
        + " --linear" * linear
        + "".join(
            f" {flags[k]} {v:g}" if isinstance(v, float) else f" {flags[k]} {v}"
            for k, v in kw.items()
            if k in flags and v is not None and not (k == "distortion" and v == "auto")
        )
    )
    out: dict[str, Any] = {
        "_comment": f"Clicked in planecam ui{' on ' + photo if photo else ''}; the same "
        f"estimate: {command}",
        "object_points": obj.tolist(),
        "image_points": img.tolist(),
        "image_size": list(image_size),
    }
    if "principal_point" in kw:
        out["principal_point"] = list(kw["principal_point"])
    return out


BLENDER_TEMPLATE = """\
# Blender camera reproducing the view solved by planecam {version}{photo}.
# Run in Blender's Python console or Text Editor (Blender >= 2.8).
# World frame: the plane's frame (z = x cross y){flip}, in metres{unit_note}.{dist_note}
import bpy
from mathutils import Matrix

scene = bpy.context.scene
scene.render.resolution_x = {w}
scene.render.resolution_y = {h}
scene.render.resolution_percentage = 100
scene.render.pixel_aspect_x = {ax!r}  # alpha = fy / fx = {alpha!r}
scene.render.pixel_aspect_y = {ay!r}

data = bpy.data.cameras.new("planecam")
data.sensor_fit = "HORIZONTAL"
data.sensor_width = 36.0
data.lens = {lens!r}  # f = {f!r} px over {w} px
data.shift_x = {shift_x!r}  # principal point ({cx!r}, {cy!r}) px
data.shift_y = {shift_y!r}
cam = bpy.data.objects.new("planecam", data)
scene.collection.objects.link(cam)
cam.matrix_world = Matrix((
{matrix}
))
scene.camera = cam

# The clicked points on the plane, as a mesh for checking the match.
mesh = bpy.data.meshes.new("planecam points")
mesh.from_pydata({verts!r}, [], [])
scene.collection.objects.link(bpy.data.objects.new("planecam points", mesh))
"""


def blender_script(cam: Camera, obj: F64, units: str, photo: str, version: str) -> str:
    """A Blender Python snippet creating this camera (resolution, lens, shift, pixel aspect,
    pose) and the points.

    Blender's camera looks down its -z axis with y up, OpenCV's down +z with y down, so the
    camera's world matrix is R^T diag(1, -1, -1) at C = -R^T t. With sensor_fit HORIZONTAL a
    pixel spans sensor_width / (lens w) (so lens = 36 f / w mm), the principal point sits at
    shift_x = ((w - 1) / 2 - cx) / w and shift_y = (cy - (h - 1) / 2) / (alpha w), and
    pixel_aspect_x / pixel_aspect_y = alpha. When the camera is on the plane's -z side, the
    world is turned half a turn about x (y -> -y, z -> -z) so that the camera is above it.
    """
    scale = METRES_PER_UNIT.get(units, 1.0)
    flip = np.diag([1.0, 1.0, 1.0])
    c = -cam.R.T @ cam.t
    if c[2] < 0:
        flip = np.diag([1.0, -1.0, -1.0])
    rot = flip @ cam.R.T @ np.diag([1.0, -1.0, -1.0])
    loc = flip @ c * scale
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = rot, loc
    matrix = "\n".join("    (" + ", ".join(f"{v:.12g}" for v in row) + ")," for row in m)
    verts = [tuple(round(float(v), 9) for v in flip @ (np.r_[p, 0.0] * scale)) for p in obj]
    w, h = int(round(cam.w)), int(round(cam.h))
    cx, cy = cam.pp
    ax, ay = (cam.alpha, 1.0) if cam.alpha >= 1 else (1.0, 1 / cam.alpha)
    return BLENDER_TEMPLATE.format(
        version=version,
        photo=f" on {photo}" if photo else "",
        flip=", turned half a turn about x so that the camera is above it" if c[2] < 0 else "",
        unit_note=f" (1 {units} = {scale} m)"
        if units in METRES_PER_UNIT
        else f" (the unit {units!r} taken as 1 m)",
        w=w,
        h=h,
        ax=float(ax),
        ay=float(ay),
        alpha=cam.alpha,
        lens=36.0 * cam.f / cam.w,
        f=cam.f,
        shift_x=((cam.w - 1) / 2 - cx) / cam.w,
        shift_y=(cy - (cam.h - 1) / 2) / (cam.alpha * cam.w),
        cx=cx,
        cy=cy,
        dist_note="\n# Lens distortion (k1, k2, p1, p2, k3) = ("
        + ", ".join(f"{v:.6g}" for v in cam.dist)
        + ") is not reproduced:\n# Blender's camera has none; match it to the undistorted photo."
        if cam.dist.any()
        else "",
        matrix=matrix,
        verts=verts,
    )


# --- the endpoint ------------------------------------------------------------------------------


def _finite(x: float | None) -> float | None:
    return x if x is not None and math.isfinite(x) else None


def solve(request: Any) -> dict[str, Any]:
    """Answers ``POST /api/solve``; raises :class:`planecam.PlanecamError` (the message is
    shown on the page) for anything the library or the request rejects."""
    from .. import __version__

    if not isinstance(request, dict):
        raise InvalidInputError("the request must be a JSON object")
    size = request.get("image_size")
    if not isinstance(size, list) or len(size) != 2:
        raise InvalidInputError(
            "image_size must be [width, height]: load a photo first", argument="image_size"
        )
    image_size = (
        _number(size[0], "image_size[0]", positive=True),
        _number(size[1], "image_size[1]", positive=True),
    )
    img = _pairs(request.get("image_points"), "image_points")
    if len(img) < 4:
        raise InvalidInputError(
            f"{len(img)} points placed: click at least 4 (the corners of a known rectangle, or "
            "points of a grid or with known plane coordinates)",
            argument="image_points",
        )
    obj = object_points(request.get("plane"), len(img))
    options = request.get("options") or {}
    if not isinstance(options, dict):
        raise InvalidInputError("options must be an object", argument="options")
    units = str(request.get("units") or "")
    photo = str(request.get("photo") or "")
    kw = estimate_kwargs(options, image_size)
    solver = options.get("solver", "estimate")
    s: Solution | Estimate
    if solver == "linear":
        if kw.get("distortion") in ("auto", "none"):
            del kw["distortion"]  # the paper's solver has no distortion
        if "principal_point" in kw:
            del kw["image_size"]
        extra = sorted(set(kw) - {"principal_point", "image_size"})
        if extra:
            raise InvalidInputError(
                "the linear solver (the paper's) takes the principal point alone: "
                f"{', '.join(extra)} need the maximum-likelihood solver",
                argument="solver",
            )
        s = solve_p4p(obj, img, **kw)
    elif solver == "estimate":
        s = estimate(obj, img, **kw)
    else:
        raise InvalidInputError(
            f"solver must be 'estimate' or 'linear'; got {solver!r}", argument="solver"
        )
    dist = s.dist if isinstance(s, Estimate) else None
    cam = Camera(s.f, s.alpha, s.principal_point, s.R, s.t, image_size, dist)
    values = cam.quantities()
    std: dict[str, float | None] = {k: None for k in values}
    warnings: list[str] = []
    conditioning: float | None = None
    if isinstance(s, Estimate):
        std = propagate_std(cam, s.std, s.covariance)
        warnings = list(s.warnings)
        if not s.converged:
            warnings.append(f"the refinement did not converge in {s.iterations} iterations")
        try:  # the paper's eq. (11) conditioning of the same homography, when it exists
            pp = kw.get("principal_point")
            conditioning = solve_p4p(
                obj, img, principal_point=pp, image_size=None if pp else image_size
            ).conditioning
        except ValueError:
            conditioning = None
    else:
        conditioning = s.conditioning
    if conditioning is not None and conditioning < WEAK_CONDITIONING:
        warnings.append(
            f"the conditioning kappa = {conditioning:.3f} (eq. 11) is small: the plane is nearly "
            "parallel to a camera axis or to the image, so f is poorly determined (its error "
            "grows like 1 / kappa); a view more tilted about both image axes helps"
        )
    reproj, _ = cam.project(obj)
    residuals = np.linalg.norm(reproj - img, axis=1)
    result = solution_to_dict(s, len(img))
    if isinstance(s, Estimate):
        if s.dist.any():
            warnings.append(
                "Blender's camera has no lens distortion: the Blender export reproduces the "
                "view of the undistorted photo"
            )
    result["units"] = units
    summary = {k: {"value": _finite(v), "std": _finite(std.get(k))} for k, v in values.items()}
    summary["reprojection_error"] = {"value": s.reprojection_error, "std": None}
    return {
        "ok": True,
        "result": result,
        "summary": summary,
        "principal_point": list(s.principal_point),
        "conditioning": conditioning,
        "object_points": obj.tolist(),
        "reprojected": [[_finite(float(c)) for c in p] for p in reproj],
        "residuals": residuals.tolist(),
        "warnings": warnings,
        **plane_grid(cam, obj),
        "exports": {
            "solve_input": solve_input(obj, img, image_size, kw, photo, solver == "linear"),
            "blender": blender_script(cam, obj, units, photo, __version__),
        },
    }


def error_response(e: Exception) -> dict[str, Any]:
    """The JSON the page shows for a rejected request: the library's message and data."""
    err: dict[str, Any] = {"type": type(e).__name__, "message": str(e)}
    for attr in ("argument", "reason", "axes", "conditioning", "u", "w"):
        if hasattr(e, attr):
            v = getattr(e, attr)
            err[attr] = (
                list(v) if isinstance(v, tuple) else _finite(v) if isinstance(v, float) else v
            )
    return {"ok": False, "error": err}
