"""The arguments of a calibration as users give them, checked: the views (either layout) and
the image size."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from ._errors import InvalidInputError

F64 = npt.NDArray[np.float64]


def as_points(value: Any, what: str, widths: tuple[int, ...]) -> F64:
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
