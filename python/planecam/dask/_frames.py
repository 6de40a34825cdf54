"""Observations of a partition to the keyword arguments of :func:`planecam.estimate` per frame,
and the per-frame camera table (the serial reference). Only pandas and numpy here."""

from __future__ import annotations

import inspect
import math
from collections.abc import Iterator, Mapping
from typing import Any, Callable

import numpy as np
import numpy.typing as npt
import pandas as pd

from .._errors import InvalidInputError, PlanecamError
from .._planecam import estimate
from ._layout import KINDS, RESULT_COLUMNS, RESULT_FLOAT_COLUMNS, STRING_DTYPE, check_frame

F64 = npt.NDArray[np.float64]

OBSERVATION_ARGUMENTS = (
    "object_points",
    "image_points",
    "image_size",
    "lines",
    "circles",
    "off_plane",
)
"""The arguments of :func:`planecam.estimate` the observations fill in (not options)."""

PLANNED_ARGUMENTS = {"line": "lines", "circle": "circles", "off_plane": "off_plane"}
"""The argument of :func:`planecam.estimate` each kind other than ``point`` needs: the planned
API of issue 18 (lines, circles and points off the plane), which this planecam may lack."""

SORT_KEYS = ["match", "frame", "kind", "element", "u", "v"]
"""The canonical order of the rows: frames whole, and within a frame by kind, element and pixel,
so that the result does not depend on how the rows were stored or shuffled."""


def estimate_parameters(fn: Callable[..., Any] = estimate) -> frozenset[str] | None:
    """The parameter names of `fn` (by default :func:`planecam.estimate`), None if its signature
    cannot be read."""
    try:
        return frozenset(inspect.signature(fn).parameters)
    except (TypeError, ValueError):
        return None


def check_options(options: Mapping[str, Any]) -> None:
    """Raise :class:`InvalidInputError` (naming the option) for an option the observations set
    themselves or that :func:`planecam.estimate` does not take."""
    params = estimate_parameters()
    for name in options:
        if name in OBSERVATION_ARGUMENTS:
            raise InvalidInputError(
                f"{name!r} comes from the observations, not from the options", name
            )
        if params is not None and name not in params:
            raise InvalidInputError(
                f"planecam.estimate has no option {name!r}; it takes "
                + ", ".join(sorted(params - set(OBSERVATION_ARGUMENTS))),
                name,
            )


class _Partition:
    """The rows of a partition in canonical order, as numpy arrays, and where each frame's
    rows start and end."""

    def __init__(self, df: pd.DataFrame) -> None:
        df = df.sort_values(SORT_KEYS, kind="mergesort", na_position="last")
        self.match = df["match"].to_numpy(dtype=object)
        self.frame = df["frame"].to_numpy(dtype=np.int64)
        self.kind = df["kind"].to_numpy(dtype=object)
        self.element = df["element"].to_numpy(dtype=object)
        self.geometry = df[["x", "y", "x2", "y2", "z", "z2", "radius"]].to_numpy(np.float64)
        self.pixels = df[["u", "v"]].to_numpy(np.float64)
        self.size = df[["image_width", "image_height"]].to_numpy(np.int64)
        n = len(df)
        if n == 0:
            self.bounds = np.zeros(1, dtype=np.int64)
            return
        new = np.ones(n, dtype=bool)
        new[1:] = (self.match[1:] != self.match[:-1]) | (self.frame[1:] != self.frame[:-1])
        starts = np.flatnonzero(new)
        self.bounds = np.r_[starts, n]
        # Frames of plain points and nothing to complain about take the fast path: their
        # arguments are slices. Any other frame goes through _frame_observations' checks.
        self.xy = np.ascontiguousarray(self.geometry[:, :2])
        z = self.geometry[:, 4]
        odd = (self.kind != "point") | ~(np.isnan(z) | (z == 0.0))
        odd[1:] |= ~new[1:] & (self.element[1:] == self.element[:-1])  # a point twice
        frame_of = np.cumsum(new) - 1
        odd |= (self.size != self.size[starts][frame_of]).any(axis=1)
        self.plain = ~np.logical_or.reduceat(odd, starts)

    def frames(self) -> Iterator[tuple[int, str, int]]:
        """Each frame's index in the partition, match and frame number."""
        for i, a in enumerate(self.bounds[:-1]):
            yield i, str(self.match[a]), int(self.frame[a])


