"""Sports-field frames from lines and circles: the SoccerNet baseline's method and
`cv2.calibrateCamera` on line intersections, on simulated broadcast frames (issue 18).

Frames from `planecam.simulate_pitch_frames` (fixed seed, 1280 x 720, 1 px noise): the cameras
of `simulate_broadcast`, and per frame each visible element's visible ends plus 3 interior
points, 9 points along each visible circle or arc, goal posts and crossbars as 3-D segments.
Two configurations: "centre" (principal point at the image centre, no distortion: the peers'
camera model is exact) and "prior" (the generator's defaults: the principal point offset and k1
drawn from `estimate`'s priors, as a real broadcast frame).

Methods:

- `sn_baseline`: sn-calibration's `src/baseline_cameras.py` (SoccerNet): each element's first
  two points (the visible ends) give its image line; at least 4 lines of the plane; a
  homography by the normalised line DLT (l_plane ~ H^T l_image; points normalised to mean
  distance sqrt(2) around their centroid, Hartley; for lines, Dubrofsky & Woodham 2008 and
  Zeng, Deng & Hu 2008: lines transform by T^-T); the camera from the image of the absolute
  conic with square pixels and zero skew, the principal point constrained on the ray through
  the image centre then set there (their `estimate_calibration_matrix_from_plane_homography`,
  Hartley & Zisserman Alg. 8.2), the pose from the homography (their `from_homography`), then
  `cv2.solvePnPRefineLM` on the template keypoints matched to the nearest annotated end within
  100 px (their `refine_camera`). Their principal point is (W/2, H/2); here the image centre
  ((W - 1) / 2, (H - 1) / 2) in planecam's pixel convention, the one the generator uses.
- `cv_intersections`: the challenge's leading entries: the pairwise intersections of the
  annotated plane lines that fall in the image (`PitchObservations.line_intersections`) into
  `cv2.calibrateCamera` with CALIB_USE_INTRINSIC_GUESS | CALIB_FIX_PRINCIPAL_POINT |
  CALIB_FIX_ASPECT_RATIO | CALIB_ZERO_TANGENT_DIST | CALIB_FIX_K1..K3, K started at f = W and
  the image centre; at least 4 intersections.
- `planecam_fit`: `planecam.pitch.solve_frame`, `pc.estimate(..., lines=, circles=)`.
- `true camera (reference)`: the frame's true camera, the ceiling of the JaC columns (1 px
  noise, and the evaluator's own edge effects, see docs/pitch.md).

Reported per method and configuration: the pitch re-projection error (per frame the RMS
distance between the true and the estimated projection of the pitch points on a 1 m grid that
the true camera sees; the median over all frames, a failure counting as infinite), the share of
frames with a camera (completeness), the mean JaC@5/@10/@20 (`planecam.pitch.jac`,
sn-calibration's evaluator, against the frame's own noisy annotations) over the frames with a
camera, JaC@5 over the frames with 4 or more plane lines, and the time per frame (median).

Also the time of one Python call of `pc.estimate` (issue 18's floor: at most 0.5 ms) on frames
of 9 to 11 lines with 4 points each (the visible ends and 2 interior points) and one circle of
9 points, no keypoints, defaults (square pixels, `image_size` given): the best of 5 runs of 20
calls per frame, the median over 20 such frames of the "prior" configuration.

    python benchmarks/pitch.py [--frames 1000] [--seed 0]

writes benchmarks/pitch.json and benchmarks/pitch.md and prints the table.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import Any, Callable, Optional

import cv2
import numpy as np
import planecam as pc
from _machine import machine
from planecam.pitch import (
    PitchCamera,
    PitchObservations,
    jac,
    soccer_pitch,
    solve_frame,
)

PITCH = soccer_pitch()
THRESHOLDS = (5, 10, 20)
Fit = Callable[[PitchObservations], Optional[PitchCamera]]


# --------------------------------------------------------------------------------------------
# The SoccerNet baseline


def normalization_transform(points: np.ndarray) -> np.ndarray:
    """The similarity moving the points' centroid to 0 and their mean distance to sqrt(2)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    c = p.mean(axis=0)
    d = float(np.hypot(*(p - c).T).mean())
    s = math.sqrt(2) / d if d > 0 else 1.0
    return np.array([[s, 0, -s * c[0]], [0, s, -s * c[1]], [0, 0, 1.0]])


