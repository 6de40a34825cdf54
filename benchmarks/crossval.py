"""Cross-validation of calibration uncertainty on the shipped photos (issue 12).

Each camera of tests/data/corners.json (left*, right*; 18 views each) on its own: disjoint
random halves of 3, 5 and 8 views, --splits random splits per size (default 100), calibrated
by planecam.calibrate and by cv2.calibrateCameraExtended on the SAME splits (the same seed
draws the same index sets), and z = (p_A - p_B) / sqrt(std_A^2 + std_B^2) for p = fx, cx, cy.
Honest uncertainty gives |z| <= 2 in about 95 % of the splits (median |z| about 0.67).

    pip install ".[bench]" && python benchmarks/crossval.py [--splits 100] [--model k1k2p1p2]

writes benchmarks/crossval.json and benchmarks/crossval.md.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
from planecam.crossval import CrossValidation, cross_validate
from planecam.detect import read_corners_json

HERE = Path(__file__).resolve().parent
DATA = HERE.parent / "tests" / "data" / "corners.json"

# OpenCV's flags for planecam's model names (the same free parameters).
OPENCV_FLAGS = {
    "none": ("CALIB_FIX_K1", "CALIB_FIX_K2", "CALIB_FIX_K3", "CALIB_ZERO_TANGENT_DIST"),
    "k1": ("CALIB_FIX_K2", "CALIB_FIX_K3", "CALIB_ZERO_TANGENT_DIST"),
    "k1k2": ("CALIB_FIX_K3", "CALIB_ZERO_TANGENT_DIST"),
    "k1k2p1p2": ("CALIB_FIX_K3",),
    "k1k2p1p2k3": (),
}


def opencv_calibrator(model: str) -> Any:
    import cv2

    flags = 0
    for name in OPENCV_FLAGS[model]:
        flags |= getattr(cv2, name)

    def run(views: list[tuple[Any, Any]], image_size: Any, **_: Any) -> Any:
        obj = [
            np.hstack([np.asarray(o, np.float32), np.zeros((len(o), 1), np.float32)])
            if np.asarray(o).shape[1] == 2
            else np.asarray(o, np.float32)
            for o, _q in views
        ]
        img = [np.asarray(q, np.float32).reshape(-1, 1, 2) for _o, q in views]
        size = (int(image_size[0]), int(image_size[1]))
        out = cv2.calibrateCameraExtended(obj, img, size, None, None, flags=flags)
        k, std = out[1], out[5].ravel()
        if not np.all(np.isfinite(k)):
            raise ValueError("OpenCV returned non-finite intrinsics")
        return SimpleNamespace(
            f=float(k[0, 0]),
            principal_point=(float(k[0, 2]), float(k[1, 2])),
            std={"f": float(std[0]), "cx": float(std[2]), "cy": float(std[3])},
        )

    return run


def cameras() -> dict[str, tuple[list[tuple[Any, Any]], tuple[float, float]]]:
    names, objs, imgs, size = read_corners_json(DATA)
    assert size is not None
    out: dict[str, tuple[list[tuple[Any, Any]], tuple[float, float]]] = {}
    for cam in ("left", "right"):
        views = [(o, q) for n, o, q in zip(names, objs, imgs) if n.startswith(cam)]
        out[cam] = (views, size)
    return out


def pooled(results: list[CrossValidation]) -> CrossValidation:
    params = results[0].params
    return CrossValidation(
        params=params,
        size=np.concatenate([r.size for r in results]),
        z={p: np.concatenate([r.z[p] for r in results]) for p in params},
        failures={},
        label="both cameras",
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--splits", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--model", default="k1k2p1p2", choices=sorted(OPENCV_FLAGS))
    ap.add_argument("--sizes", default="3,5,8")
    ap.add_argument(
        "--only", choices=("planecam", "opencv"), default=None, help="run one of the two"
    )
    args = ap.parse_args()
    sizes = tuple(int(s) for s in args.sizes.split(","))
    methods: dict[str, Any] = {}
    if args.only in (None, "planecam"):
        import planecam

        if hasattr(planecam, "calibrate"):
            methods["planecam"] = None  # cross_validate's default: planecam.calibrate
        else:
            print("planecam.calibrate is not available in this build: OpenCV only")
    if args.only in (None, "opencv"):
        methods["opencv"] = opencv_calibrator(args.model)
    report: dict[str, Any] = {
        "config": {"splits": args.splits, "seed": args.seed, "model": args.model, "sizes": sizes}
    }
    md = [
        f"Cross-validation, model {args.model}, {args.splits} splits per size and camera, "
        f"seed {args.seed} (`python benchmarks/crossval.py`).",
        "",
    ]
    for method, fn in methods.items():
        per_camera = []
        t0 = time.perf_counter()
        for cam, (views, size) in cameras().items():
            kwargs = {"model": args.model} if fn is None else {}
            cv = cross_validate(
                views,
                size,
                sizes=sizes,
                splits=args.splits,
                seed=args.seed,
                calibrate=fn,
                label=cam,
                **kwargs,
            )
            per_camera.append(cv)
            report.setdefault(method, {})[cam] = cv.summary()
        both = pooled(per_camera)
        report[method]["pooled"] = both.summary()
        report[method]["seconds"] = time.perf_counter() - t0
        md += [f"**{method}** ({report[method]['seconds']:.1f} s)", ""]
        for cv in [*per_camera, both]:
            md += [f"{cv.label}:", "", cv.table(), ""]
        print(f"== {method}")
        for cv in [*per_camera, both]:
            print(cv.label)
            print(cv.table())
    (HERE / "crossval.json").write_text(json.dumps(report, indent=2))
    (HERE / "crossval.md").write_text("\n".join(md))


if __name__ == "__main__":
    main()
