"""Writes tests/data/estimate_v0_1.json: inputs and outputs of planecam 0.1's `estimate` (the
8-parameter model: known principal point, no distortion), so that the tests can check that the
camera-model engine of 0.2 gives the same answers where the model is the same.

Run once with planecam 0.1 installed (commit 1d1742c): python scripts/make_estimate_fixture.py
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import planecam as pc


def main() -> None:
    rng = np.random.default_rng(20261215)
    cases = []
    while len(cases) < 60:
        n = int(rng.choice([5, 6, 10, 20, 50]))
        s = pc.simulate(
            seed=int(rng.integers(1 << 30)),
            trial=0,
            points=n,
            noise_level=float(rng.choice([0.2, 0.5, 1.0])),
            noise="gaussian",
        )
        kw: dict[str, float] = {}
        if len(cases) % 5 == 4:
            kw["fix_alpha"] = 0.8
        try:
            e = pc.estimate(
                s["object_points"], s["image_points"], principal_point=s["principal_point"], **kw
            )
        except pc.PlanecamError:
            continue
        if not e.converged:
            continue
        cases.append(
            {
                "object_points": np.asarray(s["object_points"]).tolist(),
                "image_points": np.asarray(s["image_points"]).tolist(),
                "principal_point": list(s["principal_point"]),
                "options": kw,
                "f": e.f,
                "alpha": e.alpha,
                "R": e.R.tolist(),
                "t": e.t.tolist(),
                "std": e.std,
                "start": e.start,
            }
        )
    out = Path(__file__).resolve().parents[1] / "tests" / "data" / "estimate_v0_1.json"
    out.write_text(json.dumps({"planecam": pc.__version__, "cases": cases}, indent=1))
    print(
        f"wrote {len(cases)} cases to {out}; starts:",
        {k: sum(c["start"] == k for c in cases) for k in {c["start"] for c in cases}},
    )


if __name__ == "__main__":
    main()
