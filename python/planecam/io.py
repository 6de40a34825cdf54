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

Hostile files are refused with ``InvalidInputError`` and a message saying what is wrong:
anything but a regular file (a directory, a named pipe, a device: planecam sizes its input
before reading it), files larger than :data:`MAX_INPUT_BYTES` (read no further), text that is
not UTF-8 (a UTF-8 byte-order mark is accepted), binary files, JSON nested too deeply for
Python's parser, integers of more digits than Python converts, a key given twice in one object
(``{"views": {"a": ..., "a": ...}}`` would silently keep one), values of the wrong JSON type
(``"image_size": "64"``), integers beyond the float range.

The same functions read ``planecam calibrate``'s corners files
(:func:`planecam.detect.read_corners_json`): :func:`load_json`, :func:`points` and
:func:`pair` hold the rules and limits of both readers.
"""

from __future__ import annotations

import csv
import io
import json
import math
import stat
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


MAX_INPUT_BYTES = 16 * 1024 * 1024
"""The largest input file read (16 MiB, about 300 000 correspondences of JSON)."""


def check_input_file(path: Path) -> None:
    """Refuses what is not a regular file: missing, a directory, a named pipe, a socket or a
    device (reading a pipe could block forever and has no size to check first)."""
    try:
        mode = path.stat().st_mode
    except FileNotFoundError:
        raise InvalidInputError(f"{path}: no such file", argument="input") from None
    except OSError as e:
        raise InvalidInputError(
            f"{path}: cannot read it ({e.strerror or e})", argument="input"
        ) from None
    if stat.S_ISDIR(mode):
        raise InvalidInputError(f"{path}: is a directory, not a file", argument="input")
    if not stat.S_ISREG(mode):
        raise InvalidInputError(
            f"{path}: is not a regular file (a named pipe, socket or device); planecam reads "
            "its input from a file: save it to a file first",
            argument="input",
        )


def read_text(path: Path) -> str:
    """The file's text: a regular file of at most :data:`MAX_INPUT_BYTES`, UTF-8 with or
    without a byte-order mark; anything else is an ``InvalidInputError`` saying what the file
    is."""
    source = str(path)
    check_input_file(path)
    with path.open("rb") as fh:
        data = fh.read(MAX_INPUT_BYTES + 1)
    if len(data) > MAX_INPUT_BYTES:
        raise InvalidInputError(
            f"{source}: larger than {MAX_INPUT_BYTES // (1024 * 1024)} MiB, the most planecam "
            "reads; pass a smaller file of correspondences",
            argument="input",
        )
    for bom, name in (
        (b"\xff\xfe\x00\x00", "UTF-32"),
        (b"\x00\x00\xfe\xff", "UTF-32"),
        (b"\xff\xfe", "UTF-16"),
        (b"\xfe\xff", "UTF-16"),
    ):
        if data.startswith(bom):
            raise InvalidInputError(f"{source}: is {name} text; save it as UTF-8", "input")
    if b"\x00" in data:
        raise InvalidInputError(
            f"{source}: is a binary file, not a text file (JSON or CSV)", argument="input"
        )
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise InvalidInputError(
            f"{source}: is not UTF-8 text (byte 0x{data[e.start]:02x} at offset {e.start}); "
            "save it as UTF-8",
            argument="input",
        ) from None


class _DuplicateKey(ValueError):
    pass


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise _DuplicateKey(k)
        out[k] = v
    return out


def parse_json(text: str, source: str, argument: str = "input") -> Any:
    """JSON text -> Python values, every failure an ``InvalidInputError`` naming ``source``:
    not JSON, nested too deeply, an integer of more digits than Python converts, a key given
    twice in one object."""
    try:
        return json.loads(text, object_pairs_hook=_unique_keys)
    except _DuplicateKey as e:
        raise InvalidInputError(
            f"{source}: the key {_show(e.args[0])} appears twice in one object (JSON keeps "
            "only the last); give every view and field once",
            argument=argument,
        ) from None
    except json.JSONDecodeError as e:
        raise InvalidInputError(f"{source}: not valid JSON ({e})", argument=argument) from None
    except RecursionError:
        raise InvalidInputError(
            f"{source}: JSON nested too deeply to read (planecam's formats need 5 levels at most)",
            argument,
        ) from None
    except ValueError as e:  # e.g. integers beyond Python's digit limit
        raise InvalidInputError(f"{source}: not usable JSON ({e})", argument=argument) from None


def load_json(path: Path) -> Any:
    """The JSON value of a file, read by :func:`read_text`'s rules and :func:`parse_json`."""
    return parse_json(read_text(path), str(path))


