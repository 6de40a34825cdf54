"""JSON-ready dictionaries of the library's results, shared by the command line
(``planecam solve --json``) and the page (``planecam ui``): the one place that decides how a
:class:`Solution`, :class:`Estimate` or :class:`RobustEstimate` is written out."""

from __future__ import annotations

import math
from typing import Any, Union

from ._planecam import Estimate, RobustEstimate, Solution

Result = Union[Solution, Estimate, RobustEstimate]


def finite_or_none(x: float | None) -> float | None:
    """``x``, or None where JSON has no number for it (NaN, infinities, absent)."""
    return x if x is not None and math.isfinite(x) else None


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
        out["iterations"] = s.refine_iterations if isinstance(s, RobustEstimate) else s.iterations
        out["converged"] = s.converged
        out["start"] = s.start
        out["warnings"] = list(s.warnings)
    if isinstance(s, RobustEstimate):
        out["method"] = "robust (LO-MSAC), then maximum likelihood on the inliers"
        out.update(iterations=s.refine_iterations, samples=s.samples, n_inliers=s.n_inliers)
        out.update(inliers=s.inliers.tolist(), rejections=s.rejections)
    if s.plane_origin is not None and s.plane_axes is not None:
        out["plane_origin"] = s.plane_origin.tolist()
        out["plane_axes"] = s.plane_axes.tolist()
    return out
