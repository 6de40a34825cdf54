"""planecam.calibrate_sequence and split_shots on simulated shots (issue 19): the floors with
fixed seeds, a cut, and bad input as typed errors naming the frame."""

from __future__ import annotations

import math

import numpy as np
import planecam as pc
import pytest

SIZE = (1280, 720)


@pytest.fixture(scope="module")
def shots() -> list[pc.SimulatedShot]:
    return [pc.simulate_shot(seed, 250) for seed in (0, 1)]


@pytest.fixture(scope="module")
def fits(shots: list[pc.SimulatedShot]) -> list[pc.SequenceResult]:
    return [pc.calibrate_sequence(s.kwargs(), SIZE) for s in shots]


def _alone(shot: pc.SimulatedShot) -> list[pc.Estimate | None]:
    out: list[pc.Estimate | None] = []
    for kw in shot.kwargs():
        try:
            out.append(pc.estimate(**kw))
        except pc.PlanecamError:
            out.append(None)
    return out


def _pitch_error(k, dist, r, t, truth) -> float:
    grid = np.array([(x, y, 0.0) for x in range(-52, 53, 2) for y in range(-34, 35, 2)], float)
    cam = grid @ truth.R.T + truth.t
    pts = grid[cam[:, 2] > 0.5]
    px = pc.project_points(pts, truth.K, truth.dist, truth.R, truth.t)
    w, h = truth.image_size
    inside = (px[:, 0] >= 0) & (px[:, 0] <= w - 1) & (px[:, 1] >= 0) & (px[:, 1] <= h - 1)
    guess = pc.project_points(pts[inside], k, dist, r, t)
    return float(np.sqrt(np.mean(np.sum((guess - px[inside]) ** 2, axis=1))))


def test_the_shared_centre_beats_each_frame_alone(shots, fits):
    shot, r = shots[0], fits[0]
    alone = _alone(shot)
    both = [i for i, e in enumerate(alone) if e is not None and r.in_fit[i]]
    assert len(both) > 150
    c_alone = np.median([np.linalg.norm(-alone[i].R.T @ alone[i].t - shot.centre[i]) for i in both])
    c_seq = np.linalg.norm(r.center - shot.centre[0])
    assert c_alone >= 5 * c_seq, (c_alone, c_seq)
    p_alone = np.median(
        [
            _pitch_error(alone[i].K, alone[i].dist, alone[i].R, alone[i].t, shot.frames[i].truth)
            for i in both
        ]
    )
    p_seq = np.median(
        [_pitch_error(r.K[i], r.dist, r.R[i], r.t[i], shot.frames[i].truth) for i in both]
    )
    assert p_alone >= 2 * p_seq, (p_alone, p_seq)


def test_frames_that_cannot_be_solved_alone_are_solved(shots, fits):
    for shot, r in zip(shots, fits):
        alone = _alone(shot)
        unsolved = [i for i, e in enumerate(alone) if e is None]
        assert len(unsolved) >= 10
        assert all(r.in_fit[i] for i in unsolved), r.flagged
        errors = [abs(r.f[i] / shot.f[i] - 1) for i in unsolved]
        assert np.median(errors) < 0.01, errors
        assert not r.flagged_frames


def test_the_std_of_f_covers_the_truth(shots, fits):
    z = np.concatenate([(r.f - s.f) / r.std["f"] for s, r in zip(shots, fits)])
    assert np.all(np.isfinite(z))
    coverage = np.mean(np.abs(z) <= 2.0)
    assert 0.93 <= coverage <= 0.97, coverage
    for s, r in zip(shots, fits):
        assert abs(r.pixel_sigma - 1.0) < 0.05
        assert np.all(np.abs(r.center - s.centre[0]) <= 4 * r.std["center"])


def test_the_result_has_its_shapes(shots, fits):
    r = fits[0]
    t = len(shots[0])
    assert r.f.shape == (t,) and r.K.shape == (t, 3, 3) and r.R.shape == (t, 3, 3)
    assert r.t.shape == (t, 3) and r.rvecs.shape == (t, 3) and r.frame_rms.shape == (t,)
    assert r.center.shape == (3,) and r.dist.shape == (5,)
    assert r.std["rotation"].shape == (t, 3) and r.std["dist"].shape == (5,)
    np.testing.assert_allclose(r.t, -np.einsum("tij,j->ti", r.R, r.center), atol=1e-9)
    np.testing.assert_allclose(r.K[:, 0, 0], r.f)
    np.testing.assert_allclose(pc._planecam.rvec_to_rotation(r.rvecs[7]), r.R[7], atol=1e-12)
    assert len(r) == t


def test_a_cut_is_flagged_and_split():
    shot = pc.simulate_shot(3, 120, cut_after=89)
    frames = shot.kwargs()
    r = pc.calibrate_sequence(frames, SIZE)
    second = set(range(90, 120))
    assert second <= set(r.flagged_frames), r.flagged
    assert len(set(r.flagged_frames) - second) <= 2
    assert np.linalg.norm(r.center - shot.centre[0]) < 0.2
    # Flagged frames solved alone keep their own camera: its centre is the second one.
    own = [i for i in second if np.isfinite(r.f[i])]
    assert own
    for i in own:
        assert np.linalg.norm(-r.R[i].T @ r.t[i] - shot.centre[i]) < 3.0
    assert pc.split_shots(frames, SIZE) == [range(0, 90), range(90, 120)]


