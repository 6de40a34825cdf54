"""Issue 22, one test per class of failure on the newer surfaces, each with the issue's example
among its cases: the page's server (malformed requests, exports, origins, slow clients, the port
and the photo), ``planecam calibrate`` and its corners reader (bad input, silent conversions,
photos, unbounded work, write errors) and the newer API (silently wrong numbers, the array and
option rules, exceptions outside planecam's classes, ``board_points``)."""

from __future__ import annotations

import ast
import http.client
import json
import math
import os
import socket
import struct
import subprocess
import sys
import threading
import time
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import planecam as pc
import pytest
from planecam.cli import main
from planecam.detect import board_points, detect, parse_pattern, read_corners_json
from planecam.ui import exports, server
from planecam.ui.quantities import PageCamera

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
PHOTO = EXAMPLES / "chessboard" / "left13.jpg"
OBJ = [[float(c), float(r)] for r in range(3) for c in range(4)]


# --- a server in its own process, for what its terminal shows ---------------------------------


class Served:
    def __init__(self, proc: subprocess.Popen[str], port: int) -> None:
        self.proc, self.port = proc, port

    def request(
        self,
        method: str,
        path: str,
        body: bytes | None = None,
        headers: dict[str, str] | None = None,
    ) -> tuple[int, dict[str, Any] | bytes]:
        conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=20)
        conn.request(method, path, body=body, headers=headers or {})
        r = conn.getresponse()
        data = r.read()
        conn.close()
        ctype = r.getheader("Content-Type") or ""
        return r.status, json.loads(data) if ctype.startswith("application/json") else data

    def raw(self, data: bytes, timeout: float = 20) -> bytes:
        with socket.create_connection(("127.0.0.1", self.port), timeout=timeout) as s:
            s.sendall(data)
            out = b""
            while chunk := s.recv(65536):
                out += chunk
        return out


def serve(photo: Path | None = None) -> Served:
    cmd = [sys.executable, "-m", "planecam.cli", "ui", "--no-browser"]
    if photo is not None:
        cmd.insert(4, str(photo))
    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT
    )
    assert proc.stdout is not None
    line = proc.stdout.readline()
    port = int(line.split("http://127.0.0.1:")[1].split("/")[0])
    return Served(proc, port)


def stop(s: Served) -> str:
    """Stops the server (Ctrl-C) and returns what it wrote on stderr."""
    import signal

    s.proc.send_signal(signal.SIGINT)
    _, err = s.proc.communicate(timeout=20)
    return err


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Served]:
    big = tmp_path_factory.mktemp("photo") / "big.png"
    big.write_bytes(b"\x89PNG\r\n\x1a\n" + os.urandom(8 << 20))  # served, never decoded
    s = serve(big)
    yield s
    if s.proc.poll() is None:
        stop(s)


def solve_body(**change: Any) -> dict[str, Any]:
    req: dict[str, Any] = {
        "image_points": [[100, 100], [300, 110], [310, 300], [90, 290]],
        "image_size": [640, 480],
        "plane": {"kind": "rectangle", "width": 1, "height": 1},
    }
    req.update(change)
    return req


JSON = {"Content-Type": "application/json"}


def post(s: Served, body: bytes, headers: dict[str, str] | None = None) -> tuple[int, Any]:
    return s.request("POST", "/api/solve", body, {**JSON, **(headers or {})})


# --- the server -----------------------------------------------------------------------------

MALFORMED = [
    # (what, raw request or body, status, the field named)
    ("non-numeric Content-Length", "content-length", 400, "Content-Length"),
    ("JSON nested 1000 deep", b"[" * 1000 + b"]" * 1000, 422, "body"),
    ("an integer of 5000 digits", b'{"image_size": [' + b"9" * 5000 + b", 1]}", 422, "body"),
    (
        "an integer beyond the float range",
        json.dumps(solve_body(image_size=[10**400, 480])).encode(),
        422,
        "image_size[0]",
    ),
    (
        "grid cols of 2**63",
        json.dumps(
            solve_body(plane={"kind": "grid", "cols": 2**63, "rows": 2**63, "spacing": 1})
        ).encode(),
        422,
        "plane.cols",
    ),
    ("a huge body", "huge", 413, "Content-Length"),
    ("a photo name that is not a string", json.dumps(solve_body(photo=[1])).encode(), 422, "photo"),
]


