"""planecam: camera pose, focal length and pixel aspect ratio from one image of four or more
points on a plane (Hu, Lei & Wu, "A short note on P4P problem", 2001).

>>> import planecam as pc
>>> s = pc.solve_p4p(object_points, image_points, image_size=(640, 480))  # doctest: +SKIP
>>> s.f, s.alpha, s.R, s.t                                                 # doctest: +SKIP
>>> scene = pc.simulate(seed=0, trial=0, noise_level=0.5)                  # doctest: +SKIP
"""

from ._batch import (
    BatchResult,
    EstimateBatch,
    RobustEstimateBatch,
    Status,
    estimate_batch,
    estimate_robust_batch,
    solve_p4p_batch,
)
from ._calibrate import (
    INTRINSIC_NAMES,
    MODELS,
    Calibration,
    CalibrationStart,
    calibrate,
    calibrate_start,
    write_opencv_yaml,
)
from ._errors import (
    DegenerateError,
    InternalError,
    InvalidInputError,
    InvalidTypeError,
    NoModelError,
    NoRealSolutionError,
    PlanecamError,
)
from ._planecam import (
    ALPHA_SIGMA,
    DEFAULT_DEGENERACY_TOL,
    DEFAULT_DISTORTION,
    DEFAULT_PLANARITY_TOL,
    DISTORTION_SIGMA,
    PRINCIPAL_POINT_SIGMA_FRACTION,
    Estimate,
    RobustEstimate,
    Solution,
    __version__,
    estimate,
    estimate_pose,
    estimate_robust,
    homography,
    project_points,
    simulate,
    solve_p4p,
    undistort_points,
)
from ._sequence import SequenceResult, calibrate_sequence, split_shots
from .broadcast import BroadcastFrame, simulate_broadcast, simulate_pitch_frames
from .broadcast_shots import SimulatedShot, simulate_shot
from .crossval import CrossValidation, cross_validate

__all__ = [
    "ALPHA_SIGMA",
    "BatchResult",
    "BroadcastFrame",
    "Calibration",
    "CalibrationStart",
    "CrossValidation",
    "INTRINSIC_NAMES",
    "MODELS",
    "calibrate",
    "calibrate_start",
    "cross_validate",
    "write_opencv_yaml",
    "DEFAULT_DEGENERACY_TOL",
    "DEFAULT_DISTORTION",
    "DEFAULT_PLANARITY_TOL",
    "DISTORTION_SIGMA",
    "PRINCIPAL_POINT_SIGMA_FRACTION",
    "DegenerateError",
    "Estimate",
    "EstimateBatch",
    "InternalError",
    "InvalidInputError",
    "InvalidTypeError",
    "NoModelError",
    "NoRealSolutionError",
    "PlanecamError",
    "RobustEstimate",
    "RobustEstimateBatch",
    "SequenceResult",
    "SimulatedShot",
    "Solution",
    "Status",
    "calibrate_sequence",
    "split_shots",
    "simulate_shot",
    "__version__",
    "estimate",
    "estimate_batch",
    "estimate_pose",
    "estimate_robust",
    "estimate_robust_batch",
    "homography",
    "project_points",
    "simulate",
    "simulate_broadcast",
    "simulate_pitch_frames",
    "solve_p4p",
    "solve_p4p_batch",
    "undistort_points",
]
