"""`planecam pitch FOLDER` on a folder of SoccerNet annotation files (issue 18: 10 000 files in
under a minute on 2 cores), and where its time goes.

The folder: `--frames` annotation JSONs written from `planecam.simulate_pitch_frames` (fixed
seed, 960 x 540, SoccerNet's normalised coordinates, 1 px noise) with bad files among them
(every 250th: a frame of two lines, a line with one point, a file that is not JSON, a frame
with an unknown element name that is skipped with a warning). Then:

- the whole command, `python -m planecam.cli pitch DIR --out OUT --no-progress`, in a new
  process each time (wall seconds, and the children's user + system CPU seconds), `--repeat`
  times; the median is quoted;
- the same run in this process through `planecam.cli.pitch.run_frames`, batched (the default:
  chunks of `CHUNK` frames through `estimate_batch`) and frame by frame (`solver=solve_frame`,
  the path before estimate_batch), and their outputs compared file by file (they must be
  identical);
- the parts of one run timed apart: reading and parsing the files, solving (batched on all
  cores, batched on one thread, and frame by frame), writing the camera JSONs and the CSV.

    python benchmarks/pitch_folder.py [--frames 10000] [--repeat 3] [--seed 0] [--folder DIR]

(`--folder`: keep the generated annotations there and reuse them on the next run.)

writes benchmarks/pitch_folder.json and benchmarks/pitch_folder.md and prints the table.
"""

from __future__ import annotations

import argparse
import filecmp
import io
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import planecam as pc
from planecam.cli.pitch import _read, camera_json, camera_row, run_frames
from planecam.pitch import soccer_pitch, soccernet_camera, solve_frame, solve_frames

HERE = Path(__file__).resolve().parent
SIZE = (960, 540)
FLOOR_SECONDS = 60.0


def machine() -> dict[str, Any]:
    """Cores, versions and the load average (this benchmark needs neither cv2 nor poselib)."""
    return {
        "cores": os.cpu_count(),
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "planecam": pc.__version__,
        "load_average_at_start": os.getloadavg()[0],
    }


def make_folder(folder: Path, n: int, seed: int) -> dict[str, int]:
    """`n` annotation files in `folder`; how many of each bad kind were written."""
    frames = pc.simulate_pitch_frames(seed, n, image_size=SIZE)
    bad = {"two_lines": 0, "one_point": 0, "not_json": 0, "unknown_name": 0}
    for i, o in enumerate(frames):
        ann: dict[str, Any] = o.to_soccernet()
        path = folder / f"{i:05d}.json"
        kind = i // 250 % 4 if i % 250 == 249 else -1
        if kind == 0:
            ann = dict(list(ann.items())[:2])
            bad["two_lines"] += 1
        elif kind == 1:
            name = next(iter(ann))
            ann[name] = ann[name][:1]
            bad["one_point"] += 1
        elif kind == 2:
            path.write_text("{not json")
            bad["not_json"] += 1
            continue
        elif kind == 3:
            ann["Stand roof"] = [{"x": 0.5, "y": 0.1}, {"x": 0.6, "y": 0.1}]
            bad["unknown_name"] += 1
        path.write_text(json.dumps(ann))
    return bad


