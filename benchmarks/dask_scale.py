"""Per-frame cameras on Dask: frames per second serial vs a local cluster, its overhead, and the
time a season takes.

Observations from `planecam.dask.simulate_observations` (independent broadcast frames of
`simulate_broadcast`, 1280 x 720, 1 px noise, the visible pitch keypoints: median 11 per frame),
`--matches` matches of `--frames-per-match` frames, written as the Parquet dataset of
`planecam.dask.write_observations` (one file, one partition, per match). Measured:

- serial: `estimate_frames_serial` on the pandas frame in this process, and the bare
  `planecam.estimate` calls on the same arguments (the core's rate; the difference is the cost
  of turning rows into arguments and results into the table);
- the cluster: `LocalCluster(n_workers=--workers, threads_per_worker=1, processes=True)` on
  127.0.0.1, its start (cluster and client), the first run (the workers import planecam, pandas
  and pyarrow), then `--repeats` runs of `estimate_frames(read_observations(path)).compute()`
  (read the Parquet files, solve, gather the table), each checked equal to the serial table
  bit for bit; the same from an unpartitioned frame (`dd.from_pandas`), which shuffles on match;
- `estimate_frames_serial` in `--workers` plain processes at once, each on its share of the
  matches (no Dask): what the machine gives that many processes at the time (on a shared
  machine it may be no more than one);
- the serial table, the plain processes and the cluster run in `--repeats` interleaved rounds
  (the best of each reported), as the load of a shared machine changes; wall and CPU time (of
  this process, and of the worker processes, all their threads);
- the cost per partition: the same on `--tiny` matches of one frame each (one task per
  partition, nearly no work in it);
- a season, 380 matches x 135 000 frames (51.3 million), at the measured rate per worker core
  on N cores (the frames are independent: the time is the frames over N times the rate, plus
  the overheads measured here, which do not grow with N).

    python benchmarks/dask_scale.py [--matches 10] [--frames-per-match 2000] [--workers 2]

writes benchmarks/dask_scale.json and benchmarks/dask_scale.md and prints the tables.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import json
import multiprocessing
import os
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import dask.dataframe as dd
import pandas as pd
import planecam as pc
import planecam.dask as pcd
from _machine import machine
from distributed import Client, LocalCluster

SEASON_MATCHES = 380
FRAMES_PER_MATCH_25FPS = 135_000  # 90 minutes at 25 fps
SEASON_FRAMES = SEASON_MATCHES * FRAMES_PER_MATCH_25FPS
CORES = (2, 8, 32, 128, 512)


def timed(fn: Any) -> tuple[float, Any]:
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def cpu_timed(fn: Any) -> tuple[float, float, Any]:
    """Wall and CPU time of this process."""
    t, c = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - t, time.process_time() - c, out


def worker_cpu(client: Client) -> float:
    """The CPU seconds the worker processes have used (all their threads)."""
    return float(sum(client.run(time.process_time).values()))


def cluster_timed(client: Client, fn: Any) -> tuple[float, float, float, Any]:
    """Wall time, the workers' CPU time and this process's CPU time of `fn`."""
    w = worker_cpu(client)
    t, c = time.perf_counter(), time.process_time()
    out = fn()
    wall, cpu = time.perf_counter() - t, time.process_time() - c
    return wall, worker_cpu(client) - w, cpu, out


def process_pool(df: pd.DataFrame, workers: int) -> tuple[Any, list[pd.DataFrame]]:
    """`workers` plain processes (no Dask), warmed up, and each one's share of the matches."""
    matches = sorted(df["match"].unique())
    parts = [df[df["match"].isin(matches[i::workers])] for i in range(workers)]
    ctx = multiprocessing.get_context("spawn")
    pool = concurrent.futures.ProcessPoolExecutor(workers, mp_context=ctx)
    list(pool.map(pcd.estimate_frames_serial, [p.head(50) for p in parts]))  # the imports
    return pool, parts


def by_frame(df: pd.DataFrame) -> pd.DataFrame:
    return df.sort_values(["match", "frame"]).reset_index(drop=True)