def line_dlt(plane_lines: np.ndarray, image_lines: np.ndarray, T1: np.ndarray, T2: np.ndarray):
    """H (plane -> image) with l_plane ~ H^T l_image, normalised by T1 (plane) and T2 (image):
    per line pair the first two rows of [l_plane]_x H^T l_image = 0."""
    rows = []
    for a, b in zip(plane_lines, image_lines):
        a = np.linalg.inv(T1).T @ a
        b = np.linalg.inv(T2).T @ b
        u, v, w = a
        cross = np.array([[0, -w, v], [w, 0, -u]])
        # (H^T b)_j = sum_i H[i, j] b_i: coefficient of H[i, j] is b_i.
        M = np.zeros((3, 9))
        for i in range(3):
            for j in range(3):
                M[j, 3 * i + j] = b[i]
        rows.append(cross @ M)
    A = np.vstack(rows)
    _, s, vt = np.linalg.svd(A)
    if s[-1] <= 0 and s[-2] <= 0:
        return None
    Hn = vt[-1].reshape(3, 3)
    H = np.linalg.inv(T2) @ Hn @ T1
    return H / H[2, 2]


def _sym(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Coefficients of a^T W b in (w11, w12, w22, w13, w23, w33) for a symmetric W."""
    return np.array(
        [
            a[0] * b[0],
            a[0] * b[1] + a[1] * b[0],
            a[1] * b[1],
            a[0] * b[2] + a[2] * b[0],
            a[1] * b[2] + a[2] * b[1],
            a[2] * b[2],
        ]
    )


def camera_from_homography(H: np.ndarray, size: tuple[int, int]):
    """SoccerNet's `from_homography`: K from the IAC (square pixels, zero skew, the principal
    point on the ray through the image centre, then put at the centre), R and t from H."""
    cx, cy = (size[0] - 1) / 2.0, (size[1] - 1) / 2.0
    h1, h2 = H[:, 0], H[:, 1]
    A = np.array(
        [
            [0, 1, 0, 0, 0, 0],
            [1, 0, -1, 0, 0, 0],
            [0, 0, 0, cy / cx, -1, 0],
            _sym(h1, h2),
            _sym(h1, h1) - _sym(h2, h2),
        ]
    )
    w = np.linalg.svd(A)[2][-1]
    w = w / w[5]
    W = np.array([[w[0], w[1], w[3]], [w[1], w[2], w[4]], [w[3], w[4], w[5]]])
    try:
        L = np.linalg.cholesky(W)
    except np.linalg.LinAlgError:
        return None
    K = np.linalg.inv(L.T)
    K /= K[2, 2]
    K = np.array([[K[0, 0], 0, cx], [0, K[1, 1], cy], [0, 0, 1.0]])
    hp = np.linalg.inv(K) @ H
    l1, l2 = 1 / np.linalg.norm(hp[:, 0]), 1 / np.linalg.norm(hp[:, 1])
    r0, r1 = hp[:, 0] * l1, hp[:, 1] * l2
    R = np.column_stack((r0, r1, np.cross(r0, r1)))
    u, _, vt = np.linalg.svd(R)
    R = u @ vt
    if np.linalg.det(R) < 0:
        u[:, 2] *= -1
        R = u @ vt
    return K, R, hp[:, 2] * math.sqrt(l1 * l2)


def sn_baseline(obs: PitchObservations) -> PitchCamera | None:
    """sn-calibration's baseline_cameras.py on one frame (see the module docstring)."""
    size = obs.image_size
    elements = [(n, px) for n, _, px in obs.lines] + [(c[0], c[3]) for c in obs.circles]
    elements = [(n, px) for n, px in elements if n != "Circle central"]
    ends = _extremity_keys()
    matches: dict[str, list[np.ndarray]] = {}
    src: list[np.ndarray] = []
    plane_lines, image_lines = [], []
    for name, px in elements:
        p1, p2 = np.r_[px[0], 1.0], np.r_[px[1], 1.0]
        src += [p1, p2]
        for key in ends[name]:
            matches.setdefault(key, []).extend([p1, p2])
        seg = PITCH.segments.get(name)
        if seg is None or seg[:, 2].any():
            continue  # circles and goal elements: no plane line
        image_lines.append(np.cross(p1, p2))
        plane_lines.append(np.cross(np.r_[seg[0, :2], 1], np.r_[seg[1, :2], 1]))
    if len(plane_lines) < 4:
        return None
    T1 = normalization_transform(np.array([PITCH.keypoints[k][:2] for k in matches]))
    T2 = normalization_transform(np.array(src)[:, :2])
    H = line_dlt(np.array(plane_lines), np.array(image_lines), T1, T2)
    if H is None:
        return None
    cam = camera_from_homography(H, size)
    if cam is None:
        return None
    K, R, t = cam
    obj, img = [], []
    for key, candidates in matches.items():
        X = PITCH.keypoints[key]
        xc = R @ X + t
        if xc[2] <= 1e-3:
            continue
        p = (K @ xc)[:2] / xc[2]
        if 0 < p[0] < size[0] and 0 < p[1] < size[1]:
            c = np.array(candidates)[:, :2]
            d = np.hypot(*(c - p).T)
            if d.min() < 100:
                obj.append(X)
                img.append(c[int(np.argmin(d))])
    if len(obj) > 3:
        rvec, _ = cv2.Rodrigues(R)
        crit = (cv2.TERM_CRITERIA_MAX_ITER + cv2.TERM_CRITERIA_EPS, 20000, 0.00001)
        # tvec as (3, 1): OpenCV 5 misreads a (3,) array here (their code passes (3,)).
        rvec, tvec = cv2.solvePnPRefineLM(
            np.array(obj, np.float64), np.array(img, np.float64), K, None, rvec,
            t.reshape(3, 1).copy(), crit,
        )  # fmt: skip
        R, t = cv2.Rodrigues(rvec)[0], tvec.ravel()
    return PitchCamera(K, R, t, np.zeros(5), size)


