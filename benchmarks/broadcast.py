"""Broadcast soccer frames: what `estimate` makes of the degenerate geometry of eq. (11).

Frames from `planecam.simulate_broadcast` (fixed seed): a 1280 x 720 TV camera about 45 m
behind the near touch line and 17 m high, f uniform in 1460-5700 px, |roll| < 1 degree, square
pixels, the principal point and k1 drawn from `estimate`'s priors (as coverage_sim.py), the
visible pitch keypoints with 1 px Gaussian noise. Each frame is given to `estimate` with the
image size only (principal point and k1 unknown, as for a real broadcast frame), in three
configurations:

- old default: alpha estimated freely (`alpha="free"` where `estimate` has `alpha=`, else the
  plain call, which then is that);
- new default: `alpha="prior"` (skipped, with a note, where `estimate` has no `alpha=`);
- `fix_alpha=1.0`;
- and, where `estimate` has `alpha=`, the plain call with the image size only (which should be
  the new default).

Reported per configuration, as shares of all the frames (a frame where `estimate` raises
counts as a miss, and the raises are counted): camera height (-z of C = -R^T t) within 1 m of
the truth, height in the plausible 10-23 m, f in the plausible 1460-5700 px, the median
relative error of f, the coverage of f by +-2 std, the converged share, the median number of
refinement steps (`e.iterations`), the 5th and 95th percentiles of alpha, and the time per
frame from Python (median and mean of single calls).

    python benchmarks/broadcast.py [--frames 1000] [--seed 0]

writes benchmarks/broadcast.json and benchmarks/broadcast.md and prints the table.
"""

from __future__ import annotations

import argparse
import inspect
import json
import time
from collections import Counter
from pathlib import Path
from typing import Any, Callable

import numpy as np
import planecam as pc
from _machine import machine

IMAGE_SIZE = (1280, 720)
FLOORS = "height within 1 m >= 95 %, all converged, f coverage 93-97 %, <= 1 ms per frame"


def has_alpha_argument() -> bool:
    try:
        return "alpha" in inspect.signature(pc.estimate).parameters
    except (TypeError, ValueError):
        return False


def configurations() -> tuple[dict[str, dict[str, Any]], list[str]]:
    notes = []
    configs: dict[str, dict[str, Any]] = {}
    if has_alpha_argument():
        configs['old default (alpha="free")'] = {"alpha": "free"}
        configs['new default (alpha="prior")'] = {"alpha": "prior"}
        configs["plain call (image_size only)"] = {}
    else:
        configs["old default (plain call, alpha free)"] = {}
        notes.append(
            'new default (alpha="prior") skipped: the installed planecam.estimate has no '
            "alpha= argument"
        )
    configs["fix_alpha=1.0"] = {"fix_alpha": 1.0}
    return configs, notes


def run(frames: list[pc.BroadcastFrame], kwargs: dict[str, Any]) -> dict[str, Any]:
    call: Callable[..., pc.Estimate] = pc.estimate
    times, failures = [], Counter[str]()
    height_ok = height_plausible = f_plausible = covered = converged = 0
    f_err, steps, alphas = [], [], []
    for fr in frames:
        t0 = time.perf_counter()
        try:
            e = call(fr.object_points, fr.image_points, image_size=fr.image_size, **kwargs)
        except pc.PlanecamError as err:
            times.append(time.perf_counter() - t0)
            failures[type(err).__name__] += 1
            continue
        times.append(time.perf_counter() - t0)
        height = -(-e.R.T @ e.t)[2]
        height_ok += abs(height + fr.centre[2]) <= 1.0
        height_plausible += 10.0 <= height <= 23.0
        f_plausible += 1460.0 <= e.f <= 5700.0
        covered += abs(e.f - fr.f) <= 2 * e.std["f"]
        converged += e.converged
        f_err.append(abs(e.f - fr.f) / fr.f)
        steps.append(e.iterations)
        alphas.append(e.alpha)
    n = len(frames)
    a5, a95 = np.percentile(alphas, [5, 95]) if alphas else (float("nan"), float("nan"))
    return {
        "kwargs": kwargs,
        "frames": n,
        "failures": sum(failures.values()),
        "failures_by_type": dict(failures),
        "height_within_1m": height_ok / n,
        "height_plausible_10_23m": height_plausible / n,
        "f_plausible_1460_5700px": f_plausible / n,
        "f_rel_error_median": float(np.median(f_err)) if f_err else float("nan"),
        "f_coverage_2std": covered / n,
        "converged": converged / n,
        "iterations_median": float(np.median(steps)) if steps else float("nan"),
        "alpha_p5": float(a5),
        "alpha_p95": float(a95),
        "ms_per_frame_median": 1e3 * float(np.median(times)),
        "ms_per_frame_mean": 1e3 * float(np.mean(times)),
    }


