"""The JSON API behind ``planecam ui``: a click-on-a-photo request in (its format:
:mod:`.request`), a camera and what to draw back on the photo out (:mod:`.quantities`), with the
exports (:mod:`.exports`). Pure functions, no HTTP: the server (:mod:`planecam.ui.server`) only
moves JSON in and out of :func:`solve`."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._errors import InvalidInputError
from .._planecam import Estimate, Solution, __version__, estimate, solve_p4p
from .._serialize import finite_or_none, solution_to_dict
from .exports import METRES_PER_UNIT, blender_script, solve_input
from .quantities import (
    DIST_NAMES,
    FULL_FRAME_DIAGONAL_MM,
    PageCamera,
    nice_step,
    plane_grid,
    propagate_std,
)
from .request import MAX_POINTS, estimate_kwargs, number, object_points, pairs, shown, text

#: The camera of the page's quantities, by its former name.
Camera = PageCamera

__all__ = [
    "DIST_NAMES",
    "FULL_FRAME_DIAGONAL_MM",
    "MAX_POINTS",
    "METRES_PER_UNIT",
    "WEAK_CONDITIONING",
    "Camera",
    "PageCamera",
    "blender_script",
    "error_response",
    "estimate_kwargs",
    "nice_step",
    "object_points",
    "plane_grid",
    "propagate_std",
    "solve",
    "solve_input",
]

#: Below this eq. (11) conditioning the page warns that f is poorly determined (on the real
#: photos of tests/data, views above 0.05 give f within 10 % of the calibration).
WEAK_CONDITIONING = 0.05

#: The click precision (px) the page assumes when none is given, for the residual check: a
#: residual RMS above ``RESIDUAL_FACTOR`` times it means the points do not fit one camera with
#: square pixels, typically a rectangle entered with the wrong width x height.
DEFAULT_CLICK_PRECISION = 1.0
RESIDUAL_FACTOR = 3.0


def solve(request: Any) -> dict[str, Any]:
    """Answers ``POST /api/solve``; raises :class:`planecam.PlanecamError` (the message is
    shown on the page) for anything the library or the request rejects."""
    if not isinstance(request, dict):
        raise InvalidInputError("the request must be a JSON object")
    size = request.get("image_size")
    if not isinstance(size, list) or len(size) != 2:
        raise InvalidInputError(
            "image_size must be [width, height]: load a photo first", argument="image_size"
        )
    image_size = (
        number(size[0], "image_size[0]", positive=True),
        number(size[1], "image_size[1]", positive=True),
    )
    img = pairs(request.get("image_points"), "image_points")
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
    units = text(request.get("units"), "units")
    photo = text(request.get("photo"), "photo")
    kw = estimate_kwargs(options, image_size)
    solver = options.get("solver", "estimate")
    s: Solution | Estimate
    if solver == "linear":
        if kw.get("distortion") in ("auto", "none"):
            del kw["distortion"]  # the paper's solver has no distortion
        kw.pop("alpha", None)  # and estimates alpha from the data (eq. 10), prior or not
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
            f"solver must be 'estimate' or 'linear'; got {shown(solver)}", argument="solver"
        )
    dist = s.dist if isinstance(s, Estimate) else None
    cam = PageCamera(s.f, s.alpha, s.principal_point, s.R, s.t, image_size, dist)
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
    alpha_free = not isinstance(s, Estimate) or s.modes["alpha"] == "free"
    if alpha_free and conditioning is not None and conditioning < WEAK_CONDITIONING:
        warnings.append(
            f"the conditioning kappa = {conditioning:.3f} (eq. 11) is small: the plane is nearly "
            "parallel to a camera axis or to the image, so f is poorly determined (its error "
            "grows like 1 / kappa); a view more tilted about both image axes helps"
        )
    reproj, _ = cam.project(obj)
    residuals = np.linalg.norm(reproj - img, axis=1)
    precision = kw.get("sigma", DEFAULT_CLICK_PRECISION)
    rms = float(np.sqrt(np.mean(residuals**2)))
    if rms > RESIDUAL_FACTOR * precision:
        warnings.append(
            f"the clicks lie {rms:.1f} px (RMS) from the solved camera's view of the plane, more "
            f"than {RESIDUAL_FACTOR:g} times the click precision ({precision:g} px): check the "
            "rectangle's width x height (or the grid's spacing) and the order of the clicks; a "
            "camera with square pixels cannot fit a rectangle of the wrong shape"
        )
    result = solution_to_dict(s, len(img))
    if isinstance(s, Estimate):
        if s.dist.any():
            warnings.append(
                "Blender's camera has no lens distortion: the Blender export reproduces the "
                "view of the undistorted photo"
            )
    result["units"] = units
    summary = {
        k: {"value": finite_or_none(v), "std": finite_or_none(std.get(k))}
        for k, v in values.items()
    }
    summary["reprojection_error"] = {"value": finite_or_none(s.reprojection_error), "std": None}
    try:
        blender: str | None = blender_script(cam, obj, units, photo, __version__)
    except InvalidInputError as e:
        blender = None
        warnings.append(f"no Blender export: {e}")
    return {
        "ok": True,
        "result": result,
        "summary": summary,
        "principal_point": list(s.principal_point),
        "conditioning": conditioning,
        "object_points": obj.tolist(),
        "reprojected": [[finite_or_none(float(c)) for c in p] for p in reproj],
        "residuals": residuals.tolist(),
        "warnings": warnings,
        **plane_grid(cam, obj),
        "exports": {
            "solve_input": solve_input(obj, img, image_size, kw, photo, solver == "linear"),
            "blender": blender,
        },
    }


def error_response(e: Exception) -> dict[str, Any]:
    """The JSON the page shows for a rejected request: the library's message and data."""
    err: dict[str, Any] = {"type": type(e).__name__, "message": str(e)}
    for attr in ("argument", "reason", "axes", "conditioning", "u", "w"):
        if hasattr(e, attr):
            v = getattr(e, attr)
            err[attr] = (
                list(v)
                if isinstance(v, tuple)
                else finite_or_none(v)
                if isinstance(v, float)
                else v
            )
    return {"ok": False, "error": err}
