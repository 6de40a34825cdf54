"""Per-frame observations of a field's named elements, and SoccerNet's annotation files.

SoccerNet's calibration annotations (sn-calibration, https://github.com/SoccerNet/sn-calibration,
README "Soccer pitch annotations" and ``src/evaluate_extremities.py: scale_points``) are one
JSON object per frame: ``{class name: [{"x": u, "y": v}, ...], ...}`` with u, v normalised
to [0, 1]; pixels are ``(u (W - 1), v (H - 1))``. Straight elements always have their two
visible extremities annotated (re-annotated frames add points along the line); circles have a
few points along their visible part, in no guaranteed order.
"""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Union

import numpy as np
import numpy.typing as npt

from .._errors import InvalidInputError
from ._template import Template
from .soccer import soccer_pitch

F64 = npt.NDArray[np.float64]

MAX_NORMALISED_OUTSIDE = 0.5
"""How far outside [0, 1] a normalised coordinate may stray (annotators click a little past the
image border) before the annotation is refused as not normalised: [-0.5, 1.5]."""

IGNORED_NAMES = ("Line unknown",)
"""SoccerNet's classes with no template element, ignored silently (and every name starting
with ``"Goal unknown"``)."""


class PitchWarning(UserWarning):
    """A planecam warning about field observations: an element name the template does not
    know (the element is skipped and listed in ``PitchObservations.skipped``)."""


@dataclass(frozen=True, eq=False)
class PitchCamera:
    """A camera in planecam's conventions: X_cam = R X + t for X in the field frame; K =
    [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] in pixels of an image of ``image_size`` (origin at the
    centre of the top-left pixel); dist in OpenCV's order (k1, k2, p1, p2, k3[, k4, k5, k6[, s1,
    s2, s3, s4]])."""

    K: F64
    R: F64
    t: F64
    dist: F64
    image_size: tuple[int, int]

    @property
    def centre(self) -> F64:
        """The camera centre in the field frame, -R^T t."""
        c: F64 = -self.R.T @ self.t
        return c


