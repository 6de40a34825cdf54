"""The local web server of ``planecam ui``: the standard library's ThreadingHTTPServer on
127.0.0.1, serving the page (``static/``, shipped in the package) and the JSON API.

Routes: ``GET /`` the page, ``GET /static/NAME`` its files, ``GET /api/config`` the version and
the photo given on the command line, ``GET /photo`` that photo, ``POST /api/solve``
(:func:`planecam.ui.api.solve`). Requests whose Host header is not this server's loopback
address are refused (a web page elsewhere cannot reach it through DNS rebinding).
"""

from __future__ import annotations

import json
import mimetypes
import sys
import threading
import traceback
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

from .._errors import InvalidInputError, PlanecamError
from .._planecam import __version__
from . import api

MAX_BODY = 4 << 20
PHOTO_TYPES = {".jpg": "image/jpeg", ".jpeg": "image/jpeg", ".png": "image/png"}


def _static_files() -> dict[str, bytes]:
    root = resources.files(__package__).joinpath("static")
    out: dict[str, bytes] = {}
    for entry in root.iterdir():
        if entry.is_file() and not entry.name.startswith("."):
            out[entry.name] = entry.read_bytes()
    return out


class UIServer(ThreadingHTTPServer):
    daemon_threads = True

    def __init__(self, port: int = 0, photo: Path | None = None, quiet: bool = False) -> None:
        super().__init__(("127.0.0.1", port), Handler)
        self.photo = photo
        self.quiet = quiet
        self.static = _static_files()
        bound = self.server_address[1]
        self.url = f"http://127.0.0.1:{bound}/"
        self.hosts = {f"127.0.0.1:{bound}", f"localhost:{bound}"}


class Handler(BaseHTTPRequestHandler):
    server: UIServer
    server_version = "planecam-ui"

    def log_message(self, format: str, *args: Any) -> None:  # noqa: A002
        if not self.server.quiet:
            super().log_message(format, *args)

    def _send(self, status: int, body: bytes, ctype: str) -> None:
        self.send_response(status)
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(body)

    def _json(self, status: int, obj: Any) -> None:
        body = json.dumps(obj, allow_nan=False).encode()
        self._send(status, body, "application/json; charset=utf-8")

    def _host_ok(self) -> bool:
        if self.headers.get("Host") in self.server.hosts:
            return True
        self._json(
            HTTPStatus.FORBIDDEN,
            {
                "ok": False,
                "error": {
                    "type": "Forbidden",
                    "message": "planecam ui answers on its loopback address only",
                },
            },
        )
        return False

    def do_GET(self) -> None:  # noqa: N802
        if not self._host_ok():
            return
        path = urlsplit(self.path).path
        if path in ("/", "/index.html"):
            self._send(HTTPStatus.OK, self.server.static["index.html"], "text/html; charset=utf-8")
        elif path.startswith("/static/") and path[8:] in self.server.static:
            name = path[8:]
            ctype = mimetypes.guess_type(name)[0] or "application/octet-stream"
            if ctype.startswith("text/") or ctype.endswith("javascript"):
                ctype += "; charset=utf-8"
            self._send(HTTPStatus.OK, self.server.static[name], ctype)
        elif path == "/api/config":
            photo = self.server.photo
            self._json(
                HTTPStatus.OK,
                {
                    "version": __version__,
                    "photo": {"name": photo.name, "url": "/photo"} if photo else None,
                },
            )
        elif path == "/favicon.ico":
            self.send_response(HTTPStatus.NO_CONTENT)
            self.end_headers()
        elif path == "/photo" and self.server.photo is not None:
            photo = self.server.photo
            try:
                data = photo.read_bytes()
            except OSError as e:
                self._json(HTTPStatus.NOT_FOUND, api.error_response(e))
                return
            self._send(HTTPStatus.OK, data, PHOTO_TYPES.get(photo.suffix.lower(), "image/jpeg"))
        else:
            self._json(
                HTTPStatus.NOT_FOUND,
                {"ok": False, "error": {"type": "NotFound", "message": f"no such page: {path}"}},
            )

    do_HEAD = do_GET

    def do_POST(self) -> None:  # noqa: N802
        if not self._host_ok():
            return
        path = urlsplit(self.path).path
        if path != "/api/solve":
            self._json(
                HTTPStatus.NOT_FOUND,
                {
                    "ok": False,
                    "error": {"type": "NotFound", "message": f"no such endpoint: {path}"},
                },
            )
            return
        try:
            length = int(self.headers.get("Content-Length") or 0)
            if not 0 < length <= MAX_BODY:
                raise InvalidInputError(f"the request body must be 1 to {MAX_BODY} bytes of JSON")
            try:
                request = json.loads(self.rfile.read(length))
            except (json.JSONDecodeError, UnicodeDecodeError) as e:
                raise InvalidInputError(f"the request is not valid JSON ({e})") from None
            self._json(HTTPStatus.OK, api.solve(request))
        except PlanecamError as e:
            self._json(HTTPStatus.UNPROCESSABLE_ENTITY, api.error_response(e))
        except Exception as e:  # never a stack trace on the page; it goes to the terminal
            traceback.print_exc(file=sys.stderr)
            self._json(
                HTTPStatus.INTERNAL_SERVER_ERROR,
                {
                    "ok": False,
                    "error": {"type": type(e).__name__, "message": f"internal error: {e}"},
                },
            )


def start(port: int = 0, photo: Path | None = None, quiet: bool = True) -> UIServer:
    """Starts a server in a background thread (for tests and scripts); stop it with
    ``server.shutdown(); server.server_close()``."""
    server = UIServer(port, photo, quiet)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server


def run(photo: Path | None, port: int, open_browser: bool) -> int:
    """``planecam ui``: serves until Ctrl-C."""
    if photo is not None:
        if not photo.is_file():
            raise InvalidInputError(f"{photo}: no such file", argument="photo")
        if photo.suffix.lower() not in PHOTO_TYPES:
            raise InvalidInputError(
                f"{photo}: the page loads JPEG and PNG photos", argument="photo"
            )
    try:
        server = UIServer(port, photo)
    except OSError as e:
        raise InvalidInputError(f"cannot listen on 127.0.0.1:{port}: {e}", argument="port") from e
    print(f"planecam ui: serving on {server.url} (Ctrl-C to stop)", flush=True)
    if open_browser:
        import webbrowser

        webbrowser.open(server.url)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        print("\nplanecam ui: stopped", flush=True)
    finally:
        server.server_close()
    return 0
