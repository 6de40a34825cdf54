"""The arguments of a calibration as users give them, checked: the views (either layout), the
image size and the options checked before the binding sees them. The array rules are the
library's (README, Reliability): real numbers in any array-like; complex, boolean, object,
string and structured dtypes and masked arrays refused with ``InvalidTypeError`` naming the
argument."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from ._errors import InvalidInputError, InvalidTypeError

F64 = npt.NDArray[np.float64]


#: The range of ``fix_alpha`` (as ``estimate``'s).
FIX_ALPHA_RANGE = (1e-3, 1e3)

_DTYPE_PROBLEMS = {
    "c": "holds complex numbers: pass real coordinates (a.real, if that is meant)",
    "b": "holds booleans: pass numbers",
    "O": "holds Python objects that are not all real numbers (None, strings, complex numbers, "
    "integers too large for a float, ...): pass numbers",
    "U": "holds strings: pass numbers",
    "S": "holds strings: pass numbers",
}


def real_array(value: Any, what: str, argument: str) -> F64:
    """``value`` as a float64 array if it is an array-like of real numbers; else
    ``InvalidTypeError`` saying what it holds (the rules of the library's array arguments)."""
    if isinstance(value, np.ma.MaskedArray):
        raise InvalidTypeError(
            f"{what} is a masked array: planecam does not apply masks; pass the valid rows "
            "only (for example a[~a.mask.any(axis=1)].data)",
            argument=argument,
        )
    if isinstance(value, (str, bytes, dict)):
        raise InvalidTypeError(
            f"{what} must be an array of numbers; got {type(value).__name__}", argument=argument
        )
    try:
        a = np.asarray(value)
    except (TypeError, ValueError, OverflowError) as e:
        raise InvalidTypeError(
            f"{what} must be an array of numbers; could not convert it ({e})", argument=argument
        ) from None
    kind = a.dtype.kind
    if kind not in "fiu":
        problem = _DTYPE_PROBLEMS.get(kind, "does not hold numbers")
        raise InvalidTypeError(
            f"{what} must be an array of numbers; it {problem} (dtype {a.dtype})",
            argument=argument,
        )
    return np.asarray(a, dtype=np.float64)


def as_points(value: Any, what: str, widths: tuple[int, ...]) -> F64:
    a = real_array(value, what, "views")
    if a.ndim != 2 or a.shape[1] not in widths:
        shape = "(" + ", ".join(str(d) for d in a.shape) + ("," if a.ndim == 1 else "") + ")"
        cols = " or ".join(f"(N, {w})" for w in widths)
        raise InvalidInputError(f"{what} must be a {cols} array; got shape {shape}", "views")
    return a


def _real_number(value: Any, name: str) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        raise InvalidTypeError(
            f"{name} must be a number; got {_shown(value)} ({type(value).__name__})",
            argument=name,
        )
    try:
        return float(value)
    except OverflowError:
        return math.inf


def _shown(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def check_options(
    *,
    fix_alpha: Any = None,
    principal_point: Any = None,
    model: Any = None,
    names: Any = None,
    n_views: int = 0,
) -> tuple[float | None, tuple[float, float] | None]:
    """The calibration options checked here (the others by the binding): ``fix_alpha`` None or
    a number in :data:`FIX_ALPHA_RANGE`, ``principal_point`` None or two finite numbers,
    ``model`` a string, ``names`` one string per view."""
    alpha: float | None = None
    if fix_alpha is not None:
        alpha = _real_number(fix_alpha, "fix_alpha")
        low, high = FIX_ALPHA_RANGE
        if not low <= alpha <= high:
            raise InvalidInputError(
                f"fix_alpha must be in [{low:g}, {high:g}] (alpha = fy / fx); got "
                f"{_shown(fix_alpha)}",
                argument="fix_alpha",
            )
    pp: tuple[float, float] | None = None
    if principal_point is not None:
        a = real_array(principal_point, "principal_point", "principal_point")
        if a.shape != (2,):
            raise InvalidInputError(
                f"principal_point must be a pair (cx, cy) in pixels; got shape {a.shape}",
                argument="principal_point",
            )
        if not np.all(np.isfinite(a)) or np.abs(a).max() > 1e30:
            raise InvalidInputError(
                "principal_point must be two finite numbers (cx, cy) within 1e30; got "
                f"({a[0]}, {a[1]})",
                argument="principal_point",
            )
        pp = (float(a[0]), float(a[1]))
    if model is not None and not isinstance(model, str):
        raise InvalidTypeError(
            f"model must be a string (a distortion model's name); got {_shown(model)}",
            argument="model",
        )
    if names is not None:
        if isinstance(names, (str, bytes)) or not isinstance(names, Sequence):
            raise InvalidTypeError(
                f"names must be a list of strings, one per view; got {_shown(names)}", "names"
            )
        if not all(isinstance(n, str) for n in names):
            raise InvalidTypeError("names must be strings, one per view", argument="names")
        if len(names) != n_views:
            raise InvalidInputError(
                f"names has {len(names)} entries for {n_views} views", argument="names"
            )
    return alpha, pp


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
            first = np.asarray(views[0])  # its shape only: the dtype is checked below
            shared = first.ndim == 2 and first.shape[1] in (2, 3) and first.shape[0] != 2
        except (TypeError, ValueError):
            shared = False
        if shared:
            images = views[1]
            if isinstance(images, np.ndarray) and images.ndim == 2:
                shared = False  # a single (object, image) pair written as a 2-list of arrays
    if shared:
        obj = as_points(views[0], "object_points", (2, 3))
        images = views[1]
        if isinstance(images, np.ndarray) and images.ndim == 3:
            images = list(images)
        if not isinstance(images, Sequence) or len(images) == 0:
            raise InvalidInputError(
                "with shared object points, the second element must be a non-empty list of "
                "(N, 2) image point arrays",
                argument="views",
            )
        imgs = [as_points(q, f"views[{i}] image_points", (2,)) for i, q in enumerate(images)]
        return [obj] * len(imgs), imgs
    objs: list[F64] = []
    imgs = []
    for i, v in enumerate(views):
        if isinstance(v, str) or not isinstance(v, (Sequence, np.ndarray)) or len(v) != 2:
            raise InvalidInputError(
                f"views[{i}] must be a pair (object_points, image_points)", argument="views"
            )
        objs.append(as_points(v[0], f"views[{i}] object_points", (2, 3)))
        imgs.append(as_points(v[1], f"views[{i}] image_points", (2,)))
    return objs, imgs


def image_size_pair(image_size: Any) -> tuple[float, float]:
    """(width, height): two positive finite numbers (not a string, bytes, booleans, a dict)."""
    what = "image_size must be a pair (width, height) of positive numbers in pixels"
    if isinstance(image_size, (str, bytes, dict)) or image_size is None:
        raise InvalidTypeError(f"{what}; got {_shown(image_size)}", argument="image_size")
    a = real_array(image_size, "image_size", "image_size")
    if a.shape != (2,):
        raise InvalidInputError(
            f"{what}; got {_shown(image_size)} (shape {a.shape})", argument="image_size"
        )
    w, h = float(a[0]), float(a[1])
    if not (math.isfinite(w) and math.isfinite(h) and w > 0 and h > 0):
        raise InvalidInputError(
            f"image_size must be two positive numbers (width, height); got ({w}, {h})",
            argument="image_size",
        )
    return (w, h)