def generator_stats(frames: list[pc.BroadcastFrame]) -> dict[str, Any]:
    counts = np.array([len(fr.names) for fr in frames])
    redraws = sum(fr.redraws for fr in frames)
    c = np.array([fr.centre for fr in frames])
    return {
        "visible_keypoints": {
            "median": float(np.median(counts)),
            "p5": float(np.percentile(counts, 5)),
            "p95": float(np.percentile(counts, 95)),
            "min": int(counts.min()),
            "max": int(counts.max()),
            "histogram": {int(k): int(v) for k, v in zip(*np.unique(counts, return_counts=True))},
        },
        "redraw_share": redraws / (redraws + len(frames)),
        "centre_mean": c.mean(axis=0).tolist(),
        "centre_std": c.std(axis=0).tolist(),
        "height_range": [float(-c[:, 2].max()), float(-c[:, 2].min())],
        "true_height_plausible_10_23m": float(((-c[:, 2] >= 10) & (-c[:, 2] <= 23)).mean()),
    }


COLUMNS = [
    ("height ±1 m", "height_within_1m", "{:.1%}"),
    ("height 10-23 m", "height_plausible_10_23m", "{:.1%}"),
    ("f 1460-5700", "f_plausible_1460_5700px", "{:.1%}"),
    ("median f err", "f_rel_error_median", "{:.2%}"),
    ("f cov. ±2σ", "f_coverage_2std", "{:.1%}"),
    ("converged", "converged", "{:.1%}"),
    ("median steps", "iterations_median", "{:.0f}"),
    ("alpha p5", "alpha_p5", "{:.5f}"),
    ("alpha p95", "alpha_p95", "{:.5f}"),
    ("ms/frame (median)", "ms_per_frame_median", "{:.3f}"),
    ("ms/frame (mean)", "ms_per_frame_mean", "{:.3f}"),
    ("raised", "failures", "{}"),
]


def table(results: dict[str, dict[str, Any]]) -> str:
    head = "| configuration | " + " | ".join(c[0] for c in COLUMNS) + " |"
    rule = "|---" * (len(COLUMNS) + 1) + "|"
    rows = [
        f"| {name} | " + " | ".join(fmt.format(r[key]) for _, key, fmt in COLUMNS) + " |"
        for name, r in results.items()
    ]
    return "\n".join([head, rule, *rows])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path(__file__).parent)
    args = ap.parse_args()
    info = machine()
    frames = pc.simulate_broadcast(args.seed, args.frames, image_size=IMAGE_SIZE, noise=1.0)
    configs, notes = configurations()
    results = {name: run(frames, kwargs) for name, kwargs in configs.items()}
    gen = generator_stats(frames)
    vk = gen["visible_keypoints"]
    md = "\n".join(
        [
            "# Broadcast soccer frames: alpha free, under the prior, fixed",
            "",
            f"`python benchmarks/broadcast.py` ({args.frames} frames of `simulate_broadcast`, "
            f"seed {args.seed}, {IMAGE_SIZE[0]} x {IMAGE_SIZE[1]}, 1 px noise, principal point "
            f"and k1 unknown: `estimate(..., image_size=...)`); planecam {info['planecam']}, "
            f"machine: {info['cpu']}, {info['cores']} cores (load "
            f"{info['load_average_at_start']:.2f} at the start).",
            "",
            "Shares over all frames (a frame where `estimate` raises counts as a miss; `raised` "
            "counts them). Height: -z of the camera centre C = -R^T t. f coverage: |f - f_true| "
            "<= 2 std(f). Steps: `e.iterations`. Time: single calls from Python.",
            "",
            table(results),
            "",
            f"Floors of the square-pixels issue for the new default: {FLOORS}.",
            "",
            f"Frames: visible keypoints median {vk['median']:.0f} (5th-95th percentile "
            f"{vk['p5']:.0f}-{vk['p95']:.0f}, {vk['min']} to {vk['max']}); "
            f"{gen['redraw_share']:.1%} of the camera draws were redrawn (fewer than 4 visible "
            "keypoints or no four of them in general position). The true height lies in 10-23 m in "
            f"{gen['true_height_plausible_10_23m']:.1%} of the frames (17 +- 3 m drawn), the "
            "ceiling of that column.",
            *(["", *(f"Note: {n}." for n in notes)] if notes else []),
            "",
        ]
    )
    print(md)
    record = {
        "args": {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()},
        "machine": info,
        "image_size": IMAGE_SIZE,
        "estimate_has_alpha": has_alpha_argument(),
        "generator": gen,
        "notes": notes,
        "results": results,
    }
    (args.out / "broadcast.json").write_text(json.dumps(record, indent=2) + "\n")
    (args.out / "broadcast.md").write_text(md)


if __name__ == "__main__":
    main()
