"""Field templates as plain data: named segments, arcs and keypoints in each field's frame.

>>> from planecam.pitch import soccer_pitch
>>> p = soccer_pitch()                      # FIFA 105 x 68 m, SoccerNet's frame and names
>>> p.keypoints["L_PENALTY_MARK"]
array([-41.5,   0. ,   0. ])
>>> names, xy = p.keypoint_array()          # the 35 keypoints on the plane, (35, 2)
>>> p.segments["Side line top"].shape
(2, 3)
"""

from ._template import Arc, Template
from .soccer import soccer_pitch

__all__ = ["Arc", "Template", "soccer_pitch"]
