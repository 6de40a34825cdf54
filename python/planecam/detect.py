"""Calibration targets found in photos, with OpenCV (the optional ``detect`` extra:
``pip install "planecam[detect]"``).

- Chessboards: ``cv2.findChessboardCornersSB`` (the sector-based detector, sub-pixel by
  itself), or ``cv2.findChessboardCorners`` then ``cv2.cornerSubPix`` (``method="classic"``,
  the detector the shipped ``corners.json`` was made with); by default the first, with the
  second as a fall-back on photos where it finds nothing.
- Circle grids: ``cv2.findCirclesGrid``, asymmetric (``kind="circles"``) or symmetric
  (``kind="symmetric_circles"``).

Photos where the pattern is not found, that do not load, whose header declares more than
:data:`MAX_IMAGE_PIXELS` (refused before decoding), or whose size differs from the first photo's
are listed in ``Detections.failed`` with the reason; they do not stop the others. The decoders'
own warnings (OpenCV's log, libjpeg's "Corrupt JPEG data") are kept off stderr.
"""

from __future__ import annotations

import contextlib
import glob
import json
import math
import os
import sys
import tempfile
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import numpy.typing as npt

from ._errors import InvalidInputError, InvalidTypeError
from ._image_size import MAX_IMAGE_PIXELS, image_dimensions

F64 = npt.NDArray[np.float64]

IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".bmp", ".tif", ".tiff", ".webp", ".pgm", ".ppm")

KINDS = ("chessboard", "circles", "symmetric_circles")


def _cv2() -> Any:
    try:
        import cv2
    except ImportError:
        raise ModuleNotFoundError(
            "finding calibration patterns in photos needs OpenCV, an optional extra: "
            'pip install "planecam[detect]" (or pip install opencv-python-headless); '
            "or give the corners as JSON (the layout of tests/data/corners.json)"
        ) from None
    try:  # planecam reports what failed, one line per photo; OpenCV's own log stays quiet
        cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)
    except AttributeError:
        pass
    return cv2


#: The most points a pattern may have (COLS x ROWS), e.g. 100 x 100: beyond any printed target,
#: and a bound on the work of a typo (``--chessboard 100000x100000``).
MAX_PATTERN_POINTS = 10_000

#: The largest plane coordinate a pattern may reach (the coordinate range of the library).
MAX_COORDINATE = 1e30


def _check_pattern(cols: Any, rows: Any, shown: str) -> tuple[int, int]:
    if not all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in (cols, rows)):
        raise InvalidTypeError(
            f"pattern must be two whole numbers (cols, rows); got {shown}", argument="pattern"
        )
    cols, rows = int(cols), int(rows)
    if cols < 2 or rows < 2 or cols * rows < 4:
        raise InvalidInputError(
            f"pattern size must have at least 2 columns, 2 rows and 4 points; got {shown}",
            argument="pattern",
        )
    if cols * rows > MAX_PATTERN_POINTS:
        raise InvalidInputError(
            f"pattern size {shown} has {cols * rows} points; at most {MAX_PATTERN_POINTS} are "
            "supported (check COLSxROWS: inner corners of a chessboard, circles of a grid)",
            argument="pattern",
        )
    return cols, rows


def parse_pattern(text: str) -> tuple[int, int]:
    """``"COLSxROWS"`` (for example ``"6x5"``) -> (cols, rows); at least 2 x 2 and at most
    :data:`MAX_PATTERN_POINTS` points."""
    if not isinstance(text, str):
        raise InvalidTypeError(
            f"pattern must be a string COLSxROWS, for example '6x5'; got {type(text).__name__}",
            argument="pattern",
        )
    parts = text.lower().replace("*", "x").split("x")
    shown = repr(text) if len(text) <= 40 else repr(text[:37] + "...")
    try:
        if len(parts) != 2 or not all(p.strip().isdigit() and len(p.strip()) <= 9 for p in parts):
            raise ValueError
        cols, rows = (int(p) for p in parts)
    except ValueError:
        raise InvalidInputError(
            f"pattern size must be COLSxROWS, for example 6x5 (inner corners of a chessboard, "
            f"circles of a grid); got {shown}",
            argument="pattern",
        ) from None
    return _check_pattern(cols, rows, shown)


