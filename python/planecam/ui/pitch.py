"""The pitch mode of ``planecam ui``: clicks on the elements of a field template (lines, circles
and arcs, goal posts, keypoints) in, the camera, the whole template drawn back over the photo
and the per-element residuals out. Pure functions, no HTTP (the server moves JSON in and out).

Requests:

- ``POST /api/pitch/template`` ``{"template": "soccer" | "basketball" | "tennis" | {...}}``:
  the template as plain data (:meth:`planecam.pitch.Template.to_dict`, checked by
  :meth:`~planecam.pitch.Template.from_dict` when it is a user's file), for the page's diagram;
- ``POST /api/pitch`` (:func:`solve_pitch`)::

    {"template": "soccer" | {...},                    # as above
     "image_size": [width, height],                   # whole pixels
     "elements": [{"name": "Middle line", "points": [[u, v], ...]}, ...],
     "options": {...},                                # as the rectangle mode's
     "photo": "frame.jpg"}

  A segment of the template is a line (2 or more clicks anywhere along it, on the plane or
  off it: a goal post), an arc a circle (3 or more), a keypoint one click;
- ``POST /api/pitch/annotation`` (:func:`annotation_elements`): a SoccerNet annotation
  (``{"annotation": {...}, "image_size": [w, h], "template": ...}``) read by
  :func:`planecam.pitch.read_soccernet_annotation` into the clicks of the page.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np
import numpy.typing as npt

from .._errors import InvalidInputError
from .._planecam import Estimate, __version__, estimate
from .._serialize import finite_or_none, solution_to_dict
from ..pitch import (
    PitchObservations,
    PitchWarning,
    Template,
    basketball_court,
    pan_tilt_roll,
    read_soccernet_annotation,
    soccer_pitch,
    soccernet_camera,
    tennis_court,
)
from .exports import blender_script
from .quantities import PageCamera, image_polylines, propagate_std
from .request import MAX_POINTS, estimate_kwargs, pairs, shown, text

F64 = npt.NDArray[np.float64]

TEMPLATES = {"soccer": soccer_pitch, "basketball": basketball_court, "tennis": tennis_court}

#: The fewest clicks of an element of each kind.
MIN_CLICKS = {"line": 2, "circle": 3, "keypoint": 1}

#: As the rectangle mode: an element whose residual RMS exceeds this many times the click
#: precision (``sigma``, else 1 px) is marked.
RESIDUAL_FACTOR = 3.0
DEFAULT_CLICK_PRECISION = 1.0

#: Samples of each drawn element (segments; arcs and circles).
SEGMENT_SAMPLES = 48
ARC_SAMPLES = 180


class PitchPageCamera(PageCamera):
    """The page's camera with SoccerNet's pan and roll beside its quantities (degrees; the
    tilt of :meth:`PageCamera.quantities` is SoccerNet's tilt for a camera above the field)."""

    def quantities(self) -> dict[str, float]:
        q = super().quantities()
        pan, _, roll = pan_tilt_roll(self.R)
        q["pan"], q["roll"] = math.degrees(pan), math.degrees(roll)
        return q


def template(value: Any) -> Template:
    """A built-in template by name, or a user's as :meth:`Template.to_dict` writes it."""
    if isinstance(value, str):
        if value not in TEMPLATES:
            raise InvalidInputError(
                f"template must be one of {', '.join(TEMPLATES)} or a template file's data; got "
                f"{shown(value)}",
                argument="template",
            )
        return TEMPLATES[value]()
    if isinstance(value, dict):
        try:
            return Template.from_dict(value)
        except InvalidInputError as e:
            raise InvalidInputError(f"the template file: {e}", argument="template") from None
    raise InvalidInputError(
        "template must be a name (soccer, basketball, tennis) or a template file's data",
        argument="template",
    )


def template_answer(request: Any) -> dict[str, Any]:
    """Answers ``POST /api/pitch/template``: the template's data and each element's kind."""
    if not isinstance(request, dict):
        raise InvalidInputError("the request must be a JSON object")
    t = template(request.get("template"))
    return {"ok": True, "template": t.to_dict(), "kinds": kinds(t)}


def kinds(t: Template) -> dict[str, str]:
    """Each element's name and kind: ``line`` (a segment), ``circle`` (an arc) or
    ``keypoint``; a name the template uses twice is the first kind's."""
    out = {k: "keypoint" for k in t.keypoints}
    out.update({k: "circle" for k in t.arcs})
    out.update({k: "line" for k in t.segments})
    return out


def image_size(value: Any) -> tuple[int, int]:
    if (
        not isinstance(value, list)
        or len(value) != 2
        or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 2 for v in value)
    ):
        raise InvalidInputError(
            f"image_size must be [width, height] in whole pixels (2 or more): load a photo "
            f"first; got {shown(value)}",
            argument="image_size",
        )
    return int(value[0]), int(value[1])


