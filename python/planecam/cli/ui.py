"""``planecam ui``: serve the click-on-a-photo page (:mod:`planecam.ui`) on 127.0.0.1."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from ._common import bounded_int


def run(args: argparse.Namespace) -> int:
    from ..ui import run as serve  # only this command needs the server

    return serve(Path(args.photo) if args.photo else None, args.port, not args.no_browser)


def add_parser(sub: Any) -> None:
    ui = sub.add_parser(
        "ui",
        help="click points on a photo in the browser, get the camera, see it drawn back",
        description="Serves a local page on 127.0.0.1 (a free port unless --port) and opens it "
        "in the default browser: load a photo, click the corners of a known rectangle or grid, "
        "points of known plane coordinates, or (pitch mode) the lines and circles of a sports "
        "field template, and read f, alpha and the pose. Ctrl-C stops it.",
    )
    ui.add_argument("photo", nargs="?", metavar="PHOTO", help="a JPEG or PNG photo to open")
    ui.add_argument(
        "--port",
        type=bounded_int(0, 65535),
        default=0,
        help="port, 0 to 65535 (default 0: a free one)",
    )
    ui.add_argument("--no-browser", action="store_true", help="do not open a browser")
    ui.set_defaults(func=run)
