"""``planecam pitch``: cameras of sports frames from annotations of the field's lines, circles
and goals (SoccerNet's JSON format), written as SoccerNet camera JSONs and a CSV.

The frames are read and solved in chunks of :data:`CHUNK` files, each chunk through one
:func:`planecam.pitch.solve_frames` call (``planecam.estimate_batch``: all cores, the GIL
released), with the same results as :func:`planecam.pitch.solve_frame` frame by frame; a frame
that fails is listed with its reason and the run goes on. Exit codes as the other commands: 0
when at least one frame was solved, 2 (bad input) when the input is unusable or every frame
failed.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from .._errors import InvalidInputError, PlanecamError
from ..pitch import (
    FrameSolution,
    PitchCamera,
    PitchObservations,
    PitchWarning,
    Template,
    basketball_court,
    pan_tilt_roll,
    read_soccernet_annotation,
    soccer_pitch,
    soccernet_camera,
    solve_frames,
    tennis_court,
)
from ..pitch._soccernet import project_polylines, sample_polylines
from ._common import EXIT_INPUT, add_image_size

TEMPLATES: dict[str, Callable[[], Template]] = {
    "soccer": soccer_pitch,
    "basketball": basketball_court,
    "tennis": tennis_court,
}
IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png")
CSV_COLUMNS = [
    "frame", "status", "f", "f_std", "fx", "fy", "cx", "cy", "k1", "pan_degrees",
    "tilt_degrees", "roll_degrees", "x", "y", "z", "error",
]  # fmt: skip

Solver = Callable[[PitchObservations], FrameSolution]

CHUNK = 512
"""Annotation files read and solved together (one ``estimate_batch`` call): enough frames to
keep every core busy, few enough that the progress bar moves and memory stays small."""


def load_template(name: str) -> Template:
    """A template by name (soccer, basketball, tennis) or from a JSON file
    (:meth:`planecam.pitch.Template.from_dict`)."""
    if name in TEMPLATES:
        return TEMPLATES[name]()
    path = Path(name)
    if path.suffix == ".json" and path.is_file():
        return Template.from_dict(json.loads(path.read_text(encoding="utf-8")))
    raise InvalidInputError(
        f"--template must be one of {', '.join(TEMPLATES)} or a template JSON file, got {name!r}",
        "template",
    )


def annotation_files(source: Path) -> list[Path]:
    """The annotation files: the file itself, or a folder's *.json sorted by name."""
    if source.is_dir():
        files = sorted(p for p in source.glob("*.json") if p.is_file())
        if not files:
            raise InvalidInputError(f"no *.json annotation files in {source}", "input")
        return files
    if source.is_file():
        return [source]
    raise InvalidInputError(f"{source} is neither an annotation file nor a folder", "input")


def camera_row(stem: str, solution: FrameSolution | None, error: str = "") -> dict[str, Any]:
    """A CSV row of one frame."""
    row: dict[str, Any] = dict.fromkeys(CSV_COLUMNS, "")
    row["frame"] = stem
    if solution is None:
        row["status"], row["error"] = "failed", error
        return row
    cam = solution.camera
    pan, tilt, roll = (math.degrees(a) for a in pan_tilt_roll(cam.R))
    centre = cam.centre
    row.update(
        status="ok",
        f=f"{cam.K[0, 0]:.6g}",
        f_std="" if math.isnan(solution.f_std) else f"{solution.f_std:.3g}",
        fx=f"{cam.K[0, 0]:.6g}",
        fy=f"{cam.K[1, 1]:.6g}",
        cx=f"{cam.K[0, 2]:.6g}",
        cy=f"{cam.K[1, 2]:.6g}",
        k1=f"{cam.dist[0]:.6g}" if len(cam.dist) else "0",
        pan_degrees=f"{pan:.6g}",
        tilt_degrees=f"{tilt:.6g}",
        roll_degrees=f"{roll:.6g}",
        x=f"{centre[0]:.6g}",
        y=f"{centre[1]:.6g}",
        z=f"{centre[2]:.6g}",
    )
    return row


def _number(v: float) -> str:
    """A float as ``json.dumps`` writes it."""
    if v != v:
        return "NaN"
    if v in (math.inf, -math.inf):
        return "Infinity" if v > 0 else "-Infinity"
    return float.__repr__(v)


def camera_json(camera: dict[str, Any]) -> str:
    """``json.dumps(camera, indent=4)``, the same text, for a dict of floats and lists of
    floats (a SoccerNet camera) written without the pure-Python encoder that ``indent`` takes
    (five times faster); anything else goes to ``json.dumps``."""
    items = []
    for key, value in camera.items():
        if type(value) is float:
            body = _number(value)
        elif type(value) is list and all(type(v) is float for v in value):
            inner = ",\n".join("        " + _number(v) for v in value)
            body = f"[\n{inner}\n    ]" if value else "[]"
        else:
            return json.dumps(camera, indent=4)
        items.append(f"    {json.dumps(key)}: {body}")
    return "{\n" + ",\n".join(items) + "\n}" if items else "{}"


