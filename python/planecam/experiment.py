"""The paper's simulation experiment (Hu, Lei & Wu 2001, section 5), and options beyond it.

The trials run in the Rust core (``planecam._planecam.experiment``, one call for all noise
levels, without the GIL; a progress callback at most every 50 ms and after each level; Ctrl-C
stops it with ``KeyboardInterrupt``); this module adds the configuration record,
the files (``experiment.json``, ``experiment.csv``, ``experiment.png``), the terminal table and
the progress bar.

>>> from planecam import experiment
>>> result = experiment.run(trials=200, seed=0)            # doctest: +SKIP
>>> experiment.write(result, "results")                    # doctest: +SKIP
"""

from __future__ import annotations

import csv
import json
import math
import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import IO, Any

from ._planecam import experiment as _experiment
from ._planecam import paper_setup

__all__ = ["ProgressBar", "format_table", "plot", "run", "write"]

JSON_NAME = "experiment.json"
CSV_NAME = "experiment.csv"
PNG_NAME = "experiment.png"


def run(
    *,
    trials: int | None = None,
    seed: int = 0,
    points: int | None = None,
    noise: str | None = None,
    method: str | None = None,
    noise_levels: Sequence[float] | None = None,
    progress: Callable[[int, int], object] | None = None,
) -> dict[str, Any]:
    """Runs the experiment; returns ``{"config": {...}, "levels": [{...}, ...]}``.

    Defaults are the paper's (section 5): 200 trials per level, 4 points per trial, uniform noise
    in [-a, a] for a = 0, 0.05, ..., 1.0 pixel, the linear solver. ``noise="gaussian"`` makes
    each level a standard deviation; ``points`` > 4 uses more of the plane's 100 points.
    Means and medians in each level are over its solved trials; ``no_real_solution`` and
    ``degenerate`` count the others. Unsolved-only statistics are NaN.
    """
    setup = paper_setup()
    trials = setup["trials"] if trials is None else trials
    points = setup["points_per_trial"] if points is None else points
    noise = setup["noise"] if noise is None else noise
    method = setup["method"] if method is None else method
    levels = list(setup["noise_levels"] if noise_levels is None else noise_levels)
    stats = _experiment(
        levels,
        trials=trials,
        seed=seed,
        points=points,
        noise=noise,
        method=method,
        progress=progress,
    )
    config = {
        "f": setup["f"],
        "alpha": setup["alpha"],
        "image_size": setup["image_size"],
        "principal_point": setup["principal_point"],
        "trials": trials,
        "noise_levels": [float(a) for a in levels],
        "seed": seed,
        "points_per_trial": points,
        "plane_points": setup["plane_points"],
        "noise": noise,
        "method": method,
    }
    return {"config": config, "levels": stats}


