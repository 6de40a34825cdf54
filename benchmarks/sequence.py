"""A broadcast camera over a shot (issue 19): `planecam.calibrate_sequence` (the centre, the
principal point, alpha and k1 shared; f and the rotation per frame) against each frame alone
(`planecam.estimate`), on the simulated shots of `planecam.simulate_shot`.

    python benchmarks/sequence.py --shots 4 --frames 250 --seed 0

Writes benchmarks/sequence.json and benchmarks/sequence.md. Per shot: 250 frames at 25 fps,
1280 x 720, 1 px annotation noise, 8 % of the frames reduced to 2 or 3 elements; one more
shot with a cut to a second camera after frame 199.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np
import planecam as pc
from _machine import machine

HERE = Path(__file__).resolve().parent
SIZE = (1280, 720)
_GRID = np.array(
    [(x, y, 0.0) for x in np.arange(-52.5, 52.51, 1.0) for y in np.arange(-34.0, 34.01, 1.0)]
)


def pitch_error(k: Any, dist: Any, r: Any, t: Any, truth: Any) -> float:
    """RMS (px) over the 1 m pitch grid points the true camera sees, between their true pixels
    and those of the estimated camera (as benchmarks/pitch.py)."""
    cam = _GRID @ truth.R.T + truth.t
    ok = cam[:, 2] > 0.5
    k1 = truth.dist[0]
    if k1 < 0:
        r2 = (cam[:, 0] ** 2 + cam[:, 1] ** 2) / np.maximum(cam[:, 2], 1e-9) ** 2
        ok &= r2 < 1 / (3 * -k1)
    pts = _GRID[ok]
    if len(pts) == 0:
        return math.nan
    px = pc.project_points(pts, truth.K, truth.dist, truth.R, truth.t)
    w, h = truth.image_size
    inside = (px[:, 0] >= 0) & (px[:, 0] <= w - 1) & (px[:, 1] >= 0) & (px[:, 1] <= h - 1)
    pts, px = pts[inside], px[inside]
    if len(pts) == 0:
        return math.nan
    if ((pts @ r.T + t)[:, 2] <= 0).any():
        return math.inf
    guess = pc.project_points(pts, k, dist, r, t)
    return float(np.sqrt(np.mean(np.sum((guess - px) ** 2, axis=1))))


def alone(shot: pc.SimulatedShot) -> tuple[list[dict[str, float]], float]:
    """Each frame with `estimate` (its defaults for a photo of the image size)."""
    out = []
    t0 = time.perf_counter()
    fits = []
    for kw in shot.kwargs():
        try:
            fits.append(pc.estimate(**kw))
        except pc.PlanecamError:
            fits.append(None)
    seconds = time.perf_counter() - t0
    for i, e in enumerate(fits):
        truth = shot.frames[i].truth
        if e is None:
            out.append({"solved": False, "centre": math.inf, "pitch": math.inf})
            continue
        c = -e.R.T @ e.t
        out.append(
            {
                "solved": True,
                "centre": float(np.linalg.norm(c - shot.centre[i])),
                "pitch": pitch_error(e.K, e.dist, e.R, e.t, truth),
            }
        )
    return out, seconds


def sequence(
    shot: pc.SimulatedShot, repeats: int, threads: int | None = None
) -> tuple[pc.SequenceResult, float]:
    """`calibrate_sequence` on the shot on `threads` threads (None: all cores), the median wall
    time of `repeats` runs."""
    frames = shot.kwargs()
    times = []
    r = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = pc.calibrate_sequence(frames, SIZE, threads=threads)
        times.append(time.perf_counter() - t0)
    assert r is not None
    return r, statistics.median(times)


def per_frame(shot: pc.SimulatedShot, r: pc.SequenceResult) -> list[dict[str, float]]:
    out = []
    for i in range(len(shot)):
        truth = shot.frames[i].truth
        if not r.in_fit[i]:
            out.append({"in_fit": False})
            continue
        out.append(
            {
                "in_fit": True,
                "centre": float(np.linalg.norm(r.center - shot.centre[i])),
                "pitch": pitch_error(r.K[i], r.dist, r.R[i], r.t[i], truth),
                "z_f": float((r.f[i] - shot.f[i]) / r.std["f"][i]),
                "solved_alone": bool(r.solved_alone[i]),
            }
        )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shots", type=int, default=4)
    ap.add_argument("--frames", type=int, default=250)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    rows: list[dict[str, Any]] = []
    alone_all: list[dict[str, float]] = []
    seq_all: list[dict[str, float]] = []
    for k in range(args.shots):
        shot = pc.simulate_shot(args.seed + k, args.frames)
        a, a_seconds = alone(shot)
        r, seconds = sequence(shot, args.repeats)
        r1, seconds_1 = sequence(shot, args.repeats, threads=1)
        # The same answer on one thread as on all cores.
        assert np.array_equal(r1.f, r.f, equal_nan=True)
        s = per_frame(shot, r)
        alone_all += a
        seq_all += s
        rows.append(
            {
                "seed": args.seed + k,
                "frames": len(shot),
                "weak_frames": int(shot.weak.sum()),
                "not_solved_alone": int(sum(not x["solved"] for x in a)),
                "flagged": r.flagged_frames,
                "centre_error_m": float(np.linalg.norm(r.center - shot.centre[0])),
                "median_centre_error_alone_m": statistics.median(x["centre"] for x in a),
                "sequence_ms": 1e3 * seconds,
                "sequence_1_thread_ms": 1e3 * seconds_1,
                "alone_ms": 1e3 * a_seconds,
                "iterations": r.iterations,
                "pixel_sigma": r.pixel_sigma,
            }
        )
        print(rows[-1])
    # A cut: 200 frames of one camera, then 50 of another.
    cut_shot = pc.simulate_shot(args.seed + 100, args.frames, cut_after=args.frames - 51)
    cut, cut_seconds = sequence(cut_shot, 1)
    second = np.flatnonzero(cut_shot.camera == 1)
    first = np.flatnonzero(cut_shot.camera == 0)
    flagged = set(cut.flagged_frames)
    shots = pc.split_shots(cut_shot.kwargs(), SIZE)
    both = [
        (a, s)
        for a, s in zip(alone_all, seq_all)
        if a["solved"] and s.get("in_fit") and math.isfinite(a["pitch"])
    ]
    unsolved = [s for a, s in zip(alone_all, seq_all) if not a["solved"]]
    z = np.array([s["z_f"] for s in seq_all if s.get("in_fit")])
    summary = {
        "frames": len(seq_all),
        "median_centre_error_alone_m": statistics.median(a["centre"] for a, _ in both),
        "median_centre_error_sequence_m": statistics.median(s["centre"] for _, s in both),
        "median_pitch_error_alone_px": statistics.median(a["pitch"] for a, _ in both),
        "median_pitch_error_sequence_px": statistics.median(s["pitch"] for _, s in both),
        "frames_not_solved_alone": len(unsolved),
        "of_them_solved_in_sequence": sum(bool(s.get("in_fit")) for s in unsolved),
        "median_pitch_error_of_them_px": statistics.median(
            s["pitch"] for s in unsolved if s.get("in_fit")
        )
        if any(s.get("in_fit") for s in unsolved)
        else math.nan,
        "coverage_f_2std": float(np.mean(np.abs(z) <= 2.0)),
        "frames_in_coverage": int(len(z)),
        "median_sequence_ms_250": statistics.median(r["sequence_ms"] for r in rows),
        "median_sequence_1_thread_ms_250": statistics.median(
            r["sequence_1_thread_ms"] for r in rows
        ),
        "median_alone_ms_250": statistics.median(r["alone_ms"] for r in rows),
        "cut": {
            "second_camera_frames": int(len(second)),
            "flagged_of_them": int(sum(int(i) in flagged for i in second)),
            "flagged_first_camera_frames": int(sum(int(i) in flagged for i in first)),
            "centre_error_m": float(np.linalg.norm(cut.center - cut_shot.centre[0])),
            "split_shots": [[s.start, s.stop] for s in shots],
            "sequence_ms": 1e3 * cut_seconds,
        },
    }
    summary["centre_ratio"] = (
        summary["median_centre_error_alone_m"] / summary["median_centre_error_sequence_m"]
    )
    summary["pitch_ratio"] = (
        summary["median_pitch_error_alone_px"] / summary["median_pitch_error_sequence_px"]
    )
    print(json.dumps(summary, indent=1))
    result = {
        "command": f"python benchmarks/sequence.py --shots {args.shots} --frames {args.frames} "
        f"--seed {args.seed} --repeats {args.repeats}",
        "machine": machine(),
        "shots": rows,
        "summary": summary,
    }
    (HERE / "sequence.json").write_text(json.dumps(result, indent=1) + "\n")
    s = summary
    c = s["cut"]
    m = result["machine"]
    lines = [
        "# A broadcast camera over a shot",
        "",
        f"`{result['command']}`: {args.shots} shots of `planecam.simulate_shot` "
        f"({args.frames} frames at 25 fps, 1280 x 720, 1 px noise, 8 % of the frames with only "
        "2 or 3 elements), each solved by `planecam.calibrate_sequence` (centre, principal "
        "point, alpha and k1 shared) and frame by frame by `planecam.estimate` (its defaults "
        f"for the image size). Errors against the truth, over the {len(both)} frames both "
        "solve; pitch error: RMS over the 1 m pitch grid points the true camera sees (as "
        "`benchmarks/pitch.py`).",
        "",
        "| | each frame alone | shared centre | ratio | floor |",
        "|---|---|---|---|---|",
        f"| median camera-centre error (m) | {s['median_centre_error_alone_m']:.3f} | "
        f"{s['median_centre_error_sequence_m']:.4f} | {s['centre_ratio']:.1f} | >= 5 |",
        f"| median pitch re-projection error (px) | {s['median_pitch_error_alone_px']:.2f} | "
        f"{s['median_pitch_error_sequence_px']:.2f} | {s['pitch_ratio']:.1f} | >= 2 |",
        "",
        f"- Frames that cannot be solved alone: {s['frames_not_solved_alone']}; solved within "
        f"the sequence: {s['of_them_solved_in_sequence']} (median pitch error "
        f"{s['median_pitch_error_of_them_px']:.2f} px).",
        f"- Coverage of f by +-2 std over {s['frames_in_coverage']} frames: "
        f"{100 * s['coverage_f_2std']:.1f} % (floor 93-97 %).",
        f"- A cut after frame {args.frames - 51}: {c['flagged_of_them']} of the "
        f"{c['second_camera_frames']} frames of the second camera flagged, "
        f"{c['flagged_first_camera_frames']} of the first camera's; the centre "
        f"{c['centre_error_m']:.3f} m off; `split_shots`: {c['split_shots']}.",
        f"- Time per {args.frames}-frame shot (median of {args.repeats} runs per shot, median "
        f"over shots): `calibrate_sequence` {s['median_sequence_ms_250']:.0f} ms on all "
        f"{m['cores']} cores, {s['median_sequence_1_thread_ms_250']:.0f} ms on one thread "
        f"(`threads=1`, the same answer); `estimate` frame by frame "
        f"{s['median_alone_ms_250']:.0f} ms (floor: 50 ms for the sequence). "
        f"CPU: {m['cpu']}, {m['cores']} cores, load average at the start "
        f"{m.get('load_average_at_start', 'n/a')}.",
        "",
        "Per shot:",
        "",
        "| seed | frames | weak | not solved alone | flagged | centre error (m) "
        "| alone: median centre error (m) | sequence (ms) | sequence, 1 thread (ms) "
        "| alone (ms) | iterations |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    md = "\n".join(lines) + "\n"
    for r in rows:
        md += (
            f"| {r['seed']} | {r['frames']} | {r['weak_frames']} | {r['not_solved_alone']} | "
            f"{len(r['flagged'])} | {r['centre_error_m']:.4f} | "
            f"{r['median_centre_error_alone_m']:.3f} | {r['sequence_ms']:.0f} | "
            f"{r['sequence_1_thread_ms']:.0f} | {r['alone_ms']:.0f} | {r['iterations']} |\n"
        )
    (HERE / "sequence.md").write_text(md)


if __name__ == "__main__":
    main()
