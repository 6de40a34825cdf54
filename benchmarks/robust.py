"""Robust estimation side by side: planecam.estimate_robust against the OpenCV chains
(findHomography with RANSAC, USAC_MAGSAC or USAC_ACCURATE, then initCameraMatrix2D and
solvePnP) and PoseLib's homography estimator followed by the paper's formula (eq. 10), on
the same scenes with outliers.

    pip install ".[bench]" && python benchmarks/robust.py

writes benchmarks/robust_results.json and benchmarks/robust_results.md and prints the table.

Scenes (fixed seed): a 1920 x 1080 image, principal point at its centre (known to every
method), f uniform in [800, 2500] px, alpha = 1 (OpenCV's and PoseLib's model; planecam
estimates alpha all the same), a plane tilted 0.4 to 1.1 rad ("general") or 0.05 to 0.15 rad
("near fronto-parallel") or turned about the camera x axis only with 0.02 to 0.06 rad about
y ("near axis-parallel"); N points of the plane's square [-1, 1]^2 that fall inside the image;
a fraction of them replaced by pixels uniform over the image (outliers), Gaussian noise on the
others. Half of the scenes are mirrored: plane coordinates (x, y) -> (-x, y), the other
handedness of the same kind of view. Every method gets the same inlier threshold, 4 sigma
(about 99.97 % of the Gaussian inliers), and otherwise its defaults (OpenCV: 2000 iterations,
confidence 0.995; PoseLib: 1000 to 100 000 iterations, 0.9999; planecam: up to 100 000,
0.9999, seed 0).

Reported per configuration: the median time per call, the inlier recall and precision
(pooled over the scenes, against the generated truth), the median relative error of f over
the answered scenes, how many scenes had no answer (an exception or no homography) and how
many answers were wrong (f off by more than 10 %). For planecam also the median f error of
`planecam.estimate` on the true inliers (the floor) and the number of "confident wrong"
answers (f off by more than 5 of its own standard deviations and by more than 10 %).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any, Callable

import cv2
import numpy as np
import planecam as pc
import poselib
from _machine import machine

HERE = Path(__file__).parent
W, H = 1920, 1080
PP = ((W - 1) / 2, (H - 1) / 2)


def rodrigues(rvec: Any) -> np.ndarray:
    return np.asarray(cv2.Rodrigues(np.asarray(rvec, float))[0])


def make_scene(
    rng: np.random.Generator, n: int, ratio: float, sigma: float, kind: str, mirrored: bool
) -> dict[str, Any]:
    while True:
        f = float(rng.uniform(800, 2500))
        if kind == "general":
            theta, phi = rng.uniform(0.4, 1.1), rng.uniform(0, 2 * np.pi)
            r = rodrigues(theta * np.array([np.cos(phi), np.sin(phi), 0])) @ rodrigues(
                [0, 0, rng.uniform(0, 2 * np.pi)]
            )
        elif kind == "near fronto-parallel":
            theta, phi = rng.uniform(0.05, 0.15), rng.uniform(0, 2 * np.pi)
            r = rodrigues(theta * np.array([np.cos(phi), np.sin(phi), 0])) @ rodrigues(
                [0, 0, rng.uniform(0, 2 * np.pi)]
            )
        else:  # near axis-parallel: plane normal nearly in the camera's y-z plane
            r = rodrigues([rng.uniform(0.5, 1.0), rng.uniform(0.02, 0.06), 0.0])
        depth = rng.uniform(2.5, 5)
        t = np.array([rng.uniform(-0.1, 0.1) * depth, rng.uniform(-0.1, 0.1) * depth, depth])
        k = np.array([[f, 0, PP[0]], [0, f, PP[1]], [0, 0, 1]])
        obj = rng.uniform(-1, 1, size=(20 * n, 2))
        xc = np.c_[obj, np.zeros(len(obj))] @ r.T + t
        front = xc[:, 2] > 0
        uv = xc @ k.T
        img = uv[:, :2] / np.where(front, uv[:, 2], 1.0)[:, None]
        inside = front & (img[:, 0] >= 0) & (img[:, 0] <= W - 1)
        inside &= (img[:, 1] >= 0) & (img[:, 1] <= H - 1)
        if inside.sum() < n:
            continue
        idx = np.flatnonzero(inside)[:n]
        obj, img = obj[idx], img[idx]
        break
    n_out = int(round(ratio * n))
    truth = np.ones(n, bool)
    out = rng.permutation(n)[:n_out]
    truth[out] = False
    noisy = img + rng.normal(0, sigma, size=img.shape)
    noisy[out] = np.c_[rng.uniform(0, W - 1, n_out), rng.uniform(0, H - 1, n_out)]
    if mirrored:
        obj = obj * np.array([-1.0, 1.0])
    return {"f": f, "obj": obj, "img": noisy, "truth": truth, "mirrored": mirrored}


# ---------------------------------------------------------------------------------------------
# The methods: each returns (f or None, inlier mask or None, std of f or None).

Result = tuple[float | None, np.ndarray | None, float | None]


def ours(s: dict[str, Any], threshold: float) -> Result:
    try:
        e = pc.estimate_robust(s["obj"], s["img"], principal_point=PP, threshold=threshold)
    except pc.PlanecamError:
        return None, None, None
    return e.f, e.inliers, e.std["f"]


def opencv(method: int) -> Callable[[dict[str, Any], float], Result]:
    def run(s: dict[str, Any], threshold: float) -> Result:
        obj, img = s["obj"], s["img"]
        h, mask = cv2.findHomography(obj, img, method, threshold)
        if h is None or mask is None:
            return None, None, None
        inl = mask.ravel().astype(bool)
        if inl.sum() < 4:
            return None, inl, None
        obj3 = np.c_[obj[inl], np.zeros(inl.sum())]
        try:
            k = cv2.initCameraMatrix2D(
                [obj3.astype(np.float32)], [img[inl].astype(np.float32)], (W, H), aspectRatio=0
            )
            ok, rvec, tvec = cv2.solvePnP(obj3, img[inl], k, None, flags=cv2.SOLVEPNP_IPPE)
        except cv2.error:
            return None, inl, None
        cv2.Rodrigues(rvec)
        return float(k[0, 0]), inl, None

    return run


def paper_formula(h: np.ndarray) -> float | None:
    """f from a homography by the paper's eq. (10), principal point PP."""
    hc = np.array([[1, 0, -PP[0]], [0, 1, -PP[1]], [0, 0, 1]]) @ h
    (h11, h12, _), (h21, h22, _), (h31, h32, _) = hc
    a = np.array([[h11 * h12, h21 * h22], [h11**2 - h12**2, h21**2 - h22**2]])
    b = np.array([-h31 * h32, h32**2 - h31**2])
    try:
        u, w = np.linalg.solve(a, b)
    except np.linalg.LinAlgError:
        return None
    if not (u > 0 and w > 0):
        return None
    return float(1 / np.sqrt(u))


