"""The report figure of a calibration: per-view RMS, residual vectors over the image, and how
much of the image the board covered (where more photos are needed)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

F64 = npt.NDArray[np.float64]


def _hull(points: F64) -> F64:
    """Convex hull (Andrew's monotone chain), counter-clockwise."""
    pts = sorted({(float(x), float(y)) for x, y in points})
    if len(pts) < 3:
        return np.array(pts, dtype=np.float64)

    def cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1], dtype=np.float64)


def coverage_grid(
    image_points: Sequence[F64], image_size: tuple[float, float], cells: tuple[int, int] = (16, 12)
) -> npt.NDArray[np.int64]:
    """How many views' boards (their convex hulls) cover each cell of a grid over the image:
    an array (rows, cols); zeros are where more photos are needed."""
    from matplotlib.path import Path as MplPath

    w, h = image_size
    nx, ny = cells
    xs = (np.arange(nx) + 0.5) * w / nx - 0.5
    ys = (np.arange(ny) + 0.5) * h / ny - 0.5
    centres = np.array([(x, y) for y in ys for x in xs])
    count = np.zeros(ny * nx, dtype=np.int64)
    for q in image_points:
        q = np.asarray(q, dtype=np.float64)
        if q.shape[0] < 3 or not np.all(np.isfinite(q)):
            continue
        count += MplPath(_hull(q)).contains_points(centres).astype(np.int64)
    return count.reshape(ny, nx)


def report_figure(
    calibration: Any,
    image_points: Sequence[F64],
    path: str | Path | None = None,
    *,
    names: Sequence[str] | None = None,
) -> Any:
    """Draws the three panels for a :class:`planecam.Calibration` and the observed pixels of
    its views; saves to ``path`` if given, returns the matplotlib figure."""
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    c = calibration
    w, h = c.image_size
    rms = np.asarray(c.view_rms, dtype=np.float64)
    v = len(rms)
    labels = (
        list(names)
        if names
        else (list(c.view_names) if c.view_names else [str(i) for i in range(v)])
    )
    flagged = set(c.flagged_views)
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8), gridspec_kw={"width_ratios": [1.1, 1, 1]})

    ax = axes[0]
    colours = ["tab:red" if i in flagged else "tab:blue" for i in range(v)]
    ax.bar(np.arange(v), np.nan_to_num(rms), color=colours)
    ax.axhline(float(c.rms), color="k", lw=1, ls="--", label=f"overall RMS {float(c.rms):.3f} px")
    ax.set_xticks(np.arange(v))
    ax.set_xticklabels([str(s).rsplit(".", 1)[0] for s in labels], rotation=90, fontsize=7)
    ax.set_ylabel("RMS reprojection error (px)")
    ax.set_title("per view" + (" (red: flagged)" if flagged else ""))
    ax.legend(fontsize=8)

    ax = axes[1]
    res = [np.asarray(r, dtype=np.float64) for r in c.residuals]
    allr = np.concatenate([r for r in res if r.size]) if res else np.zeros((0, 2))
    typical = float(np.sqrt(np.nanmean(np.sum(allr**2, axis=1)))) if allr.size else 1.0
    scale = 0.04 * max(w, h) / max(typical, 1e-12)
    for q, r in zip(image_points, res):
        q = np.asarray(q, dtype=np.float64)
        if r.shape != q.shape:
            continue
        ax.quiver(
            q[:, 0],
            q[:, 1],
            r[:, 0] * scale,
            r[:, 1] * scale,
            angles="xy",
            scale_units="xy",
            scale=1,
            width=0.002,
            color="tab:blue",
        )
    for vi, pi in c.flagged_points:
        q = np.asarray(image_points[vi], dtype=np.float64)
        ax.plot(q[pi, 0], q[pi, 1], "o", mfc="none", mec="tab:red", ms=7)
    ax.set_xlim(-0.5, w - 0.5)
    ax.set_ylim(h - 0.5, -0.5)
    ax.set_aspect("equal")
    ax.set_title(f"residuals (observed - projected) x {scale:.0f}")

    ax = axes[2]
    grid = coverage_grid(image_points, (w, h))
    im = ax.imshow(grid, extent=(-0.5, w - 0.5, h - 0.5, -0.5), cmap="viridis", vmin=0)
    for q in image_points:
        q = np.asarray(q, dtype=np.float64)
        if q.shape[0] >= 3 and np.all(np.isfinite(q)):
            hull = _hull(q)
            ax.plot(*np.vstack([hull, hull[:1]]).T, color="w", lw=0.6, alpha=0.7)
    ax.set_aspect("equal")
    ax.set_title(f"board coverage ({int(np.sum(grid == 0))} of {grid.size} cells empty)")
    fig.colorbar(im, ax=ax, fraction=0.035, label="views covering")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig
