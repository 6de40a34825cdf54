"""What the commands of ``planecam`` share: the exit codes, the arguments several commands take
(``--principal-point``, ``--image-size``, ``--json``, ``--alpha``) and the formatting of a
value with its standard deviation."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path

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


class OutputError(Exception):
    """An output file that could not be written (``--out``): reported as a write error, exit
    code 2, not as unreadable input."""

    def __init__(self, path: Path, error: OSError) -> None:
        super().__init__(f"cannot write {path}: {error.strerror or error}")
        self.path = path


def write_output(path: Path, write: Callable[[Path], object]) -> None:
    """``write(path)``, an OSError of it raised as :class:`OutputError`."""
    try:
        write(path)
    except OSError as e:
        raise OutputError(path, e) from None


def bounded_int(low: int, high: int) -> Callable[[str], int]:
    """An argparse type: a whole number in [low, high] (else argparse's usage error, exit 2)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a whole number; got {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be in [{low}, {high}]; got {value}")
        return value

    parse.__name__ = "whole number"
    return parse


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
