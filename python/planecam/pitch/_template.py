"""A playing field as plain data: named straight segments, circular arcs and keypoints.

A field of your own can be written as a plain dict (or JSON) and read with
:meth:`Template.from_dict`::

    {
      "name": "five-a-side",
      "frame": "origin at the centre mark, x along the length, y towards the camera, z down",
      "segments": {"Half": [[0, -10, 0], [0, 10, 0]], "Goal post": [[-20, 1.5, 0], [-20, 1.5, -2]]},
      "arcs": {"Centre circle": {"centre": [0, 0], "radius": 3.0},
               "Arc": {"centre": [-20, 0], "radius": 6.0, "start": -1.57, "end": 1.57}},
      "keypoints": {"CENTRE": [0, 0, 0]}
    }

Coordinates are metres in the field's own frame, which must be right-handed with the field
the plane z = 0 (z = x cross y: with y towards the camera, z points down, so a point above the
field has z < 0). Arc angles are radians from +x, counter-clockwise in the (x, y) plane (from
+x towards +y), ``start`` to ``end``; a full circle omits them. :meth:`Template.to_dict` writes
the same form (a round trip gives an equal template).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np
import numpy.typing as npt

from .._errors import InvalidInputError

F64 = npt.NDArray[np.float64]


def frozen_array(values: npt.ArrayLike, shape: tuple[int, ...]) -> F64:
    """A read-only float64 copy of `values` with the given shape."""
    a = np.array(values, dtype=np.float64).reshape(shape)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class Arc:
    """A circle or a circular arc on the plane z = 0 of the field.

    ``centre`` (3,) in the field frame (z = 0), ``radius`` in metres, and the arc runs
    counter-clockwise in the (x, y) plane from ``start`` to ``end`` (radians from +x; a full
    circle is ``0`` to ``2 pi``).
    """

    centre: F64
    radius: float
    start: float = 0.0
    end: float = 2.0 * math.pi

    @property
    def is_circle(self) -> bool:
        """Whether the arc is the full circle (it spans 2 pi)."""
        return self.end - self.start >= 2.0 * math.pi - 1e-12

    def points(self, n: int) -> F64:
        """`n` points (n, 3) evenly spaced along the arc, both ends included (for a full
        circle the end, equal to the start, is left out)."""
        if self.is_circle:
            a = np.linspace(self.start, self.end, n, endpoint=False)
        else:
            a = np.linspace(self.start, self.end, n)
        out = np.zeros((n, 3))
        out[:, 0] = self.centre[0] + self.radius * np.cos(a)
        out[:, 1] = self.centre[1] + self.radius * np.sin(a)
        return out


@dataclass(frozen=True)
class Template:
    """A field: its elements under their names, in the field's own frame (metres).

    - ``segments``: name -> (2, 3) array, the two ends of a straight line element; z = 0 on
      the field plane, z != 0 for elements off it (goal posts, crossbars).
    - ``arcs``: name -> :class:`Arc` (circles and arcs on the plane).
    - ``keypoints``: name -> (3,) array, the field's named points (line intersections, spots).

    All arrays are read-only and the mappings immutable. To describe another field, build a
    ``Template`` from your own dicts (``Template("my field", segments, arcs, keypoints)``) or
    extend one with :meth:`with_elements`.
    """

    name: str
    segments: Mapping[str, F64]
    arcs: Mapping[str, Arc]
    keypoints: Mapping[str, F64]
    frame: str = ""
    """A sentence on the field's frame (origin, axes), for people reading the data."""

    def __post_init__(self) -> None:
        object.__setattr__(
            self,
            "segments",
            MappingProxyType({k: frozen_array(v, (2, 3)) for k, v in self.segments.items()}),
        )
        object.__setattr__(self, "arcs", MappingProxyType(dict(self.arcs)))
        object.__setattr__(
            self,
            "keypoints",
            MappingProxyType({k: frozen_array(v, (3,)) for k, v in self.keypoints.items()}),
        )

    def with_elements(
        self,
        segments: Mapping[str, npt.ArrayLike] | None = None,
        arcs: Mapping[str, Arc] | None = None,
        keypoints: Mapping[str, npt.ArrayLike] | None = None,
    ) -> Template:
        """A copy with elements added (or replaced where the name exists)."""
        seg = {**self.segments, **{k: frozen_array(v, (2, 3)) for k, v in (segments or {}).items()}}
        kp = {**self.keypoints, **{k: frozen_array(v, (3,)) for k, v in (keypoints or {}).items()}}
        return Template(self.name, seg, {**self.arcs, **(arcs or {})}, kp, self.frame)

    def to_dict(self) -> dict[str, Any]:
        """The template as plain JSON-ready data (lists and floats), the form
        :meth:`from_dict` reads."""
        arcs: dict[str, dict[str, Any]] = {}
        for k, a in self.arcs.items():
            d: dict[str, Any] = {"centre": [float(a.centre[0]), float(a.centre[1])]}
            d["radius"] = float(a.radius)
            if not a.is_circle:
                d["start"], d["end"] = float(a.start), float(a.end)
            arcs[k] = d
        return {
            "name": self.name,
            "frame": self.frame,
            "segments": {k: v.tolist() for k, v in self.segments.items()},
            "arcs": arcs,
            "keypoints": {k: v.tolist() for k, v in self.keypoints.items()},
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Template:
        """A template from plain data (a dict as :meth:`to_dict` writes it, e.g. parsed JSON).

        ``segments``: name -> two points (x, y, z) (or (x, y) on the plane); ``arcs``: name ->
        {"centre": (x, y), "radius": r > 0, optional "start", "end" in radians};
        ``keypoints``: name -> (x, y, z) (or (x, y)). Raises InvalidInputError naming the
        element for a missing or malformed entry, a non-finite number, a zero-length segment, a
        non-positive radius or an arc with ``end <= start``.
        """
        if not isinstance(data, Mapping):
            raise InvalidInputError(f"a template must be a dict, got {type(data).__name__}")
        name = data.get("name", "field")
        if not isinstance(name, str):
            raise InvalidInputError(f"template name must be a string, got {name!r}", "name")
        frame = data.get("frame", "")
        if not isinstance(frame, str):
            raise InvalidInputError(f"template frame must be a string, got {frame!r}", "frame")
        segments = {k: _point_array(v, 2, f"segment {k!r}") for k, v in _entries(data, "segments")}
        for k, v in segments.items():
            if np.array_equal(v[0], v[1]):
                raise InvalidInputError(
                    f"segment {k!r} has zero length (both ends at {v[0].tolist()}); give two "
                    "distinct points",
                    k,
                )
        keypoints = {
            k: _point_array(v, 1, f"keypoint {k!r}")[0] for k, v in _entries(data, "keypoints")
        }
        arcs = {k: _arc(k, v) for k, v in _entries(data, "arcs")}
        return cls(name, segments, arcs, keypoints, frame)

    def keypoint_array(self, planar: bool = True) -> tuple[tuple[str, ...], F64]:
        """The keypoints' names and coordinates: (N, 2) on the plane z = 0 when `planar`
        (keypoints off the plane left out), else (N, 3) for all of them."""
        if planar:
            names = tuple(k for k, v in self.keypoints.items() if v[2] == 0.0)
            return names, np.array([self.keypoints[k][:2] for k in names]).reshape(-1, 2)
        names = tuple(self.keypoints)
        return names, np.array([self.keypoints[k] for k in names]).reshape(-1, 3)


def _entries(data: Mapping[str, Any], key: str) -> list[tuple[str, Any]]:
    block = data.get(key, {})
    if not isinstance(block, Mapping):
        raise InvalidInputError(f"template {key!r} must be a dict of named elements", key)
    for k in block:
        if not isinstance(k, str):
            raise InvalidInputError(f"template {key!r}: element names must be strings", key)
    return list(block.items())


def _point_array(value: Any, n: int, what: str) -> F64:
    """`n` points as an (n, 3) array (z = 0 added to 2-D points)."""
    try:
        a = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{what} must be numbers, got {value!r}", what) from None
    if a.ndim == 1:
        a = a[None, :]
    if a.shape not in ((n, 2), (n, 3)):
        raise InvalidInputError(
            f"{what} must be {n} point(s) of 2 or 3 coordinates, got shape {a.shape}", what
        )
    if not np.isfinite(a).all():
        raise InvalidInputError(f"{what} has a NaN or infinite coordinate", what)
    if a.shape[1] == 2:
        a = np.c_[a, np.zeros(n)]
    return a


def _arc(name: str, value: Any) -> Arc:
    what = f"arc {name!r}"
    if not isinstance(value, Mapping) or "centre" not in value or "radius" not in value:
        raise InvalidInputError(f"{what} must be a dict with 'centre' and 'radius'", name)
    centre = _point_array(value["centre"], 1, what)[0]
    if centre[2] != 0.0:
        raise InvalidInputError(f"{what}: arcs lie on the field plane, centre z must be 0", name)
    numbers = {}
    for key, default in (("radius", None), ("start", 0.0), ("end", 2.0 * math.pi)):
        v = value.get(key, default)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise InvalidInputError(f"{what}: {key} must be a finite number, got {v!r}", name)
        numbers[key] = float(v)
    if numbers["radius"] <= 0:
        raise InvalidInputError(f"{what}: radius must be > 0, got {numbers['radius']!r}", name)
    if numbers["end"] <= numbers["start"]:
        raise InvalidInputError(f"{what}: end must exceed start (radians, counter-clockwise)", name)
    return Arc(frozen_array(centre, (3,)), numbers["radius"], numbers["start"], numbers["end"])
