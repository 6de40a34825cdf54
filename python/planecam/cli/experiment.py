"""``planecam experiment``: the paper's simulation (section 5), written as JSON, CSV and a
figure (:mod:`planecam.experiment` does the work)."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from .._planecam import paper_setup
from ._common import EXIT_INPUT


def run(args: argparse.Namespace) -> int:
    from .. import experiment

    # The bar appears once the run has taken 2 s (and only on a terminal).
    progress = experiment.ProgressBar(sys.stderr) if sys.stderr.isatty() else None
    result = experiment.run(
        trials=args.trials,
        seed=args.seed,
        points=args.points,
        noise=args.noise,
        method=args.method,
        progress=progress,
    )
    try:
        paths = experiment.write(result, args.out)
    except OSError as e:
        print(f"planecam: cannot write the results: {e}", file=sys.stderr)
        return EXIT_INPUT
    print(experiment.format_table(result))
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0


def add_parser(sub: Any) -> None:
    setup = paper_setup()
    exp = sub.add_parser(
        "experiment",
        help="run the paper's simulation experiment (section 5) and write JSON, CSV and a figure",
        description="The simulation of Hu, Lei & Wu (2001), section 5: f = 1000, alpha = 0.8, "
        "a 512 x 512 image, per trial a random plane with 100 points and a random camera, 4 of "
        "the points inside the image; uniform noise of amplitude 0, 0.05, ..., 1.0 px on each "
        "coordinate, the same scenes at every level. Writes DIR/experiment.json, "
        "DIR/experiment.csv and DIR/experiment.png and prints a table.",
    )
    exp.add_argument(
        "--trials",
        type=int,
        default=setup["trials"],
        metavar="N",
        help="trials per noise level (default %(default)s)",
    )
    exp.add_argument(
        "--seed", type=int, default=0, metavar="S", help="random seed (default %(default)s)"
    )
    exp.add_argument(
        "--out",
        default="results",
        metavar="DIR",
        help="output directory, created if needed (default %(default)s)",
    )
    exp.add_argument(
        "--points",
        type=int,
        default=setup["points_per_trial"],
        metavar="N",
        help="points per trial, 4 (the paper) to 100 (default %(default)s)",
    )
    exp.add_argument(
        "--noise",
        default=setup["noise"],
        metavar="|".join(setup["noise_models"]),
        help="uniform (each coordinate in [-a, a]) or gaussian (sigma a) (default %(default)s)",
    )
    exp.add_argument(
        "--method",
        default=setup["method"],
        metavar="|".join(setup["methods"]),
        help="the estimator: " + ", ".join(setup["methods"]) + " (default %(default)s)",
    )
    exp.set_defaults(func=run)
