"""The local web server of ``planecam ui``: the standard library's ThreadingHTTPServer on
127.0.0.1, serving the page (``static/``, shipped in the package) and the JSON API.

Routes: ``GET /`` the page, ``GET /static/NAME`` its files, ``GET /api/config`` the version and
the photo given on the command line, ``GET /photo`` that photo (streamed from the file),
``POST /api/solve`` (:func:`planecam.ui.api.solve`), and the pitch mode's ``POST /api/pitch``,
``/api/pitch/template`` and ``/api/pitch/annotation`` (:mod:`planecam.ui.pitch`).

What it promises (README, Reliability):

- only this page talks to it: a Host header that is not this server's loopback address is
  refused (DNS rebinding), as is a request whose ``Origin`` (or, without one, ``Referer``) is
  not this page's origin (403), and every ``POST`` takes ``Content-Type:
  application/json`` only (415), which a cross-origin form cannot send without a preflight;
- every answer is JSON (the page's files and the photo aside), malformed requests included:
  4xx naming what is wrong, and one log line on the terminal per request, never a traceback
  (a bug is a 500 with one line);
- bounded work: a body of at most :data:`MAX_BODY` bytes, :data:`READ_TIMEOUT` s of silence
  and :data:`REQUEST_DEADLINE` s in all to send a request, at most :data:`MAX_CONNECTIONS`
  connections served at once (more get a 503 at once), a listen backlog of
  :data:`LISTEN_BACKLOG`; a client that goes away mid-answer is not an error.
"""

from __future__ import annotations

import json
import mimetypes
import shutil
import socket
import sys
import threading
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

from .._errors import InvalidInputError, PlanecamError
from .._planecam import __version__
from ..io import check_input_file, parse_json
from . import api, pitch

#: The largest request body, bytes (10 000 points of JSON take about 400 kB).
MAX_BODY = 4 << 20
#: Seconds a connection may stay silent while sending its request.
READ_TIMEOUT = 10.0
#: Seconds a client has to send its whole request (headers and body).
REQUEST_DEADLINE = 30.0
#: Connections served at once; more are answered 503 at once.
MAX_CONNECTIONS = 32
#: Connections the kernel queues before the server accepts them.
LISTEN_BACKLOG = 64

PHOTO_TYPES = {".jpg": "image/jpeg", ".jpeg": "image/jpeg", ".png": "image/png"}

#: The JSON endpoints (``POST``): the rectangle and grid modes' and the pitch mode's.
ROUTES = {
    "/api/solve": api.solve,
    "/api/pitch": pitch.solve_pitch,
    "/api/pitch/template": pitch.template_answer,
    "/api/pitch/annotation": pitch.annotation_elements,
}

#: Errors of a client that went away: not worth a line, never a traceback.
DISCONNECTS = (ConnectionError, TimeoutError, socket.timeout)


def _static_files() -> dict[str, bytes]:
    root = resources.files(__package__).joinpath("static")
    out: dict[str, bytes] = {}
    for entry in root.iterdir():
        if entry.is_file() and not entry.name.startswith("."):
            out[entry.name] = entry.read_bytes()
    return out


def _error(kind: str, message: str, argument: str | None = None) -> dict[str, Any]:
    err: dict[str, Any] = {"type": kind, "message": message}
    if argument is not None:
        err["argument"] = argument
    return {"ok": False, "error": err}


def _log(text: str) -> None:
    try:
        sys.stderr.write(text + "\n")
        sys.stderr.flush()
    except (OSError, ValueError):
        pass


