"""One frame's camera from its line, circle and point observations, through
``planecam.estimate(..., lines=, circles=, off_plane=)``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._errors import InvalidInputError
from .._planecam import estimate
from ._observations import PitchCamera, PitchObservations


@dataclass(frozen=True)
class FrameSolution:
    """A frame's camera (:class:`PitchCamera`), the std of f (px; NaN when unknown) and the
    estimator's result object."""

    camera: PitchCamera
    f_std: float
    estimate: Any


def solve_frame(obs: PitchObservations, **options: Any) -> FrameSolution:
    """The camera of one frame from its observations: ``planecam.estimate(**obs.estimate_kwargs(),
    **options)`` (square pixels and the principal point under its prior at the image centre by
    default, as ``planecam.estimate``). Raises InvalidInputError when the frame has no element,
    and the estimator's typed errors when it has too little (InvalidInputError saying what is
    missing, DegenerateError, NoRealSolutionError)."""
    if not obs.lines and not obs.circles and not obs.keypoints:
        raise InvalidInputError("the frame has no usable element", "lines")
    kwargs = obs.estimate_kwargs()
    if kwargs.get("off_plane") is None:
        kwargs.pop("off_plane")
    e = estimate(**kwargs, **options)
    std = getattr(e, "std", {}) or {}
    camera = PitchCamera(
        np.asarray(e.K, dtype=np.float64),
        np.asarray(e.R, dtype=np.float64),
        np.asarray(e.t, dtype=np.float64),
        np.asarray(e.dist, dtype=np.float64),
        obs.image_size,
    )
    return FrameSolution(camera, float(std.get("f", float("nan"))), e)
