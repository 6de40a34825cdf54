"""`planecam.estimate_batch`: frames per second on one thread and on two (issue 19 floor: the
batch on 2 cores at least 1.8 times the single-thread rate).

Frames: `--frames` simulated broadcast frames of lines and circles
(`planecam.simulate_pitch_frames`, fixed seed, 1280 x 720, 1 px noise, k1 drawn from the prior)
and as many of keypoints (`planecam.simulate_broadcast`, the same cameras), each solved with
`estimate`'s defaults (image size given: principal point and k1 under their priors, square
pixels). Per kind of frame, the same frames:

- loop: a Python loop of `planecam.estimate(**frame, image_size=...)`, one call per frame (the
  single-thread rate the floor is measured against);
- batch, 1 thread: `planecam.estimate_batch(frames, image_size=..., threads=1)`;
- batch, 2 threads: `planecam.estimate_batch(frames, image_size=..., threads=2)`.

A round runs the loop, then the batch on 1, 2, 2 and 1 threads (a drift of the machine cancels
in the ratio), `--repeat` rounds; the median of the rounds is quoted (and the best).
The machine is shared: the load average is recorded at the start and the end.

    python benchmarks/batch.py [--frames 500] [--repeat 7] [--seed 0]

writes benchmarks/batch.json and benchmarks/batch.md and prints the table.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import resource
import sys
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np
import planecam as pc

HERE = Path(__file__).resolve().parent
SIZE = (1280, 720)
FLOOR = 1.8
KEYS = ("object_points", "image_points", "lines", "circles", "off_plane")


def machine() -> dict[str, Any]:
    return {
        "cores": os.cpu_count(),
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "planecam": pc.__version__,
        "load_average_at_start": os.getloadavg()[0],
    }


def pitch_frames(seed: int, n: int) -> list[dict[str, Any]]:
    out = []
    for o in pc.simulate_pitch_frames(seed, n, image_size=SIZE):
        kwargs = o.estimate_kwargs()
        out.append({k: kwargs[k] for k in KEYS if kwargs[k] is not None})
    return out


def point_frames(seed: int, n: int) -> list[dict[str, Any]]:
    return [
        {"object_points": f.object_points, "image_points": f.image_points}
        for f in pc.simulate_broadcast(seed, n, image_size=SIZE)
    ]


def loop(frames: list[dict[str, Any]]) -> None:
    for frame in frames:
        try:
            pc.estimate(**frame, image_size=SIZE)
        except pc.PlanecamError:
            pass


def runners(frames: list[dict[str, Any]]) -> dict[str, Callable[[], object]]:
    return {
        "loop of estimate": lambda: loop(frames),
        "estimate_batch, 1 thread": lambda: pc.estimate_batch(frames, image_size=SIZE, threads=1),
        "estimate_batch, 2 threads": lambda: pc.estimate_batch(frames, image_size=SIZE, threads=2),
    }


def cpu_seconds() -> float:
    """CPU seconds of this process, all threads."""
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _twin(kind: str, seed: int, n: int, conn: Any) -> None:
    """A process that solves the same frames with the 1-thread batch each time it is told."""
    frames = pitch_frames(seed, n) if kind == "lines and circles" else point_frames(seed, n)
    pc.estimate_batch(frames, image_size=SIZE, threads=1)  # warm-up
    while conn.recv():
        t0 = time.perf_counter()
        pc.estimate_batch(frames, image_size=SIZE, threads=1)
        conn.send(time.perf_counter() - t0)


class Ceiling:
    """What the machine gives two independent processes: two processes (spawned, so that
    nothing is shared with this one) each run the 1-thread batch on the same frames, first one
    alone, then both at once. The ceiling of a round is the two processes' joint rate over the
    one alone's: 2 on two equal, otherwise idle cores; less when the host slows one core (this
    machine is a virtual one whose two cores' speeds change with the host's other work, by up
    to 2 times, each on its own). No program on 2 threads can beat it in that round."""

    def __init__(self, kind: str, seed: int, n: int) -> None:
        ctx = mp.get_context("spawn")
        self.conns = []
        self.procs = []
        for _ in range(2):
            ours, theirs = ctx.Pipe()
            proc = ctx.Process(target=_twin, args=(kind, seed, n, theirs), daemon=True)
            proc.start()
            self.conns.append(ours)
            self.procs.append(proc)

    def round(self) -> float:
        a, b = self.conns
        a.send(True)
        alone = float(a.recv())
        a.send(True)
        b.send(True)
        both = [float(a.recv()), float(b.recv())]
        return alone / both[0] + alone / both[1]

    def close(self) -> None:
        for c in self.conns:
            c.send(False)
        for p in self.procs:
            p.join(timeout=60)


def measure(
    frames: list[dict[str, Any]], repeat: int, ceiling: Ceiling | None = None
) -> dict[str, dict[str, Any]]:
    run = runners(frames)
    seconds: dict[str, list[float]] = {name: [] for name in run}
    cpu: dict[str, list[float]] = {name: [] for name in run}
    for fn in run.values():  # warm-up
        fn()
    # A round: the loop, then the two batches in the order 1, 2, 2, 1 threads (each batch's
    # time in the round the mean of its two runs), so that a drift of the machine's speed
    # during the round cancels in their ratio.
    names = list(run)
    order = [names[0], names[1], names[2], names[2], names[1]]
    ceilings: list[float] = []
    for _ in range(repeat):
        if ceiling is not None:
            ceilings.append(ceiling.round())
        wall: dict[str, list[float]] = {name: [] for name in run}
        used: dict[str, list[float]] = {name: [] for name in run}
        for name in order:
            c0, t0 = cpu_seconds(), time.perf_counter()
            run[name]()
            wall[name].append(time.perf_counter() - t0)
            used[name].append(cpu_seconds() - c0)
        for name in run:
            seconds[name].append(float(np.mean(wall[name])))
            cpu[name].append(float(np.mean(used[name])))
    # The ratio within a round does not see the machine's speed drift between rounds (other
    # work on it): the median of those ratios.
    paired = {
        name: float(np.median(np.array(seconds["loop of estimate"]) / np.array(s)))
        for name, s in seconds.items()
    }
    ratios_1 = np.array(seconds["estimate_batch, 1 thread"]) / np.array(
        seconds["estimate_batch, 2 threads"]
    )
    paired_1 = float(np.median(ratios_1))
    spread_1 = [float(q) for q in np.quantile(ratios_1, [0.0, 0.25, 0.75, 1.0])]
    # The machine's ceiling in each round, and the batch's speed-up over it in the same round.
    machine_2 = float(np.median(ceilings)) if ceilings else float("nan")
    of_ceiling = float(np.median(ratios_1 / np.array(ceilings))) if ceilings else float("nan")
    return {
        name: {
            "paired_speedup_vs_loop": paired[name],
            "paired_speedup_vs_1_thread": paired_1,
            # The rounds' ratios of the 1-thread to the 2-thread batch: min, quartiles, max.
            "paired_speedup_vs_1_thread_spread": spread_1,
            # Two independent 1-thread processes over one (see Ceiling), median of the rounds.
            "two_processes_vs_one": machine_2,
            # The rounds' median of (2 threads / 1 thread) / (two processes / one).
            "speedup_of_two_processes": of_ceiling,
            "fps_median": len(frames) / float(np.median(s)),
            "fps_best": len(frames) / min(s),
            "ms_per_frame_median": 1e3 * float(np.median(s)) / len(frames),
            # CPU seconds over wall seconds: the cores the run actually got (2 threads on a
            # machine busy with other work get less than 2).
            "cores_used_median": float(np.median(np.array(cpu[name]) / np.array(s))),
        }
        for name, s in seconds.items()
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", type=int, default=500)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    info = machine()
    kinds = {
        "lines and circles": pitch_frames(args.seed, args.frames),
        "keypoints": point_frames(args.seed, args.frames),
    }
    results: dict[str, Any] = {}
    for kind, frames in kinds.items():
        ceiling = Ceiling(kind, args.seed, args.frames)
        rates = measure(frames, args.repeat, ceiling)
        ceiling.close()
        single = rates["loop of estimate"]["fps_median"]
        two = rates["estimate_batch, 2 threads"]["fps_median"]
        one = rates["estimate_batch, 1 thread"]["fps_median"]
        ok = int(pc.estimate_batch(frames, image_size=SIZE).ok.sum())
        results[kind] = {
            "frames": len(frames),
            "solved": ok,
            "rates": rates,
            "speedup_2_threads_vs_loop": two / single,
            "speedup_2_threads_vs_1_thread": two / one,
            "paired_speedup_2_threads_vs_loop": rates["estimate_batch, 2 threads"][
                "paired_speedup_vs_loop"
            ],
            "paired_speedup_2_threads_vs_1_thread": rates["estimate_batch, 2 threads"][
                "paired_speedup_vs_1_thread"
            ],
            "paired_speedup_2_threads_vs_1_thread_spread": rates["estimate_batch, 2 threads"][
                "paired_speedup_vs_1_thread_spread"
            ],
            "two_processes_vs_one": rates["estimate_batch, 2 threads"]["two_processes_vs_one"],
            "speedup_of_two_processes": rates["estimate_batch, 2 threads"][
                "speedup_of_two_processes"
            ],
        }
        print(kind, json.dumps(results[kind], indent=1), flush=True)
    info["load_average_at_end"] = os.getloadavg()[0]
    out = {"machine": info, "floor": FLOOR, "seed": args.seed, "results": results}
    (HERE / "batch.json").write_text(json.dumps(out, indent=2) + "\n")
    md = [
        "# `estimate_batch`: frames per second",
        "",
        f"Generated by `python benchmarks/batch.py --frames {args.frames} --repeat "
        f"{args.repeat} --seed {args.seed}` on {info['cores']} cores (load average "
        f"{info['load_average_at_start']:.2f} at the start, {info['load_average_at_end']:.2f} "
        "at the end; the machine is shared, so the rates move with the other work on it). "
        f"Medians over {args.repeat} rounds (best in brackets); cores: CPU seconds over wall "
        "seconds, the cores the run got (below 2 for the 2-thread run when another session "
        "kept a core busy: Linux's autogroup scheduler shares the cores equally between "
        "sessions, whatever their number of threads). Floor: 2 threads at least "
        f"{FLOOR}x the single-thread rate. The speed-ups are the medians of the ratios within "
        "a round (a round runs the loop, then the batch on 1, 2, 2 and 1 threads back to back, "
        "so the machine's drift between rounds, and a steady drift within one, cancel); the "
        "batch on 1 thread reads the frames' dicts on the calling thread "
        "while its one solving thread works, so it uses a little more than one core. Under "
        "the table, the spread of the rounds' ratios of 2 threads to 1 thread, and what the "
        "machine itself gives two processes in the same rounds (its two virtual cores' speeds "
        "change with the host's other work, each on its own).",
        "",
        "| frames | loop of `estimate` | batch, 1 thread | batch, 2 threads | 2 threads / loop "
        "| 2 threads / 1 thread |",
        "|---|---|---|---|---|---|",
    ]
    for kind, r in results.items():
        cells = [
            f"{v['fps_median']:.0f} ({v['fps_best']:.0f}) fps, {v['ms_per_frame_median']:.3f} ms, "
            f"{v['cores_used_median']:.2f} cores"
            for v in r["rates"].values()
        ]
        md.append(
            f"| {kind} ({r['frames']}, {r['solved']} solved) | "
            + " | ".join(cells)
            + f" | **{r['paired_speedup_2_threads_vs_loop']:.2f}x** "
            f"| **{r['paired_speedup_2_threads_vs_1_thread']:.2f}x** |"
        )
    md.append("")
    for kind, r in results.items():
        lo, q1, q3, hi = r["paired_speedup_2_threads_vs_1_thread_spread"]
        md.append(
            f"- {kind}: 2 threads / 1 thread over the {args.repeat} rounds: quartiles "
            f"{q1:.2f}x to {q3:.2f}x, all within {lo:.2f}x to {hi:.2f}x. The machine's "
            f"ceiling (two independent 1-thread processes over one, in the same rounds): "
            f"{r['two_processes_vs_one']:.2f}x; the batch's speed-up is "
            f"{100 * r['speedup_of_two_processes']:.0f} % of it (median of the rounds)."
        )
    md.append("")
    (HERE / "batch.md").write_text("\n".join(md))
    print("\n".join(md))


if __name__ == "__main__":
    main()
