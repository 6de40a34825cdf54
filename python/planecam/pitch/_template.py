"""A playing field as plain data: named straight segments, circular arcs and keypoints."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
import numpy.typing as npt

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
        return Template(self.name, seg, {**self.arcs, **(arcs or {})}, kp)

    def keypoint_array(self, planar: bool = True) -> tuple[tuple[str, ...], F64]:
        """The keypoints' names and coordinates: (N, 2) on the plane z = 0 when `planar`
        (keypoints off the plane left out), else (N, 3) for all of them."""
        if planar:
            names = tuple(k for k, v in self.keypoints.items() if v[2] == 0.0)
            return names, np.array([self.keypoints[k][:2] for k in names]).reshape(-1, 2)
        names = tuple(self.keypoints)
        return names, np.array([self.keypoints[k] for k in names]).reshape(-1, 3)