def elements(value: Any, t: Template) -> list[tuple[str, str, F64]]:
    """The clicked elements as (name, kind, pixels (M, 2)), checked: a known name, once, with
    enough clicks for its kind."""
    if not isinstance(value, list) or not value:
        raise InvalidInputError(
            "elements must be a list of {name, points}: pick an element on the diagram and "
            "click on the photo",
            argument="elements",
        )
    known = kinds(t)
    out: list[tuple[str, str, F64]] = []
    seen: set[str] = set()
    total = 0
    for i, el in enumerate(value):
        if not isinstance(el, dict) or not isinstance(el.get("name"), str):
            raise InvalidInputError(
                f"elements[{i}] must be an object with a name and points; got {shown(el)}",
                argument="elements",
            )
        name = el["name"]
        if name not in known:
            raise InvalidInputError(
                f"element {shown(name)} is not in the template {t.name!r}: pick one of its "
                "elements on the diagram",
                argument=name,
            )
        if name in seen:
            raise InvalidInputError(
                f"element {name!r} is given twice: send its clicks once", argument=name
            )
        seen.add(name)
        try:
            px = pairs(el.get("points"), f"element {name!r}")
        except InvalidInputError as e:
            raise InvalidInputError(str(e), argument=name) from None
        kind = known[name]
        need = MIN_CLICKS[kind]
        if kind == "keypoint" and len(px) != 1:
            raise InvalidInputError(
                f"keypoint {name!r} has {len(px)} clicks; a keypoint takes exactly 1",
                argument=name,
            )
        if len(px) < need:
            raise InvalidInputError(
                f"{kind} {name!r} has {len(px)} click{'s' * (len(px) != 1)}; a {kind} needs at "
                f"least {need}: click {need - len(px)} more on it, or delete it",
                argument=name,
            )
        total += len(px)
        if total > MAX_POINTS:
            raise InvalidInputError(f"more than {MAX_POINTS} clicks in all", argument="elements")
        out.append((name, kind, px))
    return out


def observations(
    els: list[tuple[str, str, F64]], t: Template, size: tuple[int, int]
) -> PitchObservations:
    """The clicks as the library's observations of the template's elements."""
    lines, circles, keypoints = [], [], []
    for name, kind, px in els:
        if kind == "line":
            seg = t.segments[name]
            lines.append((name, seg[:, :2].copy() if not seg[:, 2].any() else seg.copy(), px))
        elif kind == "circle":
            arc = t.arcs[name]
            circles.append((name, arc.centre[:2].copy(), float(arc.radius), px))
        else:
            keypoints.append((name, t.keypoints[name].copy(), px[0]))
    return PitchObservations(tuple(lines), tuple(circles), size, tuple(keypoints))


def element_order(obs: PitchObservations) -> list[tuple[str, int, str]]:
    """(kind, index) of :attr:`Estimate.element_residuals` -> the element's name."""
    out = [("line", i, n) for i, (n, _, _) in enumerate(obs.lines)]
    out += [("circle", i, c[0]) for i, c in enumerate(obs.circles)]
    return out


def drawing(cam: PageCamera, t: Template) -> list[dict[str, Any]]:
    """The whole template in the photo as the solved camera sees it (distortion included):
    each element's polylines (split where it leaves the region the page shows), a keypoint's
    pixel (None when behind the camera or far outside)."""
    out: list[dict[str, Any]] = []
    for name, seg in t.segments.items():
        pts = seg[0] + np.linspace(0.0, 1.0, SEGMENT_SAMPLES)[:, None] * (seg[1] - seg[0])
        out.append({"name": name, "kind": "line", "polylines": image_polylines(cam, pts)})
    for name, arc in t.arcs.items():
        pts = arc.points(ARC_SAMPLES)
        if arc.is_circle:
            pts = np.vstack([pts, pts[:1]])
        out.append({"name": name, "kind": "circle", "polylines": image_polylines(cam, pts)})
    names = list(t.keypoints)
    if names:
        uv, z = cam.project(np.array([t.keypoints[k] for k in names]))
        zmin = 1e-3 * float(np.linalg.norm(cam.t))
        for name, p, d in zip(names, uv, z):
            ok = d > zmin and bool(np.all(np.isfinite(p)))
            ok = ok and -2 * cam.w < p[0] < 3 * cam.w and -2 * cam.h < p[1] < 3 * cam.h
            point = [round(float(p[0]), 3), round(float(p[1]), 3)] if ok else None
            out.append({"name": name, "kind": "keypoint", "point": point})
    return out