def board_points(pattern: tuple[int, int], square: float = 1.0, kind: str = "chessboard") -> F64:
    """Plane coordinates of the pattern's points in the order OpenCV's detectors return them:
    row by row, ``(col, row) * square`` for a chessboard or a symmetric grid, and
    ``((2 col + row % 2) * square, row * square)`` for an asymmetric circle grid (OpenCV's
    calibration sample: ``square`` is half the distance between neighbours in a row).
    ``pattern`` is (cols, rows) as :func:`parse_pattern` bounds it (or its string), ``square`` a
    positive number whose board stays within 1e30, ``kind`` one of :data:`KINDS`."""
    if isinstance(pattern, str):
        pattern = parse_pattern(pattern)
    if isinstance(pattern, (str, bytes)) or not isinstance(pattern, (tuple, list, np.ndarray)):
        raise InvalidTypeError(
            f"pattern must be (cols, rows) or 'COLSxROWS'; got {type(pattern).__name__}",
            argument="pattern",
        )
    if len(pattern) != 2:
        raise InvalidInputError(
            f"pattern must be (cols, rows); got {len(pattern)} values", argument="pattern"
        )
    cols, rows = _check_pattern(pattern[0], pattern[1], f"({pattern[0]!r}, {pattern[1]!r})")
    if isinstance(kind, bool) or not isinstance(kind, str):
        raise InvalidTypeError(
            f"kind must be one of {', '.join(KINDS)}; got {type(kind).__name__}", "kind"
        )
    if kind not in KINDS:
        raise InvalidInputError(f"kind must be one of {', '.join(KINDS)}; got {kind!r}", "kind")
    if isinstance(square, bool) or not isinstance(square, (int, float, np.integer, np.floating)):
        raise InvalidTypeError(
            f"square must be a positive number; got {type(square).__name__}", argument="square"
        )
    try:
        side = float(square)
    except OverflowError:
        side = math.inf
    if not (side > 0 and math.isfinite(side)):
        raise InvalidInputError(f"square must be a positive number; got {side:g}", "square")
    if side * 2 * max(cols, rows) > MAX_COORDINATE:
        raise InvalidInputError(
            f"square {side:g} puts the board's points beyond {MAX_COORDINATE:g}, the "
            "coordinate range planecam supports; give it in a smaller unit",
            argument="square",
        )
    if kind == "circles":
        pts = [((2 * c + r % 2) * side, r * side) for r in range(rows) for c in range(cols)]
    else:
        pts = [(c * side, r * side) for r in range(rows) for c in range(cols)]
    return np.array(pts, dtype=np.float64)


def image_paths(spec: str | Path | Iterable[str | Path]) -> list[Path]:
    """A folder (its images, sorted by name), a glob pattern, one file, or a list of them."""
    if isinstance(spec, (list, tuple)):
        out: list[Path] = []
        for s in spec:
            out.extend(image_paths(s))
        return out
    p = Path(str(spec))
    if p.is_dir():
        return sorted(q for q in p.iterdir() if q.suffix.lower() in IMAGE_SUFFIXES)
    if any(ch in str(spec) for ch in "*?["):
        return [Path(q) for q in sorted(glob.glob(str(spec)))]
    return [p]


@dataclass
class Detections:
    """What :func:`detect` found: the pattern's plane coordinates, the pixels of every photo
    where it was found (by name, in the order of ``object_points``), and the photos where it
    was not, with the reason."""

    object_points: F64
    image_points: dict[str, F64]
    image_size: tuple[int, int] | None
    failed: list[tuple[str, str]] = field(default_factory=list)
    kind: str = "chessboard"
    pattern: tuple[int, int] = (0, 0)
    square: float = 1.0

    @property
    def names(self) -> list[str]:
        """The names of the photos where the pattern was found, in order."""
        return list(self.image_points)

    def views(self) -> tuple[F64, list[F64]]:
        """``(object_points, [image_points, ...])``, the shared layout ``calibrate`` takes."""
        return self.object_points, list(self.image_points.values())

    def to_corners_json(self) -> dict[str, Any]:
        """The layout of ``tests/data/corners.json`` (readable by ``planecam calibrate``)."""
        size = list(self.image_size) if self.image_size else None
        return {
            "board": {
                "kind": self.kind,
                "inner_corners" if self.kind == "chessboard" else "grid": list(self.pattern),
                "square_size": self.square,
            },
            "object_points": self.object_points.tolist(),
            "views": {
                n: {"image_size": size, "image_points": np.round(q, 4).tolist()}
                for n, q in self.image_points.items()
            },
            "failed": [{"name": n, "reason": r} for n, r in self.failed],
        }


