"""Reading correspondence files for the ``planecam`` command.

JSON (one view)::

    {"object_points": [[x, y], ...] | [[x, y, z], ...],
     "image_points": [[u, v], ...],
     "image_size": [width, height],          # or
     "principal_point": [cx, cy]}

JSON (several views sharing the object points, as ``corners.json`` of the shipped data)::

    {"object_points": [[x, y], ...],
     "views": {"NAME": {"image_points": [...], "image_size": [w, h]}, ...}}

CSV: a header naming the columns ``x, y, u, v`` or ``x, y, z, u, v`` (any order), or no header
and 4 or 5 numeric columns in that order. The principal point or image size of a CSV comes from
the command line.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from ._errors import InvalidInputError

F64 = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Problem:
    """One view to solve: correspondences and what is known of the principal point."""

    object_points: F64
    image_points: F64
    image_size: tuple[float, float] | None = None
    principal_point: tuple[float, float] | None = None
    name: str = ""


def _pair(value: Any, key: str, source: str) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in value)
    except (TypeError, ValueError):
        raise InvalidInputError(
            f"{source}: '{key}' must be a pair of numbers; got {value!r}", argument=key
        ) from None
    return (a, b)


def _points(value: Any, key: str, source: str) -> F64:
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError(
            f"{source}: '{key}' must be a list of coordinate lists", argument=key
        ) from None


def read_json(path: Path, view: str | None = None) -> Problem:
    source = str(path)
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise InvalidInputError(f"{source}: not valid JSON ({e})") from None
    if not isinstance(data, dict):
        raise InvalidInputError(f"{source}: expected a JSON object at the top level")
    entry: dict[str, Any] = data
    name = path.stem
    if "views" in data:
        views = data["views"]
        if not isinstance(views, dict) or not views:
            raise InvalidInputError(f"{source}: 'views' must be a non-empty object")
        if view is None:
            if len(views) != 1:
                names = ", ".join(sorted(views)[:5])
                raise InvalidInputError(
                    f"{source} holds {len(views)} views: choose one with --view "
                    f"(for example {names})"
                )
            view = next(iter(views))
        if view not in views:
            raise InvalidInputError(f"{source}: no view named {view!r}")
        entry = {**{k: v for k, v in data.items() if k != "views"}, **views[view]}
        name = view
    elif view is not None:
        raise InvalidInputError(f"{source} has no 'views': drop --view")
    for key in ("object_points", "image_points"):
        if key not in entry:
            raise InvalidInputError(f"{source}: missing '{key}'", argument=key)
    return Problem(
        object_points=_points(entry["object_points"], "object_points", source),
        image_points=_points(entry["image_points"], "image_points", source),
        image_size=_pair(entry["image_size"], "image_size", source)
        if "image_size" in entry
        else None,
        principal_point=_pair(entry["principal_point"], "principal_point", source)
        if "principal_point" in entry
        else None,
        name=name,
    )


def read_csv(path: Path) -> Problem:
    source = str(path)
    with path.open(newline="") as fh:
        rows = [r for r in csv.reader(fh) if r and any(c.strip() for c in r)]
    if not rows:
        raise InvalidInputError(f"{source}: the file is empty")
    header = [c.strip().lower() for c in rows[0]]
    if set(header) >= {"x", "y", "u", "v"}:
        cols = ["x", "y", "z", "u", "v"] if "z" in header else ["x", "y", "u", "v"]
        index = [header.index(c) for c in cols]
        body = rows[1:]
    else:
        if len(header) not in (4, 5):
            raise InvalidInputError(
                f"{source}: expected columns x, y[, z], u, v (a header naming them, or 4 or 5 "
                f"numeric columns); got {len(header)} columns"
            )
        index = list(range(len(header)))
        body = rows
    try:
        table = np.array([[float(r[i]) for i in index] for r in body], dtype=np.float64)
    except (ValueError, IndexError) as e:
        raise InvalidInputError(f"{source}: every row needs {len(index)} numbers ({e})") from None
    if table.ndim != 2 or table.shape[0] == 0:
        raise InvalidInputError(f"{source}: no data rows")
    return Problem(object_points=table[:, :-2], image_points=table[:, -2:], name=path.stem)


def read_problem(path: Path, view: str | None = None) -> Problem:
    """Reads a JSON or CSV correspondence file (by its extension; JSON if unsure)."""
    if not path.exists():
        raise InvalidInputError(f"{path}: no such file")
    if path.suffix.lower() in (".csv", ".txt"):
        if view is not None:
            raise InvalidInputError(f"{path}: --view applies to JSON files with 'views'")
        return read_csv(path)
    return read_json(path, view)