@dataclass(frozen=True, eq=False)
class PitchObservations:
    """One frame's observed field elements, in pixels of an image of ``image_size``.

    - ``lines``: (name, segment, pixels): the template segment (2, 2) on the plane z = 0 or
      (2, 3) off it (goal posts, crossbars) and the pixels (M >= 2, 2) on its image;
    - ``circles``: (name, centre (2,), radius, pixels (M >= 3, 2)): circles and arcs of the
      plane (an arc is its circle with points on part of it);
    - ``keypoints``: (name, point (3,), pixel (2,)): named points, when the source has any;
    - ``skipped``: the names in the source that the template does not know;
    - ``truth``: the true camera of a simulated frame, else None.

    Instances compare by identity (their fields are arrays).
    """

    lines: tuple[tuple[str, F64, F64], ...]
    circles: tuple[tuple[str, F64, float, F64], ...]
    image_size: tuple[int, int]
    keypoints: tuple[tuple[str, F64, F64], ...] = ()
    skipped: tuple[str, ...] = ()
    truth: PitchCamera | None = None

    @property
    def names(self) -> tuple[str, ...]:
        """The names of the observed lines, circles and keypoints."""
        return (
            tuple(n for n, _, _ in self.lines)
            + tuple(c[0] for c in self.circles)
            + tuple(n for n, _, _ in self.keypoints)
        )

    def estimate_kwargs(self) -> dict[str, Any]:
        """The keyword arguments of the planned ``planecam.estimate`` with line and circle
        observations (issue 18): ``object_points`` / ``image_points`` (the keypoints on the
        plane, or None), ``image_size``, ``lines=[(segment, pixels), ...]`` (segments (2, 2) on
        the plane, (2, 3) off it), ``circles=[(centre, radius, pixels), ...]`` and
        ``off_plane=(X (K, 3), pixels (K, 2))`` for keypoints off the plane (None when there are
        none). Coordinates pass unchanged: the template frames have z = x cross y."""
        on = [(p[:2], px) for _, p, px in self.keypoints if p[2] == 0.0]
        off = [(p, px) for _, p, px in self.keypoints if p[2] != 0.0]
        return {
            "object_points": np.array([p for p, _ in on]) if on else None,
            "image_points": np.array([px for _, px in on]) if on else None,
            "image_size": self.image_size,
            "lines": [(seg, px) for _, seg, px in self.lines],
            "circles": [(c, r, px) for _, c, r, px in self.circles],
            "off_plane": (np.array([p for p, _ in off]), np.array([px for _, px in off]))
            if off
            else None,
        }

    def to_soccernet(self) -> dict[str, list[dict[str, float]]]:
        """The observations as a SoccerNet annotation dict (normalised by (W - 1, H - 1)); a
        keypoint is a list of its one point (as :func:`read_soccernet_annotation` reads it)."""
        w, h = self.image_size
        out: dict[str, list[dict[str, float]]] = {}
        elements = [(n, p) for n, _, p in self.lines] + [(c[0], c[3]) for c in self.circles]
        elements += [(n, p.reshape(1, 2)) for n, _, p in self.keypoints]
        for name, px in elements:
            out[name] = [{"x": float(u / (w - 1)), "y": float(v / (h - 1))} for u, v in px]
        return out

    def line_intersections(
        self, margin: float = 0.0
    ) -> tuple[tuple[tuple[str, str], ...], F64, F64]:
        """The pairwise intersections of the observed lines on the plane that cross within the
        image (``margin`` px beyond its border allowed): the pairs of names, the plane points
        (N, 2) and the pixels (N, 2), as the challenge's leading entries feed
        ``cv2.calibrateCamera``. Each image line is the total-least-squares line of its pixels;
        lines parallel on the plane (which meet at infinity) are left out."""
        w, h = self.image_size
        planar = [(n, s, px) for n, s, px in self.lines if s.shape == (2, 2) or not s[:, 2].any()]
        img_lines, plane_lines = [], []
        for _, s, px in planar:
            img_lines.append(fit_image_line(px))
            a, b = np.r_[s[0, :2], 1.0], np.r_[s[1, :2], 1.0]
            plane_lines.append(np.cross(a, b))
        pairs: list[tuple[str, str]] = []
        obj: list[F64] = []
        img: list[F64] = []
        for i in range(len(planar)):
            for j in range(i + 1, len(planar)):
                p = np.cross(plane_lines[i], plane_lines[j])
                scale = np.linalg.norm(plane_lines[i][:2]) * np.linalg.norm(plane_lines[j][:2])
                if abs(p[2]) <= 1e-9 * scale:
                    continue
                q = np.cross(img_lines[i], img_lines[j])
                if abs(q[2]) < 1e-12:
                    continue
                u, v = q[0] / q[2], q[1] / q[2]
                if -margin <= u <= w - 1 + margin and -margin <= v <= h - 1 + margin:
                    pairs.append((planar[i][0], planar[j][0]))
                    obj.append(p[:2] / p[2])
                    img.append(np.array([u, v]))
        return tuple(pairs), np.array(obj).reshape(-1, 2), np.array(img).reshape(-1, 2)


def fit_image_line(pixels: npt.ArrayLike) -> F64:
    """The homogeneous line (a, b, c), a^2 + b^2 = 1, of least squared distances to the pixels
    (M >= 2, 2)."""
    p = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
    c = p.mean(axis=0)
    _, _, vt = np.linalg.svd(p - c)
    n = vt[-1]
    out: F64 = np.array([n[0], n[1], -float(n @ c)])
    return out


Source = Union[str, Path, Mapping[str, Any]]


def _load(source: Source) -> Mapping[str, Any]:
    if isinstance(source, Mapping):
        return source
    if isinstance(source, (str, Path)):
        with open(source, encoding="utf-8") as f:
            try:
                data = json.load(f)
            except json.JSONDecodeError as e:
                raise InvalidInputError(f"{source}: not valid JSON ({e})", "source") from None
        if not isinstance(data, Mapping):
            raise InvalidInputError(
                f"{source}: a SoccerNet annotation is a JSON object of named elements, got "
                f"{type(data).__name__}",
                "source",
            )
        return data
    raise InvalidInputError(
        f"source must be a path or a parsed dict, got {type(source).__name__}", "source"
    )


