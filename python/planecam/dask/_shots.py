"""Per-shot cameras: each match's frames split into shots (:func:`planecam.split_shots`) and
each shot solved with its camera centre shared (:func:`planecam.calibrate_sequence`); the
serial reference and the partition function the Dask tasks run. Only pandas and numpy here."""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from .._errors import InvalidInputError, PlanecamError
from .._planecam import DEFAULT_MIN_SHOT_FRAMES
from .._sequence import calibrate_sequence, split_shots
from ._frames import _context, _frame_observations, _Partition, estimate_parameters
from ._layout import STRING_DTYPE, check_frame

SHOT_FLOAT_COLUMNS = (
    "f", "alpha", "cx", "cy", "k1", "k2", "k3", "p1", "p2", "rx", "ry", "rz", "tx", "ty", "tz",
    "cx_m", "cy_m", "cz_m", "f_std", "frame_rms",
)  # fmt: skip
"""The float columns of the per-shot camera table, in order."""

SHOT_RESULT_COLUMNS = ("match", "frame", "shot", "status", "message", *SHOT_FLOAT_COLUMNS)
"""The columns of the per-shot camera table (:func:`calibrate_shots_serial`)."""

SPLIT_OPTIONS = ("alpha", "alpha_sigma", "principal_point_sigma", "distortion")
"""The options of :func:`planecam.calibrate_sequence` that :func:`planecam.split_shots` also
takes (its single-frame solves use them)."""

SEQUENCE_OPTIONS = (
    *SPLIT_OPTIONS, "smoothness", "sigma", "max_iterations",
)  # fmt: skip
"""The options :func:`calibrate_shots_serial` passes on to :func:`planecam.calibrate_sequence`."""


def check_shot_options(options: Mapping[str, Any]) -> None:
    """Raise :class:`InvalidInputError` (naming it) for an option the per-shot table does not
    take."""
    for name in options:
        if name not in SEQUENCE_OPTIONS:
            raise InvalidInputError(
                f"calibrate_shots has no option {name!r}; it takes min_frames, "
                + ", ".join(SEQUENCE_OPTIONS),
                name,
            )


def shot_result_meta() -> pd.DataFrame:
    """The empty per-shot camera table with its dtypes (Dask's ``meta``)."""
    cols: dict[str, Any] = {
        "match": pd.Series([], dtype=STRING_DTYPE),
        "frame": pd.Series([], dtype=np.int64),
        "shot": pd.Series([], dtype=np.int64),
        "status": pd.Series([], dtype=STRING_DTYPE),
        "message": pd.Series([], dtype=STRING_DTYPE),
    }
    for c in SHOT_FLOAT_COLUMNS:
        cols[c] = pd.Series([], dtype=np.float64)
    return pd.DataFrame(cols)


class _Table:
    """The rows of the per-shot table being filled, one per frame of the partition."""

    def __init__(self, n: int) -> None:
        self.match: list[str] = [""] * n
        self.frame = np.zeros(n, dtype=np.int64)
        self.shot = np.full(n, -1, dtype=np.int64)
        self.status = ["ok"] * n
        self.message = [""] * n
        self.values = np.full((n, len(SHOT_FLOAT_COLUMNS)), np.nan)

    def fail(self, i: int, err: PlanecamError) -> None:
        self.status[i], self.message[i] = type(err).__name__, str(err)
        self.values[i] = np.nan

    def frame_of(self, i: int, r: Any, k: int) -> None:
        """Row `i` from frame `k` of the sequence result `r`."""
        R, t = r.R[k], r.t[k]
        k1, k2, p1, p2, k3 = (float(v) for v in r.dist)
        cx, cy = r.principal_point
        centre = -R.T @ t if np.isfinite(t).all() else np.full(3, np.nan)
        self.values[i] = [
            r.f[k], r.alpha, cx, cy, k1, k2, k3, p1, p2, *r.rvecs[k], *t, *centre,
            r.std["f"][k], r.frame_rms[k],
        ]  # fmt: skip

    def to_frame(self) -> pd.DataFrame:
        cols: dict[str, Any] = {
            "match": pd.array(self.match, dtype=STRING_DTYPE),
            "frame": self.frame,
            "shot": self.shot,
            "status": pd.array(self.status, dtype=STRING_DTYPE),
            "message": pd.array(self.message, dtype=STRING_DTYPE),
        }
        for j, c in enumerate(SHOT_FLOAT_COLUMNS):
            cols[c] = self.values[:, j]
        return pd.DataFrame(cols, columns=list(SHOT_RESULT_COLUMNS))