class UIServer(ThreadingHTTPServer):
    daemon_threads = True
    request_queue_size = LISTEN_BACKLOG

    def __init__(self, port: int = 0, photo: Path | None = None, quiet: bool = False) -> None:
        if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
            raise InvalidInputError(
                f"port must be a whole number in [0, 65535] (0: a free one); got {port!r:.40}",
                argument="port",
            )
        super().__init__(("127.0.0.1", port), Handler)
        self.photo = photo
        self.quiet = quiet
        self.static = _static_files()
        bound = self.server_address[1]
        self.url = f"http://127.0.0.1:{bound}/"
        self.hosts = {f"127.0.0.1:{bound}", f"localhost:{bound}"}
        self.origins = {f"http://{h}" for h in self.hosts}
        self.slots = threading.BoundedSemaphore(MAX_CONNECTIONS)

    def log(self, text: str) -> None:
        if not self.quiet:
            _log(text)

    def process_request(self, request: Any, client_address: Any) -> None:
        if not self.slots.acquire(blocking=False):
            self._refuse_busy(request)
            return
        try:
            super().process_request(request, client_address)
        except BaseException:
            self.slots.release()
            raise

    def process_request_thread(self, request: Any, client_address: Any) -> None:
        try:
            super().process_request_thread(request, client_address)
        finally:
            self.slots.release()

    def _refuse_busy(self, request: Any) -> None:
        body = json.dumps(
            _error("Busy", f"planecam ui serves {MAX_CONNECTIONS} connections at once; retry")
        ).encode()
        head = (
            "HTTP/1.0 503 Service Unavailable\r\nContent-Type: application/json; charset=utf-8"
            f"\r\nContent-Length: {len(body)}\r\nRetry-After: 1\r\nConnection: close\r\n\r\n"
        ).encode()
        try:
            request.settimeout(1.0)
            request.sendall(head + body)
        except OSError:
            pass
        self.log("planecam ui: too many connections, one refused (503)")
        self.shutdown_request(request)

    def handle_error(self, request: Any, client_address: Any) -> None:
        """One line, never a traceback; nothing at all for a client that went away."""
        e = sys.exc_info()[1]
        if isinstance(e, DISCONNECTS):
            return
        _log(f"planecam ui: error while serving {client_address[0]}: {type(e).__name__}: {e}")


