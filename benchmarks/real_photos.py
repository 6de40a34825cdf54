"""`estimate` on the 36 real webcam photos of tests/data/corners.json, one view at a time,
given only the image size, against the 18-view OpenCV calibration of each camera as the truth.

For each camera: how many views `estimate` answers, the median relative error of f, and the
share of answered views whose 2-sigma interval f +- 2 std(f) contains the reference fx.
"before" is planecam 0.1's model (the principal point fixed at the image centre, no
distortion); "after" the defaults (principal point under a prior, k1 when the points allow it).

Usage: python benchmarks/real_photos.py
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import planecam as pc

DATA = Path(__file__).resolve().parents[1] / "tests" / "data" / "corners.json"
# OpenCV calibrateCamera on all 18 views of each camera (tests/data/README.md).
REFERENCE_FX = {"left": 962.9, "right": 968.2}
SETTINGS: dict[str, dict[str, Any]] = {
    "before (0.1 model)": {"principal_point": (319.5, 239.5), "distortion": "none"},
    "after (defaults: square pixels)": {"image_size": (640, 480)},
    "after, alpha='free'": {"image_size": (640, 480), "alpha": "free"},
    "after, distortion='none'": {"image_size": (640, 480), "distortion": "none"},
    "after, distortion='k1k2'": {"image_size": (640, 480), "distortion": "k1k2"},
}


def evaluate(corners: dict[str, Any], camera: str, options: dict[str, Any]) -> dict[str, Any]:
    obj = np.asarray(corners["object_points"], float)
    fx = REFERENCE_FX[camera]
    errors, covered, answered, warned = [], [], 0, 0
    views = [v for name, v in sorted(corners["views"].items()) if name.startswith(camera)]
    for v in views:
        try:
            e = pc.estimate(obj, v["image_points"], **options)
        except pc.PlanecamError:
            continue
        answered += 1
        errors.append(abs(e.f - fx) / fx)
        covered.append(abs(e.f - fx) <= 2 * e.std["f"])
        warned += any("does not determine f" in w for w in e.warnings)
    return {
        "views": len(views),
        "answered": answered,
        "f_rel_error_median": float(np.median(errors)),
        "coverage_2sigma": float(np.mean(covered)),
        "warned_undetermined": warned,
    }


def main() -> None:
    corners = json.loads(DATA.read_text())
    results = {
        label: {cam: evaluate(corners, cam, opts) for cam in REFERENCE_FX}
        for label, opts in SETTINGS.items()
    }
    for label, per_camera in results.items():
        cells = [
            f"{cam}: {r['answered']}/{r['views']} answered, median |f - fx| / fx "
            f"{r['f_rel_error_median']:.1%}, 2-sigma coverage {r['coverage_2sigma']:.0%}"
            for cam, r in per_camera.items()
        ]
        print(f"{label:26s} " + "; ".join(cells))
    out = Path(__file__).with_name("real_photos.json")
    out.write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
