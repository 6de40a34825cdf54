"""The soccer pitch in SoccerNet's world frame, with SoccerNet's element names.

Frame (as SoccerNet's calibration challenge): origin at the centre mark, x along the length
(towards the right goal), y across it towards the main camera's side ("bottom" in SoccerNet's
names is y > 0, "top" y < 0), z down; the pitch is the plane z = 0, so points above the grass
(the goal crossbars at z = -2.44 m) have z < 0.

The markings' sizes are those of the Laws of the Game (penalty area 16.5 x 40.32 m, goal area
5.5 x 18.32 m, penalty mark 11 m from the goal line, centre circle and penalty arcs of radius
9.15 m, goals 7.32 x 2.44 m); only the pitch's length and width are free.

Names are SoccerNet's exactly, so its annotation files can be matched by name; note that
SoccerNet's ``"Goal left post left "`` ends with a space (:data:`GOAL_LEFT_POST_LEFT`).
"""

from __future__ import annotations

import math

from .._errors import InvalidInputError
from ._template import Arc, Template, frozen_array

GOAL_LINE_TO_PENALTY_MARK = 11.0
PENALTY_AREA_WIDTH = 40.32
PENALTY_AREA_LENGTH = 16.5
GOAL_AREA_WIDTH = 18.32
GOAL_AREA_LENGTH = 5.5
CENTRE_CIRCLE_RADIUS = 9.15
GOAL_HEIGHT = 2.44
GOAL_WIDTH = 7.32

FIFA_LENGTH = 105.0
FIFA_WIDTH = 68.0

SOCCER_FRAME = (
    "SoccerNet's: origin at the centre mark, x along the length towards the right goal, y "
    "towards the main camera's side, z down (z = x cross y); the pitch is z = 0"
)

GOAL_LEFT_POST_LEFT = "Goal left post left "
"""SoccerNet's name of that post, trailing space included."""

MIRRORED: dict[str, str] = {
    "Side line top": "Side line bottom",
    "Side line left": "Side line right",
    "Middle line": "Middle line",
    "Big rect. left top": "Big rect. right bottom",
    "Big rect. left bottom": "Big rect. right top",
    "Big rect. left main": "Big rect. right main",
    "Small rect. left top": "Small rect. right bottom",
    "Small rect. left bottom": "Small rect. right top",
    "Small rect. left main": "Small rect. right main",
    "Circle left": "Circle right",
    "Circle central": "Circle central",
    "Goal left crossbar": "Goal right crossbar",
    GOAL_LEFT_POST_LEFT: "Goal right post left",
    "Goal left post right": "Goal right post right",
}
"""SoccerNet's symmetric classes: each element and its image under the half-turn about the
centre mark (the labels an annotator looking from the other side would give)."""
MIRRORED.update({v: k for k, v in list(MIRRORED.items())})


