"""SoccerNet in and out: annotations as PitchObservations, the camera JSON, the JaC metric."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np
import planecam as pc
import pytest
from planecam.broadcast import rotation_from_pan_tilt_roll
from planecam.pitch import (
    PitchObservations,
    PitchWarning,
    jac,
    jac_summary,
    read_soccernet_annotation,
    read_soccernet_camera,
    soccer_pitch,
    soccernet_camera,
)
from planecam.pitch.soccer import MIRRORED

ANNOTATION = {
    "Side line top": [{"x": 0.1, "y": 0.2}, {"x": 0.9, "y": 0.25}, {"x": 0.5, "y": 0.225}],
    "Big rect. left main": [{"x": 0.3, "y": 0.3}, {"x": 0.2, "y": 0.8}],
    "Goal left post left": [{"x": 0.05, "y": 0.4}, {"x": 0.06, "y": 0.5}],
    "Circle left": [{"x": 0.4, "y": 0.4}, {"x": 0.45, "y": 0.5}, {"x": 0.42, "y": 0.6}],
    "Line unknown": [{"x": 0.5, "y": 0.5}],
    "Goal unknown": [{"x": 0.5, "y": 0.5}],
    "Goal unknown crossbar": [{"x": 0.5, "y": 0.5}],
}  # fmt: skip


def read(data: object, size: tuple[int, int] = (1920, 1080)) -> PitchObservations:
    return read_soccernet_annotation(data, size)  # type: ignore[arg-type]


def test_read_annotation() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the unknown classes of SoccerNet pass silently
        obs = read(ANNOTATION)
    assert obs.image_size == (1920, 1080) and obs.skipped == ()
    names = [n for n, _, _ in obs.lines]
    assert names == ["Side line top", "Big rect. left main", "Goal left post left "]
    top = obs.lines[0]
    np.testing.assert_array_equal(top[1], [[-52.5, -34], [52.5, -34]])
    np.testing.assert_allclose(top[2][0], [0.1 * 1919, 0.2 * 1079])  # scaled by (W - 1, H - 1)
    post = obs.lines[2][1]
    assert post.shape == (2, 3) and post[:, 2].min() == -2.44  # off the plane: 3-D
    (name, centre, radius, px), = obs.circles  # fmt: skip
    assert name == "Circle left" and radius == 9.15 and px.shape == (3, 2)
    np.testing.assert_array_equal(centre, [-41.5, 0])
    kw = obs.estimate_kwargs()
    assert set(kw) == {
        "object_points", "image_points", "image_size", "lines", "circles", "off_plane"
    }  # fmt: skip
    assert kw["object_points"] is None and kw["off_plane"] is None
    assert [s.shape for s, _ in kw["lines"]] == [(2, 2), (2, 2), (2, 3)]
    assert kw["circles"][0][1] == 9.15


def test_unknown_names_warn_and_are_listed(tmp_path: Path) -> None:
    data = {**ANNOTATION, "Penalty spot": [{"x": 0.5, "y": 0.5}], "Ad board": []}
    with pytest.warns(PitchWarning, match="Penalty spot"):
        obs = read(data)
    assert obs.skipped == ("Penalty spot", "Ad board") and len(obs.lines) == 3
    path = tmp_path / "frame.json"
    path.write_text(json.dumps({**ANNOTATION, "L_PENALTY_MARK": [{"x": 0.25, "y": 0.5}]}))
    obs = read_soccernet_annotation(path, (960, 540))
    (kname, kp, kpx), = obs.keypoints  # fmt: skip
    assert kname == "L_PENALTY_MARK" and kp.tolist() == [-41.5, 0, 0]
    np.testing.assert_allclose(kpx, [0.25 * 959, 0.5 * 539])
    np.testing.assert_array_equal(obs.estimate_kwargs()["object_points"], [[-41.5, 0]])


@pytest.mark.parametrize(
    ("element", "points", "match"),
    [
        ("Side line top", [{"x": 0.1, "y": 0.2}], "at least 2"),
        ("Circle central", [{"x": 0.1, "y": 0.2}, {"x": 0.2, "y": 0.2}], "at least 3"),
        ("Middle line", [{"x": math.nan, "y": 0.2}, {"x": 0.2, "y": 0.3}], "nan"),
        ("Middle line", [{"x": "0.1", "y": 0.2}, {"x": 0.2, "y": 0.3}], "must be a number"),
        ("Middle line", [{"x": True, "y": 0.2}, {"x": 0.2, "y": 0.3}], "must be a number"),
        ("Middle line", [{"x": 812.0, "y": 0.2}, {"x": 0.2, "y": 0.3}], "far outside"),
        ("Middle line", [{"x": 0.1}, {"x": 0.2, "y": 0.3}], "expected"),
        ("Middle line", {"x": 0.1, "y": 0.2}, "expected a list"),
    ],
)
def test_bad_annotation_names_the_element(element: str, points: object, match: str) -> None:
    with pytest.raises(pc.InvalidInputError, match=match) as info:
        read({"Side line left": [{"x": 0, "y": 0}, {"x": 0, "y": 1}], element: points})
    assert info.value.argument == element and element in str(info.value)


def test_bad_sources(tmp_path: Path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(pc.InvalidInputError, match="not valid JSON"):
        read_soccernet_annotation(bad)
    bad.write_text("[1, 2]")
    with pytest.raises(pc.InvalidInputError, match="JSON object"):
        read_soccernet_annotation(bad)
    with pytest.raises(pc.InvalidInputError, match="image_size"):
        read(ANNOTATION, (0, 540))
    with pytest.raises(FileNotFoundError):
        read_soccernet_annotation(tmp_path / "missing.json")


def test_line_intersections_are_the_true_projections() -> None:
    obs = pc.simulate_pitch_frames(4, 5, noise=0.0, distortion=False)
    for o in obs:
        pairs, plane, px = o.line_intersections()
        assert len(pairs) == len(plane) == len(px) > 0
        tr = o.truth
        assert tr is not None
        np.testing.assert_allclose(pc.project_points(plane, tr.K, None, tr.R, tr.t), px, atol=1e-6)
        w, h = o.image_size
        assert (px >= 0).all() and (px[:, 0] <= w - 1).all() and (px[:, 1] <= h - 1).all()
        # Parallel lines of the plane meet at infinity: never paired.
        assert ("Side line top", "Side line bottom") not in pairs
        for a, b in pairs:
            assert a in o.names and b in o.names and "Goal" not in a + b


# --------------------------------------------------------------------------------------------
# The camera JSON

KEYS = [
    "pan_degrees", "tilt_degrees", "roll_degrees", "position_meters", "x_focal_length",
    "y_focal_length", "principal_point", "radial_distortion", "tangential_distortion",
    "thin_prism_distortion",
]  # fmt: skip


@pytest.mark.parametrize("n_dist", [0, 5, 8, 12])
def test_camera_round_trip(n_dist: int) -> None:
    rng = np.random.default_rng(n_dist)
    for fr in pc.simulate_broadcast(1, 40, image_size=(1920, 1080)):
        dist = rng.normal(0, 0.05, n_dist) if n_dist else None
        cam = soccernet_camera(fr.K, fr.R, fr.t, dist, fr.image_size)
        assert list(cam) == KEYS
        assert len(cam["radial_distortion"]) == 6 and len(cam["thin_prism_distortion"]) == 4
        back = json.loads(json.dumps(cam))
        K, R, t, d = read_soccernet_camera(back, fr.image_size)
        np.testing.assert_allclose(K, fr.K, rtol=0, atol=1e-9)
        np.testing.assert_allclose(R, fr.R, rtol=0, atol=1e-12)
        np.testing.assert_allclose(t, fr.t, rtol=0, atol=1e-9)
        expected = np.zeros(5) if dist is None else dist
        assert len(d) == max(5, n_dist)
        np.testing.assert_allclose(d, expected, rtol=0, atol=1e-15)
        # The angles are the generator's (SoccerNet's ZXZ, checked in test_broadcast).
        assert cam["pan_degrees"] == pytest.approx(fr.pan, abs=1e-9)
        assert cam["tilt_degrees"] == pytest.approx(fr.tilt, abs=1e-9)
        assert cam["roll_degrees"] == pytest.approx(fr.roll, abs=1e-9)
        np.testing.assert_allclose(cam["position_meters"], fr.centre, atol=1e-9)
        R2 = rotation_from_pan_tilt_roll(cam["pan_degrees"], cam["tilt_degrees"], 0.0)
        assert np.abs(R2 - R).max() < 0.02  # roll within a degree


def test_camera_resolution() -> None:
    K = np.array([[2000.0, 0, 959.5], [0, 2000.0, 539.5], [0, 0, 1]])
    R, t = rotation_from_pan_tilt_roll(10, 80, 0), np.array([0.0, 5, 60])
    cam = soccernet_camera(K, R, t, None, (1920, 1080))
    # Rescaled to 960 x 540 by the annotations' factors 959 / 1919 and 539 / 1079.
    assert cam["principal_point"] == pytest.approx([479.5, 269.5])
    assert cam["x_focal_length"] == pytest.approx(2000 * 959 / 1919)
    assert cam["y_focal_length"] == pytest.approx(2000 * 539 / 1079)
    same = soccernet_camera(K, R, t, None, (1920, 1080), resolution=None)
    assert same["x_focal_length"] == 2000.0 and same["principal_point"] == [959.5, 539.5]
    K2, _, _, _ = read_soccernet_camera(same, resolution=None)
    np.testing.assert_array_equal(K2, K)


def test_camera_errors() -> None:
    K, R, t = np.diag([1000.0, 1000, 1]), np.eye(3), np.zeros(3)
    with pytest.raises(pc.InvalidInputError, match="skew"):
        soccernet_camera(np.array([[1000.0, 1, 0], [0, 1000, 0], [0, 0, 1]]), R, t)
    with pytest.raises(pc.InvalidInputError, match="rotation"):
        soccernet_camera(K, 2 * R, t)
    with pytest.raises(pc.InvalidInputError, match="14"):
        soccernet_camera(K, R, t, np.zeros(14))
    cam = soccernet_camera(K, R, t)
    del cam["x_focal_length"]
    with pytest.raises(pc.InvalidInputError, match="x_focal_length") as info:
        read_soccernet_camera(cam)
    assert info.value.argument == "x_focal_length"


# --------------------------------------------------------------------------------------------
# JaC


def hand_made_frame(noise: float = 0.5) -> PitchObservations:
    """The main camera at the middle line, 17 m high and 45 m behind the near touch line,
    looking at the centre mark, no distortion: every element it sees lies well inside."""
    centre = np.array([0.0, 34.0 + 45.0, -17.0])
    d = -centre / np.linalg.norm(centre)
    tilt = math.degrees(math.acos(d[2]))
    R = rotation_from_pan_tilt_roll(0.0, tilt, 0.0)
    K = np.array([[1100.0, 0, 639.5], [0, 1100.0, 359.5], [0, 0, 1]])
    cam = pc.pitch.PitchCamera(K, R, -R @ centre, np.zeros(5), (1280, 720))
    from planecam.broadcast import pitch_observations

    return pitch_observations(cam, soccer_pitch(), np.random.default_rng(0), noise=noise)


def test_jac_true_camera_is_one() -> None:
    obs = hand_made_frame()
    tr = obs.truth
    assert tr is not None
    assert {n for n, _, _ in obs.lines} >= {"Middle line", "Side line top", "Side line bottom"}
    assert [c[0] for c in obs.circles] == ["Circle central", "Circle left", "Circle right"]
    for t in (5, 10, 20):
        r = jac(obs, tr.K, tr.R, tr.t, tr.dist, obs.image_size, t)
        assert r.value == 1.0 and r.fp == r.fn == 0 and not r.mirrored
        assert r.tp == len(obs.lines) + len(obs.circles)
    # The same from the annotation as SoccerNet writes it; "Line unknown" is always an FN.
    ann = obs.to_soccernet()
    assert jac(ann, tr.K, tr.R, tr.t, None, obs.image_size, 5).value == 1.0
    r = jac({**ann, "Line unknown": [{"x": 0.5, "y": 0.5}]}, tr.K, tr.R, tr.t, None, (1280, 720))
    assert r.fn == 1 and r.classes["Line unknown"] == "FN"


def test_jac_shifted_camera_drops_the_right_classes() -> None:
    obs = hand_made_frame(noise=0.0)
    tr = obs.truth
    assert tr is not None
    K = tr.K.copy()
    K[0, 2] += 9.0  # the whole image 6.7 px to the right at 960 x 540
    r5 = jac(obs, K, tr.R, tr.t, None, obs.image_size, 5)
    r10 = jac(obs, K, tr.R, tr.t, None, obs.image_size, 10)
    annotated = {n for n, _, _ in obs.lines} | {c[0] for c in obs.circles}
    for name in annotated:  # TP exactly when every point is within the threshold
        assert (r5.classes[name] == "TP") == bool((r5.distances[name] < 5).all()), name
        assert r10.classes[name] == "TP", name
    # Across the shift (the middle line, the goal-area fronts, the circles): off by 6.7 px.
    for name in ("Middle line", "Small rect. right main", "Circle central", "Circle right"):
        assert r5.classes[name] == "FP" and 6 < r5.distances[name].max() < 7.5, name
    # Cut by the image's sides at both ends, the near touch line slides along itself.
    assert r5.classes["Side line bottom"] == "TP"
    # Shifted into the image, an element nobody annotated is a false positive at any threshold.
    assert r5.classes["Big rect. left bottom"] == r10.classes["Big rect. left bottom"] == "FP"
    assert (r10.tp, r10.fp, r10.fn) == (len(annotated), 1, 0)
    assert r5.value == pytest.approx(r5.tp / (r5.tp + r5.fp + r5.fn)) and r5.value < 0.5


def test_jac_mirrored_labels_recovered() -> None:
    obs = pc.simulate_pitch_frames(2, 1, noise=0.5, distortion=False)[0]
    tr = obs.truth
    assert tr is not None
    ann = obs.to_soccernet()
    mirrored = {MIRRORED[k]: v for k, v in ann.items()}
    assert mirrored.keys() != ann.keys()  # a frame of one half of the pitch
    r = jac(mirrored, tr.K, tr.R, tr.t, None, obs.image_size, 10)
    direct = jac(ann, tr.K, tr.R, tr.t, None, obs.image_size, 10)
    assert r.mirrored and not direct.mirrored and r.value == direct.value > 0.8
    no_mirror = jac(mirrored, tr.K, tr.R, tr.t, None, obs.image_size, 10, mirror={})
    assert no_mirror.value < 0.5 and not no_mirror.mirrored


def test_jac_summary_and_errors() -> None:
    s = jac_summary([1.0, None, 0.5, None])
    assert (s.completeness, s.mean_jac, s.score, s.n_frames) == (0.5, 0.75, 0.375, 4)
    obs = hand_made_frame()
    tr = obs.truth
    assert tr is not None
    with pytest.raises(pc.InvalidInputError, match="threshold"):
        jac(obs, tr.K, tr.R, tr.t, None, obs.image_size, 0)
    with pytest.raises(pc.InvalidInputError, match="K"):
        jac(obs, np.eye(2), tr.R, tr.t, None, obs.image_size)