def solve_pitch(request: Any) -> dict[str, Any]:
    """Answers ``POST /api/pitch``; raises :class:`planecam.PlanecamError` (shown on the page)
    for anything the library or the request rejects."""
    if not isinstance(request, dict):
        raise InvalidInputError("the request must be a JSON object")
    t = template(request.get("template"))
    size = image_size(request.get("image_size"))
    els = elements(request.get("elements"), t)
    options = request.get("options") or {}
    if not isinstance(options, dict):
        raise InvalidInputError("options must be an object", argument="options")
    if options.get("solver", "estimate") != "estimate":
        raise InvalidInputError(
            "the pitch mode solves with the maximum-likelihood estimate only (lines and "
            "circles); choose it as the solver",
            argument="solver",
        )
    photo = text(request.get("photo"), "photo")
    kw = estimate_kwargs(options, (float(size[0]), float(size[1])))
    obs = observations(els, t, size)
    call = obs.estimate_kwargs()
    if call["off_plane"] is None:
        del call["off_plane"]
    call.update(kw)
    s: Estimate = estimate(**call)
    cam = PitchPageCamera(s.f, s.alpha, s.principal_point, s.R, s.t, size, s.dist)
    values = cam.quantities()
    std = propagate_std(cam, s.std, s.covariance)
    warnings_ = list(s.warnings)
    if not s.converged:
        warnings_.append(f"the refinement did not converge in {s.iterations} iterations")
    precision = float(kw.get("sigma", DEFAULT_CLICK_PRECISION))
    residuals = _residuals(s, obs, cam, precision)
    bad = [r for r in residuals if r["flagged"]]
    if bad:
        warnings_.append(
            f"{len(bad)} element{'s' * (len(bad) > 1)} lie more than {RESIDUAL_FACTOR:g} times "
            f"the click precision ({precision:g} px) from the solved camera's view of the "
            "template: "
            + ", ".join(f"{r['name']} ({r['rms']:.1f} px)" for r in bad)
            + "; check that each was picked right on the diagram (left/right, top/bottom)"
        )
    n_clicks = sum(len(px) for _, _, px in els)
    result = solution_to_dict(s, n_clicks)
    result["units"] = "m"
    result["template"] = t.name
    result["elements"] = {name: px.tolist() for name, _, px in els}
    if s.dist.any():
        warnings_.append(
            "Blender's camera has no lens distortion: the Blender export reproduces the view "
            "of the undistorted photo"
        )
    summary = {
        k: {"value": finite_or_none(v), "std": finite_or_none(std.get(k))}
        for k, v in values.items()
    }
    summary["reprojection_error"] = {"value": finite_or_none(s.reprojection_error), "std": None}
    _, plane = t.keypoint_array(planar=True)
    try:
        blender: str | None = blender_script(cam, plane, "m", photo, __version__)
    except InvalidInputError as e:
        blender = None
        warnings_.append(f"no Blender export: {e}")
    return {
        "ok": True,
        "result": result,
        "summary": summary,
        "principal_point": list(s.principal_point),
        "element_residuals": residuals,
        "drawing": drawing(cam, t),
        "warnings": warnings_,
        "exports": {
            "soccernet_camera": soccernet_camera(s.K, s.R, s.t, s.dist, size),
            "annotation": annotation(obs),
            "blender": blender,
        },
    }


def _residuals(
    s: Estimate, obs: PitchObservations, cam: PageCamera, precision: float
) -> list[dict[str, Any]]:
    """Each clicked element's residual RMS (px: a curve's clicks' distances to the projected
    curve, the library's; a keypoint's pixel error) and whether it is marked."""
    names = {(k, i): n for k, i, n in element_order(obs)}
    out: list[dict[str, Any]] = []
    for r in s.element_residuals:
        key = (str(r["kind"]), int(r["index"]))
        if key in names:
            rms = float(r["rms"])
            out.append(
                {
                    "name": names[key],
                    "kind": key[0],
                    "rms": finite_or_none(rms),
                    "count": int(r["count"]),
                }
            )
    for name, point, px in obs.keypoints:
        uv, _ = cam.project(point[None, :])
        err = float(np.linalg.norm(uv[0] - px))
        out.append({"name": name, "kind": "keypoint", "rms": finite_or_none(err), "count": 1})
    for row in out:
        value = row["rms"]
        row["flagged"] = value is None or value > RESIDUAL_FACTOR * precision
    return out


def annotation(obs: PitchObservations) -> dict[str, list[dict[str, float]]]:
    """The clicks as a SoccerNet annotation (normalised by (W - 1, H - 1); a keypoint as a
    list of its one point), as :func:`planecam.pitch.read_soccernet_annotation` reads it."""
    return obs.to_soccernet()


def annotation_elements(request: Any) -> dict[str, Any]:
    """Answers ``POST /api/pitch/annotation``: a SoccerNet annotation for the open photo, as
    the page's clicks (pixels), with the names the template does not know."""
    if not isinstance(request, dict):
        raise InvalidInputError("the request must be a JSON object")
    t = template(request.get("template"))
    size = image_size(request.get("image_size"))
    data = request.get("annotation")
    if not isinstance(data, dict):
        raise InvalidInputError(
            "annotation must be a SoccerNet annotation: a JSON object of named elements",
            argument="annotation",
        )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PitchWarning)
        obs = read_soccernet_annotation(data, size, t)
    out = [{"name": n, "points": px.tolist()} for n, _, px in obs.lines]
    out += [{"name": c[0], "points": c[3].tolist()} for c in obs.circles]
    out += [{"name": n, "points": [px.tolist()]} for n, _, px in obs.keypoints]
    return {"ok": True, "elements": out, "skipped": list(obs.skipped)}