def _solve_match(
    table: _Table,
    rows: Sequence[int],
    frames: list[dict[str, Any]],
    size: tuple[int, int],
    min_frames: int,
    options: Mapping[str, Any],
) -> None:
    """The shots of one match (its frames `frames`, rows `rows` of `table`) solved in place."""
    split = {k: v for k, v in options.items() if k in SPLIT_OPTIONS}
    shots = _frame_by_frame(
        lambda fr: split_shots(fr, size, min_frames=min_frames, **split), table, rows, frames
    )
    if shots is None:
        return
    for n, s in enumerate(shots):
        for k in s:
            table.shot[rows[k]] = n
        r = _frame_by_frame(
            lambda fr: calibrate_sequence(fr, size, **options),
            table,
            [rows[k] for k in s],
            frames[s.start : s.stop],
        )
        if r is None:
            continue
        flagged = dict(r.flagged)
        for j, k in enumerate(s):
            i = rows[k]
            if table.status[i] != "ok":
                continue  # the frame's own error stays (it entered the shot empty)
            table.frame_of(i, r, j)
            if j in flagged:
                table.status[i], table.message[i] = "flagged", flagged[j]
            else:
                table.message[i] = "; ".join(r.warnings)


_IN_FRAME = re.compile(r"^frames\[(\d+)\]: ")


def _frame_by_frame(
    solve: Callable[[list[dict[str, Any]]], Any],
    table: _Table,
    rows: Sequence[int],
    frames: list[dict[str, Any]],
) -> Any:
    """``solve(frames)`` (:func:`planecam.split_shots` or :func:`planecam.calibrate_sequence`).
    A frame it refuses (an error naming ``frames[k]``: a NaN pixel, a zero-length segment)
    becomes a failed row and is emptied in `frames` (in place: it keeps its place in time, and
    the sequence flags it), and `solve` is tried again; an error of the whole sequence fails
    the rows still ok. None then."""
    last: PlanecamError | None = None
    for _ in range(len(frames) + 1):
        try:
            return solve(frames)
        except InvalidInputError as err:
            m = _IN_FRAME.match(str(err))
            k = int(m.group(1)) if m else -1
            if not 0 <= k < len(frames) or not frames[k]:
                last = err
                break
            i = rows[k]
            table.fail(i, _context(table.match[i], int(table.frame[i]), err))
            frames[k] = {}
        except PlanecamError as err:
            last = err
            break
    for i in rows:
        if table.status[i] == "ok" and last is not None:
            table.fail(i, last)
    return None


def calibrate_shots_partition(
    df_partition: pd.DataFrame, min_frames: int, options: Mapping[str, Any]
) -> pd.DataFrame:
    """The per-shot camera table of one pandas partition (see :func:`calibrate_shots_serial`);
    what each Dask task runs. Every match of the partition must be whole in it."""
    part = _Partition(check_frame(df_partition))
    params = estimate_parameters()
    n = len(part.bounds) - 1
    table = _Table(n)
    by_match: dict[str, list[int]] = {}
    for i, match, frame in part.frames():
        table.match[i], table.frame[i] = match, frame
        by_match.setdefault(match, []).append(i)
    for match, rows in by_match.items():
        frames: list[dict[str, Any]] = []
        size: tuple[int, int] | None = None
        for i in rows:
            try:
                kw = _frame_observations(part, i, params)
                if size is None:
                    size = kw["image_size"]
                elif kw["image_size"] != size:
                    raise InvalidInputError(
                        f"image size {kw['image_size']} differs from the match's first frame's "
                        f"{size}: a shot is one camera; give the frames of one size",
                        "image_width",
                    )
            except PlanecamError as err:
                table.fail(i, _context(match, int(table.frame[i]), err))
                kw = {}  # keeps its place in time; the sequence flags it
            kw.pop("image_size", None)
            frames.append({k: v for k, v in kw.items() if v is not None})
        if size is not None:
            _solve_match(table, rows, frames, size, min_frames, options)
    return table.to_frame()