def poselib_chain(s: dict[str, Any], threshold: float) -> Result:
    h, info = poselib.estimate_homography(s["obj"], s["img"], {"max_reproj_error": threshold})
    inl = np.asarray(info["inliers"], bool)
    return paper_formula(np.asarray(h)), inl, None


METHODS: dict[str, Callable[[dict[str, Any], float], Result]] = {
    "planecam.estimate_robust": ours,
    "OpenCV RANSAC chain": opencv(cv2.RANSAC),
    "OpenCV USAC_MAGSAC chain": opencv(cv2.USAC_MAGSAC),
    "OpenCV USAC_ACCURATE chain": opencv(cv2.USAC_ACCURATE),
    "PoseLib homography + eq. (10)": poselib_chain,
}


def timed(fn: Callable[[], Result], repeats: int) -> tuple[Result, float]:
    times = []
    out: Result = (None, None, None)
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return out, float(np.median(times))


def run_config(
    rng: np.random.Generator,
    n: int,
    ratio: float,
    sigma: float,
    kind: str,
    count: int,
    repeats: int,
) -> dict[str, Any]:
    threshold = 4 * sigma
    scenes = [make_scene(rng, n, ratio, sigma, kind, mirrored=i % 2 == 1) for i in range(count)]
    row: dict[str, Any] = {
        "points": n,
        "outliers": ratio,
        "noise": sigma,
        "kind": kind,
        "scenes": count,
        "threshold": threshold,
        "methods": {},
    }
    floor = []
    for s in scenes:
        try:
            e = pc.estimate(s["obj"][s["truth"]], s["img"][s["truth"]], principal_point=PP)
            floor.append(abs(e.f - s["f"]) / s["f"])
        except pc.PlanecamError:
            pass
    row["estimate_on_true_inliers_f_error_median"] = float(np.median(floor)) if floor else None
    for name, fn in METHODS.items():
        times, ferr, tp, fp, fn_, failed, wrong, confident_wrong = [], [], 0, 0, 0, 0, 0, 0
        by_hand = {"plain": [0, 0], "mirrored": [0, 0]}  # [correct, total]
        for s in scenes:
            (f, inl, fstd), dt = timed(lambda s=s, fn=fn: fn(s, threshold), repeats)
            times.append(dt)
            hand = "mirrored" if s["mirrored"] else "plain"
            by_hand[hand][1] += 1
            truth = s["truth"]
            if inl is not None:
                tp += int((inl & truth).sum())
                fp += int((inl & ~truth).sum())
                fn_ += int((~inl & truth).sum())
            else:
                fn_ += int(truth.sum())
            if f is None or not np.isfinite(f):
                failed += 1
                continue
            err = abs(f - s["f"]) / s["f"]
            ferr.append(err)
            if err > 0.1:
                wrong += 1
                if fstd is not None and abs(f - s["f"]) > 5 * fstd:
                    confident_wrong += 1
            else:
                by_hand[hand][0] += 1
        row["methods"][name] = {
            "time_ms_median": 1e3 * float(np.median(times)),
            "recall": tp / max(tp + fn_, 1),
            "precision": tp / max(tp + fp, 1) if tp + fp else None,
            "f_error_median": float(np.median(ferr)) if ferr else None,
            "no_answer": failed,
            "wrong": wrong,
            "confident_wrong": confident_wrong if name == "planecam.estimate_robust" else None,
            "correct_plain": by_hand["plain"],
            "correct_mirrored": by_hand["mirrored"],
        }
    return row


