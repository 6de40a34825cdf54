"""Calibration targets found in photos, with OpenCV (the optional ``detect`` extra:
``pip install "planecam[detect]"``).

- Chessboards: ``cv2.findChessboardCornersSB`` (the sector-based detector, sub-pixel by
  itself), or ``cv2.findChessboardCorners`` then ``cv2.cornerSubPix`` (``method="classic"``,
  the detector the shipped ``corners.json`` was made with); by default the first, with the
  second as a fall-back on photos where it finds nothing.
- Circle grids: ``cv2.findCirclesGrid``, asymmetric (``kind="circles"``) or symmetric
  (``kind="symmetric_circles"``).

Photos where the pattern is not found, that do not load, or whose size differs from the first
photo's are listed in ``Detections.failed`` with the reason; they do not stop the others.
"""

from __future__ import annotations

import glob
import json
import sys
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import numpy.typing as npt

from ._errors import InvalidInputError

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
    return cv2


def parse_pattern(text: str) -> tuple[int, int]:
    """``"COLSxROWS"`` (for example ``"6x5"``) -> (cols, rows)."""
    parts = text.lower().replace("*", "x").split("x")
    try:
        cols, rows = (int(p) for p in parts)
    except ValueError:
        raise InvalidInputError(
            f"pattern size must be COLSxROWS, for example 6x5 (inner corners of a chessboard, "
            f"circles of a grid); got {text!r}",
            argument="pattern",
        ) from None
    if cols < 2 or rows < 2 or cols * rows < 4:
        raise InvalidInputError(
            f"pattern size must have at least 2 columns, 2 rows and 4 points; got {text!r}",
            argument="pattern",
        )
    return cols, rows


def board_points(pattern: tuple[int, int], square: float = 1.0, kind: str = "chessboard") -> F64:
    """Plane coordinates of the pattern's points in the order OpenCV's detectors return them:
    row by row, ``(col, row) * square`` for a chessboard or a symmetric grid, and
    ``((2 col + row % 2) * square, row * square)`` for an asymmetric circle grid (OpenCV's
    calibration sample: ``square`` is half the distance between neighbours in a row)."""
    cols, rows = pattern
    if not (square > 0 and np.isfinite(square)):
        raise InvalidInputError(
            f"square must be a positive number; got {square}", argument="square"
        )
    if kind == "circles":
        pts = [((2 * c + r % 2) * square, r * square) for r in range(rows) for c in range(cols)]
    else:
        pts = [(c * square, r * square) for r in range(rows) for c in range(cols)]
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
    if kind not in KINDS:
        raise InvalidInputError(f"kind must be one of {', '.join(KINDS)}; got {kind!r}", "kind")
    if method not in ("auto", "sb", "classic"):
        raise InvalidInputError(
            f"method must be auto, sb or classic; got {method!r}", argument="method"
        )
    if isinstance(pattern, str):
        pattern = parse_pattern(pattern)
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
        img = cv2.imread(str(p), cv2.IMREAD_GRAYSCALE)
        if img is None:
            failed.append((name, "could not be read as an image"))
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
        object_points=board_points(pattern, square, kind),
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
    top-level ``object_points`` are used."""
    source = str(path)
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise InvalidInputError(f"{source}: cannot read it as JSON ({e})") from None
    views = data.get("views") if isinstance(data, dict) else None
    if not isinstance(views, dict) or not views:
        raise InvalidInputError(
            f"{source}: expected an object with 'views': {{name: {{'image_points': ...}}}}",
            argument="views",
        )
    shared = data.get("object_points")
    names, objs, imgs = [], [], []
    size = None
    for name, v in views.items():
        if not isinstance(v, dict) or "image_points" not in v:
            raise InvalidInputError(f"{source}: view {name!r} has no 'image_points'", "views")
        obj = v.get("object_points", shared)
        if obj is None:
            raise InvalidInputError(
                f"{source}: view {name!r} has no 'object_points' and the file none shared",
                argument="object_points",
            )
        names.append(str(name))
        objs.append(np.asarray(obj, dtype=np.float64))
        imgs.append(np.asarray(v["image_points"], dtype=np.float64))
        vs = v.get("image_size", data.get("image_size"))
        if vs is not None:
            vs = (float(vs[0]), float(vs[1]))
            if size is not None and vs != size:
                raise InvalidInputError(
                    f"{source}: view {name!r} has image_size {vs}, others {size}: one "
                    "calibration is for one image size",
                    argument="image_size",
                )
            size = vs
    return names, objs, imgs, size
