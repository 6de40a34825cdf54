"""One frame's camera from its line, circle and point observations, through the planned
``planecam.estimate(..., lines=, circles=, off_plane=)`` of issue 18.

Until the core accepts lines and circles, :func:`has_line_observations` is False and
:func:`solve_frame` raises InvalidInputError saying so; nothing else changes when it lands.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from .._errors import InvalidInputError
from .._planecam import estimate
from ._observations import PitchCamera, PitchObservations

NO_LINES_MESSAGE = (
    "this planecam has no line observations yet: planecam.estimate takes no lines= or circles= "
    "(issue 18); update planecam, or solve from keypoints with planecam.estimate"
)


def has_line_observations(function: Callable[..., Any] = estimate) -> bool:
    """Whether `function` (default :func:`planecam.estimate`) takes ``lines=`` and
    ``circles=`` (read from its signature)."""
    try:
        params = inspect.signature(function).parameters
    except (TypeError, ValueError):
        return False
    return "lines" in params and "circles" in params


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
    default, as ``planecam.estimate``). Raises InvalidInputError when this planecam has no line
    observations yet, or when the frame has too little (the estimator's typed errors pass
    through: DegenerateError, NoRealSolutionError, InvalidInputError)."""
    if not has_line_observations():
        raise InvalidInputError(NO_LINES_MESSAGE, "lines")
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