class Handler(BaseHTTPRequestHandler):
    server: UIServer
    server_version = "planecam-ui"
    timeout = READ_TIMEOUT
    # Errors before the request line is parsed are answered as HTTP/1.0 (a status line and
    # headers), never as HTTP/0.9's bare body.
    default_request_version = "HTTP/1.0"

    def setup(self) -> None:
        super().setup()
        self._read_done = False
        self._deadline = threading.Timer(REQUEST_DEADLINE, self._expire)
        self._deadline.daemon = True
        self._deadline.start()

    def finish(self) -> None:
        self._deadline.cancel()
        try:
            super().finish()
        except DISCONNECTS:
            pass

    def _expire(self) -> None:
        """The request was not sent in time: close the reading side (the read fails)."""
        if not self._read_done:
            try:
                self.connection.shutdown(socket.SHUT_RD)
            except OSError:
                pass

    def _request_read(self) -> None:
        self._read_done = True
        self._deadline.cancel()

    def log_message(self, format: str, *args: Any) -> None:  # noqa: A002
        """One line per request: control characters of the request escaped, at most 300."""
        if self.server.quiet:
            return
        message = format % args
        message = "".join(c if c.isprintable() else f"\\x{ord(c):02x}" for c in message)
        if len(message) > 300:
            message = message[:297] + "..."
        _log(f"{self.address_string()} - - [{self.log_date_time_string()}] {message}")

    def log_error(self, format: str, *args: Any) -> None:  # noqa: A002
        self.log_message(format, *args)

    def parse_request(self) -> bool:
        """The standard library's, and an empty request line is a 400 (it closes silently)."""
        if not getattr(self, "raw_requestline", b"").strip():
            self.command, self.request_version = "", self.default_request_version
            self.requestline = ""
            self.send_error(HTTPStatus.BAD_REQUEST, "the request line is empty")
            return False
        return super().parse_request()

    def send_error(self, code: int, message: str | None = None, explain: str | None = None) -> None:
        """The standard library's protocol errors, as JSON: a malformed request line or
        headers (400, 414, 431), an unknown method (405, not 501), an HTTP version other than
        1.x (400, not 505)."""
        if code == HTTPStatus.NOT_IMPLEMENTED:
            code, message = HTTPStatus.METHOD_NOT_ALLOWED, "only GET, HEAD and POST are served"
        elif code == HTTPStatus.HTTP_VERSION_NOT_SUPPORTED:
            code, message = HTTPStatus.BAD_REQUEST, "only HTTP/1.0 and HTTP/1.1 are served"
        elif code >= 500:
            code = HTTPStatus.BAD_REQUEST
        status = HTTPStatus(code)
        self.close_connection = True
        if not hasattr(self, "command") or self.command is None:
            self.command = ""
        self._json(status, _error(status.phrase.replace(" ", ""), message or status.phrase))

    def _send(self, status: int, body: bytes, ctype: str) -> None:
        self.send_response(status)
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        if self.close_connection:
            self.send_header("Connection", "close")
        self.end_headers()
        try:
            if self.command != "HEAD":
                self.wfile.write(body)
        except DISCONNECTS:
            self.close_connection = True

    def _json(self, status: int, obj: Any) -> None:
        body = json.dumps(obj, allow_nan=False).encode()
        self._send(status, body, "application/json; charset=utf-8")

    def _origin_ok(self) -> bool:
        """The Host is this server's loopback address, and the Origin (or Referer) if any is
        this page's."""
        if self.headers.get("Host") not in self.server.hosts:
            self._json(
                HTTPStatus.FORBIDDEN,
                _error("Forbidden", "planecam ui answers on its loopback address only", "Host"),
            )
            return False
        origin = self.headers.get("Origin")
        field = "Origin"
        if origin is None and self.headers.get("Referer") is not None:
            parts = urlsplit(self.headers.get("Referer", ""))
            origin, field = f"{parts.scheme}://{parts.netloc}", "Referer"
        if origin is not None and origin not in self.server.origins:
            self._json(
                HTTPStatus.FORBIDDEN,
                _error(
                    "Forbidden",
                    f"planecam ui answers its own page only; the request's {field} is "
                    f"{origin[:80]!r}",
                    field,
                ),
            )
            return False
        return True

    def do_GET(self) -> None:  # noqa: N802
        self._request_read()
        if not self._origin_ok():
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
            self._send_photo(self.server.photo)
        else:
            self._json(HTTPStatus.NOT_FOUND, _error("NotFound", f"no such page: {path[:200]}"))

    do_HEAD = do_GET

    def _send_photo(self, photo: Path) -> None:
        """The photo streamed from its file in blocks (never read whole into memory)."""
        try:
            fh = photo.open("rb")
        except OSError as e:
            self._json(HTTPStatus.NOT_FOUND, api.error_response(e))
            return
        with fh:
            size = photo.stat().st_size
            self.send_response(HTTPStatus.OK)
            self.send_header("Content-Type", PHOTO_TYPES.get(photo.suffix.lower(), "image/jpeg"))
            self.send_header("Content-Length", str(size))
            self.send_header("Cache-Control", "no-store")
            self.send_header("X-Content-Type-Options", "nosniff")
            self.end_headers()
            if self.command != "HEAD":
                try:
                    shutil.copyfileobj(fh, self.wfile, 1 << 16)
                except DISCONNECTS:
                    self.close_connection = True

    def _body(self) -> bytes:
        """The request body: a Content-Length of 1 to MAX_BODY bytes, read in time."""
        if self.headers.get("Transfer-Encoding") is not None:
            raise _HTTPError(
                HTTPStatus.LENGTH_REQUIRED,
                "send the body with a Content-Length, not a Transfer-Encoding",
                "Transfer-Encoding",
            )
        raw = self.headers.get("Content-Length")
        if raw is None:
            raise _HTTPError(
                HTTPStatus.LENGTH_REQUIRED, "a Content-Length is needed", "Content-Length"
            )
        text = raw.strip()
        if not (text.isascii() and text.isdigit()) or len(text) > 12:
            raise _HTTPError(
                HTTPStatus.BAD_REQUEST,
                f"Content-Length must be a whole number of bytes; got {raw[:40]!r}",
                "Content-Length",
            )
        length = int(text)
        if not 0 < length <= MAX_BODY:
            raise _HTTPError(
                HTTPStatus.REQUEST_ENTITY_TOO_LARGE if length else HTTPStatus.BAD_REQUEST,
                f"the request body must be 1 to {MAX_BODY} bytes of JSON; got {length}",
                "Content-Length",
            )
        chunks: list[bytes] = []
        left = length
        try:
            while left > 0:
                chunk = self.rfile.read(min(left, 1 << 16))
                if not chunk:
                    break
                chunks.append(chunk)
                left -= len(chunk)
        except (TimeoutError, socket.timeout, OSError):
            left = -1
        self._request_read()
        if left != 0:
            self.close_connection = True
            raise _HTTPError(
                HTTPStatus.REQUEST_TIMEOUT,
                f"the request body did not arrive in time ({length} bytes announced)",
                "body",
            )
        return b"".join(chunks)

    def do_POST(self) -> None:  # noqa: N802
        if not self._origin_ok():
            self._request_read()
            return
        path = urlsplit(self.path).path
        if path not in ROUTES:
            self._request_read()
            self.close_connection = True
            self._json(HTTPStatus.NOT_FOUND, _error("NotFound", f"no such endpoint: {path[:200]}"))
            return
        try:
            ctype = (self.headers.get("Content-Type") or "").split(";")[0].strip().lower()
            if ctype != "application/json":
                self._request_read()
                self.close_connection = True
                raise _HTTPError(
                    HTTPStatus.UNSUPPORTED_MEDIA_TYPE,
                    "the API takes Content-Type: application/json",
                    "Content-Type",
                )
            body = self._body()
            try:
                text = body.decode("utf-8")
            except UnicodeDecodeError as e:
                raise InvalidInputError(
                    f"the request is not valid JSON (not UTF-8 at byte {e.start})", "body"
                ) from None
            request = parse_json(text, "the request", "body")
            self._json(HTTPStatus.OK, ROUTES[path](request))
        except _HTTPError as e:
            self._json(e.status, _error(e.status.phrase.replace(" ", ""), str(e), e.field))
        except PlanecamError as e:
            self._json(HTTPStatus.UNPROCESSABLE_ENTITY, api.error_response(e))
        except DISCONNECTS:
            self.close_connection = True
        except Exception as e:  # a bug: one line on the terminal, never a stack trace
            _log(
                f"planecam ui: internal error ({type(e).__name__}: {str(e)[:200]}); "
                "please report it"
            )
            self._json(
                HTTPStatus.INTERNAL_SERVER_ERROR,
                _error(type(e).__name__, f"internal error: {str(e)[:200]}"),
            )


class _HTTPError(Exception):
    def __init__(self, status: HTTPStatus, message: str, field: str) -> None:
        super().__init__(message)
        self.status = status
        self.field = field


def start(port: int = 0, photo: Path | None = None, quiet: bool = True) -> UIServer:
    """Starts a server in a background thread (for tests and scripts); stop it with
    ``server.shutdown(); server.server_close()``."""
    server = UIServer(port, photo, quiet)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server


def run(photo: Path | None, port: int, open_browser: bool) -> int:
    """``planecam ui``: serves until Ctrl-C."""
    if photo is not None:
        try:
            check_input_file(photo)  # a named pipe would block the first /photo
        except InvalidInputError as e:
            raise InvalidInputError(str(e), argument="photo") from None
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