_ENDS: dict[str, tuple[str, ...]] = {}


def _extremity_keys() -> dict[str, tuple[str, ...]]:
    """SoccerNet's `line_extremities_keys`: each element's two end keypoints."""
    if not _ENDS:
        for name, seg in PITCH.segments.items():
            _ENDS[name] = tuple(
                next(k for k, v in PITCH.keypoints.items() if np.array_equal(v, end)) for end in seg
            )
        _ENDS["Circle left"] = (
            "TL_16M_LINE_AND_PENALTY_ARC_INTERSECTION",
            "BL_16M_LINE_AND_PENALTY_ARC_INTERSECTION",
        )
        _ENDS["Circle right"] = (
            "TR_16M_LINE_AND_PENALTY_ARC_INTERSECTION",
            "BR_16M_LINE_AND_PENALTY_ARC_INTERSECTION",
        )
    return _ENDS


# --------------------------------------------------------------------------------------------
# cv2.calibrateCamera on line intersections

CV_FLAGS = (
    cv2.CALIB_USE_INTRINSIC_GUESS
    | cv2.CALIB_FIX_PRINCIPAL_POINT
    | cv2.CALIB_FIX_ASPECT_RATIO
    | cv2.CALIB_ZERO_TANGENT_DIST
    | cv2.CALIB_FIX_K1
    | cv2.CALIB_FIX_K2
    | cv2.CALIB_FIX_K3
)


def cv_intersections(obs: PitchObservations) -> PitchCamera | None:
    _, plane, px = obs.line_intersections()
    if len(plane) < 4:
        return None
    w, h = obs.image_size
    K0 = np.array([[float(w), 0, (w - 1) / 2.0], [0, float(w), (h - 1) / 2.0], [0, 0, 1]])
    obj = np.c_[plane, np.zeros(len(plane))].astype(np.float32)
    try:
        _, K, d, rvecs, tvecs = cv2.calibrateCamera(
            [obj], [px.astype(np.float32)], (w, h), K0, np.zeros(5), flags=CV_FLAGS
        )
    except cv2.error:
        return None
    R = cv2.Rodrigues(rvecs[0])[0]
    return PitchCamera(K, R, tvecs[0].ravel(), np.zeros(5), obs.image_size)


# --------------------------------------------------------------------------------------------
# planecam


def planecam_fit(obs: PitchObservations) -> PitchCamera | None:
    """The planned `pc.estimate(..., lines=, circles=)` through `solve_frame`."""
    try:
        return solve_frame(obs).camera
    except pc.PlanecamError:
        return None


# --------------------------------------------------------------------------------------------
# Metrics

_GRID = np.array(
    [(x, y, 0.0) for x in np.arange(-52.5, 52.51, 1.0) for y in np.arange(-34.0, 34.01, 1.0)]
)