def fmt(x: float | None, spec: str) -> str:
    return "-" if x is None else format(x, spec)


def markdown(result: dict[str, Any]) -> str:
    lines = [
        "# Robust estimation: planecam against OpenCV and PoseLib",
        "",
        f"`python benchmarks/robust.py` ({result['scenes_per_config']} scenes per row, "
        f"{result['repeats']} timed calls per scene, seed {result['seed']}); machine: "
        f"{result['machine']['cpu']}, {result['machine']['cores']} cores, OpenCV "
        f"{result['machine']['opencv']}, PoseLib {result['machine']['poselib']}.",
        "",
        "Time: median per call (ms). Recall / precision of the inliers, pooled over the scenes. "
        "f err: median relative error of f over the answered scenes. fail: scenes without an "
        "answer; wrong: answers with f off by more than 10 %.",
        "",
        "| points | outliers | noise | view | method | time (ms) | recall | precision "
        "| f err | fail | wrong |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in result["rows"]:
        for name, m in row["methods"].items():
            lines.append(
                f"| {row['points']} | {row['outliers']:.1f} | {row['noise']:.1f} | {row['kind']} "
                f"| {name} | {m['time_ms_median']:.3f} | {fmt(m['recall'], '.4f')} "
                f"| {fmt(m['precision'], '.4f')} | {fmt(m['f_error_median'], '.2e')} "
                f"| {m['no_answer']} | {m['wrong']} |"
            )
        lines.append(
            f"| | | | | `estimate` on the true inliers | | | "
            f"| {fmt(row['estimate_on_true_inliers_f_error_median'], '.2e')} | | |"
        )
    lines += [
        "",
        "Correct answers (f within 10 %) by handedness of the plane coordinates, over all rows:",
        "",
        "| method | plain | mirrored (x -> -x) |",
        "|---|---|---|",
    ]
    for name in METHODS:
        plain = [0, 0]
        mirrored = [0, 0]
        for row in result["rows"]:
            m = row["methods"][name]
            plain = [a + b for a, b in zip(plain, m["correct_plain"])]
            mirrored = [a + b for a, b in zip(mirrored, m["correct_mirrored"])]
        lines.append(f"| {name} | {plain[0]} / {plain[1]} | {mirrored[0]} / {mirrored[1]} |")
    cw = sum(
        r["methods"]["planecam.estimate_robust"]["confident_wrong"] or 0 for r in result["rows"]
    )
    lines += [
        "",
        f"planecam answers wrong by more than 5 of its own standard deviations: {cw}.",
        "",
    ]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", type=int, default=8, help="scenes per configuration")
    ap.add_argument("--repeats", type=int, default=3, help="timed calls per scene")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=HERE)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    configs = [
        (n, ratio, sigma, "general")
        for n in (100, 1000)
        for ratio in (0.2, 0.5, 0.7, 0.9)
        for sigma in (0.5, 1.0)
    ]
    configs += [
        (1000, 0.5, 1.0, "near fronto-parallel"),
        (1000, 0.5, 1.0, "near axis-parallel"),
        (100, 0.5, 1.0, "near fronto-parallel"),
        (100, 0.5, 1.0, "near axis-parallel"),
    ]
    result: dict[str, Any] = {
        "machine": machine(),
        "seed": args.seed,
        "scenes_per_config": args.scenes,
        "repeats": args.repeats,
        "rows": [],
    }
    for n, ratio, sigma, kind in configs:
        row = run_config(rng, n, ratio, sigma, kind, args.scenes, args.repeats)
        result["rows"].append(row)
        m = row["methods"]["planecam.estimate_robust"]
        print(
            f"N={n} outliers={ratio} noise={sigma} {kind}: planecam {m['time_ms_median']:.3f} ms"
            f" recall {m['recall']:.4f}, RANSAC chain "
            f"{row['methods']['OpenCV RANSAC chain']['time_ms_median']:.3f} ms",
            flush=True,
        )
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "robust_results.json").write_text(json.dumps(result, indent=2) + "\n")
    md = markdown(result)
    (args.out / "robust_results.md").write_text(md)
    print(md)


if __name__ == "__main__":
    main()