def _cv2() -> Any:
    try:
        import cv2
    except ImportError:
        raise InvalidInputError(
            "--images draws with OpenCV, which is not installed: pip install 'planecam[detect]'",
            "images",
        ) from None
    return cv2


def write_overlay(image_path: Path, camera: PitchCamera, pitch: Template, out_path: Path) -> None:
    """The `pitch` drawn with `camera` (in pixels of the camera's image size) over the image,
    written to `out_path` (OpenCV, the ``detect`` extra)."""
    cv2 = _cv2()
    image = cv2.imread(str(image_path))
    if image is None:
        raise InvalidInputError(f"cannot read the image {image_path}", "images")
    h, w = image.shape[:2]
    cw, ch = camera.image_size
    K = np.diag([(w - 1) / (cw - 1), (h - 1) / (ch - 1), 1.0]) @ camera.K
    d = np.zeros(12)
    d[: len(camera.dist)] = camera.dist
    polylines = project_polylines(
        K, camera.R, camera.t, d, (w, h), sample_polylines(pitch, 0.2, 0.2)
    )
    for poly in polylines.values():
        pts = np.round(poly).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(image, [pts], False, (0, 255, 255), 2, cv2.LINE_AA)
    if not cv2.imwrite(str(out_path), image):
        raise InvalidInputError(f"cannot write {out_path}", "out")


def _find_image(folder: Path, stem: str) -> Path | None:
    for suffix in IMAGE_SUFFIXES:
        for candidate in (folder / f"{stem}{suffix}", folder / f"{stem}{suffix.upper()}"):
            if candidate.is_file():
                return candidate
    return None


def _progress(stream: TextIO, i: int, n: int) -> None:
    width = 30
    done = width * i // n
    stream.write(f"\r[{'#' * done}{'.' * (width - done)}] {i}/{n}")
    if i == n:
        stream.write("\n")
    stream.flush()


def _read(
    path: Path, image_size: tuple[int, int], pitch: Template
) -> tuple[PitchObservations | Exception, list[str]]:
    """One annotation file as observations (or the error reading it) and its warnings."""
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", PitchWarning)
            obs: PitchObservations | Exception = read_soccernet_annotation(path, image_size, pitch)
    except (PlanecamError, OSError) as e:
        obs = e
    return obs, [str(w.message) for w in caught]


def _solve(
    observations: list[PitchObservations], solver: Solver | None
) -> list[FrameSolution | Exception]:
    """The chunk's frames solved: by `solver` frame by frame, or (None) all together."""
    if solver is None:
        return list(solve_frames(observations))
    out: list[FrameSolution | Exception] = []
    for obs in observations:
        try:
            out.append(solver(obs))
        except (PlanecamError, OSError) as e:
            out.append(e)
    return out


class _Writer:
    """What ``run_frames`` prints and writes, frame after frame in the files' order."""

    def __init__(
        self,
        out: Path | None,
        images: Path | None,
        pitch: Template,
        stdout: TextIO,
        stderr: TextIO,
        progress: bool,
        total: int,
    ) -> None:
        self.out, self.images, self.pitch = out, images, pitch
        self.stdout, self.stderr = stdout, stderr
        self.progress, self.total, self.done = progress, total, 0
        self.rows: list[dict[str, Any]] = []
        self.failed: list[tuple[str, str]] = []

    def chunk(
        self,
        part: Sequence[Path],
        read: list[tuple[PitchObservations | Exception, list[str]]],
        solving: Future[list[FrameSolution | Exception]],
    ) -> None:
        """The frames of one chunk: `read` per file, `solving` the solutions of those read."""
        solved = iter(solving.result())
        for path, (obs, caught) in zip(part, read):
            for message in caught:
                print(f"planecam: {path.name}: {message}", file=self.stderr)
            outcome = next(solved) if isinstance(obs, PitchObservations) else obs
            self.frame(path, outcome)
            self.done += 1
            if self.progress:
                _progress(self.stderr, self.done, self.total)

    def frame(self, path: Path, outcome: FrameSolution | Exception) -> None:
        stem = path.stem
        if isinstance(outcome, Exception):
            reason = f"{type(outcome).__name__}: {outcome}"
            self.failed.append((path.name, reason))
            self.rows.append(camera_row(stem, None, reason))
            return
        self.rows.append(camera_row(stem, outcome))
        cam = outcome.camera
        f_std = "" if math.isnan(outcome.f_std) else f" ± {outcome.f_std:.2g}"
        print(f"{path.name}: f = {cam.K[0, 0]:.1f}{f_std} px", file=self.stdout)
        if self.out is None:
            return
        js = soccernet_camera(cam.K, cam.R, cam.t, cam.dist, cam.image_size)
        (self.out / f"camera_{stem}.json").write_text(camera_json(js) + "\n")
        if self.images is not None:
            image = _find_image(self.images, stem)
            if image is None:
                print(f"planecam: {path.name}: no image {stem}.jpg/.png", file=self.stderr)
            else:
                write_overlay(image, cam, self.pitch, self.out / f"overlay_{stem}.png")


