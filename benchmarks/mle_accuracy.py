"""Accuracy of planecam.estimate against the Cramér-Rao lower bound, and its answer rate.

    python benchmarks/mle_accuracy.py [--draws 400] [--seed 0] [--out benchmarks/mle_accuracy.json]

1. One well-conditioned scene (f = 1000, alpha = 0.8, 20 points, CRLB of f below 3 % of f),
   400 draws of Gaussian pixel noise with sigma = 0.5 px: the RMS error of f and alpha against
   the bound sigma^2 (J^T J)^-1, J computed here by central differences at the true parameters
   (independently of the Rust Jacobian), and the mean reported std of f against the RMS error.
2. 8 points, uniform noise up to 1.5 px, random tilts: how often the linear solver and the
   estimator give a finite positive f and alpha on non-degenerate trials.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
import planecam as pc  # noqa: E402
from conftest import project, random_scene, rodrigues  # noqa: E402

F, ALPHA, PP = 1000.0, 0.8, (255.5, 255.5)


def projections(theta: np.ndarray, R0: np.ndarray, obj: np.ndarray) -> np.ndarray:
    """Pixels as a function of (f, alpha, rx, ry, rz, tx, ty, tz), R = exp([r]x) R0."""
    f, alpha = theta[0], theta[1]
    K = np.array([[f, 0, PP[0]], [0, alpha * f, PP[1]], [0, 0, 1]])
    R = rodrigues(theta[2:5]) @ R0
    return project(K, R, theta[5:8], np.c_[obj, np.zeros(len(obj))]).ravel()


def crlb(sc, sigma: float) -> np.ndarray:
    theta = np.r_[sc.f, sc.alpha, np.zeros(3), sc.t]
    J = np.empty((2 * len(sc.obj), 8))
    for k in range(8):
        h = 1e-6 * max(1.0, abs(theta[k]))
        e = np.zeros(8)
        e[k] = h
        J[:, k] = (projections(theta + e, sc.R, sc.obj) - projections(theta - e, sc.R, sc.obj)) / (
            2 * h
        )
    return sigma**2 * np.linalg.inv(J.T @ J)


def efficiency(draws: int, seed: int) -> dict[str, float]:
    rng = np.random.default_rng(seed)
    sigma = 0.5
    while True:
        sc = random_scene(rng, 20, f=F, alpha=ALPHA, pp=PP, tilt=(0.4, 1.0))
        bound = crlb(sc, sigma)
        if np.sqrt(bound[0, 0]) < 0.03 * F:
            break
    fs, alphas, stds, linear = [], [], [], []
    for _ in range(draws):
        noisy = sc.img + rng.normal(0, sigma, sc.img.shape)
        e = pc.estimate(sc.obj, noisy, principal_point=PP)
        fs.append(e.f)
        alphas.append(e.alpha)
        stds.append(e.std["f"])
        linear.append(pc.solve_p4p(sc.obj, noisy, principal_point=PP).f)
    rmse_f = float(np.sqrt(np.mean((np.array(fs) - F) ** 2)))
    rmse_a = float(np.sqrt(np.mean((np.array(alphas) - ALPHA) ** 2)))
    return {
        "draws": draws,
        "sigma_px": sigma,
        "crlb_f": float(np.sqrt(bound[0, 0])),
        "rmse_f": rmse_f,
        "rmse_f_over_crlb": rmse_f / float(np.sqrt(bound[0, 0])),
        "crlb_alpha": float(np.sqrt(bound[1, 1])),
        "rmse_alpha": rmse_a,
        "rmse_alpha_over_crlb": rmse_a / float(np.sqrt(bound[1, 1])),
        "linear_rmse_f_over_crlb": float(np.sqrt(np.mean((np.array(linear) - F) ** 2)))
        / float(np.sqrt(bound[0, 0])),
        "mean_reported_std_f": float(np.mean(stds)),
        "reported_std_over_rmse_f": float(np.mean(stds)) / rmse_f,
    }


def answer_rate(trials: int, seed: int) -> dict[str, float]:
    rng = np.random.default_rng(seed + 1)
    counted = linear_ok = estimate_ok = 0
    for _ in range(trials):
        sc = random_scene(rng, 8, f=F, alpha=ALPHA, pp=PP, tilt=(0.05, 1.2))
        noisy = sc.img + rng.uniform(-1.5, 1.5, sc.img.shape)
        try:
            s = pc.solve_p4p(sc.obj, noisy, principal_point=PP)
            linear_ok += bool(np.isfinite(s.f) and s.f > 0 and s.alpha > 0)
        except pc.NoRealSolutionError:
            pass
        except pc.DegenerateError:
            continue  # not counted: the geometry determines no answer
        counted += 1
        try:
            e = pc.estimate(sc.obj, noisy, principal_point=PP)
            estimate_ok += bool(np.isfinite(e.f) and e.f > 0 and e.alpha > 0)
        except pc.PlanecamError:
            pass
    return {
        "trials": counted,
        "linear_answer_rate": linear_ok / counted,
        "estimate_answer_rate": estimate_ok / counted,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=400)
    ap.add_argument("--trials", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "mle_accuracy.json")
    args = ap.parse_args()
    eff = efficiency(args.draws, args.seed)
    rate = answer_rate(args.trials, args.seed)
    print(f"20 points, sigma {eff['sigma_px']} px, {eff['draws']} draws of one scene:")
    print(
        f"  f:     RMSE {eff['rmse_f']:.3f} px, CRLB {eff['crlb_f']:.3f} px, "
        f"ratio {eff['rmse_f_over_crlb']:.3f}"
    )
    print(f"  (the linear solver alone: f RMSE {eff['linear_rmse_f_over_crlb']:.3f} x CRLB)")
    print(
        f"  alpha: RMSE {eff['rmse_alpha']:.2e}, CRLB {eff['crlb_alpha']:.2e}, "
        f"ratio {eff['rmse_alpha_over_crlb']:.3f}"
    )
    print(
        f"  mean reported std(f) {eff['mean_reported_std_f']:.3f} px = "
        f"{eff['reported_std_over_rmse_f']:.3f} x RMSE"
    )
    print(f"8 points, uniform noise up to 1.5 px, {rate['trials']} non-degenerate trials:")
    print(f"  linear solver answers {100 * rate['linear_answer_rate']:.1f} %")
    print(f"  estimate answers      {100 * rate['estimate_answer_rate']:.1f} %")
    args.out.write_text(json.dumps({"efficiency": eff, "answer_rate": rate}, indent=2) + "\n")


if __name__ == "__main__":
    main()