def _size(image_size: object) -> tuple[int, int]:
    what = "(width, height), two integers >= 2"
    if isinstance(image_size, (tuple, list)) and len(image_size) == 2:
        vals = []
        for v in image_size:
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
                break
            if not math.isfinite(float(v)) or float(v) != int(v) or int(v) < 2:
                break
            vals.append(int(v))
        if len(vals) == 2:
            return vals[0], vals[1]
    raise InvalidInputError(f"image_size must be {what}, got {image_size!r}", "image_size")


_NUMBER_TYPES = {float, int}


def _ignored(name: str) -> bool:
    return name in IGNORED_NAMES or name.startswith("Goal unknown")


def _pixels_fast(
    data: Mapping[Any, Any], known: Callable[[str], bool], size: tuple[int, int]
) -> dict[str, F64] | None:
    """The pixels of every element of an annotation whose (stripped) name is `known`, read
    in one go: when every such element is a list of ``{"x": number, "y": number}`` dicts
    (JSON's floats and ints) all within the normalised range and every name is a string.
    None for anything else; then :func:`read_soccernet_annotation` reads the elements one by
    one (:func:`_pixels`) and says what is wrong. Equal to the one-by-one reading whenever it
    returns."""
    rows: list[tuple[Any, Any]] = []
    spans: list[tuple[str, int, int]] = []
    for raw, points in data.items():
        if type(raw) is not str:
            return None
        name = raw.rstrip()
        if _ignored(name) or not known(name):
            continue
        if type(points) is not list:
            return None
        first = len(rows)
        try:
            rows.extend([(p["x"], p["y"]) for p in points])
        except (KeyError, TypeError, IndexError):
            return None
        spans.append((raw, first, len(rows)))
    if not {type(c) for row in rows for c in row} <= _NUMBER_TYPES:
        return None
    try:
        a = np.array(rows, dtype=np.float64).reshape(-1, 2)
    except (OverflowError, ValueError):
        return None
    lo, hi = -MAX_NORMALISED_OUTSIDE, 1.0 + MAX_NORMALISED_OUTSIDE
    if not ((a >= lo) & (a <= hi)).all():  # also false for NaN and inf
        return None
    a *= np.array([size[0] - 1, size[1] - 1], dtype=np.float64)
    return {raw: a[first:last] for raw, first, last in spans}


def _pixels(name: str, points: object, size: tuple[int, int]) -> F64:
    """The annotated points of element `name` scaled to pixels, checked."""
    if not isinstance(points, Sequence) or isinstance(points, (str, bytes)):
        raise InvalidInputError(
            f"element {name!r}: expected a list of {{'x': ..., 'y': ...}} points, got "
            f"{type(points).__name__}",
            name,
        )
    out = np.empty((len(points), 2))
    lo, hi = -MAX_NORMALISED_OUTSIDE, 1.0 + MAX_NORMALISED_OUTSIDE
    for i, p in enumerate(points):
        if not isinstance(p, Mapping) or "x" not in p or "y" not in p:
            raise InvalidInputError(
                f"element {name!r}, point {i}: expected {{'x': ..., 'y': ...}}, got {p!r}", name
            )
        for j, key in enumerate(("x", "y")):
            v = p[key]
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise InvalidInputError(
                    f"element {name!r}, point {i}: {key} must be a number, got {v!r}", name
                )
            if not isinstance(v, int) and not math.isfinite(v):  # ints are finite
                raise InvalidInputError(
                    f"element {name!r}, point {i}: {key} is {v!r}; remove the point", name
                )
            if not lo <= v <= hi:
                raise InvalidInputError(
                    f"element {name!r}, point {i}: {key} = {v!r} is far outside [0, 1]; "
                    "SoccerNet's coordinates are normalised by the image size (divide pixels "
                    "by (W - 1, H - 1))",
                    name,
                )
            out[i, j] = v * (size[j] - 1)
    return out