def test_the_progress_callback_sees_the_cost_fall_and_can_stop_it():
    shot = pc.simulate_shot(4, 30, weak_fraction=0.0)
    seen: list[tuple[int, float]] = []
    pc.calibrate_sequence(shot.kwargs(), SIZE, progress=lambda i, c: seen.append((i, c)))
    assert seen and all(isinstance(i, int) for i, _ in seen)
    assert all(b[1] <= a[1] for a, b in zip(seen, seen[1:]) if b[0] == a[0] + 1)

    def stop(i: int, c: float) -> None:
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        pc.calibrate_sequence(shot.kwargs(), SIZE, progress=stop)


def test_smoothness_priors_narrow_the_zoom():
    shot = pc.simulate_shot(5, 60, weak_fraction=0.0)
    plain = pc.calibrate_sequence(shot.kwargs(), SIZE)
    smooth = pc.calibrate_sequence(shot.kwargs(), SIZE, smoothness={"log_f": 0.01, "rotation": 0.5})
    assert np.median(smooth.std["f"]) < np.median(plain.std["f"])
    assert np.all(np.isfinite(smooth.f))


def test_bad_input_names_the_frame():
    shot = pc.simulate_shot(6, 6, weak_fraction=0.0)
    frames = shot.kwargs()
    with pytest.raises(pc.InvalidInputError, match=r"^frames is empty") as e:
        pc.calibrate_sequence([], SIZE)
    assert e.value.argument == "frames"
    bad = [dict(f) for f in frames]
    lines = [(seg, px.copy()) for seg, px in bad[3]["lines"]]
    lines[0][1][1, 0] = math.nan
    bad[3]["lines"] = lines
    with pytest.raises(pc.InvalidInputError, match=r"^frames\[3\]: lines\[0\]: pixel 1 is NaN"):
        pc.calibrate_sequence(bad, SIZE)
    other = [dict(f) for f in frames]
    other[2]["image_size"] = (640, 480)
    with pytest.raises(pc.InvalidInputError, match=r"^frames\[2\]: image_size is \(640, 480\)"):
        pc.calibrate_sequence(other, SIZE)
    with pytest.raises(pc.InvalidInputError, match=r"^frames\[1\]: .*has the key 'points'"):
        pc.calibrate_sequence([frames[0], {"points": []}], SIZE)
    # Points without their pixels, and 3-D points: read as estimate reads them.
    half = [frames[0], {"object_points": np.zeros((4, 2))}]
    with pytest.raises(pc.InvalidInputError, match=r"^frames\[1\]: image_points is needed"):
        pc.calibrate_sequence(half, SIZE)
    space = [frames[0], {"object_points": np.eye(4, 3), "image_points": np.zeros((4, 2))}]
    with pytest.raises(pc.InvalidInputError, match=r"^frames\[1\]: object_points must be \(N, 2\)"):
        pc.calibrate_sequence(space, SIZE)
    with pytest.raises(pc.InvalidInputError, match=r"^frames\[0\]: .*must hold dicts"):
        pc.calibrate_sequence([[1, 2]], SIZE)
    with pytest.raises(pc.InvalidInputError, match="smoothness"):
        pc.calibrate_sequence(frames, SIZE, smoothness={"zoom": 0.1})
    with pytest.raises(pc.InvalidInputError, match="center"):
        pc.calibrate_sequence(frames, SIZE, center="free")
    with pytest.raises(pc.InvalidInputError, match="no frame that can be solved alone"):
        pc.calibrate_sequence([{}, {}], SIZE)
    # A frame without observations: flagged, not fatal, NaN row.
    r = pc.calibrate_sequence([*frames[:3], {}, *frames[3:]], SIZE)
    assert r.flagged_frames == [3] and r.flagged[0][1] == "no observations"
    assert math.isnan(r.f[3]) and np.all(np.isnan(r.R[3])) and math.isnan(r.frame_rms[3])
    assert np.all(np.isfinite(r.f[[0, 1, 2, 4, 5, 6]]))


def test_the_answer_does_not_depend_on_the_threads(shots, fits):
    # The frames' blocks are formed on the threads and summed in order: bit for bit the same.
    one = pc.calibrate_sequence(shots[0].kwargs(), SIZE, threads=1)
    two = pc.calibrate_sequence(shots[0].kwargs(), SIZE, threads=2)
    for r in (one, two):
        assert np.array_equal(r.f, fits[0].f, equal_nan=True)
        assert np.array_equal(r.center, fits[0].center)
        assert np.array_equal(r.std["f"], fits[0].std["f"], equal_nan=True)
    for bad in (0, -1, 2.5, "2"):
        with pytest.raises(pc.InvalidInputError, match="threads") as e:
            pc.calibrate_sequence(shots[0].kwargs()[:5], SIZE, threads=bad)
        assert e.value.argument == "threads"


def test_simulate_shot_checks_its_arguments():
    with pytest.raises(pc.InvalidInputError, match="n_frames"):
        pc.simulate_shot(0, 0)
    with pytest.raises(pc.InvalidInputError, match="cut_after"):
        pc.simulate_shot(0, 10, cut_after=9)
    with pytest.raises(pc.InvalidInputError, match="weak_fraction"):
        pc.simulate_shot(0, 10, weak_fraction=2.0)
    a, b = pc.simulate_shot(7, 20), pc.simulate_shot(7, 20)
    np.testing.assert_array_equal(a.f, b.f)
    assert np.all(a.centre == a.centre[0])
    weak = np.flatnonzero(a.weak)
    for i in weak:
        assert len(a.frames[i].lines) + len(a.frames[i].circles) <= 3