@contextlib.contextmanager
def _quiet_stderr() -> Iterator[None]:
    """File descriptor 2 sent to a scratch file for the duration (the decoders' C libraries
    write their warnings there, past Python's sys.stderr); as is when it cannot be moved."""
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError, AttributeError):
        yield
        return
    try:
        with tempfile.TemporaryFile() as scratch:
            os.dup2(scratch.fileno(), 2)
            try:
                yield
            finally:
                os.dup2(saved, 2)
    finally:
        os.close(saved)


def _read_image(cv2: Any, path: Path) -> tuple[Any, str]:
    """(grayscale image or None, the reason it is not loaded): refused by its header's
    dimensions beyond :data:`MAX_IMAGE_PIXELS` before decoding; the decoder's warnings (OpenCV's,
    libjpeg's) captured and dropped: planecam's own line says what failed."""
    if not path.is_file():  # before opening: a named pipe would block
        return None, "no such file" if not path.exists() else "is not a regular file"
    try:
        dims = image_dimensions(path)
    except OSError as e:
        return None, f"could not be read ({e.strerror or e})"
    if dims is not None and dims[0] * dims[1] > MAX_IMAGE_PIXELS:
        return None, (
            f"is {dims[0]}x{dims[1]} pixels by its header, more than the {MAX_IMAGE_PIXELS:,} "
            "pixels planecam decodes; not loaded"
        )
    with _quiet_stderr():
        try:
            img = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        except cv2.error:
            img = None
    if img is None:
        return None, "could not be read as an image"
    return img, ""


class _Progress:
    def __init__(self, total: int, stream: TextIO | None) -> None:
        self.total, self.stream, self.done = total, stream, 0

    def step(self, label: str) -> None:
        self.done += 1
        if self.stream is None:
            return
        width = 30
        filled = int(width * self.done / max(self.total, 1))
        bar = "#" * filled + "-" * (width - filled)
        end = "\n" if self.done == self.total else ""
        self.stream.write(f"\r[{bar}] {self.done}/{self.total} {label[:40]:<40}{end}")
        self.stream.flush()


def _find(cv2: Any, gray: Any, kind: str, pattern: tuple[int, int], method: str) -> F64 | None:
    if kind == "chessboard":
        if method in ("sb", "auto"):
            flags = cv2.CALIB_CB_NORMALIZE_IMAGE | cv2.CALIB_CB_EXHAUSTIVE | cv2.CALIB_CB_ACCURACY
            ok, corners = cv2.findChessboardCornersSB(gray, pattern, flags=flags)
            if ok:
                return np.asarray(corners, dtype=np.float64).reshape(-1, 2)
            if method == "sb":
                return None
        flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
        ok, corners = cv2.findChessboardCorners(gray, pattern, flags=flags)
        if not ok:
            return None
        criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 1e-3)
        corners = cv2.cornerSubPix(gray, corners, (3, 3), (-1, -1), criteria)
        return np.asarray(corners, dtype=np.float64).reshape(-1, 2)
    flags = cv2.CALIB_CB_ASYMMETRIC_GRID if kind == "circles" else cv2.CALIB_CB_SYMMETRIC_GRID
    ok, centres = cv2.findCirclesGrid(gray, pattern, flags=flags)
    if not ok:
        return None
    return np.asarray(centres, dtype=np.float64).reshape(-1, 2)


