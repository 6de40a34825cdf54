"""``planecam calibrate``: one camera from several photos of a plane (or their corners)."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

from .._calibrate import INTRINSIC_NAMES, MODELS, Calibration, calibrate, write_opencv_yaml
from .._errors import InvalidInputError
from ..crossval import MAX_SPLITS
from ._common import (
    EXIT_INPUT,
    add_image_size,
    add_json,
    add_principal_point,
    alpha_option,
    bounded_int,
    plus_minus,
    write_output,
)


def format_calibration(c: Calibration, names: list[str], n_points: int) -> str:
    s = c.std
    cx, cy = c.principal_point
    used = [i for i in range(len(c.view_rms)) if math.isfinite(float(c.view_rms[i]))]
    lines = [
        f"calibration of {len(used)} views ({n_points} points), model {c.model}, "
        f"{c.iterations} iterations from the {c.start.get('method', '?')} start",
        f"  f                 {plus_minus(c.f, '.3f', s['f'])} px",
        f"  alpha (fy/fx)     {plus_minus(c.alpha, '.6f', s['alpha'])}",
        f"  fx, fy            {c.fx:.3f}, {c.fy:.3f} px",
        f"  principal point   ({plus_minus(cx, '.3f', s['cx'])}, "
        f"{plus_minus(cy, '.3f', s['cy'])}) px",
        "  distortion        "
        + ", ".join(
            f"{n} {plus_minus(float(v), '.5f', s[n])}" for n, v in zip(INTRINSIC_NAMES[4:], c.dist)
        ),
        f"  RMS               {c.rms:.4f} px (noise estimate {c.sigma:.4f} px per coordinate, "
        f"{c.dof} degrees of freedom)",
        f"  std               {c.uncertainty}: "
        + {
            "larger": "per parameter the larger of white-noise propagation and the "
            "jackknife over views",
            "noise": "white pixel noise propagated",
            "jackknife": "jackknife over views",
        }.get(c.uncertainty, ""),
        "  per-view RMS (worst first):",
    ]
    order = sorted(used, key=lambda i: -float(c.view_rms[i]))
    for i in order:
        mark = "  flagged" if i in c.flagged_views else ""
        mark += "  (left out)" if c.rejected and i in c.flagged_views else ""
        lines.append(f"    {names[i]:<24} {float(c.view_rms[i]):.4f} px{mark}")
    if c.flagged_points:
        pts = ", ".join(f"{names[v]}[{p}]" for v, p in c.flagged_points[:12])
        more = f" and {len(c.flagged_points) - 12} more" if len(c.flagged_points) > 12 else ""
        verb = "left out" if c.rejected else "flagged"
        lines.append(f"  corners {verb}: {pts}{more}")
    if c.flagged_views and not c.rejected:
        lines.append(
            "  flagged views: "
            + ", ".join(names[i] for i in c.flagged_views)
            + " (rerun with --reject-outliers to leave them out)"
        )
    for i, reason in c.failed_views:
        lines.append(f"  failed view {names[i]}: {reason}")
    lines.extend(f"  warning: {w}" for w in c.warnings)
    return "\n".join(lines)


def _load(args: argparse.Namespace) -> tuple[list[str], list[Any], list[Any], Any, list[str]]:
    """(names, object points, image points, image size, notes on photos that failed)."""
    from ..detect import board_points, parse_pattern, read_corners_json

    path = Path(args.input)
    is_json = path.suffix.lower() == ".json"
    if is_json:
        if args.chessboard or args.circles:
            raise InvalidInputError(
                f"{path} is a corners file: --chessboard and --circles apply to photos"
            )
        names, objs, imgs, size = read_corners_json(path)
        return names, objs, imgs, size, []
    if bool(args.chessboard) == bool(args.circles):
        raise InvalidInputError(
            "photos need the pattern: --chessboard COLSxROWS (inner corners) or --circles "
            "COLSxROWS (asymmetric grid), and --square SIZE; or give a corners JSON file",
            argument="pattern",
        )
    kind = "chessboard" if args.chessboard else "circles"
    pattern = parse_pattern(args.chessboard or args.circles)  # bounded before any work
    board_points(pattern, args.square, kind)
    if not any(ch in args.input for ch in "*?[") and not path.exists():
        raise InvalidInputError(f"{path}: no such file or folder", argument="input")
    from ..detect import detect

    kind = "chessboard" if args.chessboard else "circles"
    d = detect(
        args.input,
        pattern,
        kind=kind,
        square=args.square,
        method=args.detector,
        progress=(not args.no_progress) and sys.stderr.isatty(),
    )
    notes = [f"{n}: {r}" for n, r in d.failed]
    if not d.image_points:
        raise InvalidInputError(
            f"the {kind} {d.pattern[0]}x{d.pattern[1]} was found in none of the "
            f"{len(d.failed)} photos; check the pattern size (inner corners for a chessboard)"
            + (f"; first: {notes[0]}" if notes else ""),
            argument="pattern",
        )
    if args.out:
        out = Path(args.out)
        write_output(out, lambda p: p.mkdir(parents=True, exist_ok=True))
        corners = json.dumps(d.to_corners_json(), allow_nan=False)
        write_output(out / "corners.json", lambda p: p.write_text(corners))
    obj, imgs = d.views()
    return d.names, [obj] * len(imgs), imgs, d.image_size, notes


def run(args: argparse.Namespace) -> int:
    try:
        names, objs, imgs, size, notes = _load(args)
    except ModuleNotFoundError as e:
        print(f"planecam: {e}", file=sys.stderr)
        return EXIT_INPUT
    if args.image_size:
        size = (args.image_size[0], args.image_size[1])
    if size is None:
        raise InvalidInputError(
            "the image size is unknown: pass --image-size W H (or put image_size in the file)",
            argument="image_size",
        )
    views = list(zip(objs, imgs))
    kwargs: dict[str, Any] = {
        "model": args.model,
        "principal_point": tuple(args.principal_point) if args.principal_point else None,
        "alpha": alpha_option(args.alpha),
        "alpha_sigma": args.alpha_sigma,
        "fix_alpha": args.fix_alpha,
        "uncertainty": args.uncertainty,
        "reject_outliers": args.reject_outliers,
    }
    c = calibrate(views, size, names=names, **kwargs)
    n_points = int(sum(len(q) for q in imgs))
    out: dict[str, Any] = c.to_dict()
    out["not_detected"] = notes
    cv_text = ""
    if args.cross_validate:
        from ..crossval import cross_validate

        sizes = [s for s in (3, 5, 8) if 2 * s <= len(views)]
        if not sizes:
            raise InvalidInputError(
                f"--cross-validate needs at least 6 views (two disjoint sets of 3); got "
                f"{len(views)}"
            )
        cv = cross_validate(views, size, sizes=sizes, splits=args.cross_validate, **kwargs)
        out["cross_validation"] = cv.summary()
        cv_text = (
            "cross-validation (disjoint random halves; honest std give |z| <= 2 in about 95 % "
            "of the splits):\n" + cv.table()
        )
    if args.out:
        d = Path(args.out)
        write_output(d, lambda p: p.mkdir(parents=True, exist_ok=True))
        text = json.dumps(out, indent=2, allow_nan=False)
        write_output(d / "calibration.json", lambda p: p.write_text(text))
        write_output(d / "calibration.yaml", lambda p: write_opencv_yaml(c, p))
        try:
            line = c.colmap()
        except InvalidInputError:
            line = None
        if line is not None:
            header = "# COLMAP camera list: CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
            write_output(d / "cameras.txt", lambda p: p.write_text(header + line + "\n"))
        from .._report import report_figure

        write_output(d / "report.png", lambda p: report_figure(c, imgs, p, names=names))
    if args.json:
        print(json.dumps(out, indent=2, allow_nan=False))
    else:
        print(format_calibration(c, names, n_points))
        for n in notes:
            print(f"  not detected: {n}")
        if cv_text:
            print(cv_text)
        if args.out:
            print(
                f"wrote {args.out}/calibration.json, calibration.yaml (OpenCV FileStorage), "
                "cameras.txt (COLMAP), report.png"
            )
    return 0


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "calibrate",
        help="calibrate one camera from several photos of a plane (or their corners)",
        description="Calibrate one camera. INPUT is a corners JSON file (the layout of "
        "tests/data/corners.json) or photos: a folder, a glob or a file, with --chessboard or "
        '--circles (finding the pattern needs OpenCV: pip install "planecam[detect]").',
    )
    p.add_argument("input", metavar="INPUT", help="corners JSON, or a folder / glob of photos")
    p.add_argument(
        "--chessboard",
        metavar="COLSxROWS",
        help="chessboard, inner corners (at most 10 000 points)",
    )
    p.add_argument(
        "--circles", metavar="COLSxROWS", help="asymmetric circle grid (at most 10 000 points)"
    )
    p.add_argument(
        "--square",
        type=float,
        default=1.0,
        metavar="SIZE",
        help="square size (circle grids: half the spacing in a row), object units "
        "(default %(default)s)",
    )
    p.add_argument(
        "--detector",
        default="auto",
        choices=("auto", "sb", "classic"),
        help="chessboard detector: sector-based, classic + cornerSubPix, or auto (sb, then "
        "classic) (default %(default)s)",
    )
    p.add_argument(
        "--model",
        default="k1k2p1p2",
        choices=list(MODELS),
        help="distortion model (default %(default)s)",
    )
    add_principal_point(p, "keep the principal point fixed at this value")
    p.add_argument(
        "--alpha",
        metavar="MODE",
        help="alpha = fy/fx: free (default, as cv2.calibrateCamera), prior (square pixels under "
        "a log-normal prior of median 1) or a number (fixed)",
    )
    p.add_argument(
        "--alpha-sigma", type=float, metavar="S", help="std of ln alpha under --alpha prior"
    )
    p.add_argument(
        "--fix-alpha", type=float, metavar="A", help="keep alpha = fy/fx fixed (as --alpha A)"
    )
    add_image_size(p, "image size (overrides the file)")
    p.add_argument(
        "--uncertainty",
        default="larger",
        choices=("larger", "noise", "jackknife"),
        help="which uncertainty std reports (default %(default)s)",
    )
    p.add_argument(
        "--reject-outliers",
        action="store_true",
        help="leave out the flagged views and corners and solve again",
    )
    p.add_argument(
        "--cross-validate",
        type=bounded_int(0, MAX_SPLITS),
        default=0,
        metavar="N",
        help=f"also check the std by N random disjoint splits per set size (0 to {MAX_SPLITS})",
    )
    p.add_argument(
        "--out",
        metavar="DIR",
        help="write calibration.json, calibration.yaml, cameras.txt and report.png there",
    )
    add_json(p)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)