def read_soccernet_annotation(
    source: Source,
    image_size: tuple[int, int] = (960, 540),
    template: Template | None = None,
) -> PitchObservations:
    """One frame's SoccerNet annotation (a JSON file's path, or the parsed dict) as
    :class:`PitchObservations` in pixels of an image of `image_size` (normalised coordinates
    times (W - 1, H - 1), as sn-calibration's ``scale_points``).

    Names are matched to the `template`'s (default: :func:`soccer_pitch`, SoccerNet's names);
    a name matches with trailing spaces ignored, so both ``"Goal left post left "`` (SoccerNet's
    spelling) and ``"Goal left post left"`` are read. Segments become ``lines`` (with their 3-D
    ends when off the plane: goal posts and crossbars), arcs ``circles`` (the centre circle and
    the penalty arcs, as parts of their circles), and template keypoint names ``keypoints``
    (their first point). ``"Line unknown"`` and ``"Goal unknown ..."`` are ignored; other
    unknown names are skipped with a :class:`PitchWarning` and listed in ``skipped``.

    Raises InvalidInputError naming the element for a line with fewer than 2 points, a circle
    with fewer than 3, a NaN or non-numeric coordinate, or one far outside [0, 1]
    (:data:`MAX_NORMALISED_OUTSIDE`), and for an unreadable file.
    """
    size = _size(image_size)
    data = _load(source)
    pitch = soccer_pitch() if template is None else template
    seg_names = {k.rstrip(): k for k in pitch.segments}
    arc_names = {k.rstrip(): k for k in pitch.arcs}
    kp_names = {k.rstrip(): k for k in pitch.keypoints}
    lines: list[tuple[str, F64, F64]] = []
    circles: list[tuple[str, F64, float, F64]] = []
    keypoints: list[tuple[str, F64, F64]] = []
    skipped: list[str] = []

    def known(name: str) -> bool:
        return name in seg_names or name in arc_names or name in kp_names

    fast = _pixels_fast(data, known, size)
    for raw, points in data.items():
        if not isinstance(raw, str):
            raise InvalidInputError(f"element names must be strings, got {raw!r}", "source")
        name = raw.rstrip()
        if _ignored(name):
            continue
        if not known(name):
            skipped.append(raw)
            continue
        px = fast[raw] if fast is not None else _pixels(raw, points, size)
        if name in seg_names:
            key = seg_names[name]
            if len(px) < 2:
                raise InvalidInputError(
                    f"line {raw!r} has {len(px)} point(s); a line needs at least 2 (drop it or "
                    "add a point)",
                    raw,
                )
            seg = pitch.segments[key]
            planar = seg[0, 2] == 0.0 and seg[1, 2] == 0.0  # (not seg[:, 2].any(), faster)
            lines.append((key, seg[:, :2].copy() if planar else seg.copy(), px))
        elif name in arc_names:
            key = arc_names[name]
            if len(px) < 3:
                raise InvalidInputError(
                    f"circle {raw!r} has {len(px)} point(s); a circle needs at least 3 (drop "
                    "it or add points)",
                    raw,
                )
            arc = pitch.arcs[key]
            circles.append((key, arc.centre[:2].copy(), float(arc.radius), px))
        else:
            key = kp_names[name]
            if len(px) < 1:
                raise InvalidInputError(f"keypoint {raw!r} has no point", raw)
            keypoints.append((key, pitch.keypoints[key].copy(), px[0]))
    if skipped:
        warnings.warn(
            f"skipped {len(skipped)} element(s) that {pitch.name} does not know: "
            + ", ".join(repr(s) for s in skipped),
            PitchWarning,
            stacklevel=2,
        )
    return PitchObservations(tuple(lines), tuple(circles), size, tuple(keypoints), tuple(skipped))
