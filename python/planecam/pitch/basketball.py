"""The basketball court of the FIBA Official Basketball Rules (2022), Art. 2 and Diagram 1-2.

Frame (as the soccer pitch's, :mod:`planecam.pitch.soccer`): origin at the centre of the
court, x along the length towards the right basket, y across it towards the main camera's side
("bottom" is y > 0, "top" y < 0), z down (z = x cross y); the floor is the plane z = 0, so the
rims (3.05 m above the floor) are at z = -3.05.

Measurements (FIBA, to the lines' edges; a template line is the line's centre and the 5 cm
line width is ignored): court 28 x 15 m; centre circle radius 1.80 m; restricted area ("key")
4.90 m wide and 5.80 m from the end line to the free-throw line; free-throw semicircle radius
1.80 m centred on the middle of the free-throw line; the basket's centre 1.575 m from the end
line; the three-point line an arc of radius 6.75 m about the point on the floor below the
basket's centre, joined to the end line by two lines parallel to the side lines, 0.90 m from
them; the no-charge semicircle of radius 1.25 m about the same point, joined to the end line's
side by two 0.375 m lines; the backboard's front face 1.20 m from the end line, 1.80 m wide, its
lower edge 2.90 m and upper edge 3.95 m above the floor; the rim's inner radius 0.225 m.
"""

from __future__ import annotations

import math

from ._template import Arc, Template, frozen_array

LENGTH = 28.0
WIDTH = 15.0
CENTRE_CIRCLE_RADIUS = 1.80
KEY_WIDTH = 4.90
KEY_LENGTH = 5.80
FREE_THROW_RADIUS = 1.80
BASKET_FROM_END_LINE = 1.575
THREE_POINT_RADIUS = 6.75
THREE_POINT_FROM_SIDE_LINE = 0.90
NO_CHARGE_RADIUS = 1.25
NO_CHARGE_LINE = 0.375
RIM_HEIGHT = 3.05
RIM_RADIUS = 0.225
BACKBOARD_FROM_END_LINE = 1.20
BACKBOARD_WIDTH = 1.80
BACKBOARD_BOTTOM = 2.90
BACKBOARD_TOP = 3.95

BASKETBALL_FRAME = (
    "origin at the centre of the court, x along the length towards the right basket, y towards "
    "the main camera's side, z down (z = x cross y); the floor is z = 0, the rims at z = -3.05"
)