def run_frames(
    files: Sequence[Path],
    image_size: tuple[int, int],
    pitch: Template,
    out: Path | None,
    images: Path | None,
    solver: Solver | None = None,
    progress: bool = False,
    stdout: TextIO | None = None,
    stderr: TextIO | None = None,
    chunk: int = CHUNK,
) -> int:
    """Solve every annotation file, print one line per frame, write the cameras under `out`
    (``camera_<stem>.json`` as SoccerNet's, ``cameras.csv``) and the overlays
    (``overlay_<stem>.png``) when `images` is given; the exit code. The files are read and
    solved `chunk` at a time, by :func:`planecam.pitch.solve_frames` (or by `solver`, one
    frame at a time, when given); what is printed and written does not depend on `chunk`."""
    stdout = stdout or sys.stdout
    stderr = stderr or sys.stderr
    if images is not None:
        _cv2()  # fail before any work
        if out is None:
            raise InvalidInputError("--images writes overlays: give --out DIR too", "images")
        if not images.is_dir():
            raise InvalidInputError(f"--images {images} is not a folder", "images")
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    w = _Writer(out, images, pitch, stdout, stderr, progress, len(files))
    step = max(1, chunk)
    # Chunk k is solved in the background (estimate_batch releases the GIL) while this thread
    # reads chunk k + 1 and then writes chunk k - 1: the reading and writing, which need the
    # GIL, overlap the solving.
    with ThreadPoolExecutor(max_workers=1) as pool:
        pending: tuple[Sequence[Path], list[Any], Future[list[Any]]] | None = None
        for first in range(0, len(files), step):
            part = files[first : first + step]
            read = [_read(path, image_size, pitch) for path in part]
            todo = [o for o, _ in read if isinstance(o, PitchObservations)]
            solving = pool.submit(_solve, todo, solver)
            if pending is not None:
                w.chunk(*pending)
            pending = (part, read, solving)
        if pending is not None:
            w.chunk(*pending)
    rows, failed = w.rows, w.failed
    if out is not None:
        with open(out / "cameras.csv", "w", newline="", encoding="utf-8") as f:
            writer = csv.DictWriter(f, fieldnames=CSV_COLUMNS)
            writer.writeheader()
            writer.writerows(rows)
    if failed:
        print(f"planecam: {len(failed)} of {len(files)} frames failed:", file=stderr)
        for name, reason in failed:
            print(f"  {name}: {reason}", file=stderr)
    if len(failed) == len(files):
        print("planecam: no frame solved", file=stderr)
        return EXIT_INPUT
    return 0


def run(args: argparse.Namespace) -> int:
    pitch = load_template(args.template)
    files = annotation_files(Path(args.input))
    size = (960, 540)
    if args.image_size is not None:
        w, h = args.image_size
        if w != int(w) or h != int(h) or w < 2 or h < 2:
            raise InvalidInputError(
                f"--image-size must be two integers >= 2, got {w:g} {h:g}", "image_size"
            )
        size = (int(w), int(h))
    return run_frames(
        files,
        size,
        pitch,
        Path(args.out) if args.out else None,
        Path(args.images) if args.images else None,
        progress=(not args.no_progress) and len(files) > 1 and sys.stderr.isatty(),
    )


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "pitch",
        help="cameras of sports frames from annotated field lines (SoccerNet's JSON)",
        description="Solve each frame of a SoccerNet-style annotation (named lines, circles and "
        "goal elements, normalised image coordinates) for the camera. ANNOTATION is one JSON "
        "file or a folder of them (all *.json, sorted). Frames that fail are listed, not fatal.",
    )
    p.add_argument("input", metavar="ANNOTATION", help="annotation JSON file or folder")
    p.add_argument(
        "--template",
        default="soccer",
        metavar="NAME",
        help="soccer (default, SoccerNet's names), basketball, tennis, or a template JSON file",
    )
    add_image_size(p, "the annotated images' size in pixels (default 960 540, SoccerNet's)")
    p.add_argument(
        "--images",
        metavar="DIR",
        help="the frames' images (<stem>.jpg or .png): draw the template back on each into "
        "--out (needs OpenCV: pip install 'planecam[detect]')",
    )
    p.add_argument(
        "--out",
        metavar="DIR",
        help="write camera_<stem>.json (SoccerNet's camera format, at 960 x 540) and cameras.csv",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.set_defaults(func=run)
