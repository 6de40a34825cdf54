"""Renders a broadcast-like soccer frame with a known camera: examples/broadcast/frame.jpg and
its truth, examples/broadcast/truth.json (the shipped frame of `planecam ui`'s pitch mode and
of its browser test, tests/test_ui_browser_pitch.py).

The camera is frame FRAME of ``planecam.simulate_pitch_frames(seed=SEED)`` (the generator of
the square-pixels issue: a TV camera behind the near touch line, OpenCV's k1, the principal
point off the centre as its prior). Every pixel is traced back to the pitch through the
library's camera model (``planecam.undistort_points``, then the ray through the pixel meets
the plane z = 0), at 2 x 2 samples per pixel: mown stripes of grass with some texture, the
white markings of ``planecam.pitch.soccer_pitch()`` (12 cm wide), a darker surround and grey
stands above the horizon; the goals (posts and crossbars, off the plane) are drawn over it from
their projections (``planecam.project_points``, so the distortion bends them too).

Needs Pillow (not a dependency of planecam; it is on most machines)::

    python scripts/render_broadcast_frame.py            # writes examples/broadcast/
    python scripts/render_broadcast_frame.py --out DIR --seed 0 --frame 8
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
import numpy.typing as npt
import planecam as pc
from planecam.pitch import pan_tilt_roll, soccer_pitch

F64 = npt.NDArray[np.float64]

ROOT = Path(__file__).resolve().parent.parent
SEED, FRAME = 0, 8
SIZE = (1280, 720)
LINE_WIDTH = 0.12  # m, the Laws of the Game's maximum
SUPER = 2  # samples per pixel along each axis
STRIPE = 105.0 / 18  # m, mown stripes across the length
QUALITY = 88


def _rays(
    cam: pc.pitch.PitchCamera, size: tuple[int, int]
) -> tuple[F64, F64, npt.NDArray[np.bool_], F64]:
    """The pitch point (x, y) hit by the ray through each sample, its distance, whether it
    hits (in front of the camera) and the ray's unit direction in the pitch frame. Samples at
    (U + 0.5) / SUPER - 0.5 for U in 0 .. SUPER W."""
    w, h = size
    us = (np.arange(SUPER * w) + 0.5) / SUPER - 0.5
    vs = (np.arange(SUPER * h) + 0.5) / SUPER - 0.5
    uu, vv = np.meshgrid(us, vs)
    px = np.c_[uu.ravel(), vv.ravel()]
    und = pc.undistort_points(px, cam.K, cam.dist)
    d = np.c_[und, np.ones(len(und))] @ np.linalg.inv(cam.K).T  # camera-frame rays
    dw = d @ cam.R  # R^T d, row-wise: the rays in the pitch frame
    c = cam.centre
    with np.errstate(divide="ignore", invalid="ignore"):
        s = -c[2] / dw[:, 2]
    hit = s > 0
    xy = c[:2] + np.where(hit, s, 0.0)[:, None] * dw[:, :2]
    dist = np.where(hit, s * np.linalg.norm(dw, axis=1), np.inf)
    return xy, dist, hit, dw / np.linalg.norm(dw, axis=1)[:, None]


def _markings(xy: F64, dist: F64, ray: F64, f: float) -> npt.NDArray[np.bool_]:
    """Samples on a white line of the pitch (segments and arcs on the plane): 12 cm wide, or
    about a pixel across where that is thinner (far away, or seen at a grazing angle), as a
    camera's blur would show it. A pixel's footprint on the grass across a line of normal n is
    dist / f * sqrt((n.a)^2 / sin(e)^2 + 1 - (n.a)^2), a the ray's direction along the grass,
    e its elevation."""
    pitch = soccer_pitch()
    sin_e = np.maximum(np.abs(ray[:, 2]), 1e-3)
    along = ray[:, :2] / np.maximum(np.linalg.norm(ray[:, :2], axis=1), 1e-12)[:, None]

    def half(n: F64) -> F64:
        c = n @ along.T if n.ndim == 1 else np.einsum("ij,ij->i", n, along)
        foot = dist / f * np.sqrt(c**2 / sin_e**2 + 1 - c**2)
        out: F64 = np.maximum(LINE_WIDTH / 2, 0.5 * foot)
        return out

    on = np.zeros(len(xy), bool)
    for seg in pitch.segments.values():
        if seg[:, 2].any():
            continue
        a, b = seg[0, :2], seg[1, :2]
        ab = b - a
        s = np.clip(((xy - a) @ ab) / (ab @ ab), 0.0, 1.0)
        n = np.array([-ab[1], ab[0]]) / np.linalg.norm(ab)
        on |= np.linalg.norm(xy - (a + s[:, None] * ab), axis=1) < half(n)
    for arc in pitch.arcs.values():
        rel = xy - arc.centre[:2]
        r = np.linalg.norm(rel, axis=1)
        radial = rel / np.maximum(r, 1e-9)[:, None]
        ring = np.abs(r - arc.radius) < half(radial)
        if not arc.is_circle:
            ang = np.mod(np.arctan2(rel[:, 1], rel[:, 0]) - arc.start, 2 * math.pi)
            ring &= ang <= arc.end - arc.start
        on |= ring
    for name in ("CENTER_MARK", "L_PENALTY_MARK", "R_PENALTY_MARK"):
        on |= np.linalg.norm(xy - pitch.keypoints[name][:2], axis=1) < 0.11
    return on


def render(cam: pc.pitch.PitchCamera, seed: int) -> object:
    from PIL import Image, ImageDraw

    w, h = cam.image_size
    rng = np.random.default_rng([seed, 20])
    xy, dist, hit, ray = _rays(cam, (w, h))
    n = len(xy)
    # Grass: two greens in stripes across the length, a slow mottling and pixel noise.
    stripe = (np.floor(xy[:, 0] / STRIPE) % 2).astype(float)
    mottle = 0.5 + 0.5 * np.sin(xy[:, 0] * 0.37 + 1.3) * np.sin(xy[:, 1] * 0.29 + 0.4)
    light = 0.82 + 0.1 * stripe + 0.06 * mottle + rng.normal(0.0, 0.035, n)
    grass = np.array([62.0, 138.0, 58.0])
    rgb = light[:, None] * grass
    pitch = soccer_pitch()
    hl, hw = 52.5, 34.0
    outside = (np.abs(xy[:, 0]) > hl + 3) | (np.abs(xy[:, 1]) > hw + 3)
    rgb[outside] = (0.75 + rng.normal(0.0, 0.03, int(outside.sum())))[:, None] * np.array(
        [70.0, 112.0, 60.0]
    )
    white = _markings(xy, dist, ray, float(cam.K[0, 0]))
    rgb[white] = 232.0 + rng.normal(0.0, 6.0, (int(white.sum()), 3))
    # Far away the grass goes a little hazy; above the horizon the stands.
    haze = np.clip((dist - 60.0) / 400.0, 0.0, 0.35)[:, None]
    rgb = (1 - haze) * rgb + haze * np.array([150.0, 160.0, 150.0])
    stands = ~hit | (np.abs(xy[:, 1]) > hw + 12) | (np.abs(xy[:, 0]) > hl + 12)
    rows = np.repeat(np.arange(SUPER * h), SUPER * w)
    crowd = 70 + 30 * ((rows // 3) % 2) + rng.normal(0.0, 25.0, n)
    rgb[stands] = np.clip(crowd[stands], 20, 200)[:, None] * np.array([1.0, 0.95, 0.9])
    img = np.clip(rgb, 0, 255).reshape(SUPER * h, SUPER * w, 3).astype(np.uint8)
    big = Image.fromarray(img, "RGB")
    # The goals: posts and crossbars, 12 cm thick, drawn from their (distorted) projections.
    draw = ImageDraw.Draw(big)
    for seg in pitch.segments.values():
        if not seg[:, 2].any():
            continue
        pts = seg[0] + np.linspace(0, 1, 24)[:, None] * (seg[1] - seg[0])
        depth = (pts @ cam.R.T + cam.t)[:, 2]
        if (depth <= 1.0).any():
            continue
        uv = pc.project_points(pts, cam.K, cam.dist, cam.R, cam.t)
        width = max(1, round(SUPER * LINE_WIDTH * cam.K[0, 0] / float(depth.mean())))
        big_uv = [((u + 0.5) * SUPER - 0.5, (v + 0.5) * SUPER - 0.5) for u, v in uv]
        draw.line(big_uv, fill=(245, 245, 245), width=width)
    return big.resize((w, h), Image.Resampling.BOX)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "examples" / "broadcast")
    ap.add_argument("--seed", type=int, default=SEED)
    ap.add_argument("--frame", type=int, default=FRAME)
    args = ap.parse_args()
    try:
        import PIL  # noqa: F401
    except ImportError:
        raise SystemExit("this script needs Pillow: pip install pillow") from None
    obs = pc.simulate_pitch_frames(seed=args.seed, n_frames=args.frame + 1, image_size=SIZE)
    cam = obs[args.frame].truth
    assert cam is not None
    image = render(cam, args.seed)
    args.out.mkdir(parents=True, exist_ok=True)
    image.save(args.out / "frame.jpg", quality=QUALITY, optimize=True)  # type: ignore[attr-defined]
    pan, tilt, roll = (math.degrees(a) for a in pan_tilt_roll(cam.R))
    truth = {
        "_comment": "The true camera of frame.jpg, rendered by scripts/render_broadcast_frame.py "
        f"from planecam.simulate_pitch_frames(seed={args.seed}, image_size={list(SIZE)}) frame "
        f"{args.frame}. Conventions of planecam: X_cam = R X + t with X in SoccerNet's pitch "
        "frame (origin at the centre mark, x along the length, y towards the camera, z down), "
        "pixels from the centre of the top-left pixel, dist = OpenCV's (k1, k2, p1, p2, k3).",
        "template": "soccer",
        "image_size": list(SIZE),
        "seed": args.seed,
        "frame": args.frame,
        "K": cam.K.tolist(),
        "dist": cam.dist.tolist(),
        "R": cam.R.tolist(),
        "t": cam.t.tolist(),
        "f": float(cam.K[0, 0]),
        "alpha": float(cam.K[1, 1] / cam.K[0, 0]),
        "principal_point": [float(cam.K[0, 2]), float(cam.K[1, 2])],
        "centre": cam.centre.tolist(),
        "height": float(-cam.centre[2]),
        "pan_degrees": pan,
        "tilt_degrees": tilt,
        "roll_degrees": roll,
    }
    (args.out / "truth.json").write_text(json.dumps(truth, indent=1) + "\n")
    size = (args.out / "frame.jpg").stat().st_size
    print(f"wrote {args.out / 'frame.jpg'} ({size // 1024} KB) and {args.out / 'truth.json'}")


if __name__ == "__main__":
    main()
