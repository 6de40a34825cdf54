"""The basketball (FIBA) and tennis (ITF) templates, and templates as plain data."""

from __future__ import annotations

import json
import math

import numpy as np
import planecam as pc
import pytest
from planecam.pitch import Template, basketball_court, soccer_pitch, tennis_court


def test_basketball_dimensions() -> None:
    b = basketball_court()
    k = b.keypoints
    np.testing.assert_array_equal(k["BR_CORNER"], [14, 7.5, 0])
    np.testing.assert_array_equal(k["L_KEY_T_FREE_THROW"], [-8.2, -2.45, 0])
    np.testing.assert_allclose(k["L_BASKET_FLOOR"], [-12.425, 0, 0])
    np.testing.assert_allclose(k["R_RIM_CENTRE"], [12.425, 0, -3.05])
    # The three-point line: straight 0.90 m inside the side lines, then the 6.75 m arc.
    np.testing.assert_allclose(k["L_THREE_POINT_B_END"], [-14, 6.6, 0])
    joint = k["L_THREE_POINT_B_ARC"]
    assert math.hypot(joint[0] + 12.425, joint[1]) == pytest.approx(6.75)
    arc = b.arcs["Three-point arc left"]
    ends = arc.points(2)
    np.testing.assert_allclose(sorted(ends[:, 1]), [-6.6, 6.6])
    np.testing.assert_allclose(ends[:, 0], joint[0])
    assert arc.points(3)[1][0] == pytest.approx(-12.425 + 6.75)  # bulges towards the centre
    right = b.arcs["Three-point arc right"].points(3)[1]
    assert right[0] == pytest.approx(12.425 - 6.75)
    assert b.arcs["Centre circle"].radius == 1.80 and b.arcs["Centre circle"].is_circle
    assert b.arcs["Free-throw circle right"].radius == 1.80
    nc = b.arcs["No-charge arc left"]
    assert nc.radius == 1.25 and nc.end - nc.start == pytest.approx(math.pi)
    assert nc.points(3)[1][0] == pytest.approx(-12.425 + 1.25)
    # Off the floor: the rims and backboards have z < 0 (z = x cross y points down).
    off = [n for n, v in k.items() if v[2] != 0]
    assert all(k[n][2] < 0 for n in off) and "L_RIM_FRONT" in off
    assert b.segments["Backboard left lower edge"][0][2] == -2.90
    assert len(b.segments) == 27 and len(b.arcs) == 7


def test_tennis_dimensions() -> None:
    t = tennis_court()
    k = t.keypoints
    np.testing.assert_allclose(k["BR_DOUBLES"], [11.885, 5.485, 0])
    np.testing.assert_allclose(k["TL_SINGLES"], [-11.885, -4.115, 0])
    np.testing.assert_allclose(k["R_SERVICE_T"], [6.40, -4.115, 0])
    np.testing.assert_allclose(t.segments["Centre service line"][:, :2], [[-6.4, 0], [6.4, 0]])
    np.testing.assert_allclose(k["NET_B_POST_TOP"], [0, 5.485 + 0.914, -1.07])
    np.testing.assert_allclose(k["NET_CENTRE_TOP"], [0, 0, -0.914])
    assert np.linalg.norm(np.diff(t.segments["Centre mark left"], axis=0)) == pytest.approx(0.1)
    assert not t.arcs and len(t.segments) == 15


@pytest.mark.parametrize("make", [soccer_pitch, basketball_court, tennis_court])
def test_every_element_named_and_frame_documented(make: object) -> None:
    tpl = make()  # type: ignore[operator]
    assert "z = x cross y" in tpl.frame
    names = list(tpl.segments) + list(tpl.arcs) + list(tpl.keypoints)
    assert len(names) == len(set(names)) and all(isinstance(n, str) and n for n in names)
    for name, seg in tpl.segments.items():  # segments end at keypoints, no zero length
        assert np.linalg.norm(seg[1] - seg[0]) > 0, name
        for end in seg:
            assert any(np.allclose(end, v) for v in tpl.keypoints.values()), name


@pytest.mark.parametrize("make", [soccer_pitch, basketball_court, tennis_court])
def test_dict_round_trip(make: object) -> None:
    tpl = make()  # type: ignore[operator]
    data = json.loads(json.dumps(tpl.to_dict()))
    back = Template.from_dict(data)
    assert back.to_dict() == tpl.to_dict()
    assert back.name == tpl.name and back.frame == tpl.frame
    for name, arc in tpl.arcs.items():
        np.testing.assert_array_equal(back.arcs[name].points(7), arc.points(7))


def test_own_field_from_dict() -> None:
    field = Template.from_dict(
        {
            "name": "five-a-side",
            "segments": {"Half": [[0, -10], [0, 10]], "Post": [[-20, 1.5, 0], [-20, 1.5, -2]]},
            "arcs": {"Centre": {"centre": [0, 0], "radius": 3}, "D": {"centre": [-20, 0],
                     "radius": 6, "start": -1.0, "end": 1.0}},
            "keypoints": {"C": [0, 0]},
        }
    )  # fmt: skip
    assert field.segments["Half"].tolist() == [[0, -10, 0], [0, 10, 0]]
    assert field.arcs["Centre"].is_circle and not field.arcs["D"].is_circle
    np.testing.assert_array_equal(field.keypoints["C"], [0, 0, 0])


@pytest.mark.parametrize(
    ("data", "element"),
    [
        ({"segments": {"A": [[0, 0], [0, 0]]}}, "A"),
        ({"segments": {"A": [[0, 0], [1, math.nan]]}}, "segment 'A'"),
        ({"segments": {"A": [[0, 0, 0]]}}, "segment 'A'"),
        ({"segments": {"A": "north"}}, "segment 'A'"),
        ({"arcs": {"B": {"centre": [0, 0], "radius": 0}}}, "B"),
        ({"arcs": {"B": {"centre": [0, 0, 1], "radius": 2}}}, "B"),
        ({"arcs": {"B": {"centre": [0, 0], "radius": 2, "start": 1, "end": 0}}}, "B"),
        ({"arcs": {"B": {"radius": 2}}}, "B"),
        ({"keypoints": {"K": [1, "x", 0]}}, "keypoint 'K'"),
        ({"segments": []}, "segments"),
    ],
)
def test_from_dict_errors_name_the_element(data: dict[str, object], element: str) -> None:
    with pytest.raises(pc.InvalidInputError) as info:
        Template.from_dict(data)
    assert info.value.argument == element