def _json_ready(x: Any) -> Any:
    """NaN (a statistic of a level without solved trials) becomes null."""
    if isinstance(x, float) and math.isnan(x):
        return None
    if isinstance(x, dict):
        return {k: _json_ready(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_json_ready(v) for v in x]
    return x


def write(result: dict[str, Any], out: str | os.PathLike[str]) -> list[Path]:
    """Writes ``experiment.json``, ``experiment.csv`` (one row per level) and
    ``experiment.png`` into the directory ``out`` (created if needed); returns their paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / JSON_NAME, out / CSV_NAME, out / PNG_NAME]
    text = json.dumps(_json_ready(result), indent=2, allow_nan=False)
    paths[0].write_text(text + "\n")
    levels = result["levels"]
    with paths[1].open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(levels[0]) if levels else ["noise"])
        w.writeheader()
        for row in _json_ready(levels):
            w.writerow({k: "" if v is None else v for k, v in row.items()})
    plot(result, paths[2])
    return paths


def plot(result: dict[str, Any], path: str | os.PathLike[str]) -> None:
    """A figure in the spirit of the paper's Figure 2: f, alpha, the rotation columns, t, the
    median errors and the no-real-solution rate against the noise level."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    cfg, levels = result["config"], result["levels"]
    a = [lv["noise"] for lv in levels]

    def col(key: str, scale: float = 1.0) -> list[float]:
        return [lv[key] * scale for lv in levels]

    fig = Figure(figsize=(13, 7.5))
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.08, top=0.91, wspace=0.25, hspace=0.35)
    FigureCanvasAgg(fig)
    ax = fig.subplots(2, 3).ravel()
    xlabel = "noise amplitude a (px)" if cfg["noise"] == "uniform" else "noise sigma (px)"

    ax[0].plot(a, col("f_mean"), "o-", label="mean")
    ax[0].plot(a, col("f_median"), "s-", label="median")
    ax[0].axhline(cfg["f"], color="k", ls="--", lw=0.8, label="true")
    ax[0].set(title="focal length f", ylabel="pixels")
    ax[1].plot(a, col("alpha_mean"), "o-", label="mean")
    ax[1].plot(a, col("alpha_median"), "s-", label="median")
    ax[1].axhline(cfg["alpha"], color="k", ls="--", lw=0.8, label="true")
    ax[1].set(title="aspect ratio alpha")
    for i in (1, 2, 3):
        ax[2].plot(a, col(f"r{i}_dot_mean"), "o-", label=f"r{i}")
    ax[2].set(title="rotation columns: mean of r_est . r_true")
    ax[3].plot(a, col("t_rel_error_mean", 100), "o-", label="mean")
    ax[3].plot(a, col("t_rel_error_median", 100), "s-", label="median")
    ax[3].set(title="translation: |t - t_true| / |t_true|", ylabel="%")
    ax[4].plot(a, col("f_rel_error_median", 100), "o-", label="f (relative)")
    alpha_rel = [lv["alpha_abs_error_median"] / cfg["alpha"] * 100 for lv in levels]
    ax[4].plot(a, alpha_rel, "s-", label="alpha (relative)")
    ax[4].plot(a, col("t_rel_error_median", 100), "^-", label="t (relative)")
    ax[4].set(title="median relative errors", ylabel="%")
    n = [lv["trials"] for lv in levels]
    ax[5].plot(a, [100 * lv["no_real_solution"] / t for lv, t in zip(levels, n)], "o-")
    ax[5].plot(a, [100 * lv["degenerate"] / t for lv, t in zip(levels, n)], "s-")
    ax[5].legend(["no real solution (eq. 10)", "degenerate (eq. 11)"], fontsize=8)
    ax[5].set(title="trials without a solution", ylabel="% of trials")
    for x in ax:
        x.set_xlabel(xlabel)
        x.grid(alpha=0.3)
    for x in ax[:5]:
        x.legend(fontsize=8)
    fig.suptitle(
        f"Hu, Lei & Wu (2001) section 5: f = {cfg['f']:g}, alpha = {cfg['alpha']:g}, "
        f"{cfg['image_size'][0]} x {cfg['image_size'][1]} image, {cfg['points_per_trial']} "
        f"points, {cfg['noise']} noise, {cfg['method']} solver, {cfg['trials']} trials per "
        f"level, seed {cfg['seed']}  (means and medians over solved trials)",
        fontsize=10,
    )
    fig.savefig(path, dpi=90)


_COLUMNS = [
    ("noise", "noise", "{:.2f}"),
    ("solved", "solved", "{:d}"),
    ("no_real_solution", "no real", "{:d}"),
    ("degenerate", "degen", "{:d}"),
    ("f_mean", "f mean", "{:.2f}"),
    ("f_median", "f median", "{:.2f}"),
    ("alpha_mean", "a mean", "{:.4f}"),
    ("alpha_median", "a median", "{:.4f}"),
    ("r1_dot_mean", "r1.r1*", "{:.5f}"),
    ("r2_dot_mean", "r2.r2*", "{:.5f}"),
    ("r3_dot_mean", "r3.r3*", "{:.5f}"),
    ("t_rel_error_mean", "t err", "{:.4f}"),
]


def format_table(result: dict[str, Any]) -> str:
    """A compact table, one row per noise level."""
    cfg = result["config"]
    rows = [[h for _, h, _ in _COLUMNS]]
    for lv in result["levels"]:
        rows.append(
            [
                "-" if isinstance(lv[k], float) and math.isnan(lv[k]) else fmt.format(lv[k])
                for k, _, fmt in _COLUMNS
            ]
        )
    widths = [max(len(r[i]) for r in rows) for i in range(len(_COLUMNS))]
    lines = [
        f"planecam experiment: {cfg['trials']} trials per level, {cfg['points_per_trial']} "
        f"points, {cfg['noise']} noise, {cfg['method']} solver, seed {cfg['seed']} "
        "(means/medians over solved trials; t err = mean |t - t*| / |t*|)"
    ]
    lines += ["  ".join(c.rjust(w) for c, w in zip(r, widths)) for r in rows]
    return "\n".join(lines)


class ProgressBar:
    """A one-line progress bar on a terminal stream: ``progress(done, total)`` of
    :func:`run` (trials done and in all). Nothing is drawn during the first ``delay`` seconds,
    so quick runs stay quiet; the finished bar is wiped."""

    def __init__(self, stream: IO[str], width: int = 30, delay: float = 2.0) -> None:
        self.stream = stream
        self.width = width
        self.delay = delay
        self.start = time.monotonic()

    def __call__(self, done: int, total: int) -> None:
        if time.monotonic() - self.start < self.delay:
            return
        filled = self.width * done // max(total, 1)
        line = f"  [{'#' * filled}{'-' * (self.width - filled)}] {done}/{total} trials"
        # The finished bar is wiped, so that the table that follows starts on a clean line.
        self.stream.write("\r" + (line if done < total else " " * len(line) + "\r"))
        self.stream.flush()
