"""The requests of ``planecam ui``: checking the page's JSON and turning it into the arguments of
the library (plane coordinates of the clicks, keyword arguments of :func:`planecam.estimate`).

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
from typing import Any

import numpy as np
import numpy.typing as npt

from .._errors import InvalidInputError

F64 = npt.NDArray[np.float64]

MAX_POINTS = 10_000

#: The most columns (or rows) of a grid.
MAX_GRID = 10_000

#: The longest text field (``units``, ``photo``), characters.
MAX_TEXT = 1000


def shown(value: Any) -> str:
    """``repr(value)``, cut to 40 characters (a 5000-digit integer is not echoed back)."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**30:
        return f"an integer of {len(str(abs(value)))} digits"
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def number(value: Any, name: str, *, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InvalidInputError(f"{name} must be a number; got {shown(value)}", argument=name)
    try:
        x = float(value)
    except OverflowError:
        x = math.inf
    if not math.isfinite(x) or (positive and x <= 0):
        kind = "a positive number" if positive else "a finite number"
        raise InvalidInputError(f"{name} must be {kind}; got {shown(value)}", argument=name)
    return x


def count(value: Any, name: str, high: int = MAX_GRID) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= high:
        raise InvalidInputError(
            f"{name} must be a whole number in [1, {high}]; got {shown(value)}", argument=name
        )
    return value


def text(value: Any, name: str) -> str:
    """An optional string field: absent or null is empty; at most :data:`MAX_TEXT`
    characters."""
    if value is None:
        return ""
    if not isinstance(value, str):
        raise InvalidInputError(f"{name} must be a string; got {shown(value)}", argument=name)
    if len(value) > MAX_TEXT:
        raise InvalidInputError(
            f"{name} must be at most {MAX_TEXT} characters; got {len(value)}", argument=name
        )
    return value


def pairs(value: Any, name: str) -> F64:
    if not isinstance(value, list):
        raise InvalidInputError(f"{name} must be a list of [x, y] pairs", argument=name)
    if len(value) > MAX_POINTS:
        raise InvalidInputError(
            f"{name} has {len(value)} points; at most {MAX_POINTS} are accepted", argument=name
        )
    rows = []
    for i, p in enumerate(value):
        if not isinstance(p, list) or len(p) != 2:
            raise InvalidInputError(
                f"{name}[{i}] must be a pair [x, y]; got {shown(p)}", argument=name
            )
        rows.append([number(p[0], f"{name}[{i}][0]"), number(p[1], f"{name}[{i}][1]")])
    return np.array(rows, dtype=np.float64).reshape(-1, 2)


def object_points(plane: Any, n: int) -> F64:
    """Plane coordinates of the first ``n`` clicked points for a plane description."""
    if not isinstance(plane, dict):
        raise InvalidInputError("plane must be an object with a 'kind'", argument="plane")
    kind = plane.get("kind")
    if kind == "rectangle":
        w = number(plane.get("width"), "plane.width", positive=True)
        h = number(plane.get("height"), "plane.height", positive=True)
        if n != 4:
            raise InvalidInputError(
                f"a rectangle needs its 4 corners, in order around it; {n} points are placed",
                argument="image_points",
            )
        return np.array([[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]])
    if kind == "grid":
        cols = count(plane.get("cols"), "plane.cols")
        rows = count(plane.get("rows"), "plane.rows")
        s = number(plane.get("spacing"), "plane.spacing", positive=True)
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
        obj = pairs(pts, "object_points")
        if len(obj) < n:
            raise InvalidInputError(
                f"{n} points are placed but only {len(obj)} have plane coordinates",
                argument="object_points",
            )
        return obj[:n]
    raise InvalidInputError(
        f"plane.kind must be 'rectangle', 'grid' or 'points'; got {shown(kind)}",
        argument="plane",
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
    - ``alpha``: ``"prior"`` (default: square pixels, alpha under the library's prior of
      median 1, whatever the principal point), ``"free"`` (the paper's model, from the data
      alone) or ``"fixed"`` (alpha = 1, f alone estimated; also ``fix_alpha: true``), with
      ``alpha_sigma`` for the prior's std of ln alpha;
    - ``distortion``: ``"auto"`` (default, the library's), ``"none"``, ``"k1"``, ``"k1k2"``;
    - ``sigma``: the pixel noise of the clicks, for the std (else from the residuals).
    """
    kw: dict[str, Any] = {"image_size": image_size}  # also sets the prior on f, as the CLI
    mode = options.get("principal_point", "centre_prior")
    if mode == "centre":
        kw["principal_point"] = ((image_size[0] - 1) / 2, (image_size[1] - 1) / 2)
    elif mode == "known":
        kw["principal_point"] = (number(options.get("cx"), "cx"), number(options.get("cy"), "cy"))
    elif mode != "centre_prior":
        raise InvalidInputError(
            f"principal_point must be 'centre', 'centre_prior' or 'known'; got {shown(mode)}",
            argument="principal_point",
        )
    if mode != "centre" and options.get("principal_point_sigma") is not None:
        kw["principal_point_sigma"] = number(
            options["principal_point_sigma"], "principal_point_sigma (the prior's std, px)"
        )
    alpha = options.get("alpha", "fixed" if options.get("fix_alpha") else "prior")
    if alpha not in ("prior", "free", "fixed"):
        raise InvalidInputError(
            "alpha must be 'prior' (square pixels), 'free' or 'fixed' (alpha = 1); got "
            f"{shown(alpha)}",
            argument="alpha",
        )
    if alpha == "fixed":
        kw["fix_alpha"] = 1.0
    elif alpha == "prior" and "principal_point" in kw:
        kw["alpha"] = "prior"  # the library's default with a principal point would be free
    elif alpha == "free" and "principal_point" not in kw:
        kw["alpha"] = "free"  # the library's default with the image size alone is the prior
    if options.get("alpha_sigma") is not None:
        if alpha != "prior":
            raise InvalidInputError(
                "alpha_sigma applies only with alpha 'prior'", argument="alpha_sigma"
            )
        kw["alpha"] = "prior"
        kw["alpha_sigma"] = number(options["alpha_sigma"], "alpha_sigma", positive=True)
    kw["distortion"] = options.get("distortion", "auto")
    if options.get("sigma") is not None:
        kw["sigma"] = number(options["sigma"], "sigma (click precision, px)", positive=True)
    return kw
