"""planecam side by side with OpenCV and PoseLib on the same random 4-point problems.

    python benchmarks/compare.py [--quick]

Needs the ``bench`` extra (``pip install ".[bench]"``: opencv-python-headless, poselib).
Measures, in one run:

- per-call time of ``planecam.solve_p4p``, of the OpenCV chain (findHomography +
  initCameraMatrix2D + solvePnP IPPE + Rodrigues) and of PoseLib's ``p4pf``, all with their
  inputs prepared beforehand (median over repeats of a loop over the problems);
- batch throughput of ``planecam.solve_p4p_batch`` at B = 200 000 (and B = 1 000);
- accuracy at 0.5 px Gaussian noise: median and 90th percentile of the relative errors of f
  and alpha, and the failures of each method counted honestly: planecam reports rows without
  a real solution (NoRealSolutionError / Status.NO_REAL_SOLUTION) or degenerate rows;
  OpenCV returns numbers for those rows too (it takes an absolute value), which we count;
  PoseLib's p4pf is a solver for non-planar points and returns no solution on a plane.

Prints a table and writes benchmarks/results.json and benchmarks/results.md.
"""

from __future__ import annotations

import argparse
import json
import time
import timeit
from pathlib import Path

import cv2
import numpy as np
import planecam as pc
import poselib
from _machine import machine

HERE = Path(__file__).parent
W, H = 1280, 960
PP = ((W - 1) / 2, (H - 1) / 2)  # OpenCV's initCameraMatrix2D uses the image centre


def rodrigues(rvec: np.ndarray) -> np.ndarray:
    return np.asarray(cv2.Rodrigues(np.asarray(rvec, float))[0])


def scenes(rng: np.random.Generator, count: int) -> list[dict]:
    """Random well-posed views of 4 points in [-1, 1]^2: f in [500, 3000] px, alpha in
    [0.7, 1.4], tilt 0.3 to 1.0 rad, principal point at the image centre."""
    out = []
    while len(out) < count:
        f = float(rng.uniform(500, 3000))
        alpha = float(rng.uniform(0.7, 1.4))
        theta, phi = rng.uniform(0.3, 1.0), rng.uniform(0, 2 * np.pi)
        r = rodrigues(theta * np.array([np.cos(phi), np.sin(phi), 0])) @ rodrigues(
            [0, 0, rng.uniform(0, 2 * np.pi)]
        )
        depth = rng.uniform(3, 8)
        t = np.array([rng.uniform(-0.2, 0.2) * depth, rng.uniform(-0.2, 0.2) * depth, depth])
        obj = rng.uniform(-1, 1, size=(4, 2))
        xc = np.c_[obj, np.zeros(4)] @ r.T + t
        if np.any(xc[:, 2] <= 0):
            continue
        k = np.array([[f, 0, PP[0]], [0, alpha * f, PP[1]], [0, 0, 1]])
        uv = xc @ k.T
        img = uv[:, :2] / uv[:, 2:]
        # No three points nearly collinear, in the plane or in the image.
        tri = [np.delete(np.arange(4), i) for i in range(4)]

        def area2(p: np.ndarray, a: int, b: int, c: int) -> float:
            (x1, y1), (x2, y2) = p[b] - p[a], p[c] - p[a]
            return float(abs(x1 * y2 - x2 * y1))

        area = min(area2(p, *abc) for p in (obj, img / f) for abc in tri)
        if area < 0.05:
            continue
        out.append({"f": f, "alpha": alpha, "R": r, "t": t, "obj": obj, "img": img})
    return out


def opencv_chain(
    obj2: np.ndarray, obj3: np.ndarray, obj3f: np.ndarray, img: np.ndarray, imgf: np.ndarray
):
    cv2.findHomography(obj2, img)
    k = cv2.initCameraMatrix2D([obj3f], [imgf], (W, H), aspectRatio=0)
    ok, rvec, tvec = cv2.solvePnP(obj3, img, k, None, flags=cv2.SOLVEPNP_IPPE)
    r, _ = cv2.Rodrigues(rvec)
    return k, r, tvec


def per_call_us(fn, inputs: list[tuple], repeats: int) -> float:
    def loop() -> None:
        for args in inputs:
            fn(*args)

    loop()
    times = [timeit.timeit(loop, number=1) / len(inputs) * 1e6 for _ in range(repeats)]
    return float(np.median(times))


def timing(problems: list[dict], repeats: int) -> dict:
    ours = [(p["obj"], p["img"], PP) for p in problems]
    cv_in = []
    pl_in = []
    for p in problems:
        obj3 = np.c_[p["obj"], np.zeros(4)]
        cv_in.append(
            (p["obj"], obj3, obj3.astype(np.float32), p["img"], p["img"].astype(np.float32))
        )
        pl_in.append((np.ascontiguousarray(p["img"] - PP), obj3, True))
    return {
        "planecam.solve_p4p": per_call_us(
            lambda o, i, c: pc.solve_p4p(o, i, principal_point=c), ours, repeats
        ),
        "OpenCV chain": per_call_us(opencv_chain, cv_in, repeats),
        "PoseLib p4pf": per_call_us(poselib.p4pf, pl_in, repeats),
    }


