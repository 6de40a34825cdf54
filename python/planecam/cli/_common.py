"""What the commands of ``planecam`` share: the exit codes, the arguments several commands take
(``--principal-point``, ``--image-size``, ``--json``, ``--alpha``) and the formatting of a
value with its standard deviation."""

from __future__ import annotations

import argparse
import math

from .._errors import InvalidInputError

EXIT_INTERNAL = 1
EXIT_INPUT = 2
EXIT_DEGENERATE = 3
EXIT_NO_REAL_SOLUTION = 4
EXIT_INTERRUPTED = 130


def plus_minus(value: float, fmt: str, std: float | None) -> str:
    """``value ± std`` (``?`` for a std that is not finite, ``(fixed)`` for 0), or the value
    alone when there is no std."""
    text = format(value, fmt)
    if std is None:
        return text
    if not math.isfinite(std):
        return f"{text} ± ?"
    return f"{text} ± {std:.2g}" if std > 0 else f"{text} (fixed)"


def add_principal_point(parser: argparse.ArgumentParser, text: str) -> None:
    """``--principal-point CX CY``, pixels."""
    parser.add_argument("--principal-point", nargs=2, type=float, metavar=("CX", "CY"), help=text)


def add_image_size(parser: argparse.ArgumentParser, text: str) -> None:
    """``--image-size W H``, pixels."""
    parser.add_argument("--image-size", nargs=2, type=float, metavar=("W", "H"), help=text)


def add_json(parser: argparse.ArgumentParser) -> None:
    """``--json``: print the result as JSON instead of text."""
    parser.add_argument("--json", action="store_true", help="print machine-readable JSON")


def alpha_option(text: str | None) -> str | float | None:
    """--alpha: prior, free, or a number (alpha fixed there)."""
    if text is None or text in ("prior", "free"):
        return text
    try:
        return float(text)
    except ValueError:
        raise InvalidInputError(
            f"--alpha must be prior, free or a number (alpha = fy/fx fixed); got {text!r}",
            argument="alpha",
        ) from None