def visible_pitch(truth: PitchCamera) -> tuple[np.ndarray, np.ndarray]:
    """The 1 m pitch grid points the true camera sees, and their true pixels."""
    cam = _GRID @ truth.R.T + truth.t
    ok = cam[:, 2] > 0.5
    k1 = truth.dist[0]
    if k1 < 0:
        r2 = (cam[:, 0] ** 2 + cam[:, 1] ** 2) / np.maximum(cam[:, 2], 1e-9) ** 2
        ok &= r2 < 1 / (3 * -k1)
    pts = _GRID[ok]
    px = pc.project_points(pts, truth.K, truth.dist, truth.R, truth.t)
    w, h = truth.image_size
    inside = (px[:, 0] >= 0) & (px[:, 0] <= w - 1) & (px[:, 1] >= 0) & (px[:, 1] <= h - 1)
    return pts[inside], px[inside]


def pitch_error(est: PitchCamera, truth: PitchCamera) -> float:
    pts, px = visible_pitch(truth)
    if len(pts) == 0:
        return math.nan
    hom = (pts @ est.R.T + est.t) @ est.K.T
    if (hom[:, 2] <= 0).any():
        return math.inf
    if est.dist.any():
        guess = pc.project_points(pts, est.K, est.dist, est.R, est.t)
    else:
        guess = hom[:, :2] / hom[:, 2:]
    return float(np.sqrt(np.mean(np.sum((guess - px) ** 2, axis=1))))


def evaluate(fit: Fit, frames: list[PitchObservations]) -> dict[str, Any]:
    errors, times, jacs = [], [], {t: [] for t in THRESHOLDS}
    jac5_4 = []
    for o in frames:
        assert o.truth is not None
        t0 = time.perf_counter()
        cam = fit(o)
        times.append(time.perf_counter() - t0)
        n_plane = sum(s.shape == (2, 2) for _, s, _ in o.lines)
        if cam is None:
            errors.append(math.inf)
            for t in THRESHOLDS:
                jacs[t].append(None)
            if n_plane >= 4:
                jac5_4.append(0.0)
            continue
        errors.append(pitch_error(cam, o.truth))
        for t in THRESHOLDS:
            jacs[t].append(jac(o, cam.K, cam.R, cam.t, cam.dist, o.image_size, t).value)
        if n_plane >= 4:
            jac5_4.append(jacs[5][-1])
    got = [e for e in errors if math.isfinite(e)]
    out: dict[str, Any] = {
        "frames": len(frames),
        "completeness": float(np.mean([j is not None for j in jacs[5]])),
        "median_pitch_error_px": float(np.median(errors)),
        "p90_pitch_error_px": float(np.percentile(errors, 90)),
        "median_pitch_error_solved_px": float(np.median(got)) if got else math.nan,
        "jac5_4lines": float(np.mean(jac5_4)) if jac5_4 else math.nan,
        "median_time_ms": 1000 * float(np.median(times)),
    }
    for t in THRESHOLDS:
        vals = [v for v in jacs[t] if v is not None]
        out[f"jac{t}"] = float(np.mean(vals)) if vals else math.nan
    return out


def true_camera(obs: PitchObservations) -> PitchCamera | None:
    """The reference: the frame's true camera (the metric's ceiling at this noise)."""
    return obs.truth


METHODS: dict[str, Fit] = {
    "true camera (reference)": true_camera,
    "SoccerNet baseline (line DLT + IAC)": sn_baseline,
    "cv2.calibrateCamera on intersections": cv_intersections,
    "planecam_fit (lines + circles)": planecam_fit,
}


