"""Simulated observations in the layout of :mod:`planecam.dask`, from
:func:`planecam.simulate_broadcast`."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..broadcast import simulate_broadcast
from ._layout import COLUMNS


def simulate_observations(
    n_matches: int = 4,
    frames_per_match: int = 2000,
    *,
    seed: int = 0,
    noise: float = 1.0,
    image_size: tuple[int, int] = (1280, 720),
) -> pd.DataFrame:
    """Observations of `n_matches` matches of `frames_per_match` frames each: match ``i``
    (named ``"sim-000"``, ``"sim-001"``, ...) is ``simulate_broadcast(seed + i,
    frames_per_match, noise=noise, image_size=image_size)`` (independent broadcast frames,
    each a new camera), frame ``k`` its ``k``-th frame, every visible keypoint a row of kind
    ``"point"`` under its SoccerNet name. Deterministic for a given `seed`."""
    parts = []
    for i in range(n_matches):
        frames = simulate_broadcast(seed + i, frames_per_match, noise=noise, image_size=image_size)
        counts = np.array([len(fr.names) for fr in frames])
        n = int(counts.sum())
        obj = np.concatenate([fr.object_points for fr in frames])
        img = np.concatenate([fr.image_points for fr in frames])
        nan = np.full(n, np.nan)
        parts.append(
            pd.DataFrame(
                {
                    "match": np.full(n, f"sim-{i:03d}", dtype=object),
                    "frame": np.repeat(np.arange(len(frames), dtype=np.int64), counts),
                    "element": np.array([k for fr in frames for k in fr.names], dtype=object),
                    "kind": np.full(n, "point", dtype=object),
                    "x": obj[:, 0],
                    "y": obj[:, 1],
                    "x2": nan,
                    "y2": nan,
                    "z": nan,
                    "z2": nan,
                    "radius": nan,
                    "u": img[:, 0],
                    "v": img[:, 1],
                    "image_width": np.full(n, image_size[0], dtype=np.int64),
                    "image_height": np.full(n, image_size[1], dtype=np.int64),
                }
            )
        )
    return pd.concat(parts, ignore_index=True)[list(COLUMNS)]
