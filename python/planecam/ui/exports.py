"""The exports of ``planecam ui``: the ``planecam solve`` input file of the clicked points
(:func:`solve_input`) and a Blender script building the solved camera (:func:`blender_script`).

What the exports embed comes from the request, so it is escaped or refused: every string the
Blender script holds is a Python literal (``repr``, which escapes newlines, quotes, backslashes
and NUL), even in comments, and every number is checked finite (a camera with NaN or inf gives
no script, with the reason); the solve input is a JSON value (the page writes it with
``JSON.stringify``)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from .._errors import InvalidInputError
from .quantities import PageCamera

F64 = npt.NDArray[np.float64]

#: Metres per unit for the unit labels the page offers (others are taken as 1 Blender unit).
METRES_PER_UNIT = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254, "ft": 0.3048}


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
        "alpha": "--alpha",
        "alpha_sigma": "--alpha-sigma",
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
# Blender camera reproducing the view solved by planecam (PLANECAM_VERSION below) on the
# photo PHOTO below (empty when the page had no name for it).
# Run in Blender's Python console or Text Editor (Blender >= 2.8).
# World frame: the plane's frame (z = x cross y){flip}, in metres{unit_note}.{dist_note}
PLANECAM_VERSION = {version}
PHOTO = {photo}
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


def blender_script(cam: PageCamera, obj: F64, units: str, photo: str, version: str) -> str:
    """A Blender Python snippet creating this camera (resolution, lens, shift, pixel aspect,
    pose) and the points.

    Blender's camera looks down its -z axis with y up, OpenCV's down +z with y down, so the
    camera's world matrix is R^T diag(1, -1, -1) at C = -R^T t. With sensor_fit HORIZONTAL a
    pixel spans sensor_width / (lens w) (so lens = 36 f / w mm), the principal point sits at
    shift_x = ((w - 1) / 2 - cx) / w and shift_y = (cy - (h - 1) / 2) / (alpha w), and
    pixel_aspect_x / pixel_aspect_y = alpha. When the camera is on the plane's -z side, the
    world is turned half a turn about x (y -> -y, z -> -z) so that the camera is above it.
    """
    numbers = [cam.f, cam.alpha, cam.w, cam.h, *cam.pp, *np.ravel(cam.R), *np.ravel(cam.t)]
    numbers += [*np.ravel(obj), *np.ravel(cam.dist)]
    if not all(math.isfinite(float(v)) for v in numbers):
        raise InvalidInputError(
            "the camera or the points hold NaN or inf: a Blender script would not reproduce "
            "them; fix the clicks first",
            argument="camera",
        )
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
        version=repr(str(version)),
        photo=repr(str(photo)),
        flip=", turned half a turn about x so that the camera is above it" if c[2] < 0 else "",
        unit_note=f" (1 {units} = {scale!r} m)"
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
