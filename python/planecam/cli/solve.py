"""``planecam solve``: one view from a JSON or CSV file of correspondences, printed as text or
JSON (:mod:`planecam._serialize`)."""

from __future__ import annotations

import argparse
import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from .._errors import InvalidInputError
from .._planecam import (
    ALPHA_SIGMA,
    DEFAULT_DEGENERACY_TOL,
    DEFAULT_PLANARITY_TOL,
    PRINCIPAL_POINT_SIGMA_FRACTION,
    Estimate,
    RobustEstimate,
    Solution,
    __version__,
    estimate,
    estimate_robust,
    solve_p4p,
)
from .._serialize import Result, solution_to_dict
from ..io import Problem, read_problem
from ._common import add_image_size, add_json, add_principal_point, alpha_option, plus_minus


def _fmt_row(v: Iterable[float]) -> str:
    return "[" + ", ".join(f"{x: .6f}" for x in v) + "]"


_MODE_WORDS = {"free": "estimated", "prior": "estimated under a prior", "fixed": "fixed"}


def _intrinsics_lines(s: Estimate | RobustEstimate) -> list[str]:
    """The principal point and the distortion, with std and how each was treated."""
    sd, modes = s.std, s.modes
    cx, cy = s.principal_point
    pp_mode = _MODE_WORDS[modes["cx"]]
    pp = f"({plus_minus(cx, '.3f', sd['cx'])}, {plus_minus(cy, '.3f', sd['cy'])}) px, {pp_mode}"
    names = ("k1", "k2", "p1", "p2", "k3")
    shown = [
        f"{k} = {plus_minus(v, '.5f', sd[k])}"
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
    if isinstance(s, Solution):
        method = "linear solver (Hu, Lei & Wu 2001)"
    elif isinstance(s, RobustEstimate):
        method = (
            f"robust: {s.n_inliers} inliers after {s.samples} samples, maximum likelihood "
            f"on them ({s.refine_iterations} iterations)"
        )
    else:
        method = f"maximum likelihood, {s.iterations} iterations from the {s.start} start"
    lines = [
        f"planecam {__version__}: {problem.name or 'input'}, {n} points, {method}",
        f"  f                 {plus_minus(s.f, '.3f', sd.get('f'))} px",
        f"  alpha (fy/fx)     {plus_minus(s.alpha, '.6f', sd.get('alpha'))}",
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


def run(args: argparse.Namespace) -> int:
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
                for v in (
                    args.alpha,
                    args.alpha_sigma,
                    args.fix_alpha,
                    args.sigma,
                    args.distortion,
                    args.principal_point_sigma,
                )
            )
            or args.robust
        ):
            raise InvalidInputError(
                "--alpha, --alpha-sigma, --fix-alpha, --sigma, --distortion, "
                "--principal-point-sigma and --robust apply to the refined estimate: drop --linear"
            )
        s = solve_p4p(*points, principal_point=pp, image_size=None if pp else size, **tols)
    elif args.robust:
        s = estimate_robust(
            *points,
            principal_point=pp,
            image_size=None if pp else size,
            threshold=args.threshold,
            alpha=alpha_option(args.alpha),
            alpha_sigma=args.alpha_sigma,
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
            alpha=alpha_option(args.alpha),
            alpha_sigma=args.alpha_sigma,
            fix_alpha=args.fix_alpha,
            sigma=args.sigma,
            **tols,
        )
    if args.json:
        print(json.dumps(solution_to_dict(s, len(problem.image_points)), indent=2))
    else:
        print(format_solution(s, problem))
    return 0


def add_parser(sub: Any) -> None:
    solve = sub.add_parser(
        "solve",
        help="solve one view from a JSON or CSV file of correspondences",
        description="Solve one view. INPUT is a JSON file (object_points, image_points, and "
        "image_size or principal_point) or a CSV file with columns x, y[, z], u, v.",
    )
    solve.add_argument("input", metavar="INPUT", help="JSON or CSV file")
    solve.add_argument("--view", help="the view to solve, for JSON files with several 'views'")
    add_principal_point(solve, "principal point in pixels (overrides the file)")
    add_image_size(
        solve,
        "image size; without --principal-point the principal point is estimated under a "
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
        "--alpha",
        metavar="MODE",
        help="the aspect ratio alpha = fy/fx: prior (square pixels under a log-normal prior of "
        f"median 1 and std {ALPHA_SIGMA:g} in ln alpha; the default without --principal-point), "
        "free (estimated from the data alone, the paper's model; the default with "
        "--principal-point) or a number (fixed there)",
    )
    solve.add_argument(
        "--alpha-sigma",
        type=float,
        metavar="S",
        help=f"std of ln alpha under --alpha prior (default {ALPHA_SIGMA:g})",
    )
    solve.add_argument(
        "--fix-alpha",
        type=float,
        metavar="A",
        help="estimate f alone with alpha = fy/fx fixed (the older spelling of --alpha A)",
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
    add_json(solve)
    solve.set_defaults(func=run)