def test_malformed_requests_get_a_4xx_json_error_naming_the_field_and_one_log_line():
    s = serve()
    try:
        for what, body, status, field in MALFORMED:
            if body == "content-length":
                raw = s.raw(
                    f"POST /api/solve HTTP/1.1\r\nHost: 127.0.0.1:{s.port}\r\n"
                    "Content-Type: application/json\r\nContent-Length: abc\r\n\r\n{}".encode()
                )
                got = int(raw.split()[1])
                answer = json.loads(raw.split(b"\r\n\r\n", 1)[1])
            elif body == "huge":
                raw = s.raw(
                    f"POST /api/solve HTTP/1.1\r\nHost: 127.0.0.1:{s.port}\r\n"
                    "Content-Type: application/json\r\nContent-Length: 1000000000\r\n\r\n".encode()
                )
                got = int(raw.split()[1])
                answer = json.loads(raw.split(b"\r\n\r\n", 1)[1])
            else:
                assert isinstance(body, bytes)
                got, answer = post(s, body)
            assert got == status, (what, answer)
            assert answer["ok"] is False and answer["error"]["argument"] == field, what
    finally:
        err = stop(s)
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == len(MALFORMED), err


def test_exports_escape_what_they_embed():
    """The issue's example: a photo name with a newline became statements of the script."""
    name = "x.jpg\nimport os; os.system('echo pwned') # \"quote\" \\ back \x00 nul \u2028"
    cam = PageCamera(
        800.0, 1.0, (319.5, 239.5), np.eye(3), np.array([0.0, 0.0, 5.0]), (640, 480), None
    )
    obj = np.array(OBJ[:4])
    script = exports.blender_script(cam, obj, "m\nimport sys", name, pc.__version__)
    tree = ast.parse(script)
    assigned = {
        n.targets[0].id: ast.literal_eval(n.value)
        for n in tree.body
        if isinstance(n, ast.Assign)
        and isinstance(n.targets[0], ast.Name)
        and n.targets[0].id in ("PHOTO", "PLANECAM_VERSION")
    }
    assert assigned == {"PHOTO": name, "PLANECAM_VERSION": pc.__version__}
    imports = [n for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom))]
    assert sorted(a.name for n in imports for a in n.names) == ["Matrix", "bpy"]
    assert "os.system" not in "".join(ln for ln in script.splitlines() if "PHOTO" not in ln)
    for bad in (math.nan, math.inf):
        broken = PageCamera(bad, 1.0, (319.5, 239.5), np.eye(3), np.zeros(3) + 5, (640, 480), None)
        with pytest.raises(pc.InvalidInputError, match="NaN or inf"):
            exports.blender_script(broken, obj, "m", "p.jpg", pc.__version__)


def test_cross_origin_requests_are_refused_and_the_api_takes_json_only(served):
    body = json.dumps(solve_body()).encode()
    own = f"http://127.0.0.1:{served.port}"
    # The example: another origin, text/plain (a "simple" request, no preflight).
    status, answer = served.request(
        "POST",
        "/api/solve",
        body,
        {"Origin": "http://evil.example", "Content-Type": "text/plain"},
    )
    assert status == 403 and answer["error"]["argument"] == "Origin"
    status, answer = post(served, body, {"Referer": "http://evil.example/page"})
    assert status == 403 and answer["error"]["argument"] == "Referer"
    status, answer = post(served, body, {"Origin": "null"})
    assert status == 403
    status, answer = served.request("GET", "/photo", None, {"Referer": "http://evil.example/"})
    assert status == 403
    status, answer = served.request("POST", "/api/solve", body, {"Content-Type": "text/plain"})
    assert status == 415 and answer["error"]["argument"] == "Content-Type"
    # The page's own requests: its origin, JSON.
    status, answer = post(served, body, {"Origin": own, "Referer": own + "/"})
    assert status == 200 and answer["ok"] is True
    status, _ = served.request("GET", "/api/config", None, {"Referer": own + "/"})
    assert status == 200


