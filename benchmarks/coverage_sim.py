"""Does `estimate`'s 2-sigma interval cover the truth on simulated real-camera views?

Each draw: a 640 x 480 camera with f = 800, alpha near 1, its principal point off the image
centre and a radial lens distortion k1, a 9 x 7 board (63 points) seen with a tilt of 0.3 to 0.9 rad
filling about 70 % of the image, Gaussian pixel noise of 0.5 px. `estimate` is given only the
image size (its defaults: principal point under a prior centred on the image centre, sigma
0.03 of the diagonal = 24 px; k1 under a zero-mean prior, sigma 0.25; alpha under the
square-pixel prior, log-normal with median 1 and sigma 0.005 in ln alpha).

Two set-ups:
- "prior": the principal point offset, k1 and alpha drawn from the priors themselves (the
  calibration check of a Bayesian interval: nominal coverage is 95 %);
- "webcam": the offset fixed at (2.7, 31.4) px, the left webcam of tests/data (4 % of the
  diagonal, 1.3 sigma), k1 = -0.2 and alpha = 0.99926 (its calibration).

Usage: python benchmarks/coverage_sim.py [--draws 1000] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
import planecam as pc

W, H, F = 640, 480, 800.0
CENTRE = ((W - 1) / 2, (H - 1) / 2)


def rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    a = axis / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


def board() -> np.ndarray:
    xs, ys = np.meshgrid(np.linspace(-1, 1, 9), np.linspace(-0.75, 0.75, 7))
    return np.c_[xs.ravel(), ys.ravel()]


def draw(rng: np.random.Generator, setup: str) -> dict[str, object] | None:
    sigma_pp = pc.PRINCIPAL_POINT_SIGMA_FRACTION * math.hypot(W, H)
    if setup == "prior":
        pp = np.array(CENTRE) + rng.normal(0, sigma_pp, 2)
        k1 = rng.normal(0, pc.DISTORTION_SIGMA[0])
        alpha = math.exp(rng.normal(0, pc.ALPHA_SIGMA))
    else:
        pp = np.array(CENTRE) + [2.7, 31.4]
        k1 = -0.2
        alpha = 0.99926
    K = np.array([[F, 0, pp[0]], [0, alpha * F, pp[1]], [0, 0, 1]])
    dist = np.array([k1, 0, 0, 0, 0])
    tilt = rng.uniform(0.3, 0.9)
    phi = rng.uniform(0, 2 * math.pi)
    R = rotation(np.array([math.cos(phi), math.sin(phi), 0]), tilt) @ rotation(
        np.array([0, 0, 1.0]), rng.uniform(-math.pi, math.pi)
    )
    t = np.array([rng.normal(0, 0.1), rng.normal(0, 0.1), 3.6])
    obj = board()
    try:
        img = pc.project_points(obj, K, dist, R, t)
    except pc.PlanecamError:
        return None
    if not ((img[:, 0] > 0) & (img[:, 0] < W - 1) & (img[:, 1] > 0) & (img[:, 1] < H - 1)).all():
        return None
    img = img + rng.normal(0, 0.5, img.shape)
    return {"obj": obj, "img": img, "pp": pp, "k1": k1, "alpha": alpha}


def run(draws: int, seed: int, setup: str, before: bool = False) -> dict[str, float]:
    """Coverage over `draws` answered draws; `before` = planecam 0.1's model (principal point
    fixed at the image centre, no distortion)."""
    rng = np.random.default_rng(seed)
    hits = {"f": 0, "alpha": 0, "cx": 0, "cy": 0, "k1": 0}
    errors, answered, tried = [], 0, 0
    while answered < draws:
        d = draw(rng, setup)
        tried += 1
        if d is None:
            continue
        try:
            if before:
                e = pc.estimate(d["obj"], d["img"], principal_point=CENTRE, distortion="none")
            else:
                e = pc.estimate(d["obj"], d["img"], image_size=(W, H))
        except pc.PlanecamError:
            continue
        answered += 1
        pp = d["pp"]
        truth = {"f": F, "alpha": d["alpha"], "cx": pp[0], "cy": pp[1], "k1": d["k1"]}  # type: ignore[index]
        got = {
            "f": e.f,
            "alpha": e.alpha,
            "cx": e.principal_point[0],
            "cy": e.principal_point[1],
            "k1": e.dist[0],
        }
        for k in hits:
            hits[k] += abs(got[k] - truth[k]) <= 2 * e.std[k]
        errors.append(abs(e.f - F) / F)
    out = {f"coverage_{k}": v / answered for k, v in hits.items()}
    out["f_rel_error_median"] = float(np.median(errors))
    out["draws"] = answered
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    results = {
        f"{setup}{' (0.1 model)' if before else ''}": run(args.draws, args.seed, setup, before)
        for setup in ("prior", "webcam")
        for before in (False, True)
    }
    for setup, r in results.items():
        print(
            f"{setup:19s} draws {r['draws']}: 2-sigma coverage f {r['coverage_f']:.1%}, "
            f"alpha {r['coverage_alpha']:.1%}, cx {r['coverage_cx']:.1%}, "
            f"cy {r['coverage_cy']:.1%}, k1 {r['coverage_k1']:.1%}; "
            f"median |f/800 - 1| {r['f_rel_error_median']:.2%}"
        )
    out = Path(__file__).with_name("coverage_sim.json")
    out.write_text(json.dumps({"args": vars(args), "results": results}, indent=2) + "\n")


if __name__ == "__main__":
    main()