def _same_rows(values: F64) -> bool:
    """Whether every row of `values` equals the first (NaN equal to NaN)."""
    first = values[0]
    same = (values == first) | (np.isnan(values) & np.isnan(first))
    return bool(same.all())


def _elements(element: npt.NDArray[Any]) -> list[slice]:
    """The runs of equal names in `element` (sorted, so each name is one run)."""
    n = len(element)
    new = np.ones(n, dtype=bool)
    new[1:] = element[1:] != element[:-1]
    starts = np.r_[np.flatnonzero(new), n]
    return [slice(int(a), int(b)) for a, b in zip(starts[:-1], starts[1:])]


def _frame_observations(part: _Partition, i: int, params: frozenset[str] | None) -> dict[str, Any]:
    """The keyword arguments of :func:`planecam.estimate` for the partition's frame `i`."""
    rows = slice(int(part.bounds[i]), int(part.bounds[i + 1]))
    if part.plain[i]:
        size = part.size[rows.start]
        return {
            "image_size": (int(size[0]), int(size[1])),
            "object_points": part.xy[rows],
            "image_points": part.pixels[rows],
        }
    kind = part.kind[rows]
    element = part.element[rows]
    geometry = part.geometry[rows]
    pixels = part.pixels[rows]
    size = part.size[rows]
    bad = sorted({str(k) for k in kind if k not in KINDS})
    if bad:
        raise InvalidInputError(
            f"unknown kind {', '.join(map(repr, bad))}; the kinds are {', '.join(KINDS)}", "kind"
        )
    if not (size == size[0]).all():
        raise InvalidInputError(
            "the rows of one frame have different image_width / image_height", "image_width"
        )
    present = {str(k) for k in kind}
    for k, argument in PLANNED_ARGUMENTS.items():
        if k in present and (params is None or argument not in params):
            raise InvalidInputError(
                f"{k} observations need planecam.estimate({argument}=...), the planned API of "
                "issue 18, which this planecam does not have yet",
                argument,
            )
    out: dict[str, Any] = {"image_size": (int(size[0, 0]), int(size[0, 1]))}
    points = kind == "point"
    if points.any():
        names = element[points]
        if len(set(names)) < len(names):
            dup = sorted({str(n) for n in names[1:][names[1:] == names[:-1]]})
            raise InvalidInputError(
                f"point {', '.join(map(repr, dup))} observed more than once in one frame",
                "element",
            )
        z = geometry[points, 4]
        off = ~(np.isnan(z) | (z == 0.0))
        if off.any():
            raise InvalidInputError(
                f"point {str(names[off][0])!r} has z = {z[off][0]!r}; a point off the plane is "
                "kind 'off_plane'",
                "z",
            )
        out["object_points"] = np.ascontiguousarray(geometry[points, :2])
        out["image_points"] = np.ascontiguousarray(pixels[points])
    else:
        out["object_points"] = None
        out["image_points"] = None
    for k, argument in (("line", "lines"), ("circle", "circles")):
        mask = kind == k
        if not mask.any():
            continue
        items: list[tuple[Any, ...]] = []
        g, px, names = geometry[mask], pixels[mask], element[mask]
        for run in _elements(names):
            name = str(names[run.start])
            if not _same_rows(g[run]):
                raise InvalidInputError(
                    f"{k} {name!r}: its rows do not all give the same "
                    + ("segment" if k == "line" else "centre and radius"),
                    "element",
                )
            x, y, x2, y2, z, z2, radius = (float(v) for v in g[run.start])
            if k == "line":
                if math.isnan(z) != math.isnan(z2):
                    raise InvalidInputError(
                        f"line {name!r}: z and z2 must both be NaN (on the plane) or both set",
                        "z",
                    )
                seg = [[x, y], [x2, y2]] if math.isnan(z) else [[x, y, z], [x2, y2, z2]]
                items.append((np.array(seg), np.ascontiguousarray(px[run])))
            else:
                items.append((np.array([x, y]), radius, np.ascontiguousarray(px[run])))
        out[argument] = items
    mask = kind == "off_plane"
    if mask.any():
        out["off_plane"] = (
            np.ascontiguousarray(geometry[mask][:, [0, 1, 4]]),
            np.ascontiguousarray(pixels[mask]),
        )
    return out


