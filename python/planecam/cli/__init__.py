"""The ``planecam`` command line tool: the argument parser, one sub-command per module
(:mod:`.solve`, :mod:`.experiment`, :mod:`.calibrate`, :mod:`.pitch`, :mod:`.ui`, each with
``add_parser`` and ``run``), and :func:`main`, which maps the library's errors to exit codes
(:mod:`._common`)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from .._errors import DegenerateError, NoRealSolutionError, PlanecamError
from .._planecam import __version__
from .._serialize import Result, solution_to_dict
from . import calibrate, experiment, pitch, solve, ui
from ._common import (
    EXIT_DEGENERATE,
    EXIT_INPUT,
    EXIT_INTERNAL,
    EXIT_INTERRUPTED,
    EXIT_NO_REAL_SOLUTION,
    OutputError,
)
from .solve import format_solution

__all__ = [
    "EXIT_DEGENERATE",
    "EXIT_INPUT",
    "EXIT_INTERNAL",
    "EXIT_INTERRUPTED",
    "EXIT_NO_REAL_SOLUTION",
    "Result",
    "build_parser",
    "format_solution",
    "main",
    "solution_to_dict",
]

#: The sub-commands, in the order ``planecam --help`` lists them.
COMMANDS = (solve, experiment, calibrate, pitch, ui)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="planecam",
        description="Camera pose, focal length and aspect ratio from one image of four or more "
        "points on a plane.",
    )
    parser.add_argument("--version", action="version", version=f"planecam {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for command in COMMANDS:
        command.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        code: int = args.func(args)
        return code
    except DegenerateError as e:
        print(f"planecam: degenerate configuration ({e.reason}): {e}", file=sys.stderr)
        return EXIT_DEGENERATE
    except NoRealSolutionError as e:
        print(f"planecam: no real solution: {e}", file=sys.stderr)
        return EXIT_NO_REAL_SOLUTION
    except PlanecamError as e:
        print(f"planecam: invalid input: {e}", file=sys.stderr)
        return EXIT_INPUT
    except BrokenPipeError:
        return 0
    except OutputError as e:
        print(f"planecam: {e}", file=sys.stderr)
        return EXIT_INPUT
    except OSError as e:
        print(f"planecam: cannot read input: {e}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print("\nplanecam: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as e:  # the last line of defence: never a traceback
        print(
            f"planecam: internal error ({type(e).__name__}: {e}); please report it with the "
            "input that caused it",
            file=sys.stderr,
        )
        return EXIT_INTERNAL