def test_slow_clients_are_bounded_and_a_vanished_client_prints_nothing(monkeypatch, served):
    monkeypatch.setattr(server.Handler, "timeout", 0.5)
    monkeypatch.setattr(server, "REQUEST_DEADLINE", 1.0)
    srv = server.start()
    assert srv.request_queue_size >= 64
    port = srv.server_address[1]
    base = threading.active_count()
    held = []
    try:
        # The example, scaled: more half-sent requests than the connections served.
        for _ in range(server.MAX_CONNECTIONS + 8):
            s = socket.create_connection(("127.0.0.1", port), timeout=5)
            s.sendall(b"POST /api/solve HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Le")
            held.append(s)
        time.sleep(0.3)
        assert threading.active_count() - base <= 2 * server.MAX_CONNECTIONS + 2
        busy = [s.recv(4096) for s in held[server.MAX_CONNECTIONS :]]
        assert all(b.startswith(b"HTTP/1.0 503") and b'"ok": false' in b for b in busy)
        time.sleep(1.5)  # the held ones time out; the server answers again
        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
        conn.request("POST", "/api/solve", json.dumps(solve_body()).encode(), JSON)
        assert conn.getresponse().status == 200
        conn.close()
        # A body announced and never sent: 408 within the deadline, not a held thread.
        with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
            t0 = time.monotonic()
            s.sendall(
                f"POST /api/solve HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Type: "
                "application/json\r\nContent-Length: 100\r\n\r\n{".encode()
            )
            answer = s.recv(4096)
            assert answer.startswith(b"HTTP/1.0 408") and time.monotonic() - t0 < 3
    finally:
        for s in held:
            s.close()
        srv.shutdown()
        srv.server_close()
    # A client that goes away mid-answer (the served photo is 8 MiB): no traceback.
    for _ in range(3):
        with socket.create_connection(("127.0.0.1", served.port), timeout=5) as s:
            s.sendall(f"GET /photo HTTP/1.1\r\nHost: 127.0.0.1:{served.port}\r\n\r\n".encode())
            s.recv(100)
            s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
    time.sleep(0.3)
    status, _ = served.request("GET", "/api/config")
    assert status == 200
    err = stop(served)
    assert "Traceback" not in err and "Error" not in err, err


@pytest.mark.parametrize("port", ["99999", "-1", "65536", "http"])
def test_a_port_out_of_range_exits_2_with_a_message(port, capsys):
    with pytest.raises(SystemExit) as e:
        main(["ui", "--no-browser", "--port", port])
    assert e.value.code == 2
    assert "--port" in capsys.readouterr().err
    with pytest.raises(pc.InvalidInputError, match="port must be"):
        server.UIServer(99999)


def test_the_photo_is_streamed_not_read_whole(monkeypatch):
    def no_read_bytes(self: Path) -> bytes:
        raise AssertionError("the photo was read into memory")

    srv = server.start(photo=PHOTO)
    monkeypatch.setattr(Path, "read_bytes", no_read_bytes)
    try:
        conn = http.client.HTTPConnection("127.0.0.1", srv.server_address[1], timeout=10)
        conn.request("GET", "/photo")
        r = conn.getresponse()
        data = r.read()
        conn.close()
    finally:
        srv.shutdown()
        srv.server_close()
    monkeypatch.undo()
    assert r.status == 200 and data == PHOTO.read_bytes()


# --- planecam calibrate and its corners reader -------------------------------------------------


def corners_file(tmp_path: Path, content: Any, name: str = "c.json") -> Path:
    p = tmp_path / name
    if isinstance(content, bytes):
        p.write_bytes(content)
    elif isinstance(content, str):
        p.write_text(content)
    else:
        p.write_text(json.dumps(content))
    return p


def view_file(**view: Any) -> dict[str, Any]:
    return {"object_points": OBJ, "views": {"a": {"image_points": OBJ, **view}}}


