"""The broadcast soccer frame generator: its statistics, its projections, its determinism, exact
recovery of the camera from noise-free frames, and its argument checks."""

from __future__ import annotations

import math

import numpy as np
import planecam as pc
import pytest
from planecam.broadcast import in_general_position, rotation_from_pan_tilt_roll

N_FRAMES = 2000


@pytest.fixture(scope="module")
def frames() -> list[pc.BroadcastFrame]:
    return pc.simulate_broadcast(seed=0, n_frames=N_FRAMES)


def soccernet_pan_tilt_roll(rotation: np.ndarray) -> tuple[float, float, float]:
    """SoccerNet's rotation_matrix_to_pan_tilt_roll (sn-calibration src/camera.py), in degrees."""
    o = rotation.T
    best = None
    for tilt in (np.arccos(o[2, 2]), -np.arccos(o[2, 2])):
        s = 1.0 if np.sin(tilt) > 0 else -1.0
        pan = np.arctan2(s * o[0, 2], s * -o[1, 2])
        roll = np.arctan2(s * o[2, 0], s * o[2, 1])
        if best is None or abs(roll) < abs(best[2]):
            best = (pan, tilt, roll)
    assert best is not None
    return tuple(math.degrees(a) for a in best)  # type: ignore[return-value]


def test_camera_statistics(frames: list[pc.BroadcastFrame]) -> None:
    c = np.array([fr.centre for fr in frames])
    # Drawn around (0, 34 + 45, -17) with std (2, 9, 3); the kept frames lean about 1 m further
    # back (a farther camera sees more keypoints, fewer of its draws are redrawn).
    assert abs(c[:, 0].mean()) < 0.2
    assert 79.0 < c[:, 1].mean() < 80.5
    assert abs(c[:, 2].mean() + 17.0) < 0.3
    np.testing.assert_allclose(c.std(axis=0), [2.0, 9.0, 3.0], rtol=0.07)
    f = np.array([fr.f for fr in frames])
    assert 1460 <= f.min() < 1500 and 5650 < f.max() <= 5700
    # Narrow views see fewer keypoints and are redrawn more often: measured median 2884 px
    # (the drawn uniform: 3580).
    assert 2600 < np.median(f) < 3200
    roll = np.array([fr.roll for fr in frames])
    assert np.abs(roll).max() < 1.0 and np.abs(roll).max() > 0.99
    tilt = np.array([fr.tilt for fr in frames])
    assert 65 < tilt.min() and tilt.max() < 88  # looking across the pitch, slightly down
    for fr in frames[:200]:
        assert fr.alpha == 1.0 and fr.K[1, 1] == fr.K[0, 0] == fr.f
        assert fr.K[0, 2] == fr.principal_point[0] and fr.K[1, 2] == fr.principal_point[1]
        np.testing.assert_allclose(fr.t, -fr.R @ fr.centre, atol=1e-12)
        np.testing.assert_allclose(fr.R @ fr.R.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(fr.R) > 0


def test_priors_of_principal_point_and_k1(frames: list[pc.BroadcastFrame]) -> None:
    w, h = 1280, 720
    offset = np.array([fr.principal_point for fr in frames]) - [(w - 1) / 2, (h - 1) / 2]
    sigma = pc.PRINCIPAL_POINT_SIGMA_FRACTION * math.hypot(w, h)
    np.testing.assert_allclose(offset.std(axis=0), [sigma, sigma], rtol=0.07)
    assert np.abs(offset.mean(axis=0)).max() < 0.1 * sigma
    k1 = np.array([fr.dist[0] for fr in frames])
    assert abs(k1.std() / pc.DISTORTION_SIGMA[0] - 1) < 0.07
    assert all((fr.dist[1:] == 0).all() for fr in frames)


def test_visible_keypoints(frames: list[pc.BroadcastFrame]) -> None:
    counts = np.array([len(fr.names) for fr in frames])
    assert counts.min() >= 4
    assert 9 <= np.median(counts) <= 13  # measured 11 (real broadcast frames: median 8)
    redraws = sum(fr.redraws for fr in frames)
    assert 0.3 < redraws / (redraws + len(frames)) < 0.6  # measured 0.44
    for fr in frames:
        w, h = fr.image_size
        px = fr.image_points_exact
        assert ((px[:, 0] >= 0) & (px[:, 0] <= w - 1) & (px[:, 1] >= 0) & (px[:, 1] <= h - 1)).all()
        cam = np.c_[fr.object_points, np.zeros(len(px))] @ fr.R.T + fr.t
        assert (cam[:, 2] > 0).all()
        r2 = (cam[:, 0] ** 2 + cam[:, 1] ** 2) / cam[:, 2] ** 2
        if fr.dist[0] < 0:  # where the distortion is monotonic: no point folded into view
            assert (r2 < 1 / (3 * -fr.dist[0])).all()
        assert len(set(fr.names)) == len(fr.names)
        assert in_general_position(fr.object_points)


def test_keypoints_are_the_pitch_template() -> None:
    from planecam.pitch import soccer_pitch

    pitch = soccer_pitch()
    for fr in pc.simulate_broadcast(3, 50):
        for name, xy in zip(fr.names, fr.object_points):
            np.testing.assert_array_equal(pitch.keypoints[name], [*xy, 0.0])
    small = soccer_pitch(length=100.0, width=64.0)
    fr = pc.simulate_broadcast(3, 20, pitch=small)
    c = np.array([f.centre for f in fr])
    assert abs(c[:, 1].mean() - (32 + 45)) < 6  # behind the near touch line of that pitch
    for f in fr:
        for name, xy in zip(f.names, f.object_points):
            np.testing.assert_array_equal(small.keypoints[name], [*xy, 0.0])


def test_projections_match_the_truth(frames: list[pc.BroadcastFrame]) -> None:
    residuals = []
    for fr in frames:
        px = pc.project_points(fr.object_points, fr.K, fr.dist, fr.R, fr.t)
        np.testing.assert_allclose(px, fr.image_points_exact, atol=1e-9)
        residuals.append(fr.image_points - px)
    r = np.concatenate(residuals)
    assert abs(r.std() - 1.0) < 0.03 and np.abs(r.mean(axis=0)).max() < 0.03
    for fr in pc.simulate_broadcast(0, 50, noise=0.0):
        px = pc.project_points(fr.object_points, fr.K, fr.dist, fr.R, fr.t)
        np.testing.assert_allclose(fr.image_points, px, atol=1e-9)
        np.testing.assert_array_equal(fr.image_points, fr.image_points_exact)


def test_angles_are_soccernets(frames: list[pc.BroadcastFrame]) -> None:
    for fr in frames[:200]:
        R = rotation_from_pan_tilt_roll(fr.pan, fr.tilt, fr.roll)
        np.testing.assert_allclose(R, fr.R, atol=1e-12)
        np.testing.assert_allclose(
            soccernet_pan_tilt_roll(fr.R), (fr.pan, fr.tilt, fr.roll), atol=1e-9
        )
    # Pan = 0, tilt = 90: horizontal view from the main camera's side, image x along +x.
    R = rotation_from_pan_tilt_roll(0.0, 90.0, 0.0)
    np.testing.assert_allclose(R, [[1, 0, 0], [0, 0, 1], [0, -1, 0]], atol=1e-15)


def test_optical_axis_aims_into_the_pitch(frames: list[pc.BroadcastFrame]) -> None:
    for fr in frames[:500]:
        axis = fr.R[2]  # the optical axis in the pitch frame
        s = -fr.centre[2] / axis[2]  # where it meets z = 0
        hit = fr.centre + s * axis
        assert s > 0 and abs(hit[0]) <= 52.5 + 1e-9 and abs(hit[1]) <= 34 + 1e-9


def test_options() -> None:
    for fr in pc.simulate_broadcast(5, 30, distortion=False, principal_point="centre", alpha=1.1):
        assert (fr.dist == 0).all() and fr.principal_point == (639.5, 359.5)
        assert fr.K[1, 1] == pytest.approx(1.1 * fr.f) and fr.alpha == 1.1
    big = pc.simulate_broadcast(5, 200, image_size=(1920, 1080), principal_point=(960.0, 500.0))
    f = np.array([fr.f for fr in big])
    assert 1460 * 1.5 <= f.min() and f.max() <= 5700 * 1.5 and f.max() > 4000 * 1.5
    assert all(fr.principal_point == (960.0, 500.0) and fr.image_size == (1920, 1080) for fr in big)
    same = pc.simulate_broadcast(
        5, 3, image_size=(1920, 1080), principal_point=np.array([960, 500])
    )
    np.testing.assert_array_equal(same[2].image_points, big[2].image_points)


def test_deterministic() -> None:
    a = pc.simulate_broadcast(7, 20)
    b = pc.simulate_broadcast(7, 20)
    c = pc.simulate_broadcast(8, 20)
    for x, y in zip(a, b):
        for field in ("object_points", "image_points", "K", "dist", "R", "t", "centre"):
            np.testing.assert_array_equal(getattr(x, field), getattr(y, field))
        assert x.names == y.names and x.redraws == y.redraws
    assert not np.array_equal(a[0].centre, c[0].centre)
    # The first frames of a longer run are the frames of a shorter one.
    for x, y in zip(pc.simulate_broadcast(7, 5), a):
        np.testing.assert_array_equal(x.image_points, y.image_points)
    # The noise level changes the noise, not the cameras.
    for x, y in zip(pc.simulate_broadcast(7, 20, noise=0.0), a):
        np.testing.assert_array_equal(x.image_points_exact, y.image_points_exact)
        np.testing.assert_array_equal(x.centre, y.centre)


def test_exact_recovery_without_noise() -> None:
    for fr in pc.simulate_broadcast(11, 300, distortion=False, noise=0.0):
        e = pc.estimate(
            fr.object_points,
            fr.image_points,
            principal_point=fr.principal_point,
            fix_alpha=1.0,
            distortion="none",
        )
        assert abs(e.f / fr.f - 1) < 1e-6
        c = -e.R.T @ e.t
        assert np.linalg.norm(c - fr.centre) < 1e-6 * np.linalg.norm(fr.centre)


def test_general_position() -> None:
    line = np.c_[np.linspace(0, 1, 5), np.zeros(5)]
    assert not in_general_position(line)
    assert not in_general_position(np.r_[line, [[0.5, 1.0]]])  # all but one on a line
    assert in_general_position(np.r_[line, [[0.5, 1.0], [0.2, -1.0]]])
    assert in_general_position([[0, 0], [1, 0], [1, 1], [0, 1]])
    assert not in_general_position([[0, 0], [1, 0], [1, 1]])


@pytest.mark.parametrize(
    ("kwargs", "argument"),
    [
        ({"noise": -1.0}, "noise"),
        ({"noise": math.nan}, "noise"),
        ({"noise": "1"}, "noise"),
        ({"n_frames": 0}, "n_frames"),
        ({"n_frames": 10**6 + 1}, "n_frames"),
        ({"n_frames": 2.0}, "n_frames"),
        ({"image_size": (1280,)}, "image_size"),
        ({"image_size": (0, 720)}, "image_size"),
        ({"image_size": (1280.5, 720)}, "image_size"),
        ({"image_size": "1280x720"}, "image_size"),
        ({"seed": -1}, "seed"),
        ({"alpha": 0.0}, "alpha"),
        ({"distortion": 1}, "distortion"),
        ({"principal_point": "center"}, "principal_point"),
        ({"principal_point": (640.0, math.inf)}, "principal_point"),
    ],
)
def test_bad_arguments(kwargs: dict[str, object], argument: str) -> None:
    args: dict[str, object] = {"seed": 0, **kwargs}
    with pytest.raises(pc.InvalidInputError, match=argument) as info:
        pc.simulate_broadcast(**args)  # type: ignore[arg-type]
    assert isinstance(info.value, ValueError) and info.value.argument == argument


def test_the_default_meets_the_square_pixel_floors_on_broadcast_frames() -> None:
    """The floors of the square-pixels issue, 1000 frames (seed 0), 1 px noise, image size
    only (principal point and k1 unknown): with the default (alpha under the square-pixel
    prior) the camera height is within 1 m of the truth in at least 95 % of the frames, every
    frame converges, and f +- 2 std holds the truth in 93 to 97 %. alpha free, the paper's
    model, is far from that on the same frames (the degenerate case of eq. 11)."""
    frames = pc.simulate_broadcast(seed=0, n_frames=1000)
    height_ok = converged = covered = 0
    free_height_ok = 0
    for fr in frames:
        e = pc.estimate(fr.object_points, fr.image_points, image_size=fr.image_size)
        # eq. (10) with alpha = 1, or the search over f where it has no positive 1 / f^2
        assert e.modes["alpha"] == "prior" and e.start in ("fixed_alpha", "fallback")
        height = (e.R.T @ e.t)[2]  # -z of the centre C = -R^T t (z points down)
        height_ok += abs(height + fr.centre[2]) <= 1.0
        converged += e.converged
        covered += abs(e.f - fr.f) <= 2 * e.std["f"]
        free = pc.estimate(
            fr.object_points, fr.image_points, image_size=fr.image_size, alpha="free"
        )
        free_height_ok += abs((free.R.T @ free.t)[2] + fr.centre[2]) <= 1.0
    assert height_ok >= 950, height_ok
    assert converged == 1000
    assert 930 <= covered <= 970, covered
    assert free_height_ok < 200, free_height_ok