def number(value: Any, where: str, source: str, argument: str) -> float:
    """A JSON number as a float (``where`` says which value, for the message); NaN and the
    infinities (``NaN``, ``1e400``) are left to the library, which says which point holds them."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InvalidInputError(
            f"{source}: {where} must be a number; got {_show(value)}", argument=argument
        )
    try:
        return float(value)
    except OverflowError:
        raise InvalidInputError(
            f"{source}: {where} is a number too large for a float ({len(str(value))} digits)",
            argument=argument,
        ) from None


def _show(value: Any) -> str:
    try:
        text = (
            json.dumps(value)
            if not isinstance(value, float) or math.isfinite(value)
            else repr(value)
        )
    except (ValueError, RecursionError):
        text = type(value).__name__
    return text if len(text) <= 40 else text[:37] + "..."


def pair(value: Any, key: str, source: str, where: str | None = None) -> tuple[float, float]:
    """``[a, b]``, two numbers (``where`` names the value, default ``'key'``)."""
    where = where or f"'{key}'"
    if not isinstance(value, list) or len(value) != 2:
        raise InvalidInputError(
            f"{source}: {where} must be a pair of numbers [a, b]; got {_show(value)}",
            argument=key,
        )
    a, b = (number(v, f"{where}[{i}]", source, key) for i, v in enumerate(value))
    return (a, b)


def points(
    value: Any, key: str, source: str, widths: tuple[int, ...], where: str | None = None
) -> F64:
    """A list of points of one of ``widths`` coordinates, every one a number, as an
    (N, width) array (``where`` names the value, default ``'key'``)."""
    where = where or f"'{key}'"
    shape = "[x, y] or [x, y, z]" if widths == (2, 3) else "[u, v]"
    if not isinstance(value, list):
        raise InvalidInputError(
            f"{source}: {where} must be a list of points {shape}; got {_show(value)}",
            argument=key,
        )
    rows: list[list[float]] = []
    for i, row in enumerate(value):
        if not isinstance(row, list) or len(row) not in widths:
            raise InvalidInputError(
                f"{source}: {where}[{i}] must be a point {shape}; got {_show(row)}",
                argument=key,
            )
        rows.append([number(v, f"{where}[{i}][{j}]", source, key) for j, v in enumerate(row)])
    if len({len(r) for r in rows}) > 1:
        raise InvalidInputError(
            f"{source}: {where} mixes points with 2 and 3 coordinates", argument=key
        )
    return np.array(rows, dtype=np.float64).reshape(len(rows), len(rows[0]) if rows else 2)


def read_json(path: Path, view: str | None = None) -> Problem:
    """The `Problem` of a JSON file: one view, or the view named `view` of a file with several
    (`{"object_points": ..., "views": {NAME: {"image_points": ..., "image_size": ...}}}`)."""
    source = str(path)
    data = load_json(path)
    if not isinstance(data, dict):
        raise InvalidInputError(f"{source}: expected a JSON object at the top level")
    entry: dict[str, Any] = data
    name = path.stem
    if "views" in data:
        views = data["views"]
        if not isinstance(views, dict) or not views:
            raise InvalidInputError(
                f"{source}: 'views' must be a non-empty object {{name: view, ...}}"
            )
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
        if not isinstance(views[view], dict):
            raise InvalidInputError(
                f"{source}: view {view!r} must be an object with 'image_points'; "
                f"got {_show(views[view])}"
            )
        entry = {**{k: v for k, v in data.items() if k != "views"}, **views[view]}
        name = view
    elif view is not None:
        raise InvalidInputError(f"{source} has no 'views': drop --view")
    for key in ("object_points", "image_points"):
        if key not in entry:
            raise InvalidInputError(f"{source}: missing '{key}'", argument=key)
    return Problem(
        object_points=points(entry["object_points"], "object_points", source, (2, 3)),
        image_points=points(entry["image_points"], "image_points", source, (2,)),
        image_size=pair(entry["image_size"], "image_size", source)
        if "image_size" in entry
        else None,
        principal_point=pair(entry["principal_point"], "principal_point", source)
        if "principal_point" in entry
        else None,
        name=name,
    )


def read_csv(path: Path) -> Problem:
    """The `Problem` of a CSV file: columns x, y, u, v or x, y, z, u, v, with a header naming
    them (any order) or without one in that order."""
    source = str(path)
    text = read_text(path)
    try:
        rows = [r for r in csv.reader(io.StringIO(text)) if r and any(c.strip() for c in r)]
    except csv.Error as e:
        raise InvalidInputError(f"{source}: not a usable CSV file ({e})") from None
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
    table_rows: list[list[float]] = []
    for line, r in enumerate(body, start=1):
        try:
            table_rows.append([float(r[i]) for i in index])
        except (ValueError, IndexError):
            shown = ",".join(r)
            shown = shown if len(shown) <= 40 else shown[:37] + "..."
            raise InvalidInputError(
                f"{source}: data row {line}: every row needs {len(index)} numbers; got {shown!r}"
            ) from None
    if not table_rows:
        raise InvalidInputError(f"{source}: no data rows")
    table = np.array(table_rows, dtype=np.float64)
    return Problem(object_points=table[:, :-2], image_points=table[:, -2:], name=path.stem)


def read_problem(path: Path, view: str | None = None) -> Problem:
    """Reads a JSON or CSV correspondence file (by its extension; JSON if unsure)."""
    check_input_file(path)
    if path.suffix.lower() in (".csv", ".txt"):
        if view is not None:
            raise InvalidInputError(f"{path}: --view applies to JSON files with 'views'")
        return read_csv(path)
    return read_json(path, view)
