"""Defaults in one place: every default shown in a text signature of ``planecam._planecam``
is the core's value, which the extension exports as a module constant."""

from __future__ import annotations

import inspect

import pytest
from planecam import _planecam

# (function, parameter) -> the module constant (from the core) its default must equal.
# Parameters defaulting to None (meaning "not given") need no constant.
CONSTANTS: dict[str | tuple[str, str], str] = {
    "degeneracy_tol": "DEFAULT_DEGENERACY_TOL",
    "planarity_tol": "DEFAULT_PLANARITY_TOL",
    ("estimate", "refine"): "DEFAULT_REFINE",
    ("estimate", "max_iterations"): "DEFAULT_MAX_ITERATIONS",
    ("_estimate_batch", "refine"): "DEFAULT_REFINE",
    ("_estimate_batch", "max_iterations"): "DEFAULT_MAX_ITERATIONS",
    ("estimate_pose", "refine"): "DEFAULT_REFINE",
    ("estimate_pose", "max_iterations"): "DEFAULT_MAX_ITERATIONS",
    ("estimate_robust", "threshold"): "DEFAULT_ROBUST_THRESHOLD",
    ("estimate_robust", "confidence"): "DEFAULT_ROBUST_CONFIDENCE",
    ("estimate_robust", "max_iterations"): "DEFAULT_ROBUST_MAX_ITERATIONS",
    ("estimate_robust", "alpha_range"): "DEFAULT_ROBUST_ALPHA_RANGE",
    ("estimate_robust", "min_inliers"): "DEFAULT_ROBUST_MIN_INLIERS",
    ("estimate_robust", "local_optimization"): "DEFAULT_ROBUST_LOCAL_OPTIMIZATION",
    ("estimate_robust", "refine_iterations"): "DEFAULT_ROBUST_REFINE_ITERATIONS",
    ("_estimate_robust_batch", "threshold"): "DEFAULT_ROBUST_THRESHOLD",
    ("_estimate_robust_batch", "confidence"): "DEFAULT_ROBUST_CONFIDENCE",
    ("_estimate_robust_batch", "max_iterations"): "DEFAULT_ROBUST_MAX_ITERATIONS",
    ("_estimate_robust_batch", "alpha_range"): "DEFAULT_ROBUST_ALPHA_RANGE",
    ("_estimate_robust_batch", "min_inliers"): "DEFAULT_ROBUST_MIN_INLIERS",
    ("_estimate_robust_batch", "local_optimization"): "DEFAULT_ROBUST_LOCAL_OPTIMIZATION",
    ("_estimate_robust_batch", "refine_iterations"): "DEFAULT_ROBUST_REFINE_ITERATIONS",
    ("_calibrate", "model"): "DEFAULT_CALIBRATE_MODEL",
    ("_calibrate", "uncertainty"): "DEFAULT_CALIBRATE_UNCERTAINTY",
    ("_calibrate", "reject_outliers"): "DEFAULT_CALIBRATE_REJECT_OUTLIERS",
    ("_calibrate", "outlier_threshold"): "DEFAULT_CALIBRATE_OUTLIER_THRESHOLD",
    ("_calibrate", "view_threshold"): "DEFAULT_CALIBRATE_VIEW_THRESHOLD",
    ("_calibrate", "max_iterations"): "DEFAULT_CALIBRATE_MAX_ITERATIONS",
    ("simulate", "noise_level"): "DEFAULT_NOISE_LEVEL",
    ("simulate", "noise"): "DEFAULT_NOISE",
    ("experiment", "noise"): "DEFAULT_NOISE",
    ("experiment", "method"): "DEFAULT_METHOD",
}


def signed_functions() -> list[str]:
    return sorted(
        name
        for name in dir(_planecam)
        if callable(getattr(_planecam, name))
        and not inspect.isclass(getattr(_planecam, name))
        and getattr(getattr(_planecam, name), "__text_signature__", None)
    )


def test_the_nine_signatures_are_checked():
    assert len(signed_functions()) >= 9, signed_functions()


@pytest.mark.parametrize("name", signed_functions())
def test_every_signature_default_is_the_cores_constant(name):
    parameters = inspect.signature(getattr(_planecam, name)).parameters
    for parameter in parameters.values():
        if parameter.default is inspect.Parameter.empty or parameter.default is None:
            continue
        constant = CONSTANTS.get((name, parameter.name), CONSTANTS.get(parameter.name))
        assert constant is not None, f"{name}({parameter.name}=...): no core constant listed"
        value = getattr(_planecam, constant)
        if isinstance(value, list):
            value = tuple(value)
        assert parameter.default == value, (name, parameter.name, parameter.default, value)


# The Python wrappers of the sequence functions: their defaults are the core's constants too.
PYTHON_DEFAULTS: dict[tuple[str, str], str] = {
    ("calibrate_sequence", "center"): "DEFAULT_SEQUENCE_CENTER",
    ("calibrate_sequence", "distortion"): "DEFAULT_SEQUENCE_DISTORTION",
    ("calibrate_sequence", "max_iterations"): "DEFAULT_SEQUENCE_MAX_ITERATIONS",
    ("split_shots", "min_frames"): "DEFAULT_MIN_SHOT_FRAMES",
    ("split_shots", "distortion"): "DEFAULT_SEQUENCE_DISTORTION",
}


@pytest.mark.parametrize("name", ["calibrate_sequence", "split_shots"])
def test_the_sequence_wrappers_defaults_are_the_cores_constants(name):
    import planecam

    parameters = inspect.signature(getattr(planecam, name)).parameters
    for parameter in parameters.values():
        if parameter.default is inspect.Parameter.empty or parameter.default is None:
            continue
        constant = PYTHON_DEFAULTS.get((name, parameter.name))
        assert constant is not None, f"{name}({parameter.name}=...): no core constant listed"
        assert parameter.default == getattr(_planecam, constant), (name, parameter.name)
