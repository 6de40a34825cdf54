"""The ``planecam`` command line tool."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any, Union

from . import __version__
from ._errors import DegenerateError, InvalidInputError, NoRealSolutionError, PlanecamError
from ._planecam import (
    DEFAULT_DEGENERACY_TOL,
    DEFAULT_PLANARITY_TOL,
    PRINCIPAL_POINT_SIGMA_FRACTION,
    Estimate,
    RobustEstimate,
    Solution,
    estimate,
    estimate_robust,
    paper_setup,
    solve_p4p,
)
from .io import Problem, read_problem

EXIT_INTERNAL = 1
EXIT_INPUT = 2
EXIT_DEGENERATE = 3
EXIT_NO_REAL_SOLUTION = 4
EXIT_INTERRUPTED = 130


Result = Union[Solution, Estimate, RobustEstimate]


def solution_to_dict(s: Result, n_points: int) -> dict[str, Any]:
    """A JSON-ready dictionary of a solution or an estimate."""
    out: dict[str, Any] = {
        "method": "linear (Hu, Lei & Wu 2001)"
        if isinstance(s, Solution)
        else "maximum likelihood (Levenberg-Marquardt from the linear solution)",
        "n_points": n_points,
        "f": s.f,
        "alpha": s.alpha,
        "fx": s.fx,
        "fy": s.fy,
        "principal_point": list(s.principal_point),
        "K": s.K.tolist(),
        "R": s.R.tolist(),
        "rvec": s.rvec.tolist(),
        "t": s.t.tolist(),
        "reprojection_error": s.reprojection_error,
    }
    if isinstance(s, Solution):
        out["H"] = s.H.tolist()
        out["conditioning"] = s.conditioning
    else:
        out["std"] = {k: (v if math.isfinite(v) else None) for k, v in s.std.items()}
        out["covariance"] = [
            [v if math.isfinite(v) else None for v in row] for row in s.covariance.tolist()
        ]
        out["dist"] = s.dist.tolist()
        out["modes"] = s.modes
        out["pixel_sigma"] = s.pixel_sigma if math.isfinite(s.pixel_sigma) else None
        out["iterations"] = s.iterations
        out["converged"] = s.converged
        out["start"] = s.start
        out["warnings"] = list(s.warnings)
    if isinstance(s, RobustEstimate):
        out["method"] = "robust (LO-MSAC), then maximum likelihood on the inliers"
        out.update(iterations=s.refine_iterations, samples=s.iterations, n_inliers=s.n_inliers)
        out.update(inliers=s.inliers.tolist(), rejections=s.rejections)
    if s.plane_origin is not None and s.plane_axes is not None:
        out["plane_origin"] = s.plane_origin.tolist()
        out["plane_axes"] = s.plane_axes.tolist()
    return out


def _fmt_row(v: Iterable[float]) -> str:
    return "[" + ", ".join(f"{x: .6f}" for x in v) + "]"


def _pm(value: float, fmt: str, std: float | None) -> str:
    text = format(value, fmt)
    if std is None:
        return text
    if not math.isfinite(std):
        return f"{text} ± ?"
    return f"{text} ± {std:.2g}" if std > 0 else f"{text} (fixed)"


_MODE_WORDS = {"free": "estimated", "prior": "estimated under a prior", "fixed": "fixed"}


def _intrinsics_lines(s: Estimate | RobustEstimate) -> list[str]:
    """The principal point and the distortion, with std and how each was treated."""
    sd, modes = s.std, s.modes
    cx, cy = s.principal_point
    pp_mode = _MODE_WORDS[modes["cx"]]
    pp = f"({_pm(cx, '.3f', sd['cx'])}, {_pm(cy, '.3f', sd['cy'])}) px, {pp_mode}"
    names = ("k1", "k2", "p1", "p2", "k3")
    shown = [
        f"{k} = {_pm(v, '.5f', sd[k])}"
        + (" (kept at 0, its uncertainty included)" if v == 0 else "")
        for k, v in zip(names, s.dist.tolist())
        if modes[k] != "fixed"
    ]
    fixed = [k for k, v in zip(names, s.dist.tolist()) if modes[k] == "fixed"]
    values = dict(zip(names, s.dist.tolist()))
    if fixed and all(values[k] == 0 for k in fixed):
        shown.append(f"{', '.join(fixed)} fixed at 0")
    elif fixed:
        shown.append(", ".join(f"{k} = {values[k]:.6g}" for k in fixed) + " (given, fixed)")
    return [f"  principal point   {pp}", f"  distortion        {'; '.join(shown)}"]


def format_solution(s: Result, problem: Problem) -> str:
    n = len(problem.image_points)
    cx, cy = s.principal_point
    r = s.R
    sd: dict[str, float] = {} if isinstance(s, Solution) else s.std
    method = (
        "linear solver (Hu, Lei & Wu 2001)"
        if isinstance(s, Solution)
        else f"maximum likelihood, {s.iterations} iterations from the {s.start} start"
    )
    if isinstance(s, RobustEstimate):
        method = (
            f"robust: {s.n_inliers} inliers after {s.iterations} samples, maximum likelihood "
            f"on them ({s.refine_iterations} iterations)"
        )
    lines = [
        f"planecam {__version__}: {problem.name or 'input'}, {n} points, {method}",
        f"  f                 {_pm(s.f, '.3f', sd.get('f'))} px",
        f"  alpha (fy/fx)     {_pm(s.alpha, '.6f', sd.get('alpha'))}",
        f"  fx, fy            {s.fx:.3f}, {s.fy:.3f} px",
    ]
    if isinstance(s, Solution):
        lines.append(f"  principal point   ({cx:.3f}, {cy:.3f}) px (given, not estimated)")
    else:
        lines.extend(_intrinsics_lines(s))
    lines += [
        f"  R (world->camera) {_fmt_row(r[0])}",
        f"                    {_fmt_row(r[1])}",
        f"                    {_fmt_row(r[2])}",
        f"  rvec              {_fmt_row(s.rvec)} rad",
        f"  t                 {_fmt_row(s.t)} (object units)",
    ]
    if sd:
        rot = ", ".join(f"{sd[k]:.2g}" for k in ("rx", "ry", "rz"))
        tr = ", ".join(f"{sd[k]:.2g}" for k in ("tx", "ty", "tz"))
        lines.append(f"  std rotation      [{rot}] rad (about the camera axes)")
        lines.append(f"  std t             [{tr}]")
    lines.append(f"  reprojection RMS  {s.reprojection_error:.4f} px")
    if isinstance(s, Solution):
        lines.append(
            f"  conditioning      {s.conditioning:.4g} (eq. 11; 0 = plane parallel to a camera "
            "axis)"
        )
    else:
        lines.extend(f"  warning: {w}" for w in s.warnings)
    return "\n".join(lines)


def _distortion_option(text: str) -> str | list[float]:
    """--distortion: a model name, or five comma-separated coefficients."""
    if "," not in text:
        return text
    try:
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise InvalidInputError(
            "--distortion must be auto, none, k1, k1k2 or five numbers k1,k2,p1,p2,k3; "
            f"got {text!r}",
            argument="distortion",
        ) from None


def _cmd_solve(args: argparse.Namespace) -> int:
    problem = read_problem(Path(args.input), args.view)
    # The command line overrides the file. A principal point means it is known; an image size
    # alone puts it under a prior at the image centre (and tells the estimator the image).
    pp: tuple[float, float] | None = None
    size: tuple[float, float] | None = None
    if args.principal_point:
        pp = (args.principal_point[0], args.principal_point[1])
    elif args.image_size is None and problem.principal_point is not None:
        pp = problem.principal_point
    if args.image_size:
        size = (args.image_size[0], args.image_size[1])
    elif problem.image_size is not None:
        size = problem.image_size
    if pp is None and size is None:
        raise InvalidInputError(
            "the principal point is unknown: pass --principal-point CX CY, or --image-size W H "
            "to estimate it from the image centre (or put principal_point or image_size in the "
            "JSON file)",
            argument="principal_point",
        )
    points = (problem.object_points, problem.image_points)
    tols = {"degeneracy_tol": args.degeneracy_tol, "planarity_tol": args.planarity_tol}
    s: Result
    if args.linear:
        if (
            any(
                v is not None
                for v in (args.fix_alpha, args.sigma, args.distortion, args.principal_point_sigma)
            )
            or args.robust
        ):
            raise InvalidInputError(
                "--fix-alpha, --sigma, --distortion, --principal-point-sigma and --robust apply "
                "to the refined estimate: drop --linear"
            )
        s = solve_p4p(*points, principal_point=pp, image_size=None if pp else size, **tols)
    elif args.robust:
        s = estimate_robust(
            *points,
            principal_point=pp,
            image_size=None if pp else size,
            threshold=args.threshold,
            fix_alpha=args.fix_alpha,
            sigma=args.sigma,
            **tols,
        )
    else:
        s = estimate(
            *points,
            principal_point=pp,
            image_size=size,
            principal_point_sigma=args.principal_point_sigma,
            distortion=None if args.distortion is None else _distortion_option(args.distortion),
            fix_alpha=args.fix_alpha,
            sigma=args.sigma,
            **tols,
        )
    if args.json:
        print(json.dumps(solution_to_dict(s, len(problem.image_points)), indent=2))
    else:
        print(format_solution(s, problem))
    return 0


def _cmd_experiment(args: argparse.Namespace) -> int:
    from . import experiment

    # The bar appears once the run has taken 2 s (and only on a terminal).
    progress = experiment.ProgressBar(sys.stderr) if sys.stderr.isatty() else None
    result = experiment.run(
        trials=args.trials,
        seed=args.seed,
        points=args.points,
        noise=args.noise,
        method=args.method,
        progress=progress,
    )
    try:
        paths = experiment.write(result, args.out)
    except OSError as e:
        print(f"planecam: cannot write the results: {e}", file=sys.stderr)
        return EXIT_INPUT
    print(experiment.format_table(result))
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0


def _add_experiment_parser(sub: Any) -> None:
    setup = paper_setup()
    exp = sub.add_parser(
        "experiment",
        help="run the paper's simulation experiment (section 5) and write JSON, CSV and a figure",
        description="The simulation of Hu, Lei & Wu (2001), section 5: f = 1000, alpha = 0.8, "
        "a 512 x 512 image, per trial a random plane with 100 points and a random camera, 4 of "
        "the points inside the image; uniform noise of amplitude 0, 0.05, ..., 1.0 px on each "
        "coordinate, the same scenes at every level. Writes DIR/experiment.json, "
        "DIR/experiment.csv and DIR/experiment.png and prints a table.",
    )
    exp.add_argument(
        "--trials",
        type=int,
        default=setup["trials"],
        metavar="N",
        help="trials per noise level (default %(default)s)",
    )
    exp.add_argument(
        "--seed", type=int, default=0, metavar="S", help="random seed (default %(default)s)"
    )
    exp.add_argument(
        "--out",
        default="results",
        metavar="DIR",
        help="output directory, created if needed (default %(default)s)",
    )
    exp.add_argument(
        "--points",
        type=int,
        default=setup["points_per_trial"],
        metavar="N",
        help="points per trial, 4 (the paper) to 100 (default %(default)s)",
    )
    exp.add_argument(
        "--noise",
        default=setup["noise"],
        metavar="|".join(setup["noise_models"]),
        help="uniform (each coordinate in [-a, a]) or gaussian (sigma a) (default %(default)s)",
    )
    exp.add_argument(
        "--method",
        default=setup["method"],
        metavar="|".join(setup["methods"]),
        help="the estimator: " + ", ".join(setup["methods"]) + " (default %(default)s)",
    )
    exp.set_defaults(func=_cmd_experiment)


def _cmd_ui(args: argparse.Namespace) -> int:
    from .ui import run

    return run(Path(args.photo) if args.photo else None, args.port, not args.no_browser)


def _add_ui_parser(sub: Any) -> None:
    ui = sub.add_parser(
        "ui",
        help="click points on a photo in the browser, get the camera, see it drawn back",
        description="Serves a local page on 127.0.0.1 (a free port unless --port) and opens it "
        "in the default browser: load a photo, click the corners of a known rectangle or grid "
        "or points of known plane coordinates, and read f, alpha and the pose. Ctrl-C stops it.",
    )
    ui.add_argument("photo", nargs="?", metavar="PHOTO", help="a JPEG or PNG photo to open")
    ui.add_argument("--port", type=int, default=0, help="port (default: a free one)")
    ui.add_argument("--no-browser", action="store_true", help="do not open a browser")
    ui.set_defaults(func=_cmd_ui)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="planecam",
        description="Camera pose, focal length and aspect ratio from one image of four or more "
        "points on a plane.",
    )
    parser.add_argument("--version", action="version", version=f"planecam {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    solve = sub.add_parser(
        "solve",
        help="solve one view from a JSON or CSV file of correspondences",
        description="Solve one view. INPUT is a JSON file (object_points, image_points, and "
        "image_size or principal_point) or a CSV file with columns x, y[, z], u, v.",
    )
    solve.add_argument("input", metavar="INPUT", help="JSON or CSV file")
    solve.add_argument("--view", help="the view to solve, for JSON files with several 'views'")
    solve.add_argument(
        "--principal-point",
        nargs=2,
        type=float,
        metavar=("CX", "CY"),
        help="principal point in pixels (overrides the file)",
    )
    solve.add_argument(
        "--image-size",
        nargs=2,
        type=float,
        metavar=("W", "H"),
        help="image size; without --principal-point the principal point is estimated under a "
        "prior centred on ((W-1)/2, (H-1)/2)",
    )
    solve.add_argument(
        "--principal-point-sigma",
        type=float,
        metavar="PX",
        help="standard deviation of the principal point's prior, pixels (0 = fixed; default "
        f"{PRINCIPAL_POINT_SIGMA_FRACTION:g} of the image diagonal with --image-size, 0 with "
        "--principal-point)",
    )
    solve.add_argument(
        "--distortion",
        metavar="MODEL",
        help="lens distortion: auto (default: k1 when the points spread over the image), none, "
        "k1, k1k2, or five known coefficients k1,k2,p1,p2,k3 (OpenCV's order)",
    )
    solve.add_argument(
        "--degeneracy-tol",
        type=float,
        default=DEFAULT_DEGENERACY_TOL,
        help="threshold on the eq. (11) conditioning (default %(default)g)",
    )
    solve.add_argument(
        "--planarity-tol",
        type=float,
        default=DEFAULT_PLANARITY_TOL,
        help="relative coplanarity tolerance for 3-D points (default %(default)g)",
    )
    solve.add_argument(
        "--linear",
        action="store_true",
        help="the paper's linear solver alone (default: maximum-likelihood refinement from it)",
    )
    solve.add_argument(
        "--fix-alpha", type=float, metavar="A", help="estimate f alone with alpha = fy/fx fixed"
    )
    solve.add_argument(
        "--sigma", type=float, metavar="PX", help="known pixel noise for the uncertainty"
    )
    solve.add_argument(
        "--robust",
        action="store_true",
        help="some correspondences may be wrong: LO-MSAC, then maximum likelihood on the inliers",
    )
    solve.add_argument(
        "--threshold",
        type=float,
        default=3.0,
        metavar="PX",
        help="inlier threshold of --robust, pixels (default %(default)s)",
    )
    solve.add_argument("--json", action="store_true", help="print machine-readable JSON")
    solve.set_defaults(func=_cmd_solve)
    _add_experiment_parser(sub)
    from ._calibrate_cli import add_calibrate_parser

    add_calibrate_parser(sub)
    _add_ui_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        code: int = args.func(args)
        return code
    except DegenerateError as e:
        print(f"planecam: degenerate configuration ({e.reason}): {e}", file=sys.stderr)
        return EXIT_DEGENERATE
    except NoRealSolutionError as e:
        print(f"planecam: no real solution: {e}", file=sys.stderr)
        return EXIT_NO_REAL_SOLUTION
    except PlanecamError as e:
        print(f"planecam: invalid input: {e}", file=sys.stderr)
        return EXIT_INPUT
    except BrokenPipeError:
        return 0
    except OSError as e:
        print(f"planecam: cannot read input: {e}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print("\nplanecam: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as e:  # the last line of defence: never a traceback
        print(
            f"planecam: internal error ({type(e).__name__}: {e}); please report it with the "
            "input that caused it",
            file=sys.stderr,
        )
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