def hours(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 2 * 3600:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def versions() -> dict[str, str]:
    import dask
    import distributed
    import pyarrow

    return {
        "dask": dask.__version__,
        "distributed": distributed.__version__,
        "pandas": pd.__version__,
        "pyarrow": pyarrow.__version__,
    }


def start_cluster(workers: int) -> tuple[LocalCluster, Client]:
    cluster = LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
    )
    return cluster, Client(cluster)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--matches", type=int, default=10)
    ap.add_argument("--frames-per-match", type=int, default=2000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--tiny", type=int, default=100, help="one-frame matches for the task cost")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path(__file__).parent)
    args = ap.parse_args()
    info = machine()
    n_frames = args.matches * args.frames_per_match

    t_sim, df = timed(
        lambda: pcd.simulate_observations(args.matches, args.frames_per_match, seed=args.seed)
    )
    tiny = pcd.simulate_observations(args.tiny, 1, seed=args.seed + 10_000)
    print(f"simulated {n_frames} frames ({len(df)} rows) in {t_sim:.1f} s")

    serial = pcd.estimate_frames_serial(df)
    obs = pcd.frames_to_observations(df)
    t_core = min(timed(lambda: [pc.estimate(**kw) for _, _, kw in obs])[0] for _ in range(2))
    n_ok = int((serial["status"] == "ok").sum())
    pool, pool_parts = process_pool(df, args.workers)

    with tempfile.TemporaryDirectory() as tmp:
        path, tiny_path = Path(tmp) / "obs", Path(tmp) / "tiny"
        t_write, _ = timed(lambda: pcd.write_observations(df, path))
        pcd.write_observations(tiny, tiny_path)
        t_start, (cluster, client) = timed(lambda: start_cluster(args.workers))
        print(f"cluster of {args.workers} workers started in {t_start:.1f} s")
        try:

            def run(where: Path) -> Any:
                return lambda: pcd.estimate_frames(pcd.read_observations(where)).compute()

            t_first, _ = timed(run(path))
            cpu0 = worker_cpu(client)
            time.sleep(2.0)
            idle_cpu = (worker_cpu(client) - cpu0) / 2.0  # heartbeats and the event loops
            # Rounds of the three, interleaved, as the load of the machine changes.
            runs = []  # (wall, worker CPU, client CPU)
            serial_runs = []  # (wall, CPU)
            pool_runs = []
            for _ in range(args.repeats):
                t, cpu, out = cpu_timed(lambda: pcd.estimate_frames_serial(df))
                serial_runs.append((t, cpu))
                pool_runs.append(
                    timed(lambda: list(pool.map(pcd.estimate_frames_serial, pool_parts)))[0]
                )
                wall, cpu, client_cpu, out = cluster_timed(client, run(path))
                runs.append((wall, cpu, client_cpu))
                pd.testing.assert_frame_equal(by_frame(out), serial, check_exact=True)
            t_serial = min(r[0] for r in serial_runs)
            cpu_serial = min(r[1] for r in serial_runs)
            t_pool = min(pool_runs)
            print(f"serial {t_serial:.2f} s, plain processes {t_pool:.2f} s")
            unpartitioned = dd.from_pandas(df, npartitions=args.matches, sort=False)
            t_shuffle, out = timed(lambda: pcd.estimate_frames(unpartitioned).compute())
            pd.testing.assert_frame_equal(by_frame(out), serial, check_exact=True)
            tiny_runs = [cluster_timed(client, run(tiny_path))[:3] for _ in range(args.repeats)]
        finally:
            pool.shutdown()
            t_stop, _ = timed(lambda: (client.close(), cluster.close()))

    t_dask, cpu_dask = min(r[0] for r in runs), min(r[1] for r in runs)
    per_frame_serial, per_frame_cpu = t_serial / n_frames, cpu_serial / n_frames
    # The cost of one partition beyond its frames, from the one-frame matches: the worker
    # cores run tasks of (overhead + one frame) side by side.
    t_tiny, cpu_tiny = min(r[0] for r in tiny_runs), min(r[1] for r in tiny_runs)
    per_partition = t_tiny * args.workers / args.tiny - per_frame_serial
    per_partition_cpu = cpu_tiny / args.tiny - per_frame_cpu
    dask_fps = n_frames / t_dask
    per_core = dask_fps / args.workers
    per_cpu_second = n_frames / cpu_dask
    season = {
        str(n): {
            "at_worker_cpu_rate_s": SEASON_FRAMES / (per_cpu_second * n),
            "at_measured_wall_rate_per_worker_s": SEASON_FRAMES / (per_core * n),
        }
        for n in CORES
    }
    load_end = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    record = {
        "config": {
            "matches": args.matches,
            "frames_per_match": args.frames_per_match,
            "frames": n_frames,
            "rows": len(df),
            "workers": args.workers,
            "repeats": args.repeats,
            "tiny_matches": args.tiny,
            "seed": args.seed,
        },
        "frames_ok": n_ok,
        "simulate_s": t_sim,
        "write_parquet_s": t_write,
        "serial": {
            "table_s": t_serial,
            "table_runs_s": [r[0] for r in serial_runs],
            "table_cpu_s": cpu_serial,
            "frames_per_s": n_frames / t_serial,
            "frames_per_cpu_s": n_frames / cpu_serial,
            "core_estimate_only_s": t_core,
            "core_frames_per_s": n_frames / t_core,
            "rows_to_arguments_and_table_us_per_frame": (t_serial - t_core) / n_frames * 1e6,
            "process_pool_s": t_pool,
            "process_pool_runs_s": pool_runs,
            "process_pool_speedup": t_serial / t_pool,
        },
        "dask": {
            "cluster_start_s": t_start,
            "cluster_stop_s": t_stop,
            "first_run_s": t_first,
            "idle_workers_cpu_s_per_s": idle_cpu,
            "runs_s": [r[0] for r in runs],
            "runs_worker_cpu_s": [r[1] for r in runs],
            "runs_client_cpu_s": [r[2] for r in runs],
            "best_s": t_dask,
            "median_s": statistics.median(r[0] for r in runs),
            "frames_per_s": dask_fps,
            "frames_per_s_per_worker": per_core,
            "frames_per_worker_cpu_s": per_cpu_second,
            "speedup_over_serial": t_serial / t_dask,
            "parallel_efficiency": t_serial / t_dask / args.workers,
            "identical_to_serial": True,  # asserted on every run
            "unpartitioned_with_shuffle_s": t_shuffle,
            "tiny_runs_s": [r[0] for r in tiny_runs],
            "tiny_runs_worker_cpu_s": [r[1] for r in tiny_runs],
            "per_partition_overhead_ms": per_partition * 1e3,
            "per_partition_overhead_worker_cpu_ms": per_partition_cpu * 1e3,
        },
        "season": {"frames": SEASON_FRAMES, "cores": season},
        "machine": {**info, **versions(), "load_average_at_end": load_end},
    }
    (args.out / "dask_scale.json").write_text(json.dumps(record, indent=2) + "\n")
    md = markdown(record)
    (args.out / "dask_scale.md").write_text(md)
    print(md)


def markdown(r: dict[str, Any]) -> str:
    c, s, d, m = r["config"], r["serial"], r["dask"], r["machine"]
    w = c["workers"]
    t_shuffle = d["unpartitioned_with_shuffle_s"]
    lines = [
        "# Per-frame cameras on Dask: serial vs a local cluster, and a season",
        "",
        f"`python benchmarks/dask_scale.py` ({c['frames']} frames: {c['matches']} matches x "
        f"{c['frames_per_match']} frames of `simulate_observations`, seed {c['seed']}, "
        f"{c['rows']} rows, {r['frames_ok']} frames solved); planecam {m['planecam']}, "
        f"dask {m['dask']}, pandas {m['pandas']}, pyarrow {m['pyarrow']}, "
        f"machine: {m['cpu']}, {m['cores']} cores, load average {m['load_average_at_start']:.2f}"
        f" at the start and {m['load_average_at_end']:.2f} at the end. The machine is shared "
        "with other jobs, so wall-clock rates here are floors and noisy; the CPU time each "
        "process used (all its threads) is what a dedicated core would give. The row of plain "
        "processes (no Dask) shows how much of the machine several processes of this run get "
        "at once; a speed-up near 1 or below there means the cores are taken by other jobs, "
        "and no scheduler can do better than that row.",
        "",
        "| path | wall | frames/s (wall) | CPU | frames per CPU second | note |",
        "|---|---|---|---|---|---|",
        f"| `planecam.estimate` alone (the core) | {s['core_estimate_only_s']:.2f} s | "
        f"{s['core_frames_per_s']:.0f} | | | one process, the arguments ready |",
        f"| `estimate_frames_serial` (pandas, one process) | {s['table_s']:.2f} s | "
        f"{s['frames_per_s']:.0f} | {s['table_cpu_s']:.2f} s | {s['frames_per_cpu_s']:.0f} | "
        f"rows to arguments and the table: "
        f"{s['rows_to_arguments_and_table_us_per_frame']:.0f} µs/frame (wall) |",
        f"| `estimate_frames(read_observations(...))`, {w} workers | {d['best_s']:.2f} s "
        f"(median {d['median_s']:.2f}) | {d['frames_per_s']:.0f} | "
        f"{min(d['runs_worker_cpu_s']):.2f} s on the workers, "
        f"{min(d['runs_client_cpu_s']):.2f} s on the client | "
        f"{d['frames_per_worker_cpu_s']:.0f} | wall speed-up "
        f"{d['speedup_over_serial']:.2f} ({d['parallel_efficiency']:.0%} of {w}); "
        "identical to the serial table on every run |",
        f"| `estimate_frames_serial` in {w} plain processes at once (no Dask) | "
        f"{s['process_pool_s']:.2f} s | {c['frames'] / s['process_pool_s']:.0f} | | | "
        f"speed-up {s['process_pool_speedup']:.2f}: what this machine gives {w} processes "
        "now |",
        f"| the same from `dd.from_pandas` (shuffle on match) | {t_shuffle:.2f} s | "
        f"{c['frames'] / t_shuffle:.0f} | | | |",
        "",
        "Overhead of the cluster:",
        "",
        f"- start (`LocalCluster` of {w} worker processes and the `Client`): "
        f"{d['cluster_start_s']:.1f} s; stop {d['cluster_stop_s']:.1f} s;",
        f"- idle, the {w} workers use {d['idle_workers_cpu_s_per_s'] * 1e3:.0f} ms of CPU per "
        "second together (heartbeats, event loops), counted in their CPU time above;",
        f"- the first run {d['first_run_s']:.2f} s against {d['best_s']:.2f} s for the next "
        "ones (the workers import planecam, pandas and pyarrow, the client Dask's DataFrame);",
        f"- per partition (task): {d['per_partition_overhead_ms']:.0f} ms of wall time "
        f"({d['per_partition_overhead_worker_cpu_ms']:.0f} ms of worker CPU) beyond its frames, "
        f"from {c['tiny_matches']} one-frame matches ({min(d['tiny_runs_s']):.2f} s); a "
        f"partition is a match, {FRAMES_PER_MATCH_25FPS} frames in a real one, so this is "
        "negligible there.",
        "",
        f"## A season: {r['season']['frames'] / 1e6:.1f} million frames",
        "",
        f"{SEASON_MATCHES} matches x {FRAMES_PER_MATCH_25FPS} frames (90 min at 25 fps), the "
        "frames independent, on N cores (one worker process of one thread each): at the "
        f"workers' rate per CPU second ({d['frames_per_worker_cpu_s']:.0f} frames, what a "
        "dedicated core gives, Dask's own work on the workers included), and at the wall-clock "
        f"rate per worker measured here ({d['frames_per_s_per_worker']:.0f} frames/s, on this "
        "shared machine). Cluster start and per-partition costs add seconds, not hours.",
        "",
        "| cores | at the workers' CPU rate | at the wall rate per worker here |",
        "|---|---|---|",
    ]
    for n, v in r["season"]["cores"].items():
        lines.append(
            f"| {n} | {hours(v['at_worker_cpu_rate_s'])} | "
            f"{hours(v['at_measured_wall_rate_per_worker_s'])} |"
        )
    lines.append("")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