def calibrate_shots_serial(
    df: pd.DataFrame, *, min_frames: int = DEFAULT_MIN_SHOT_FRAMES, **options: Any
) -> pd.DataFrame:
    """The per-shot camera table of the observations `df` (pandas, the layout of
    :mod:`planecam.dask`) in one process: the reference :func:`calibrate_shots` equals.

    Each match's frames, in frame order, are split into shots (:func:`planecam.split_shots`,
    `min_frames` and the options it shares) and each shot is solved with its camera centre,
    principal point and lens shared (:func:`planecam.calibrate_sequence` with `options`:
    ``smoothness``, ``alpha``, ``alpha_sigma``, ``principal_point_sigma``, ``distortion``,
    ``sigma``, ``max_iterations``). One row per frame, sorted by (match, frame): ``shot`` (the
    shot's number within its match, from 0), ``status`` (``"ok"`` for a frame of its shot's
    fit, ``"flagged"`` for one left out of it, with the reason in ``message``, or the error's
    class name), the columns of the per-frame table (:data:`SHOT_RESULT_COLUMNS`: the shared
    ``cx``, ``cy``, ``alpha`` and distortion repeated on each of the shot's rows, the per-frame
    f, rotation and translation, the centre ``cx_m``, ``cy_m``, ``cz_m`` and ``f_std`` from
    the joint covariance) and ``frame_rms`` (px). A flagged frame solved alone carries its own
    camera; a frame that cannot be solved, NaN. A frame whose rows are bad is a failed row and
    enters its shot empty; a shot that cannot be solved fails its rows, never the table."""
    check_shot_options(options)
    if not isinstance(min_frames, int) or isinstance(min_frames, bool) or min_frames < 1:
        raise InvalidInputError(
            f"min_frames must be an integer >= 1, got {min_frames!r}", "min_frames"
        )
    out = calibrate_shots_partition(df, min_frames, options)
    return out.reset_index(drop=True)


def observations_of_frames(
    match: str, frames: Sequence[Mapping[str, Any]], image_size: tuple[int, int]
) -> pd.DataFrame:
    """The rows (the layout of :mod:`planecam.dask`) of one match's frames given as the keyword
    arguments of :func:`planecam.estimate` (``object_points`` / ``image_points``, ``lines``,
    ``circles``, ``off_plane``; as :meth:`planecam.SimulatedShot.kwargs` gives): frame ``k``
    is ``frames[k]``, its elements named ``"point {i}"``, ``"line {i}"``, ``"circle {i}"`` and
    ``"off_plane {i}"`` by their index."""
    rows: list[tuple[Any, ...]] = []
    nan = math.nan
    for k, fr in enumerate(frames):
        obj, img = fr.get("object_points"), fr.get("image_points")
        if obj is not None and img is not None:
            for i, (p, q) in enumerate(zip(np.asarray(obj), np.asarray(img))):
                rows.append((k, f"point {i}", "point", p[0], p[1], nan, nan, nan, nan, nan, *q))
        for i, (seg, px) in enumerate(fr.get("lines") or ()):
            s = np.asarray(seg, dtype=np.float64)
            z, z2 = (s[0, 2], s[1, 2]) if s.shape[1] == 3 else (nan, nan)
            for q in np.asarray(px):
                rows.append((k, f"line {i}", "line", s[0, 0], s[0, 1], s[1, 0], s[1, 1], z, z2,
                             nan, *q))  # fmt: skip
        for i, (c, radius, px) in enumerate(fr.get("circles") or ()):
            for q in np.asarray(px):
                rows.append((k, f"circle {i}", "circle", c[0], c[1], nan, nan, nan, nan,
                             float(radius), *q))  # fmt: skip
        off = fr.get("off_plane")
        if off is not None:
            for i, (p, q) in enumerate(zip(np.asarray(off[0]), np.asarray(off[1]))):
                rows.append((k, f"off_plane {i}", "off_plane", p[0], p[1], nan, nan, p[2], nan,
                             nan, *q))  # fmt: skip
    cols = ["frame", "element", "kind", "x", "y", "x2", "y2", "z", "z2", "radius", "u", "v"]
    df = pd.DataFrame(rows, columns=cols)
    df.insert(0, "match", np.full(len(df), match, dtype=object))
    df["frame"] = df["frame"].astype(np.int64)
    for c in ("element", "kind"):
        df[c] = df[c].astype(object)
    for c in cols[3:]:
        df[c] = df[c].astype(np.float64)
    df["image_width"] = np.full(len(df), image_size[0], dtype=np.int64)
    df["image_height"] = np.full(len(df), image_size[1], dtype=np.int64)
    return df
