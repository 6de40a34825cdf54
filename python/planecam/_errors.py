"""The exception classes of planecam. All subclass :class:`ValueError`."""

from __future__ import annotations

from typing import Any


class PlanecamError(ValueError):
    """Base class of every error planecam raises."""

    def __reduce__(self) -> tuple[Any, ...]:
        return (_rebuild, (type(self), self.args, self.__dict__))


def _rebuild(cls: type[PlanecamError], args: tuple[Any, ...], state: dict[str, Any]) -> Any:
    err = PlanecamError.__new__(cls)
    PlanecamError.__init__(err, *args)
    err.__dict__.update(state)
    return err


class InvalidInputError(PlanecamError):
    """The input is unusable: wrong shape or length, fewer than 4 points, NaN or inf, a missing or
    non-finite principal point, 3-D points that are not coplanar.

    ``argument`` names the offending argument (``"object_points"``, ``"image_points"``, ...).
    """

    def __init__(self, message: str, argument: str | None = None) -> None:
        super().__init__(message)
        self.argument = argument


class InvalidTypeError(InvalidInputError, TypeError):
    """An argument of the wrong Python type or dtype: a string, None or a complex number where a
    number is needed, ``refine=1`` instead of ``True``, a complex, masked, object or string
    array. Catch it as :class:`InvalidInputError` (a ``ValueError``) or as ``TypeError``."""


class InternalError(PlanecamError):
    """A bug in planecam: a Rust panic caught at the Python boundary (the last line of defence;
    no input should cause it). Please report it with the input that caused it."""


class DegenerateError(PlanecamError):
    """The configuration determines no unique solution.

    ``reason`` is one of ``"repeated_points"``, ``"collinear_points"``,
    ``"plane_through_centre"``, ``"parallel_to_x_axis"``, ``"parallel_to_y_axis"``,
    ``"parallel_to_z_axis"``, ``"fronto_parallel"``, ``"points_behind_camera"``,
    ``"no_consistent_camera"``, and for a calibration from several views ``"dependent_views"``.
    ``axes`` lists the camera axes the plane is parallel to (``("x", "y")`` when
    fronto-parallel), and ``conditioning`` is the paper's eq. (11) measure when that is the
    cause.
    """

    def __init__(
        self,
        message: str,
        reason: str = "",
        axes: tuple[str, ...] = (),
        conditioning: float | None = None,
    ) -> None:
        super().__init__(message)
        self.reason = reason
        self.axes = tuple(axes)
        self.conditioning = conditioning


class NoRealSolutionError(PlanecamError):
    """The paper's linear system (eq. 10) gives u = 1/f^2 <= 0 or w = 1/(alpha f)^2 <= 0, so no
    real f and alpha: usually noise on a weakly tilted view. ``u`` and ``w`` are the values."""

    def __init__(self, message: str, u: float = float("nan"), w: float = float("nan")) -> None:
        super().__init__(message)
        self.u = u
        self.w = w


class NoModelError(InvalidInputError):
    """The robust estimator found no camera supported by enough correspondences (all outliers,
    or too few inliers within the threshold). ``iterations`` (samples drawn), ``best_inliers``,
    ``min_inliers`` and ``rejections`` (samples refused by cause, and scored) say what it saw.
    """

    def __init__(
        self,
        message: str,
        argument: str | None = None,
        iterations: int = 0,
        best_inliers: int = 0,
        min_inliers: int = 0,
        rejections: dict[str, int] | None = None,
    ) -> None:
        super().__init__(message, argument)
        self.iterations = iterations
        self.best_inliers = best_inliers
        self.min_inliers = min_inliers
        self.rejections = dict(rejections or {})
