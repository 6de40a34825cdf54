"""Defaults written in one place: the command line's defaults are the library's, and the
library's tolerance defaults are the core's constants."""

from __future__ import annotations

import argparse
import inspect
from typing import Any

import planecam as pc
import pytest
from planecam.cli import build_parser


def command(name: str) -> argparse.ArgumentParser:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    chosen: argparse.ArgumentParser = sub.choices[name]
    return chosen


def default(function: Any, name: str) -> object:
    return inspect.signature(function).parameters[name].default


@pytest.mark.parametrize(
    ("cmd", "dest", "function", "parameter"),
    [
        ("solve", "threshold", pc.estimate_robust, "threshold"),
        ("solve", "degeneracy_tol", pc.estimate, "degeneracy_tol"),
        ("solve", "planarity_tol", pc.estimate, "planarity_tol"),
        ("calibrate", "model", pc.calibrate, "model"),
        ("calibrate", "uncertainty", pc.calibrate, "uncertainty"),
    ],
)
def test_the_command_line_defaults_are_the_librarys(cmd, dest, function, parameter):
    assert command(cmd).get_default(dest) == default(function, parameter)


def test_the_tolerance_defaults_are_the_cores_constants():
    checked = 0
    for name in pc.__all__:
        function = getattr(pc, name)
        if not callable(function) or inspect.isclass(function):
            continue
        try:
            parameters = inspect.signature(function).parameters
        except (TypeError, ValueError):
            continue
        for parameter, constant in (
            ("degeneracy_tol", pc.DEFAULT_DEGENERACY_TOL),
            ("planarity_tol", pc.DEFAULT_PLANARITY_TOL),
        ):
            if parameter in parameters:
                assert parameters[parameter].default == constant, (name, parameter)
                checked += 1
    assert checked >= 10
