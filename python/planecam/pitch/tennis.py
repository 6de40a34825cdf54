"""The tennis court of the ITF Rules of Tennis (2024), Rules 1-3 and Appendix.

Frame (as the soccer pitch's, :mod:`planecam.pitch.soccer`): origin at the centre of the court
(below the middle of the net), x along the length towards the right baseline, y across it
towards the main camera's side ("bottom" is y > 0, "top" y < 0), z down (z = x cross y); the
court is the plane z = 0, so the net's top (0.914 m at the centre, 1.07 m at the posts) has
z < 0.

Measurements (ITF; a template line is the line's centre, the line widths are ignored): court
23.77 m long, 10.97 m wide for doubles, 8.23 m for singles; the service lines 6.40 m from the
net; the centre service line joins them halfway between the singles side lines; the centre
marks 0.10 m long on the baselines; the net posts' centres 0.914 m outside the doubles court.
"""

from __future__ import annotations

from ._template import Template, frozen_array

LENGTH = 23.77
DOUBLES_WIDTH = 10.97
SINGLES_WIDTH = 8.23
SERVICE_LINE_FROM_NET = 6.40
CENTRE_MARK_LENGTH = 0.10
NET_POST_OUTSIDE = 0.914
NET_HEIGHT_POSTS = 1.07
NET_HEIGHT_CENTRE = 0.914

TENNIS_FRAME = (
    "origin at the centre of the court below the net, x along the length towards the right "
    "baseline, y towards the main camera's side, z down (z = x cross y); the court is z = 0"
)


def tennis_court() -> Template:
    """The ITF court (23.77 x 10.97 m doubles) with named elements.

    Segments: ``Baseline left`` / ``Baseline right`` (x = -+11.885, the doubles width),
    ``Doubles side line top`` / ``bottom`` (y = -+5.485), ``Singles side line top`` /
    ``bottom`` (y = -+4.115), ``Service line left`` / ``right`` (x = -+6.40, between the singles
    side lines), ``Centre service line``, ``Centre mark left`` / ``right``; off the court:
    ``Net post top`` / ``Net post bottom`` (the posts, vertical), ``Net top top half`` /
    ``Net top bottom half`` (the net's top from each post to the centre strap; the net sags, so
    the two halves are not one line). No arcs.
    Keypoints: the doubles corners ``TL_DOUBLES`` ... ``BR_DOUBLES``, the singles corners
    ``TL_SINGLES`` ..., the service lines' ends ``L_SERVICE_T`` / ``L_SERVICE_B`` ... and middles
    ``L_SERVICE_CENTRE`` / ``R_SERVICE_CENTRE``, the centre marks' ends ``L_CENTRE_MARK_END``
    (on the baseline) / ``L_CENTRE_MARK_TIP``, the net: ``NET_T_POST_FOOT`` / ``NET_T_POST_TOP``
    (and ``B``), ``NET_CENTRE_TOP`` (z = -0.914), ``NET_CENTRE_FOOT`` (on the court).
    """
    hl = LENGTH / 2.0
    hd, hs = DOUBLES_WIDTH / 2.0, SINGLES_WIDTH / 2.0
    sx = SERVICE_LINE_FROM_NET
    post_y = hd + NET_POST_OUTSIDE
    k: dict[str, tuple[float, float, float]] = {}
    for tb, y in (("T", -1.0), ("B", 1.0)):
        for lr, x in (("L", -1.0), ("R", 1.0)):
            k[f"{tb}{lr}_DOUBLES"] = (x * hl, y * hd, 0.0)
            k[f"{tb}{lr}_SINGLES"] = (x * hl, y * hs, 0.0)
            k[f"{lr}_SERVICE_{tb}"] = (x * sx, y * hs, 0.0)
        k[f"NET_{tb}_POST_FOOT"] = (0.0, y * post_y, 0.0)
        k[f"NET_{tb}_POST_TOP"] = (0.0, y * post_y, -NET_HEIGHT_POSTS)
    for lr, x in (("L", -1.0), ("R", 1.0)):
        k[f"{lr}_SERVICE_CENTRE"] = (x * sx, 0.0, 0.0)
        k[f"{lr}_CENTRE_MARK_END"] = (x * hl, 0.0, 0.0)
        k[f"{lr}_CENTRE_MARK_TIP"] = (x * (hl - CENTRE_MARK_LENGTH), 0.0, 0.0)
    k["NET_CENTRE_TOP"] = (0.0, 0.0, -NET_HEIGHT_CENTRE)
    k["NET_CENTRE_FOOT"] = (0.0, 0.0, 0.0)
    seg = {
        "Baseline left": ("TL_DOUBLES", "BL_DOUBLES"),
        "Baseline right": ("TR_DOUBLES", "BR_DOUBLES"),
        "Doubles side line top": ("TL_DOUBLES", "TR_DOUBLES"),
        "Doubles side line bottom": ("BL_DOUBLES", "BR_DOUBLES"),
        "Singles side line top": ("TL_SINGLES", "TR_SINGLES"),
        "Singles side line bottom": ("BL_SINGLES", "BR_SINGLES"),
        "Service line left": ("L_SERVICE_T", "L_SERVICE_B"),
        "Service line right": ("R_SERVICE_T", "R_SERVICE_B"),
        "Centre service line": ("L_SERVICE_CENTRE", "R_SERVICE_CENTRE"),
        "Centre mark left": ("L_CENTRE_MARK_END", "L_CENTRE_MARK_TIP"),
        "Centre mark right": ("R_CENTRE_MARK_END", "R_CENTRE_MARK_TIP"),
        "Net post top": ("NET_T_POST_FOOT", "NET_T_POST_TOP"),
        "Net post bottom": ("NET_B_POST_FOOT", "NET_B_POST_TOP"),
        "Net top top half": ("NET_T_POST_TOP", "NET_CENTRE_TOP"),
        "Net top bottom half": ("NET_CENTRE_TOP", "NET_B_POST_TOP"),
    }
    segments = {n: frozen_array([k[a], k[b]], (2, 3)) for n, (a, b) in seg.items()}
    keypoints = {n: frozen_array(v, (3,)) for n, v in k.items()}
    return Template("tennis ITF 23.77 x 10.97 m", segments, {}, keypoints, TENNIS_FRAME)