def throughput(problems: list[dict], b: int, repeats: int) -> float:
    """Problems per second of solve_p4p_batch, per-problem object and principal points."""
    reps = -(-b // len(problems))
    obj = np.tile(np.stack([p["obj"] for p in problems]), (reps, 1, 1))[:b]
    img = np.tile(np.stack([p["img"] for p in problems]), (reps, 1, 1))[:b]
    pp = np.tile(np.array(PP), (b, 1))
    pc.solve_p4p_batch(obj, img, pp)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        pc.solve_p4p_batch(obj, img, pp)
        times.append(time.perf_counter() - t0)
    return b / float(np.median(times))


def rel_stats(errors: list[float]) -> dict:
    if not errors:
        return {"median": None, "p90": None}
    return {"median": float(np.median(errors)), "p90": float(np.percentile(errors, 90))}


def accuracy(problems: list[dict], noise: float, rng: np.random.Generator) -> dict:
    noisy = [p["img"] + rng.normal(scale=noise, size=(4, 2)) for p in problems]
    res = pc.solve_p4p_batch(np.stack([p["obj"] for p in problems]), np.stack(noisy), PP)
    ours_f, ours_a, cv_f, cv_a, cv_on_failed = [], [], [], [], 0
    pl_solved = 0
    for i, (p, img) in enumerate(zip(problems, noisy)):
        obj3 = np.c_[p["obj"], np.zeros(4)]
        if res.ok[i]:
            ours_f.append(abs(res.f[i] - p["f"]) / p["f"])
            ours_a.append(abs(res.alpha[i] - p["alpha"]) / p["alpha"])
        k, _, _ = opencv_chain(p["obj"], obj3, obj3.astype(np.float32), img, img.astype(np.float32))
        fx, fy = k[0, 0], k[1, 1]
        if res.ok[i]:
            cv_f.append(abs(fx - p["f"]) / p["f"])
            cv_a.append(abs(fy / fx - p["alpha"]) / p["alpha"])
        elif np.isfinite(fx) and np.isfinite(fy):
            cv_on_failed += 1
        poses, _ = poselib.p4pf(np.ascontiguousarray(img - PP), obj3, True)
        pl_solved += len(poses) > 0
    counts = {s.name: int((res.status == s).sum()) for s in pc.Status}
    return {
        "noise_px": noise,
        "problems": len(problems),
        "planecam": {"f": rel_stats(ours_f), "alpha": rel_stats(ours_a), "status": counts},
        "OpenCV chain": {
            "f": rel_stats(cv_f),
            "alpha": rel_stats(cv_a),
            "numbers_where_no_real_solution_or_degenerate": cv_on_failed,
        },
        "PoseLib p4pf": {"problems_with_a_solution": int(pl_solved)},
    }


def fmt(x: float | None, spec: str = ".2e") -> str:
    return "-" if x is None else format(x, spec)


def markdown(r: dict) -> str:
    t, a, m = r["per_call_us"], r["accuracy"], r["machine"]
    base = t["planecam.solve_p4p"]
    load = fmt(m["load_average_at_start"], ".2f")
    lines = [
        f"Machine: {m['cpu']}, {m['cores']} cores (load average {load}"
        f" at start); Python {m['python']}, OpenCV {m['opencv']}, PoseLib {m['poselib']}.",
        "",
        "| 4 points, per Python call | time (us) | vs planecam |",
        "|---|---|---|",
    ]
    for name, us in t.items():
        lines.append(f"| {name} | {us:.2f} | {us / base:.1f}x |")
    lines += ["", "| solve_p4p_batch | problems / s |", "|---|---|"]
    for b, rate in r["batch_per_s"].items():
        lines.append(f"| B = {int(b):,} | {rate / 1e6:.2f} M |")
    ours, cv = a["planecam"], a["OpenCV chain"]
    st, n = ours["status"], a["problems"]
    failed = n - st["OK"]
    cv_numbers = cv["numbers_where_no_real_solution_or_degenerate"]
    pl_none = n - a["PoseLib p4pf"]["problems_with_a_solution"]
    lines += [
        "",
        f"Accuracy on {n} problems with {a['noise_px']} px noise (relative errors, median / 90th "
        "percentile, over the rows planecam solves):",
        "",
        "| method | f | alpha | failures |",
        "|---|---|---|---|",
        f"| planecam | {fmt(ours['f']['median'])} / {fmt(ours['f']['p90'])} | "
        f"{fmt(ours['alpha']['median'])} / {fmt(ours['alpha']['p90'])} | "
        f"{st['NO_REAL_SOLUTION']} no real solution, {st['DEGENERATE']} degenerate (reported) |",
        f"| OpenCV chain | {fmt(cv['f']['median'])} / {fmt(cv['f']['p90'])} | "
        f"{fmt(cv['alpha']['median'])} / {fmt(cv['alpha']['p90'])} | "
        f"returns finite numbers on {cv_numbers} of those {failed} rows |",
        f"| PoseLib p4pf | - | - | no solution on {pl_none} of {n} (not a planar solver) |",
    ]
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats (a smoke run)")
    args = ap.parse_args()
    repeats = 3 if args.quick else 15
    rng = np.random.default_rng(2001)
    problems = scenes(rng, 500)
    result = {
        "machine": machine(),
        "per_call_us": timing(problems, repeats),
        "batch_per_s": {str(b): throughput(problems, b, repeats) for b in (1_000, 200_000)},
        "accuracy": accuracy(scenes(rng, 300 if args.quick else 5000), 0.5, rng),
    }
    md = markdown(result)
    print(md)
    (HERE / "results.json").write_text(json.dumps(result, indent=2) + "\n")
    (HERE / "results.md").write_text(md)


if __name__ == "__main__":
    main()