BAD_FILES = [
    ({"object_points": "abc", "views": {"a": {"image_points": OBJ}}}, "'object_points' must be"),
    ({"object_points": {"x": 1}, "views": {"a": {"image_points": OBJ}}}, "'object_points' must"),
    ({"object_points": [[0, 0], [1]], "views": {"a": {"image_points": OBJ}}}, "'object_points'[1]"),
    ({"object_points": OBJ, "views": {"a": {"image_points": "abc"}}}, 'views["a"].image_points'),
    ({"object_points": OBJ, "views": {"a": {"image_points": {"u": 1}}}}, "image_points must be"),
    ({"object_points": OBJ, "views": {"a": {"image_points": [[1, 2], [3]]}}}, "image_points[1]"),
    (view_file(image_size=64), "image_size must be a pair"),
    (view_file(image_size=[1]), "image_size must be a pair"),
    (view_file(image_size=["640", "480"]), "image_size[0] must be a number"),
    (view_file(image_size={"w": 640}), "image_size must be a pair"),
    ('{"views": 1}'.encode("utf-16"), "is UTF-16 text"),
    (b'{"views": "\xe9"}', "is not UTF-8 text"),
    (bytes(range(256)), "binary file"),
    ("[" * 100_000 + "]" * 100_000, "nested too deeply"),
    ('{"object_points": [[' + "9" * 5000 + ", 0]]}", "not usable JSON"),
]