def soccer_pitch(length: float = FIFA_LENGTH, width: float = FIFA_WIDTH) -> Template:
    """The soccer pitch of `length` x `width` metres (FIFA's 105 x 68 by default).

    Keypoints (SoccerNet's ``point_dict`` names): ``CENTER_MARK``, ``L_PENALTY_MARK``,
    ``R_PENALTY_MARK``, the pitch corners ``TL_PITCH_CORNER`` ... ``BR_PITCH_CORNER``, the corners
    of the penalty areas ``L_PENALTY_AREA_TL_CORNER`` ... and of the goal areas
    ``L_GOAL_AREA_TL_CORNER`` ..., the goal posts ``L_GOAL_TL_POST`` ... (``T`` at the
    crossbar, z = -2.44, ``B`` on the goal line), where the middle line meets the touch lines
    (``T_TOUCH_AND_HALFWAY_LINES_INTERSECTION``, ``B_...``) and the centre circle
    (``T_HALFWAY_LINE_AND_CENTER_CIRCLE_INTERSECTION``, ``B_...``), and where the penalty arcs
    meet the penalty areas' front lines (``TL_16M_LINE_AND_PENALTY_ARC_INTERSECTION`` ...): 39
    points, 35 of them on the pitch plane.

    Segments: ``Side line top/bottom/left/right``, ``Middle line``, ``Big rect. <side>
    <top|bottom|main>``, ``Small rect. <side> <top|bottom|main>``, ``Goal <side> crossbar``,
    ``Goal <side> post <left|right>``. Arcs: ``Circle central``, ``Circle left``, ``Circle
    right`` (the penalty arcs, outside the penalty areas).

    Raises InvalidInputError when the markings do not fit (`width` at most the penalty area's
    40.32 m, or `length` so short that the penalty arcs reach the middle line).
    """
    for name, value in (("length", length), ("width", width)):
        if not isinstance(value, (int, float)) or not math.isfinite(value):
            raise InvalidInputError(f"{name} must be a finite number, got {value!r}", name)
    min_length = 2 * (GOAL_LINE_TO_PENALTY_MARK + CENTRE_CIRCLE_RADIUS)
    if length <= min_length:
        raise InvalidInputError(
            f"length must exceed {min_length:g} m (the penalty arcs would cross the middle "
            f"line), got {length!r}",
            "length",
        )
    if width <= PENALTY_AREA_WIDTH:
        raise InvalidInputError(
            f"width must exceed the penalty area's {PENALTY_AREA_WIDTH:g} m, got {width!r}",
            "width",
        )
    hl, hw = length / 2.0, width / 2.0
    pa, ga, gw = PENALTY_AREA_WIDTH / 2.0, GOAL_AREA_WIDTH / 2.0, GOAL_WIDTH / 2.0
    dx = PENALTY_AREA_LENGTH - GOAL_LINE_TO_PENALTY_MARK
    arc_y = math.sqrt(CENTRE_CIRCLE_RADIUS**2 - dx**2)
    k: dict[str, tuple[float, float, float]] = {
        "CENTER_MARK": (0.0, 0.0, 0.0),
        "L_PENALTY_MARK": (-hl + GOAL_LINE_TO_PENALTY_MARK, 0.0, 0.0),
        "R_PENALTY_MARK": (hl - GOAL_LINE_TO_PENALTY_MARK, 0.0, 0.0),
        "TL_PITCH_CORNER": (-hl, -hw, 0.0),
        "BL_PITCH_CORNER": (-hl, hw, 0.0),
        "TR_PITCH_CORNER": (hl, -hw, 0.0),
        "BR_PITCH_CORNER": (hl, hw, 0.0),
        "T_TOUCH_AND_HALFWAY_LINES_INTERSECTION": (0.0, -hw, 0.0),
        "B_TOUCH_AND_HALFWAY_LINES_INTERSECTION": (0.0, hw, 0.0),
        "T_HALFWAY_LINE_AND_CENTER_CIRCLE_INTERSECTION": (0.0, -CENTRE_CIRCLE_RADIUS, 0.0),
        "B_HALFWAY_LINE_AND_CENTER_CIRCLE_INTERSECTION": (0.0, CENTRE_CIRCLE_RADIUS, 0.0),
    }
    for side, s in (("L", -1.0), ("R", 1.0)):
        goal_x = s * hl
        for area, depth, half in (
            ("PENALTY", PENALTY_AREA_LENGTH, pa),
            ("GOAL", GOAL_AREA_LENGTH, ga),
        ):
            front_x = goal_x - s * depth
            outer = (goal_x, front_x) if side == "L" else (front_x, goal_x)
            # (T|B)(L|R): T = y < 0, B = y > 0; L = the smaller x, R = the larger x.
            k[f"{side}_{area}_AREA_TL_CORNER"] = (outer[0], -half, 0.0)
            k[f"{side}_{area}_AREA_TR_CORNER"] = (outer[1], -half, 0.0)
            k[f"{side}_{area}_AREA_BL_CORNER"] = (outer[0], half, 0.0)
            k[f"{side}_{area}_AREA_BR_CORNER"] = (outer[1], half, 0.0)
        # Goal posts: "left"/"right" as seen from the pitch looking at the goal (SoccerNet's).
        left_y, right_y = (gw, -gw) if side == "L" else (-gw, gw)
        k[f"{side}_GOAL_TL_POST"] = (goal_x, left_y, -GOAL_HEIGHT)
        k[f"{side}_GOAL_BL_POST"] = (goal_x, left_y, 0.0)
        k[f"{side}_GOAL_TR_POST"] = (goal_x, right_y, -GOAL_HEIGHT)
        k[f"{side}_GOAL_BR_POST"] = (goal_x, right_y, 0.0)
        arc_x = goal_x - s * PENALTY_AREA_LENGTH
        k[f"T{side}_16M_LINE_AND_PENALTY_ARC_INTERSECTION"] = (arc_x, -arc_y, 0.0)
        k[f"B{side}_16M_LINE_AND_PENALTY_ARC_INTERSECTION"] = (arc_x, arc_y, 0.0)

    ends: dict[str, tuple[str, str]] = {
        "Side line top": ("TL_PITCH_CORNER", "TR_PITCH_CORNER"),
        "Side line bottom": ("BL_PITCH_CORNER", "BR_PITCH_CORNER"),
        "Side line left": ("TL_PITCH_CORNER", "BL_PITCH_CORNER"),
        "Side line right": ("TR_PITCH_CORNER", "BR_PITCH_CORNER"),
        "Middle line": (
            "T_TOUCH_AND_HALFWAY_LINES_INTERSECTION",
            "B_TOUCH_AND_HALFWAY_LINES_INTERSECTION",
        ),
        "Big rect. left bottom": ("L_PENALTY_AREA_BL_CORNER", "L_PENALTY_AREA_BR_CORNER"),
        "Big rect. left top": ("L_PENALTY_AREA_TL_CORNER", "L_PENALTY_AREA_TR_CORNER"),
        "Big rect. left main": ("L_PENALTY_AREA_TR_CORNER", "L_PENALTY_AREA_BR_CORNER"),
        "Big rect. right bottom": ("R_PENALTY_AREA_BL_CORNER", "R_PENALTY_AREA_BR_CORNER"),
        "Big rect. right top": ("R_PENALTY_AREA_TL_CORNER", "R_PENALTY_AREA_TR_CORNER"),
        "Big rect. right main": ("R_PENALTY_AREA_TL_CORNER", "R_PENALTY_AREA_BL_CORNER"),
        "Small rect. left bottom": ("L_GOAL_AREA_BL_CORNER", "L_GOAL_AREA_BR_CORNER"),
        "Small rect. left top": ("L_GOAL_AREA_TL_CORNER", "L_GOAL_AREA_TR_CORNER"),
        "Small rect. left main": ("L_GOAL_AREA_TR_CORNER", "L_GOAL_AREA_BR_CORNER"),
        "Small rect. right bottom": ("R_GOAL_AREA_BL_CORNER", "R_GOAL_AREA_BR_CORNER"),
        "Small rect. right top": ("R_GOAL_AREA_TL_CORNER", "R_GOAL_AREA_TR_CORNER"),
        "Small rect. right main": ("R_GOAL_AREA_TL_CORNER", "R_GOAL_AREA_BL_CORNER"),
        "Goal left crossbar": ("L_GOAL_TR_POST", "L_GOAL_TL_POST"),
        GOAL_LEFT_POST_LEFT: ("L_GOAL_TL_POST", "L_GOAL_BL_POST"),
        "Goal left post right": ("L_GOAL_TR_POST", "L_GOAL_BR_POST"),
        "Goal right crossbar": ("R_GOAL_TL_POST", "R_GOAL_TR_POST"),
        "Goal right post left": ("R_GOAL_TL_POST", "R_GOAL_BL_POST"),
        "Goal right post right": ("R_GOAL_TR_POST", "R_GOAL_BR_POST"),
    }
    segments = {name: frozen_array([k[a], k[b]], (2, 3)) for name, (a, b) in ends.items()}
    half_angle = math.atan2(arc_y, dx)
    arcs = {
        "Circle central": Arc(frozen_array((0.0, 0.0, 0.0), (3,)), CENTRE_CIRCLE_RADIUS),
        "Circle left": Arc(
            frozen_array(k["L_PENALTY_MARK"], (3,)), CENTRE_CIRCLE_RADIUS, -half_angle, half_angle
        ),
        "Circle right": Arc(
            frozen_array(k["R_PENALTY_MARK"], (3,)),
            CENTRE_CIRCLE_RADIUS,
            math.pi - half_angle,
            math.pi + half_angle,
        ),
    }
    keypoints = {name: frozen_array(v, (3,)) for name, v in k.items()}
    return Template(f"soccer {length:g} x {width:g} m", segments, arcs, keypoints, SOCCER_FRAME)
