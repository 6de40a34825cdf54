"""planecam.calibrate against cv2.calibrateCamera, side by side in one run (issue 12).

1. The shipped photos (tests/data/corners.json), each camera's 18 views, model k1k2p1p2
   (OpenCV: CALIB_FIX_K3), both from their own start, and OpenCV also from planecam's
   closed-form start (CALIB_USE_INTRINSIC_GUESS): time per calibration, RMS, intrinsics.
2. Growth: synthetic views (a 9 x 6 board, f = 800, mild distortion, 0.3 px noise) for 10,
   30 and 100 views and 54 or 150 points per view.

planecam is timed with uncertainty="noise" (the solve and its noise covariance, what
calibrateCamera does) and with the default (plus the jackknife over views, V more solves).
The calls are interleaved and the minimum over the repeats is kept (the machine is shared).

    pip install ".[bench]" && python benchmarks/calibrate_speed.py

writes benchmarks/calibrate_speed.json and benchmarks/calibrate_speed.md.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import planecam as pc
from planecam.detect import read_corners_json

HERE = Path(__file__).resolve().parent
DATA = HERE.parent / "tests" / "data" / "corners.json"


def timed_together(fns: dict[str, Any], repeat: int) -> tuple[dict[str, float], dict[str, Any]]:
    """Seconds per call of each function, the calls interleaved (a, b, c, a, b, c, ...) so
    that the load of this shared machine falls on all of them alike; the minimum over
    `repeat` rounds (the least disturbed run), and each function's last result."""
    times: dict[str, list[float]] = {k: [] for k in fns}
    out: dict[str, Any] = {}
    for _ in range(repeat):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            out[k] = fn()
            times[k].append(time.perf_counter() - t0)
    return {k: float(np.min(v)) for k, v in times.items()}, out


def opencv_inputs(views: list[tuple[Any, Any]]) -> tuple[list[Any], list[Any]]:
    obj = [np.c_[np.asarray(o, np.float32), np.zeros(len(o), np.float32)] for o, _ in views]
    img = [np.asarray(q, np.float32).reshape(-1, 1, 2) for _, q in views]
    return obj, img


def compare(views: list[tuple[Any, Any]], size: tuple[int, int], repeat: int) -> dict[str, Any]:
    obj, img = opencv_inputs(views)
    flags = cv2.CALIB_FIX_K3
    start = pc.calibrate_start(views, size)
    t, r = timed_together(
        {
            "cv": lambda: cv2.calibrateCamera(obj, img, size, None, None, flags=flags),
            "cv_start": lambda: cv2.calibrateCamera(
                obj,
                img,
                size,
                start.K.copy(),
                np.zeros(5),
                flags=flags | cv2.CALIB_USE_INTRINSIC_GUESS,
            ),
            "pc": lambda: pc.calibrate(views, size, uncertainty="noise"),
        },
        repeat,
    )
    t_full, _ = timed_together({"pc_full": lambda: pc.calibrate(views, size)}, max(3, repeat // 3))
    t_cv, t_cv_start, t_pc, t_pc_full = t["cv"], t["cv_start"], t["pc"], t_full["pc_full"]
    rms_cv, k_cv = r["cv"][0], r["cv"][1]
    rms_cv2 = r["cv_start"][0]
    c = r["pc"]
    ours = np.array([c.fx, c.fy, *c.principal_point])
    theirs = np.array([k_cv[0, 0], k_cv[1, 1], k_cv[0, 2], k_cv[1, 2]])
    return {
        "views": len(views),
        "points": int(sum(len(q) for _, q in views)),
        "opencv_ms": 1e3 * t_cv,
        "opencv_from_planecam_start_ms": 1e3 * t_cv_start,
        "planecam_ms": 1e3 * t_pc,
        "planecam_with_jackknife_ms": 1e3 * t_pc_full,
        "speedup": t_cv / t_pc,
        "speedup_same_start": t_cv_start / t_pc,
        "rms_planecam": c.rms,
        "rms_opencv": float(rms_cv),
        "rms_opencv_same_start": float(rms_cv2),
        "rms_rel_diff": (c.rms - float(rms_cv)) / float(rms_cv),
        "max_intrinsic_diff_px": float(np.max(np.abs(ours - theirs))),
        "iterations": c.iterations,
    }


def synthetic(n_views: int, grid: tuple[int, int], rng: np.random.Generator) -> Any:
    k = np.array([[800.0, 0, 322], [0, 805.0, 243], [0, 0, 1]])
    dist = np.array([-0.12, 0.05, 0.0005, -0.0003, 0.0])
    cols, rows = grid
    board = np.array([(c, r) for r in range(rows) for c in range(cols)], float) * (8.0 / cols)
    board -= board.mean(axis=0)
    views = []
    while len(views) < n_views:
        axis = rng.normal(size=3) * [1, 1, 0.3]
        rvec = axis / np.linalg.norm(axis) * rng.uniform(0.2, 0.7)
        tvec = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(14, 22)])
        x = np.c_[board, np.zeros(len(board))]
        q, _ = cv2.projectPoints(x, rvec, tvec, k, dist)
        q = q.reshape(-1, 2) + rng.normal(0, 0.3, size=(len(board), 2))
        if np.all((q > 0) & (q < [640, 480])):
            views.append((board, q))
    return views


def main() -> None:
    names, objs, imgs, size = read_corners_json(DATA)
    assert size is not None
    wh = (int(size[0]), int(size[1]))
    report: dict[str, Any] = {"real": {}, "growth": []}
    for cam in ("left", "right"):
        views = [(o, q) for n, o, q in zip(names, objs, imgs) if n.startswith(cam)]
        report["real"][cam] = compare(views, wh, repeat=21)
    rng = np.random.default_rng(0)
    for grid in ((9, 6), (15, 10)):
        for n in (10, 30, 100):
            r = compare(synthetic(n, grid, rng), (640, 480), repeat=5 if n == 100 else 9)
            r["grid"] = list(grid)
            report["growth"].append(r)
    (HERE / "calibrate_speed.json").write_text(json.dumps(report, indent=2))
    md = [
        "| data | views | points | cv2.calibrateCamera (ms) | same, from planecam's start (ms) "
        "| planecam.calibrate, noise std (ms) | with jackknife (ms) | speed-up | RMS rel. diff "
        "| max intrinsic diff (px) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    rows = [(f"photos, {k}", v) for k, v in report["real"].items()] + [
        (f"synthetic {r['grid'][0]}x{r['grid'][1]}", r) for r in report["growth"]
    ]
    for label, r in rows:
        md.append(
            f"| {label} | {r['views']} | {r['points']} | {r['opencv_ms']:.1f} | "
            f"{r['opencv_from_planecam_start_ms']:.1f} | {r['planecam_ms']:.2f} | "
            f"{r['planecam_with_jackknife_ms']:.1f} | {r['speedup']:.0f}x | "
            f"{r['rms_rel_diff']:.1e} | {r['max_intrinsic_diff_px']:.1e} |"
        )
    text = "\n".join(md)
    (HERE / "calibrate_speed.md").write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