def table(results: dict[str, dict[str, dict[str, Any]]]) -> str:
    lines = [
        "| frames | method | median pitch error (px) | p90 (px) | completeness | JaC@5 | "
        "JaC@10 | JaC@20 | JaC@5, >= 4 lines | ms / frame |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for config, per in results.items():
        for name, r in per.items():
            if "skipped" in r:
                lines.append(f"| {config} | {name} | skipped: {r['skipped']} |||||||||")
                continue
            lines.append(
                f"| {config} | {name} | {r['median_pitch_error_px']:.2f} | "
                f"{r['p90_pitch_error_px']:.1f} | {r['completeness']:.3f} | {r['jac5']:.3f} | "
                f"{r['jac10']:.3f} | {r['jac20']:.3f} | {r['jac5_4lines']:.3f} | "
                f"{r['median_time_ms']:.2f} |"
            )
    return "\n".join(lines)


def estimate_call_time(seed: int) -> dict[str, Any]:
    """ms per Python call of `pc.estimate` on frames of about 10 lines x 4 points and one
    circle (see the module docs)."""
    frames = pc.simulate_pitch_frames(seed, 400, interior=2)
    chosen = []
    for o in frames:
        kw = o.estimate_kwargs()
        if kw.get("off_plane") is None:
            kw.pop("off_plane")
        if 9 <= len(kw["lines"]) <= 11 and len(kw["circles"]) == 1 and not o.keypoints:
            chosen.append(kw)
        if len(chosen) == 20:
            break
    per_frame = []
    for kw in chosen:
        pc.estimate(**kw)
        runs = []
        for _ in range(5):
            t0 = time.perf_counter()
            for _ in range(20):
                pc.estimate(**kw)
            runs.append((time.perf_counter() - t0) / 20)
        per_frame.append(1000 * min(runs))
    return {
        "frames": len(chosen),
        "median_ms_per_call": float(np.median(per_frame)),
        "min_ms_per_call": float(np.min(per_frame)),
        "max_ms_per_call": float(np.max(per_frame)),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path(__file__).parent)
    args = ap.parse_args()
    configs = {
        "centre, no distortion": {"principal_point": "centre", "distortion": False},
        "prior (pp offset, k1)": {"principal_point": "prior", "distortion": True},
    }
    results: dict[str, dict[str, dict[str, Any]]] = {}
    stats: dict[str, Any] = {}
    for config, kwargs in configs.items():
        frames = pc.simulate_pitch_frames(args.seed, args.frames, noise=1.0, **kwargs)
        n_lines = np.array([len(o.lines) for o in frames])
        n_plane = np.array([sum(s.shape == (2, 2) for _, s, _ in o.lines) for o in frames])
        stats[config] = {
            "lines_per_frame_counts": np.bincount(n_lines).tolist(),
            "median_lines": float(np.median(n_lines)),
            "share_4_plane_lines": float(np.mean(n_plane >= 4)),
            "share_with_circle": float(np.mean([len(o.circles) > 0 for o in frames])),
        }
        results[config] = {}
        for name, fit in METHODS.items():
            results[config][name] = evaluate(fit, frames)
            print(config, name, json.dumps(results[config][name]))
    text = table(results)
    print(text)
    call = estimate_call_time(args.seed)
    print("pc.estimate per call:", json.dumps(call))
    record = {
        "seed": args.seed,
        "frames": args.frames,
        "image_size": [1280, 720],
        "noise_px": 1.0,
        "machine": machine(),
        "frame_statistics": stats,
        "results": results,
        "estimate_call": call,
    }
    (args.out / "pitch.json").write_text(json.dumps(record, indent=2) + "\n")
    md = [
        "# Sports fields from lines and circles: the peers (issue 18)",
        "",
        f"`python benchmarks/pitch.py --frames {args.frames} --seed {args.seed}`: frames of "
        "`planecam.simulate_pitch_frames` at 1280 x 720 with 1 px noise (each visible line's "
        "visible ends plus 3 interior points, 9 points per visible circle or arc, goal frames "
        "in 3-D). Pitch error: RMS over the pitch points (1 m grid) the true camera sees "
        "between their true and estimated pixels, per frame; the median over all frames (a "
        "failure counts as infinite). JaC as sn-calibration's evaluator (at 960 x 540, "
        "mirrored labels, `planecam.pitch.jac`) against the frame's own annotations, mean over "
        "the frames with a camera; completeness: the share of frames with one.",
        "",
        text,
        "",
        "Frames: "
        + "; ".join(
            f"{c}: median {s['median_lines']:g} lines, {100 * s['share_4_plane_lines']:.1f} % "
            f"with >= 4 plane lines, {100 * s['share_with_circle']:.0f} % with a circle"
            for c, s in stats.items()
        )
        + ".",
        "",
        f"One Python call of `pc.estimate` on a frame of about 10 lines x 4 points and one "
        f'circle (the {call["frames"]} first such frames of the "prior" configuration, best '
        f"of 5 x 20 calls each): median {call['median_ms_per_call']:.2f} ms (from "
        f"{call['min_ms_per_call']:.2f} to {call['max_ms_per_call']:.2f}).",
        "",
    ]
    (args.out / "pitch.md").write_text("\n".join(md))


if __name__ == "__main__":
    main()
