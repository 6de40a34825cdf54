"""Field templates as plain data (named segments, arcs and keypoints in each field's frame),
per-frame observations of their elements, and SoccerNet's formats and metric.

>>> from planecam.pitch import soccer_pitch
>>> p = soccer_pitch()                      # FIFA 105 x 68 m, SoccerNet's frame and names
>>> p.keypoints["L_PENALTY_MARK"]
array([-41.5,   0. ,   0. ])
>>> names, xy = p.keypoint_array()          # the 35 keypoints on the plane, (35, 2)
>>> p.segments["Side line top"].shape
(2, 3)

Templates: :func:`soccer_pitch` (SoccerNet), :func:`basketball_court` (FIBA),
:func:`tennis_court` (ITF), or your own with :meth:`Template.from_dict`. SoccerNet:
:func:`read_soccernet_annotation` (an annotation file as :class:`PitchObservations`),
:func:`soccernet_camera` / :func:`read_soccernet_camera` (its camera JSON) and :func:`jac`
(its evaluator's JaC@t).
"""

from ._observations import (
    PitchCamera,
    PitchObservations,
    PitchWarning,
    fit_image_line,
    read_soccernet_annotation,
)
from ._soccernet import (
    EVAL_SIZE,
    JacResult,
    JacSummary,
    jac,
    jac_summary,
    pan_tilt_roll,
    read_soccernet_camera,
    soccernet_camera,
)
from ._solve import FrameSolution, solve_frame, solve_frames
from ._template import Arc, Template
from .basketball import basketball_court
from .soccer import soccer_pitch
from .tennis import tennis_court

__all__ = [
    "EVAL_SIZE",
    "Arc",
    "FrameSolution",
    "JacResult",
    "JacSummary",
    "PitchCamera",
    "PitchObservations",
    "PitchWarning",
    "Template",
    "basketball_court",
    "fit_image_line",
    "jac",
    "jac_summary",
    "pan_tilt_roll",
    "read_soccernet_annotation",
    "read_soccernet_camera",
    "soccer_pitch",
    "soccernet_camera",
    "solve_frame",
    "solve_frames",
    "tennis_court",
]