def basketball_court() -> Template:
    """The FIBA court (28 x 15 m) with named elements.

    Segments: ``Side line top`` / ``Side line bottom`` (y = -+7.5), ``End line left`` /
    ``End line right`` (x = -+14), ``Centre line``; per side (``left``: x < 0, ``right``):
    ``Key <side> top`` / ``Key <side> bottom`` (the restricted area's long sides),
    ``Free-throw line <side>``, ``Three-point line <side> top`` / ``... bottom`` (the straight
    parts), ``No-charge line <side> top`` / ``... bottom``, and off the floor the backboard's
    edges ``Backboard <side> upper edge`` / ``lower edge`` / ``top side`` / ``bottom side``
    (z < 0; the sides are its vertical edges at y < 0 and y > 0).
    Arcs: ``Centre circle``, ``Free-throw circle <side>`` (full circles),
    ``Three-point arc <side>``, ``No-charge arc <side>`` (the arcs facing the court).
    Keypoints: the court's corners ``TL_CORNER`` ... ``BR_CORNER``, ``T_CENTRE_LINE`` /
    ``B_CENTRE_LINE``, ``CENTRE``, per side ``L_KEY_TL`` ..., ``L_FREE_THROW_CENTRE``,
    ``L_THREE_POINT_T_END`` (where the straight part meets the end line) and
    ``L_THREE_POINT_T_ARC`` (where it meets the arc), ``L_BASKET_FLOOR`` (below the basket's
    centre), the rim at z = -3.05: ``L_RIM_CENTRE``, ``L_RIM_FRONT`` (towards the court),
    ``L_RIM_BACK``, ``L_RIM_T`` / ``L_RIM_B``, and the backboard's corners ``L_BACKBOARD_TT``,
    ``_TB``, ``_BT``, ``_BB`` (first letter: its upper or lower edge; second: the y < 0 or
    y > 0 side).
    """
    hl, hw = LENGTH / 2.0, WIDTH / 2.0
    k: dict[str, tuple[float, float, float]] = {
        "TL_CORNER": (-hl, -hw, 0.0),
        "TR_CORNER": (hl, -hw, 0.0),
        "BL_CORNER": (-hl, hw, 0.0),
        "BR_CORNER": (hl, hw, 0.0),
        "T_CENTRE_LINE": (0.0, -hw, 0.0),
        "B_CENTRE_LINE": (0.0, hw, 0.0),
        "CENTRE": (0.0, 0.0, 0.0),
    }
    seg: dict[str, tuple[tuple[float, float, float], tuple[float, float, float]]] = {
        "Side line top": (k["TL_CORNER"], k["TR_CORNER"]),
        "Side line bottom": (k["BL_CORNER"], k["BR_CORNER"]),
        "End line left": (k["TL_CORNER"], k["BL_CORNER"]),
        "End line right": (k["TR_CORNER"], k["BR_CORNER"]),
        "Centre line": (k["T_CENTRE_LINE"], k["B_CENTRE_LINE"]),
    }
    arcs = {"Centre circle": Arc(frozen_array((0, 0, 0), (3,)), CENTRE_CIRCLE_RADIUS)}
    y3 = hw - THREE_POINT_FROM_SIDE_LINE
    dx3 = math.sqrt(THREE_POINT_RADIUS**2 - y3**2)
    a3 = math.atan2(y3, dx3)
    hk = KEY_WIDTH / 2.0
    for side, s in (("left", -1.0), ("right", 1.0)):
        p = side[0].upper()
        end = s * hl
        basket = end - s * BASKET_FROM_END_LINE
        ft = end - s * KEY_LENGTH
        k[f"{p}_KEY_T_END"] = (end, -hk, 0.0)
        k[f"{p}_KEY_B_END"] = (end, hk, 0.0)
        k[f"{p}_KEY_T_FREE_THROW"] = (ft, -hk, 0.0)
        k[f"{p}_KEY_B_FREE_THROW"] = (ft, hk, 0.0)
        k[f"{p}_FREE_THROW_CENTRE"] = (ft, 0.0, 0.0)
        k[f"{p}_BASKET_FLOOR"] = (basket, 0.0, 0.0)
        arc_x = basket - s * dx3
        for tb, y in (("T", -y3), ("B", y3)):
            k[f"{p}_THREE_POINT_{tb}_END"] = (end, y, 0.0)
            k[f"{p}_THREE_POINT_{tb}_ARC"] = (arc_x, y, 0.0)
            k[f"{p}_NO_CHARGE_{tb}_END"] = (
                basket + s * NO_CHARGE_LINE,
                -NO_CHARGE_RADIUS if tb == "T" else NO_CHARGE_RADIUS,
                0.0,
            )
            k[f"{p}_NO_CHARGE_{tb}_ARC"] = (
                basket,
                -NO_CHARGE_RADIUS if tb == "T" else NO_CHARGE_RADIUS,
                0.0,
            )
        z = -RIM_HEIGHT
        k[f"{p}_RIM_CENTRE"] = (basket, 0.0, z)
        k[f"{p}_RIM_FRONT"] = (basket - s * RIM_RADIUS, 0.0, z)
        k[f"{p}_RIM_BACK"] = (basket + s * RIM_RADIUS, 0.0, z)
        k[f"{p}_RIM_T"] = (basket, -RIM_RADIUS, z)
        k[f"{p}_RIM_B"] = (basket, RIM_RADIUS, z)
        bx = end - s * BACKBOARD_FROM_END_LINE
        hb = BACKBOARD_WIDTH / 2.0
        for tb, zz in (("T", -BACKBOARD_TOP), ("B", -BACKBOARD_BOTTOM)):
            k[f"{p}_BACKBOARD_{tb}T"] = (bx, -hb, zz)  # second letter: the y < 0 ("top") side
            k[f"{p}_BACKBOARD_{tb}B"] = (bx, hb, zz)
        seg[f"Key {side} top"] = (k[f"{p}_KEY_T_END"], k[f"{p}_KEY_T_FREE_THROW"])
        seg[f"Key {side} bottom"] = (k[f"{p}_KEY_B_END"], k[f"{p}_KEY_B_FREE_THROW"])
        seg[f"Free-throw line {side}"] = (k[f"{p}_KEY_T_FREE_THROW"], k[f"{p}_KEY_B_FREE_THROW"])
        for tb, word in (("T", "top"), ("B", "bottom")):
            seg[f"Three-point line {side} {word}"] = (
                k[f"{p}_THREE_POINT_{tb}_END"],
                k[f"{p}_THREE_POINT_{tb}_ARC"],
            )
            seg[f"No-charge line {side} {word}"] = (
                k[f"{p}_NO_CHARGE_{tb}_END"],
                k[f"{p}_NO_CHARGE_{tb}_ARC"],
            )
        seg[f"Backboard {side} upper edge"] = (k[f"{p}_BACKBOARD_TT"], k[f"{p}_BACKBOARD_TB"])
        seg[f"Backboard {side} lower edge"] = (k[f"{p}_BACKBOARD_BT"], k[f"{p}_BACKBOARD_BB"])
        seg[f"Backboard {side} top side"] = (k[f"{p}_BACKBOARD_TT"], k[f"{p}_BACKBOARD_BT"])
        seg[f"Backboard {side} bottom side"] = (k[f"{p}_BACKBOARD_TB"], k[f"{p}_BACKBOARD_BB"])
        # Arcs facing the court: about +x for the left basket, about pi for the right one.
        facing = 0.0 if side == "left" else math.pi
        arcs[f"Free-throw circle {side}"] = Arc(frozen_array((ft, 0, 0), (3,)), FREE_THROW_RADIUS)
        arcs[f"Three-point arc {side}"] = Arc(
            frozen_array((basket, 0, 0), (3,)), THREE_POINT_RADIUS, facing - a3, facing + a3
        )
        arcs[f"No-charge arc {side}"] = Arc(
            frozen_array((basket, 0, 0), (3,)),
            NO_CHARGE_RADIUS,
            facing - math.pi / 2,
            facing + math.pi / 2,
        )
    segments = {n: frozen_array(v, (2, 3)) for n, v in seg.items()}
    keypoints = {n: frozen_array(v, (3,)) for n, v in k.items()}
    return Template("basketball FIBA 28 x 15 m", segments, arcs, keypoints, BASKETBALL_FRAME)
