"""One frame's camera from its line, circle and point observations, through
``planecam.estimate(..., lines=, circles=, off_plane=)`` (:func:`solve_frame`), and many
frames at once through ``planecam.estimate_batch`` (:func:`solve_frames`, the same results)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Union

import numpy as np

from .._batch import estimate_batch
from .._errors import InvalidInputError, PlanecamError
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
        raise _nothing_usable()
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


FRAME_KEYS = ("object_points", "image_points", "lines", "circles", "off_plane")
"""The observation arguments of ``planecam.estimate``: the keys of an ``estimate_batch``
frame."""

Outcome = Union[FrameSolution, PlanecamError]


def _nothing_usable() -> InvalidInputError:
    return InvalidInputError("the frame has no usable element", "lines")


def solve_frames(
    observations: Sequence[PitchObservations], threads: int | None = None, **options: Any
) -> list[Outcome]:
    """:func:`solve_frame` on each frame, through one ``planecam.estimate_batch`` call per
    image size (on `threads` threads, None: all cores): per frame its :class:`FrameSolution`,
    or the error ``solve_frame`` raises for it, returned in its place (never raised). The
    results equal :func:`solve_frame`'s frame by frame. `options` go to every frame's
    ``estimate`` (not ``image_size``: each frame's own is used)."""
    out: list[Outcome | None] = [None] * len(observations)
    by_size: dict[tuple[int, int], list[int]] = {}
    for i, obs in enumerate(observations):
        if not obs.lines and not obs.circles and not obs.keypoints:
            out[i] = _nothing_usable()
        else:
            by_size.setdefault(obs.image_size, []).append(i)
    for size, indices in by_size.items():
        frames = []
        for i in indices:
            kwargs = observations[i].estimate_kwargs()
            frames.append({k: kwargs[k] for k in FRAME_KEYS if kwargs[k] is not None})
        r = estimate_batch(frames, image_size=size, threads=threads, **options)
        for j, i in enumerate(indices):
            if not r.ok[j]:
                try:
                    r.frame(j)
                except PlanecamError as e:
                    out[i] = e
                continue
            camera = PitchCamera(
                r.K[j].copy(), r.R[j].copy(), r.t[j].copy(), r.dist[j].copy(), size
            )
            out[i] = FrameSolution(camera, float(r.std["f"][j]), r.frame(j))
    done: list[Outcome] = []
    for o in out:
        assert o is not None
        done.append(o)
    return done
