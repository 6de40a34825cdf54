"""The soccer pitch template: SoccerNet's names, frame and dimensions."""

from __future__ import annotations

import math

import numpy as np
import planecam as pc
import pytest
from planecam.pitch import Arc, Template, soccer_pitch
from planecam.pitch.soccer import GOAL_LEFT_POST_LEFT, MIRRORED

# sn-calibration's SoccerPitch.lines_classes without "Goal unknown" and "Line unknown".
SOCCERNET_CLASSES = {
    "Big rect. left bottom", "Big rect. left main", "Big rect. left top",
    "Big rect. right bottom", "Big rect. right main", "Big rect. right top",
    "Circle central", "Circle left", "Circle right",
    "Goal left crossbar", "Goal left post left ", "Goal left post right",
    "Goal right crossbar", "Goal right post left", "Goal right post right",
    "Middle line", "Side line bottom", "Side line left", "Side line right", "Side line top",
    "Small rect. left bottom", "Small rect. left main", "Small rect. left top",
    "Small rect. right bottom", "Small rect. right main", "Small rect. right top",
}  # fmt: skip


def test_names_are_soccernets() -> None:
    p = soccer_pitch()
    assert set(p.segments) | set(p.arcs) == SOCCERNET_CLASSES
    assert set(p.arcs) == {"Circle central", "Circle left", "Circle right"}
    assert GOAL_LEFT_POST_LEFT == "Goal left post left " and GOAL_LEFT_POST_LEFT in p.segments
    assert len(p.keypoints) == 39
    names, xy = p.keypoint_array()
    assert len(names) == 35 and xy.shape == (35, 2)
    names3, xyz = p.keypoint_array(planar=False)
    assert len(names3) == 39 and xyz.shape == (39, 3)
    assert {n for n in names3 if n not in names} == {
        f"{s}_GOAL_T{lr}_POST" for s in "LR" for lr in "LR"
    }


def test_coordinates() -> None:
    p = soccer_pitch()
    k = p.keypoints
    np.testing.assert_array_equal(k["CENTER_MARK"], [0, 0, 0])
    np.testing.assert_array_equal(k["L_PENALTY_MARK"], [-41.5, 0, 0])
    np.testing.assert_array_equal(k["BR_PITCH_CORNER"], [52.5, 34, 0])
    np.testing.assert_array_equal(k["B_TOUCH_AND_HALFWAY_LINES_INTERSECTION"], [0, 34, 0])
    np.testing.assert_array_equal(k["L_PENALTY_AREA_TR_CORNER"], [-36, -20.16, 0])
    np.testing.assert_array_equal(k["R_GOAL_AREA_BL_CORNER"], [47, 9.16, 0])
    # Goal posts as SoccerNet: x = +-52.5, y = +-3.66, crossbar at z = -2.44 (z down).
    np.testing.assert_array_equal(k["L_GOAL_TL_POST"], [-52.5, 3.66, -2.44])
    np.testing.assert_array_equal(k["R_GOAL_BL_POST"], [52.5, -3.66, 0])
    np.testing.assert_array_equal(
        p.segments["Goal left crossbar"], [[-52.5, -3.66, -2.44], [-52.5, 3.66, -2.44]]
    )
    y = math.sqrt(9.15**2 - 5.5**2)
    np.testing.assert_allclose(k["BR_16M_LINE_AND_PENALTY_ARC_INTERSECTION"], [36, y, 0])
    for name, s in p.segments.items():  # every segment ends at keypoints
        for end in s:
            assert any((end == v).all() for v in k.values()), name


def test_arcs() -> None:
    p = soccer_pitch()
    centre = p.arcs["Circle central"]
    assert centre.is_circle and centre.radius == 9.15
    pts = centre.points(8)
    np.testing.assert_allclose(np.hypot(pts[:, 0], pts[:, 1]), 9.15)
    for side in "LR":
        arc = p.arcs["Circle left" if side == "L" else "Circle right"]
        assert not arc.is_circle
        ends = arc.points(2)[:, :2]
        expected = {
            tuple(p.keypoints[f"{tb}{side}_16M_LINE_AND_PENALTY_ARC_INTERSECTION"][:2])
            for tb in "TB"
        }
        got = {tuple(e) for e in np.round(ends, 12)}
        assert got == {tuple(np.round(e, 12)) for e in expected}
        mid = arc.points(3)[1]  # the arc bulges out of the penalty area, towards the middle
        assert abs(mid[0]) == pytest.approx(52.5 - 16.5 - (9.15 - 5.5))


def test_mirrored_is_the_half_turn() -> None:
    p = soccer_pitch()
    for a, b in MIRRORED.items():
        assert MIRRORED[b] == a
        if a in p.segments:
            sa = {tuple(v) for v in p.segments[a][:, :2]}
            sb = {tuple(-v + 0.0) for v in p.segments[b][:, :2]}
            assert sa == sb, a
    assert set(MIRRORED) == SOCCERNET_CLASSES


def test_sizes_and_errors() -> None:
    p = soccer_pitch(length=100, width=64)
    np.testing.assert_array_equal(p.keypoints["TR_PITCH_CORNER"], [50, -32, 0])
    np.testing.assert_array_equal(p.keypoints["R_PENALTY_MARK"], [39, 0, 0])
    np.testing.assert_array_equal(p.keypoints["R_PENALTY_AREA_TL_CORNER"], [33.5, -20.16, 0])
    for kwargs, arg in (
        ({"length": 40.0}, "length"),
        ({"width": 40.0}, "width"),
        ({"length": math.nan}, "length"),
        ({"width": "68"}, "width"),
    ):
        with pytest.raises(pc.InvalidInputError, match=arg) as info:
            soccer_pitch(**kwargs)  # type: ignore[arg-type]
        assert info.value.argument == arg


def test_plain_immutable_data() -> None:
    p = soccer_pitch()
    with pytest.raises(ValueError):
        p.keypoints["CENTER_MARK"][0] = 1.0
    with pytest.raises(TypeError):
        p.keypoints["X"] = np.zeros(3)  # type: ignore[index]
    q = p.with_elements(
        keypoints={"MY_MARK": (1.0, 2.0, 0.0)}, arcs={"My arc": Arc(np.zeros(3), 2.0)}
    )
    assert "MY_MARK" in q.keypoints and "MY_MARK" not in p.keypoints and "My arc" in q.arcs
    assert len(q.keypoint_array()[0]) == 36
    own = Template("five-a-side", {"Half": [[0, -10, 0], [0, 10, 0]]}, {}, {"A": [0, 0, 0]})
    assert own.segments["Half"].shape == (2, 3) and not own.segments["Half"].flags.writeable