@pytest.mark.parametrize("content, words", BAD_FILES)
def test_bad_corners_files_exit_2_with_one_line(tmp_path, capsys, content, words):
    path = corners_file(tmp_path, content)
    assert main(["calibrate", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("planecam: invalid input:") and words in err, err
    assert err.count("\n") == 1


@pytest.mark.parametrize(
    "content, words",
    [
        (view_file(image_size="64"), "image_size must be a pair"),  # not (6, 4)
        (view_file(image_size=[True, True]), "image_size[0] must be a number"),  # not (1, 1)
        (view_file(image_size=[640, 480, 3]), "image_size must be a pair"),
        (view_file(image_size=[640, -480]), "two positive numbers"),
        ({"object_points": OBJ, "views": {"a": {"image_points": [["1", "2"]] * 12}}}, "number"),
        ({"object_points": OBJ, "views": {"a": {"image_points": [[True, 2]] * 12}}}, "number"),
        (
            '{"object_points": [[0, 0]], "views": {"a": {"image_points": [[1, 2]]}, '
            '"a": {"image_points": [[1, 2]]}}}',
            'the key "a" appears twice',
        ),
    ],
)
def test_silent_conversions_are_refused(tmp_path, content, words):
    path = corners_file(tmp_path, content)
    with pytest.raises(pc.InvalidInputError) as e:
        read_corners_json(path)
    assert words in str(e.value)


def tiny_png_header(w: int, h: int) -> bytes:
    def chunk(kind: bytes, data: bytes) -> bytes:
        crc = struct.pack(">I", zlib.crc32(kind + data))
        return struct.pack(">I", len(data)) + kind + data + crc

    ihdr = struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", ihdr)
        + chunk(b"IDAT", zlib.compress(b"\0" * 64))
        + chunk(b"IEND", b"")
    )


def test_photos_beyond_the_pixel_limit_are_listed_not_loaded_and_opencv_stays_quiet(tmp_path):
    pytest.importorskip("cv2")
    from planecam.detect import MAX_IMAGE_PIXELS, image_dimensions

    photos = tmp_path / "photos"
    photos.mkdir()
    (photos / "huge.png").write_bytes(tiny_png_header(50_000, 50_000))  # the example
    good = sorted((EXAMPLES / "chessboard").glob("left0[1-3].jpg"))
    for p in good:
        (photos / p.name).write_bytes(p.read_bytes())
    (photos / "truncated.jpg").write_bytes(good[0].read_bytes()[:3000])
    assert image_dimensions(photos / "huge.png") == (50_000, 50_000)
    assert image_dimensions(good[0]) == (640, 480)
    assert 50_000 * 50_000 > MAX_IMAGE_PIXELS
    d = detect(photos, "6x5")
    reasons = dict(d.failed)
    assert "pixels planecam decodes" in reasons["huge.png"]
    assert set(d.image_points) == {p.name for p in good}
    # The command: the photos calibrate; no OpenCV or libjpeg line on stderr.
    r = subprocess.run(
        [sys.executable, "-m", "planecam.cli", "calibrate", str(photos), "--chessboard", "6x5"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    assert r.stderr == "" and "not detected: huge.png" in r.stdout


def test_counts_a_user_types_are_bounded(tmp_path, capsys):
    t0 = time.monotonic()
    assert main(["calibrate", "photos", "--chessboard", "100000x100000"]) == 2
    assert "at most 10000" in capsys.readouterr().err and time.monotonic() - t0 < 1
    corners = ROOT / "tests" / "data" / "corners.json"
    for n in ("-1", "1000000", "2.5"):
        with pytest.raises(SystemExit) as e:
            main(["calibrate", str(corners), "--cross-validate", n])
        assert e.value.code == 2
        assert "--cross-validate" in capsys.readouterr().err
    # A FIFO as input: refused at once, not read (it would block), by both commands.
    fifo = tmp_path / "in.json"
    os.mkfifo(fifo)
    for command in ("solve", "calibrate"):
        assert main([command, str(fifo)]) == 2
        assert "not a regular file" in capsys.readouterr().err


def test_a_write_error_of_out_is_reported_as_such(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    corners = ROOT / "tests" / "data" / "corners.json"
    assert main(["calibrate", str(corners), "--model", "none", "--out", str(blocker / "d")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("planecam: cannot write") and "cannot read" not in err


# --- the API ------------------------------------------------------------------------------------


def six_views() -> list[tuple[np.ndarray, np.ndarray]]:
    names, objs, imgs, _ = read_corners_json(ROOT / "tests" / "data" / "corners.json")
    return list(zip(objs, imgs))[:6]


def test_cross_validation_where_every_calibration_fails_is_an_error():
    views = six_views()
    with pytest.raises(pc.InvalidInputError) as e:
        pc.cross_validate(views, (640, 480), model="bogus", splits=2)
    assert e.value.argument == "model"
    with pytest.raises(pc.InvalidInputError) as e:
        pc.cross_validate(views, (640, 480), sizes=(0,), splits=2)
    assert e.value.argument == "sizes"

    def failing(v: Any, size: Any, **kw: Any) -> Any:
        raise pc.DegenerateError("always")

    with pytest.raises(pc.InvalidInputError, match="every one of the 4 calibrations"):
        pc.cross_validate(views, (640, 480), sizes=(3,), splits=2, calibrate=failing)


OBJ_A = board_points((6, 5))
IMG_A = OBJ_A * 40 + 100


@pytest.mark.parametrize(
    "views, size, kwargs, argument",
    [
        ([(OBJ_A + 0j, IMG_A)] * 3, (640, 480), {}, "views"),
        ([(np.ma.masked_array(OBJ_A), IMG_A)] * 3, (640, 480), {}, "views"),
        ([(OBJ_A.astype(str), IMG_A)] * 3, (640, 480), {}, "views"),
        ([(OBJ_A > 0, IMG_A)] * 3, (640, 480), {}, "views"),
        ([(OBJ_A.astype(object), IMG_A)] * 3, (640, 480), {}, "views"),
        ([(OBJ_A, IMG_A)] * 3, "64", {}, "image_size"),  # was (6, 4)
        ([(OBJ_A, IMG_A)] * 3, b"64", {}, "image_size"),  # was (54, 52)
        ([(OBJ_A, IMG_A)] * 3, (True, True), {}, "image_size"),
        ([(OBJ_A, IMG_A)] * 3, (640, 480, 3), {}, "image_size"),
        ([(OBJ_A, IMG_A)] * 3, 640, {}, "image_size"),
        ([(OBJ_A, IMG_A)] * 3, (640, 480), {"fix_alpha": 1e9}, "fix_alpha"),
        ([(OBJ_A, IMG_A)] * 3, (640, 480), {"fix_alpha": "1"}, "fix_alpha"),
        ([(OBJ_A, IMG_A)] * 3, (640, 480), {"principal_point": (1j, 0)}, "principal_point"),
    ],
)
def test_the_array_and_option_rules_hold_for_calibrate_and_calibrate_start(
    views, size, kwargs, argument
):
    for fn in (pc.calibrate, pc.calibrate_start):
        with pytest.raises(pc.InvalidInputError) as e:
            fn(views, size, **kwargs)
        assert e.value.argument == argument, (fn.__name__, str(e.value))


def test_every_error_is_a_planecam_error(tmp_path):
    pytest.importorskip("cv2")
    views = six_views()
    c = pc.calibrate(views, (640, 480), model="k1")
    calls = [
        lambda: pc.calibrate(views, (640, 480), model=["k1"]),
        lambda: pc.cross_validate(views, (640, 480), splits=2.5),
        lambda: pc.cross_validate(views, (640, 480), seed="x"),
        lambda: pc.cross_validate(views, (640, 480), params=("f", "k9")),
        lambda: pc.cross_validate(views, (640, 480), splits=2, bogus=1),
        lambda: c.colmap(model=5),
        lambda: c.colmap(camera_id="1"),
        lambda: c.std_of("bogus"),
        lambda: c.std_of(None),
        lambda: pc.write_opencv_yaml(c, None),
        lambda: pc.write_opencv_yaml(c, str(tmp_path / "a\x00b.yaml")),
        lambda: parse_pattern(None),
        lambda: parse_pattern("6x5x4"),
        lambda: board_points((6, 5), square="1"),
        lambda: board_points(None),
        lambda: read_corners_json(None),
        lambda: detect(5, "6x5"),
        lambda: detect(str(tmp_path), "6x5", progress=3),
    ]
    for i, fn in enumerate(calls):
        with pytest.raises(pc.PlanecamError) as e:
            fn()
        assert isinstance(e.value, pc.InvalidInputError), i
        assert e.value.argument, i


def test_board_points_is_bounded_and_checks_its_arguments():
    with pytest.raises(pc.InvalidInputError, match="beyond 1e"):
        board_points((6, 5), 1e300)  # was inf
    with pytest.raises(pc.InvalidInputError, match="kind must be"):
        board_points((6, 5), 1.0, "bogus")
    t0 = time.monotonic()
    with pytest.raises(pc.InvalidInputError, match="at most 10000"):
        board_points((10**5, 10**5))
    assert time.monotonic() - t0 < 0.1
    assert board_points((6, 5), 2.0, "circles").shape == (30, 2)
    assert np.all(np.isfinite(board_points((100, 100), 1e27)))


def test_project_points_refuses_what_is_not_a_camera_pose():
    """The issue's examples: NaN in R or t gave NaN pixels, zeros, 2 I and a reflection were
    taken as rotations, and K[2, 2] rescaled K (cv2.projectPoints ignores it: 400 px apart)."""
    K = np.array([[800.0, 0, 320], [0, 800, 240], [0, 0, 1]])
    X = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.5]])
    R, t = np.eye(3), np.array([0.0, 0.0, 5.0])
    assert np.all(np.isfinite(pc.project_points(X, K, None, R, t)))
    nan_r = R.copy()
    nan_r[0, 0] = np.nan
    nan_t = t.copy()
    nan_t[1] = np.nan
    reflection = np.diag([1.0, 1.0, -1.0])
    for kw, argument in [
        ({"R": nan_r}, "R"),
        ({"R": np.zeros((3, 3))}, "R"),
        ({"R": 2 * np.eye(3)}, "R"),
        ({"R": reflection}, "R"),
        ({"t": nan_t}, "t"),
        ({"K": K * 2}, "K"),
    ]:
        args = {"R": R, "t": t, "K": K, **kw}
        with pytest.raises(pc.InvalidInputError) as e:
            pc.project_points(X, args["K"], None, args["R"], args["t"])
        assert e.value.argument == argument, (kw, str(e.value))


def test_min_inliers_larger_than_the_points_is_refused_not_lowered():
    from conftest import project, rodrigues

    K = np.array([[800.0, 0, 320], [0, 800, 240], [0, 0, 1]])
    obj = np.array([[x, y] for x in range(4) for y in range(3)], dtype=float)
    img = project(
        K, rodrigues([0.3, 0.2, 0.1]), np.array([-1.5, -1.0, 8.0]), np.c_[obj, 0 * obj[:, 0]]
    )
    assert pc.estimate_robust(obj, img, (320, 240), min_inliers=12).f > 0
    for m in (13, 10**18):
        with pytest.raises(pc.InvalidInputError) as e:
            pc.estimate_robust(obj, img, (320, 240), min_inliers=m)
        assert e.value.argument == "min_inliers"
