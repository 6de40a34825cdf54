"""simulate_pitch_frames: broadcast frames as line, circle and goal observations."""

from __future__ import annotations

import numpy as np
import planecam as pc
import pytest
from planecam.pitch import PitchObservations


@pytest.fixture(scope="module")
def frames() -> list[PitchObservations]:
    return pc.simulate_pitch_frames(0, 1000)


def _pixels(o: PitchObservations) -> np.ndarray:
    return np.vstack([px for _, _, px in o.lines] + [c[3] for c in o.circles])


def test_deterministic_and_the_broadcast_cameras() -> None:
    a = pc.simulate_pitch_frames(7, 4)
    b = pc.simulate_pitch_frames(7, 4)
    cams = pc.simulate_broadcast(7, 4)
    for x, y, fr in zip(a, b, cams):
        assert x.names == y.names
        np.testing.assert_array_equal(_pixels(x), _pixels(y))
        assert x.truth is not None
        np.testing.assert_array_equal(x.truth.K, fr.K)
        np.testing.assert_array_equal(x.truth.t, fr.t)
        np.testing.assert_array_equal(x.truth.dist, fr.dist)
    other = pc.simulate_pitch_frames(8, 1)[0]
    assert other.truth is not None and not np.array_equal(other.truth.K, a[0].truth.K)  # type: ignore[union-attr]


def test_exact_points_lie_on_the_elements() -> None:
    for o in pc.simulate_pitch_frames(3, 30, noise=0.0, interior=4):
        tr = o.truth
        assert tr is not None
        w, h = o.image_size
        for name, seg, px in o.lines:
            assert px.shape == (6, 2), name
            assert (px >= -1e-6).all() and (px[:, 0] <= w - 1 + 1e-6).all(), name
            assert (px[:, 1] <= h - 1 + 1e-6).all(), name
            # Undistorted, the points lie on the image line of the segment.
            und = pc.undistort_points(px, tr.K, tr.dist)
            ends = np.c_[seg, np.zeros(2)] if seg.shape == (2, 2) else seg
            hom = (ends @ tr.R.T + tr.t) @ tr.K.T  # an end may lie behind the camera
            line = np.cross(hom[0], hom[1])
            line /= np.hypot(line[0], line[1])
            assert np.abs(np.c_[und, np.ones(len(und))] @ line).max() < 1e-5, name
            # An end of the visible part is an end of the segment, on the image border, or
            # where the distortion stops being one-to-one (k1 < 0).
            seen = []
            for end3 in ends:
                try:
                    seen.append(pc.project_points(end3[None], tr.K, tr.dist, tr.R, tr.t)[0])
                except pc.InvalidInputError:
                    pass
            k1 = tr.dist[0]
            for end, u in zip(px[:2], und[:2]):
                on_end = min((np.hypot(*(p - end)) for p in seen), default=np.inf)
                border = min(end[0], end[1], w - 1 - end[0], h - 1 - end[1])
                r2 = np.sum(((u - tr.K[:2, 2]) / np.diag(tr.K)[:2]) ** 2)
                fold = k1 < 0 and abs(r2 * 3 * -k1 - 1) < 1e-4
                assert on_end < 1e-4 or border < 1e-3 or fold, name
        for name, centre, radius, px in o.circles:
            assert len(px) == 9, name
            und = pc.undistort_points(px, tr.K, tr.dist)
            H = tr.K @ np.c_[tr.R[:, :2], tr.t]
            back = np.c_[und, np.ones(len(und))] @ np.linalg.inv(H).T
            plane = back[:, :2] / back[:, 2:]
            np.testing.assert_allclose(np.hypot(*(plane - centre).T), radius, atol=1e-6)


def test_distortion_bends_lines() -> None:
    bent = 0
    for o in pc.simulate_pitch_frames(5, 20, noise=0.0):
        tr = o.truth
        assert tr is not None
        for _, _, px in o.lines:
            chord = np.cross(np.r_[px[0], 1], np.r_[px[1], 1])
            chord /= np.hypot(chord[0], chord[1])
            bent += int(np.abs(np.c_[px, np.ones(len(px))] @ chord).max() > 0.5)
    assert bent > 20


def test_noise_is_as_asked() -> None:
    exact = pc.simulate_pitch_frames(2, 100, noise=0.0)
    noisy = pc.simulate_pitch_frames(2, 100, noise=1.0)
    d = np.vstack([_pixels(n) - _pixels(e) for n, e in zip(noisy, exact)])
    assert len(d) > 5000
    assert np.std(d) == pytest.approx(1.0, abs=0.03) and abs(np.mean(d)) < 0.03


def test_statistics(frames: list[PitchObservations]) -> None:
    n_lines = np.array([len(o.lines) for o in frames])
    planar = np.array([sum(s.shape == (2, 2) for _, s, _ in o.lines) for o in frames])
    circles = np.array([len(o.circles) for o in frames])
    goals = np.array([sum(s.shape == (2, 3) for _, s, _ in o.lines) for o in frames])
    # The distribution in simulate_pitch_frames' docstring.
    assert n_lines.min() >= 2 and n_lines.max() <= 13 and np.median(n_lines) == 10
    assert np.percentile(n_lines, 5) == 5 and np.percentile(n_lines, 95) == 12
    assert np.median(planar) == 8 and np.mean(planar >= 4) == pytest.approx(0.995, abs=0.003)
    assert np.mean(circles > 0) == pytest.approx(0.95, abs=0.01)
    assert 0.3 < np.mean(goals > 0) < 1.0  # goal frames seen when the view is on a goal
    for o in frames[:50]:  # goal elements in 3-D, z = -2.44 at the crossbar
        for name, seg, _ in o.lines:
            assert (seg.shape == (2, 3)) == name.startswith("Goal"), name


def test_options_checked() -> None:
    for kwargs, arg in (
        ({"interior": -1}, "interior"),
        ({"circle_points": 2}, "circle_points"),
        ({"min_length": -1.0}, "min_length"),
        ({"noise": float("nan")}, "noise"),
    ):
        with pytest.raises(pc.InvalidInputError) as info:
            pc.simulate_pitch_frames(0, 1, **kwargs)  # type: ignore[arg-type]
        assert info.value.argument == arg