def detect(
    images: str | Path | Sequence[str | Path],
    pattern: tuple[int, int] | str,
    *,
    kind: str = "chessboard",
    square: float = 1.0,
    method: str = "auto",
    progress: bool | TextIO = False,
) -> Detections:
    """Finds a chessboard (``pattern`` = inner corners, COLSxROWS) or a circle grid in every
    photo of ``images`` (a folder, a glob, a file or a list). ``method`` for chessboards:
    ``"auto"`` (sector-based, then classic), ``"sb"`` or ``"classic"``. ``progress=True`` draws
    a progress bar on stderr (or pass a stream)."""
    cv2 = _cv2()
    if not isinstance(progress, bool) and not callable(getattr(progress, "write", None)):
        raise InvalidTypeError(
            f"progress must be True, False or a stream; got {type(progress).__name__}",
            argument="progress",
        )
    if not isinstance(images, (str, Path, Sequence)) or isinstance(images, bytes):
        raise InvalidTypeError(
            "images must be a folder, a glob, a file or a list of them; got "
            f"{type(images).__name__}",
            argument="images",
        )
    if not isinstance(method, str) or method not in ("auto", "sb", "classic"):
        raise InvalidInputError(
            f"method must be auto, sb or classic; got {method!r:.40}", argument="method"
        )
    if isinstance(pattern, str):
        pattern = parse_pattern(pattern)
    object_points = board_points(pattern, square, kind)  # checks pattern and square first
    pattern = (int(pattern[0]), int(pattern[1]))
    paths = image_paths(images if isinstance(images, (str, Path)) else list(images))
    if not paths:
        raise InvalidInputError(f"no images found in {images!r}", argument="images")
    stream: TextIO | None = (
        (sys.stderr if progress is True else progress) if progress is not False else None
    )
    bar = _Progress(len(paths), stream)
    found: dict[str, F64] = {}
    failed: list[tuple[str, str]] = []
    size: tuple[int, int] | None = None
    for p in paths:
        name = p.name if p.name not in found else str(p)
        img, why = _read_image(cv2, p)
        if img is None:
            failed.append((name, why))
        elif size is not None and (img.shape[1], img.shape[0]) != size:
            failed.append(
                (
                    name,
                    f"is {img.shape[1]}x{img.shape[0]}, not {size[0]}x{size[1]} like the "
                    "first photo (one calibration is for one camera and one image size)",
                )
            )
        else:
            pts = _find(cv2, img, kind, pattern, method)
            if pts is None:
                failed.append((name, f"no {pattern[0]}x{pattern[1]} {kind} found"))
            else:
                size = size or (int(img.shape[1]), int(img.shape[0]))
                found[name] = pts
        bar.step(name)
    return Detections(
        object_points=object_points,
        image_points=found,
        image_size=size,
        failed=failed,
        kind=kind,
        pattern=pattern,
        square=square,
    )


def read_corners_json(path: str | Path) -> tuple[list[str], list[F64], list[F64], Any]:
    """The views of a multi-view corners file (the layout of ``tests/data/corners.json``):
    names, object points and image points per view, and the image size (or None).

    A view may carry its own ``object_points`` (a partial board); otherwise the file's
    top-level ``object_points`` are used. Read by the rules and limits of ``planecam solve``'s
    reader (:mod:`planecam.io`: a regular file of at most 16 MiB, UTF-8, a bounded depth, no
    key given twice, every value of its JSON type); ``image_size`` (of a view, or
    of the file) is two positive numbers, or null when unknown."""
    from .io import load_json, pair, points

    if isinstance(path, bool) or not isinstance(path, (str, Path)):
        raise InvalidTypeError(
            f"path must be a file name (str or Path); got {type(path).__name__}", "path"
        )
    source = str(path)
    data = load_json(Path(path))
    views = data.get("views") if isinstance(data, dict) else None
    if not isinstance(views, dict) or not views:
        raise InvalidInputError(
            f"{source}: expected an object with 'views': {{name: {{'image_points': ...}}}}",
            argument="views",
        )

    def size_of(value: Any, where: str) -> tuple[float, float] | None:
        if value is None:
            return None
        w, h = pair(value, "image_size", source, where)
        if not (0 < w < math.inf and 0 < h < math.inf):
            raise InvalidInputError(
                f"{source}: {where} must be two positive numbers [width, height]; got "
                f"[{w:g}, {h:g}]",
                argument="image_size",
            )
        return (w, h)

    shared_raw = data.get("object_points")
    shared = points(shared_raw, "object_points", source, (2, 3)) if shared_raw is not None else None
    default_size = size_of(data.get("image_size"), "'image_size'")
    names, objs, imgs = [], [], []
    size = None
    for name, v in views.items():
        at = f"views[{json.dumps(name)}]"
        if not isinstance(v, dict) or "image_points" not in v:
            raise InvalidInputError(
                f"{source}: {at} must be an object with 'image_points'", argument="views"
            )
        if v.get("object_points") is not None:
            obj = points(v["object_points"], "object_points", source, (2, 3), f"{at}.object_points")
        elif shared is not None:
            obj = shared
        else:
            raise InvalidInputError(
                f"{source}: {at} has no 'object_points' and the file none shared",
                argument="object_points",
            )
        names.append(str(name))
        objs.append(obj)
        imgs.append(points(v["image_points"], "image_points", source, (2,), f"{at}.image_points"))
        vs = size_of(v.get("image_size"), f"{at}.image_size") or default_size
        if vs is not None:
            if size is not None and vs != size:
                raise InvalidInputError(
                    f"{source}: {at} has image_size {vs}, others {size}: one "
                    "calibration is for one image size",
                    argument="image_size",
                )
            size = vs
    return names, objs, imgs, size