def command(folder: Path, out: Path) -> tuple[float, float, int]:
    """One whole-process run: wall seconds, the child's CPU seconds, exit code."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "planecam.cli", "pitch", str(folder), "--out", str(out),
         "--no-progress"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        check=False,
    )  # fmt: skip
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, done.returncode


def in_process(folder: Path, out: Path, **kwargs: Any) -> tuple[float, str, str]:
    files = sorted(folder.glob("*.json"))
    stdout, stderr = io.StringIO(), io.StringIO()
    t0 = time.perf_counter()
    run_frames(files, SIZE, soccer_pitch(), out, None, stdout=stdout, stderr=stderr, **kwargs)
    return time.perf_counter() - t0, stdout.getvalue(), stderr.getvalue()


def same_outputs(a: Path, b: Path) -> bool:
    names = sorted(p.name for p in a.iterdir())
    if names != sorted(p.name for p in b.iterdir()):
        return False
    match, mismatch, errors = filecmp.cmpfiles(a, b, names, shallow=False)
    return not mismatch and not errors


def parts(folder: Path) -> dict[str, float]:
    """Seconds of each part of one run, timed apart."""
    pitch = soccer_pitch()
    files = sorted(folder.glob("*.json"))
    t0 = time.perf_counter()
    read = [_read(p, SIZE, pitch)[0] for p in files]
    t_read = time.perf_counter() - t0
    obs = [o for o in read if isinstance(o, pc.pitch.PitchObservations)]
    t0 = time.perf_counter()
    solved = solve_frames(obs)
    t_batch = time.perf_counter() - t0
    t0 = time.perf_counter()
    solve_frames(obs, threads=1)
    t_batch1 = time.perf_counter() - t0
    t0 = time.perf_counter()
    for o in obs:
        try:
            solve_frame(o)
        except pc.PlanecamError:
            pass
    t_single = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        rows = []
        for p, s in zip(files, solved):
            if isinstance(s, pc.PlanecamError):
                rows.append(camera_row(p.stem, None, str(s)))
                continue
            rows.append(camera_row(p.stem, s))
            cam = s.camera
            js = soccernet_camera(cam.K, cam.R, cam.t, cam.dist, cam.image_size)
            (Path(tmp) / f"camera_{p.stem}.json").write_text(camera_json(js) + "\n")
        t_write = time.perf_counter() - t0
    return {
        "read_and_parse": t_read,
        "solve_batch_all_cores": t_batch,
        "solve_batch_1_thread": t_batch1,
        "solve_frame_by_frame": t_single,
        "write_cameras_and_rows": t_write,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", type=int, default=10_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--folder", type=Path, help="where the annotations are kept (reused)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        folder = args.folder or root / "annotations"
        stamp = folder / "made.txt"
        t0 = time.perf_counter()
        made = f"{args.frames} {args.seed}"
        if stamp.is_file() and stamp.read_text().split("\n")[0] == made:
            bad = json.loads(stamp.read_text().split("\n")[1])
        else:
            folder.mkdir(parents=True, exist_ok=True)
            for old in folder.glob("*.json"):
                old.unlink()
            bad = make_folder(folder, args.frames, args.seed)
            stamp.write_text(f"{made}\n{json.dumps(bad)}\n")
        t_make = time.perf_counter() - t0
        info = machine()
        runs = []
        for k in range(args.repeat):
            wall, cpu, code = command(folder, root / f"out{k}")
            runs.append({"wall_s": wall, "cpu_s": cpu, "exit_code": code})
            print(f"run {k}: {wall:.2f} s wall, {cpu:.2f} s CPU, exit {code}", flush=True)
        t_batched, out_b, err_b = in_process(folder, root / "batched")
        t_single, out_s, err_s = in_process(folder, root / "single", solver=solve_frame)
        identical = (
            same_outputs(root / "batched", root / "single")
            and same_outputs(root / "batched", root / "out0")
            and out_b == out_s
            and err_b == err_s
        )
        split = parts(folder)
        failed = sum(1 for line in err_b.splitlines() if line.startswith("  ") and ".json:" in line)
    walls = [r["wall_s"] for r in runs]
    result = {
        "machine": info,
        "frames": args.frames,
        "seed": args.seed,
        "bad_files": bad,
        "frames_failed": failed,
        "make_folder_s": t_make,
        "command_runs": runs,
        "command_wall_median_s": float(np.median(walls)),
        "floor_s": FLOOR_SECONDS,
        "in_process_batched_s": t_batched,
        "in_process_frame_by_frame_s": t_single,
        "outputs_identical": identical,
        "parts_s": split,
        "load_average_at_end": os.getloadavg()[0],
    }
    (HERE / "pitch_folder.json").write_text(json.dumps(result, indent=2) + "\n")
    md = [
        f"# `planecam pitch FOLDER` on {args.frames} annotation files",
        "",
        f"Generated by `python benchmarks/pitch_folder.py --frames {args.frames} --repeat "
        f"{args.repeat} --seed {args.seed}` on {info['cores']} cores (load average "
        f"{info['load_average_at_start']:.2f} at the start, {result['load_average_at_end']:.2f} "
        "at the end; the machine is shared). "
        f"Bad files among them: {bad}; frames listed as failed: {failed}.",
        "",
        "| what | seconds |",
        "|---|---|",
        *(
            f"| whole command, run {k} (wall / CPU) | {r['wall_s']:.2f} / {r['cpu_s']:.2f} |"
            for k, r in enumerate(runs)
        ),
        f"| **whole command, median wall** (floor {FLOOR_SECONDS:.0f} s) | "
        f"**{result['command_wall_median_s']:.2f}** |",
        f"| in process, batched (`run_frames`) | {t_batched:.2f} |",
        f"| in process, frame by frame (`run_frames(solver=solve_frame)`) | {t_single:.2f} |",
        *(f"| part: {k.replace('_', ' ')} | {v:.2f} |" for k, v in split.items()),
        "",
        f"Outputs of the batched and the frame-by-frame runs identical (every camera JSON, the "
        f"CSV, stdout and stderr): **{identical}**.",
        "",
    ]
    (HERE / "pitch_folder.md").write_text("\n".join(md))
    print("\n".join(md))


if __name__ == "__main__":
    main()
