"""Is a calibration's uncertainty honest? Cross-validation over disjoint sets of views.

Split the views of one camera at random into two disjoint sets A and B of the same size,
calibrate each, and compare: for a parameter p with reported standard deviations s_A, s_B,

    z = (p_A - p_B) / sqrt(s_A^2 + s_B^2)

is standard normal when the uncertainty is honest (the two calibrations are independent), so
|z| <= 2 in about 95 % of the splits and the median |z| is about 0.67. An overconfident
uncertainty gives larger |z|, an overcautious one smaller. This is mrcal's cross-validation
("two calibrations should differ by about their combined uncertainty") reduced to numbers.

>>> from planecam.crossval import cross_validate                    # doctest: +SKIP
>>> cv = cross_validate(views, (640, 480), sizes=(3, 5, 8), splits=100)   # doctest: +SKIP
>>> print(cv.table())                                              # doctest: +SKIP
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from ._errors import InvalidInputError, InvalidTypeError
from ._serialize import finite_or_none

F64 = npt.NDArray[np.float64]

#: The parameters compared by default: fx, and the principal point.
PARAMS = ("f", "cx", "cy")

#: The parameters a calibration reports a std of (the names of ``Calibration.std``).
KNOWN_PARAMS = ("f", "alpha", "cx", "cy", "k1", "k2", "p1", "p2", "k3")

#: The most splits per set size (each costs two calibrations), and the most set sizes.
MAX_SPLITS = 10_000
MAX_SIZES = 100


def _whole(value: Any, name: str, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InvalidTypeError(
            f"{name} must be a whole number in [{low}, {high}]; got {_shown(value)}",
            argument=name,
        )
    if not low <= int(value) <= high:
        raise InvalidInputError(
            f"{name} must be a whole number in [{low}, {high}]; got {_shown(value)}",
            argument=name,
        )
    return int(value)


def _shown(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _check_arguments(
    sizes: Any, splits: Any, seed: Any, params: Any, label: Any, calibrate: Any
) -> tuple[list[int], int, int, tuple[str, ...]]:
    splits = _whole(splits, "splits", 1, MAX_SPLITS)
    seed = _whole(seed, "seed", 0, 2**64 - 1)
    if isinstance(sizes, (str, bytes)) or not isinstance(sizes, Sequence | np.ndarray):
        raise InvalidTypeError(
            f"sizes must be a list of set sizes (whole numbers >= 1); got {_shown(sizes)}",
            argument="sizes",
        )
    if not 1 <= len(sizes) <= MAX_SIZES:
        raise InvalidInputError(
            f"sizes must list 1 to {MAX_SIZES} set sizes; got {len(sizes)}", argument="sizes"
        )
    checked = [_whole(s, "sizes", 1, 10**6) for s in sizes]
    if isinstance(params, (str, bytes)) or not isinstance(params, Sequence):
        raise InvalidTypeError(
            f"params must be a list of parameter names ({', '.join(KNOWN_PARAMS)}); got "
            f"{_shown(params)}",
            argument="params",
        )
    if not params:
        raise InvalidInputError("params must name at least one parameter", argument="params")
    for p in params:
        if not isinstance(p, str) or p not in KNOWN_PARAMS:
            raise InvalidInputError(
                f"params must be names among {', '.join(KNOWN_PARAMS)}; got {_shown(p)}",
                argument="params",
            )
    if not isinstance(label, str):
        raise InvalidTypeError(f"label must be a string; got {_shown(label)}", "label")
    if calibrate is not None and not callable(calibrate):
        raise InvalidTypeError(
            f"calibrate must be a function (views, image_size, **kwargs); got {_shown(calibrate)}",
            argument="calibrate",
        )
    return checked, splits, seed, tuple(params)


def _value(result: Any, name: str) -> float:
    if name in ("cx", "cy"):
        return float(result.principal_point[0 if name == "cx" else 1])
    return float(getattr(result, name))


def split_indices(
    n_views: int, size: int, count: int, rng: np.random.Generator
) -> list[tuple[list[int], list[int]]]:
    """``count`` random pairs of disjoint index sets of ``size`` views each out of
    ``n_views``."""
    if 2 * size > n_views:
        raise InvalidInputError(
            f"two disjoint sets of {size} views need at least {2 * size} views; got {n_views}",
            argument="sizes",
        )
    out = []
    for _ in range(count):
        perm = rng.permutation(n_views)
        out.append((sorted(perm[:size].tolist()), sorted(perm[size : 2 * size].tolist())))
    return out


@dataclass
class CrossValidation:
    """The outcome: per split its set size, and per parameter z (NaN where a calibration
    failed or its std is not finite); ``failures`` counts failed calibrations by size."""

    params: tuple[str, ...]
    size: npt.NDArray[np.int64]
    z: dict[str, F64]
    failures: dict[int, int] = field(default_factory=dict)
    label: str = ""

    def fraction_within(self, bound: float = 2.0, size: int | None = None) -> dict[str, float]:
        """Per parameter, the fraction of splits (of one set size, or pooled) with
        |z| <= bound, over the splits where both calibrations succeeded."""
        out = {}
        for p in self.params:
            z = self.z[p] if size is None else self.z[p][self.size == size]
            z = z[np.isfinite(z)]
            out[p] = float(np.mean(np.abs(z) <= bound)) if z.size else math.nan
        return out

    def median_abs(self, size: int | None = None) -> dict[str, float]:
        """Per parameter, the median |z| over the splits (of one set size, or pooled) where
        both calibrations succeeded; about 0.67 for honest std."""
        out = {}
        for p in self.params:
            z = self.z[p] if size is None else self.z[p][self.size == size]
            z = z[np.isfinite(z)]
            out[p] = float(np.median(np.abs(z))) if z.size else math.nan
        return out

    def summary(self) -> dict[str, Any]:
        """A JSON-ready summary: `label`, `params`, per set size and pooled the splits, the
        fraction with |z| <= 2 and the median |z|, and the failures per set size."""
        sizes = sorted({int(s) for s in self.size})
        rows: dict[str, Any] = {}
        for s in [*sizes, None]:
            key = "pooled" if s is None else str(s)
            n = (
                int(np.sum(np.isfinite(self.z[self.params[0]][self.size == s])))
                if s
                else int(np.sum(np.isfinite(self.z[self.params[0]])))
            )
            rows[key] = {
                "splits": n,
                "within_2": {p: finite_or_none(v) for p, v in self.fraction_within(2.0, s).items()},
                "median_abs_z": {p: finite_or_none(v) for p, v in self.median_abs(s).items()},
            }
        return {
            "label": self.label,
            "params": list(self.params),
            "by_size": rows,
            "failures": {str(k): v for k, v in self.failures.items()},
        }

    def table(self) -> str:
        """A Markdown table: per set size and pooled, |z| <= 2 and median |z| per parameter."""
        s = self.summary()
        head = (
            "| views per set | splits | "
            + " | ".join(f"{p}: \\|z\\| <= 2 | {p}: median \\|z\\|" for p in self.params)
            + " |"
        )
        sep = "|" + "---|" * (2 + 2 * len(self.params))
        lines = [head, sep]
        for key, row in s["by_size"].items():
            cells = []
            for p in self.params:
                within, median = row["within_2"][p], row["median_abs_z"][p]
                cells.append("n/a" if within is None else f"{100 * within:.0f} %")
                cells.append("n/a" if median is None else f"{median:.2f}")
            lines.append(f"| {key} | {row['splits']} | " + " | ".join(cells) + " |")
        return "\n".join(lines)


Calibrator = Callable[[Sequence[tuple[Any, Any]], Any], Any]


def cross_validate(
    views: Sequence[tuple[Any, Any]],
    image_size: Any,
    *,
    sizes: Sequence[int] = (3, 5, 8),
    splits: int = 100,
    seed: int = 0,
    calibrate: Calibrator | None = None,
    params: Sequence[str] = PARAMS,
    label: str = "",
    **kwargs: Any,
) -> CrossValidation:
    """Calibrates ``splits`` random disjoint pairs of view sets for each set size and returns
    the z of every split (see the module docs). ``views`` is a list of
    ``(object_points, image_points)`` pairs; ``calibrate(views, image_size, **kwargs)``
    defaults to :func:`planecam.calibrate` and must return an object with ``f``,
    ``principal_point`` and a ``std`` dict (keys ``f``, ``cx``, ``cy``). A calibration that
    raises is counted in ``failures`` and its split left out (z = NaN); when every calibration
    fails, ``InvalidInputError`` says why (the first failure). ``splits`` is 1 to
    :data:`MAX_SPLITS`, ``sizes`` 1 to :data:`MAX_SIZES` whole numbers, ``params`` names among
    :data:`KNOWN_PARAMS`."""
    sizes, splits, seed, params = _check_arguments(sizes, splits, seed, params, label, calibrate)
    if calibrate is None:
        import inspect

        from ._calibrate import calibrate as default

        calibrate = default
        known = set(inspect.signature(default).parameters) - {"views", "image_size"}
        unknown = sorted(set(kwargs) - known)
        if unknown:
            raise InvalidTypeError(
                f"{unknown[0]} is not an option of calibrate (options: {', '.join(sorted(known))})",
                argument=unknown[0],
            )
    if isinstance(views, (str, bytes)) or not isinstance(views, Sequence):
        raise InvalidTypeError(
            "views must be a list of (object_points, image_points) pairs", argument="views"
        )
    views = list(views)
    fixed = {*kwargs, "image_size"}
    rng = np.random.default_rng(seed)
    z: dict[str, list[float]] = {p: [] for p in params}
    size_of: list[int] = []
    failures: dict[int, int] = {}
    first_error: Exception | None = None
    calls = 0
    for s in sizes:
        for a, b in split_indices(len(views), int(s), splits, rng):
            results = []
            for idx in (a, b):
                calls += 1
                try:
                    results.append(calibrate([views[i] for i in idx], image_size, **kwargs))
                except (ValueError, ArithmeticError) as e:
                    if isinstance(e, InvalidInputError) and e.argument in fixed:
                        raise  # an option or the image size fails every split: say so once
                    first_error = first_error or e
                    failures[int(s)] = failures.get(int(s), 0) + 1
                    results.append(None)
            size_of.append(int(s))
            ra, rb = results
            for p in params:
                if ra is None or rb is None:
                    z[p].append(math.nan)
                    continue
                sa, sb = float(ra.std[p]), float(rb.std[p])
                denom = math.sqrt(sa * sa + sb * sb)
                diff = _value(ra, p) - _value(rb, p)
                z[p].append(diff / denom if denom > 0 and math.isfinite(denom) else math.nan)
    if calls and sum(failures.values()) == calls:
        raise InvalidInputError(
            f"every one of the {calls} calibrations of the cross-validation failed; the first: "
            f"{first_error}",
            argument="views",
        )
    return CrossValidation(
        params=tuple(params),
        size=np.array(size_of, dtype=np.int64),
        z={p: np.array(v, dtype=np.float64) for p, v in z.items()},
        failures=failures,
        label=label,
    )