def _context(match: str, frame: int, err: PlanecamError) -> PlanecamError:
    err.args = (f"match {match!r} frame {frame}: {err}", *err.args[1:])
    return err


def frames_to_observations(df_partition: pd.DataFrame) -> list[tuple[str, int, dict[str, Any]]]:
    """The frames of a pandas partition of observations (the layout of :mod:`planecam.dask`;
    ``match`` as a column or the index), each as ``(match, frame, kwargs)`` with ``kwargs`` the
    observation arguments of :func:`planecam.estimate`: ``object_points`` / ``image_points``
    (None when the frame has no points), ``image_size``, and where the frame has them ``lines``
    (``[(segment, pixels)]``), ``circles`` (``[(centre, radius, pixels)]``) and ``off_plane``
    (``(X, pixels)``). Frames in (match, frame) order, each frame's rows in the canonical order
    (kind, element, u, v).

    Raises :class:`InvalidInputError` for a bad layout (naming the column) and for the first
    frame that cannot be turned into arguments (naming the match and frame), e.g. lines while
    :func:`planecam.estimate` has no ``lines=`` yet. :func:`estimate_frames_serial` lists such
    frames as failed rows instead."""
    part = _Partition(check_frame(df_partition))
    params = estimate_parameters()
    out = []
    for i, match, frame in part.frames():
        try:
            out.append((match, frame, _frame_observations(part, i, params)))
        except PlanecamError as err:
            raise _context(match, frame, err) from None
    return out


def _failed(err: PlanecamError) -> tuple[str, str]:
    return type(err).__name__, str(err)


def estimate_partition(df_partition: pd.DataFrame, options: Mapping[str, Any]) -> pd.DataFrame:
    """The per-frame camera table of one pandas partition (see :func:`estimate_frames_serial`);
    what each Dask task runs. Every frame of the partition must be whole in it."""
    part = _Partition(check_frame(df_partition))
    params = estimate_parameters()
    n = len(part.bounds) - 1
    matches: list[str] = []
    frames = np.empty(n, dtype=np.int64)
    status: list[str] = []
    message: list[str] = []
    values = np.full((n, len(RESULT_FLOAT_COLUMNS)), np.nan)
    iterations = np.zeros(n, dtype=np.int64)
    converged = np.zeros(n, dtype=bool)
    ok = np.zeros(n, dtype=bool)
    for i, match, frame in part.frames():
        matches.append(match)
        frames[i] = frame
        try:
            e = estimate(**_frame_observations(part, i, params), **options)
        except PlanecamError as err:
            s, m = _failed(err)
            status.append(s)
            message.append(m)
            continue
        R, t = e.R, e.t
        k1, k2, p1, p2, k3 = (float(v) for v in e.dist)
        cx, cy = e.principal_point
        values[i] = [
            e.f, e.alpha, cx, cy, k1, k2, k3, p1, p2, *e.rvec, *t, *(-R.T @ t),
            e.std.get("f", math.nan), e.reprojection_error,
        ]  # fmt: skip
        iterations[i] = e.iterations
        converged[i] = e.converged
        ok[i] = True
        status.append("ok")
        message.append("; ".join(e.warnings))
    cols: dict[str, Any] = {
        "match": pd.array(matches, dtype=STRING_DTYPE),
        "frame": frames,
        "status": pd.array(status, dtype=STRING_DTYPE),
        "message": pd.array(message, dtype=STRING_DTYPE),
    }
    for j, c in enumerate(RESULT_FLOAT_COLUMNS):
        cols[c] = values[:, j]
    cols["iterations"] = pd.arrays.IntegerArray(iterations, ~ok)
    cols["converged"] = pd.arrays.BooleanArray(converged, ~ok)
    return pd.DataFrame(cols, columns=list(RESULT_COLUMNS))


def estimate_frames_serial(df: pd.DataFrame, **estimate_options: Any) -> pd.DataFrame:
    """The per-frame camera table of the observations `df` (pandas, the layout of
    :mod:`planecam.dask`) in one process, without Dask: the reference :func:`estimate_frames`
    equals. One row per frame, sorted by (match, frame); `estimate_options` go to every
    :func:`planecam.estimate` call (``alpha=``, ``distortion=``, ...). A frame that fails is a
    row with its status (the error's class name), message and NaN."""
    check_options(estimate_options)
    out = estimate_partition(df, estimate_options)
    return out.reset_index(drop=True)
