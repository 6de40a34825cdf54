"""`planecam ui`: the JSON endpoints over HTTP (a server on a free loopback port), the mapping
of the page's options to `estimate`, and the exports."""

from __future__ import annotations

import http.client
import json
import math
import shlex
import sys
import types
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import planecam as pc
import pytest
from conftest import EXAMPLES, project, rodrigues
from planecam.cli import main
from planecam.ui import api, estimate_kwargs
from planecam.ui.server import UIServer, start

PHOTO = EXAMPLES / "chessboard" / "left13.jpg"


@pytest.fixture(scope="module")
def server() -> Iterator[UIServer]:
    srv = start(photo=PHOTO)
    yield srv
    srv.shutdown()
    srv.server_close()


def call(
    srv: UIServer, method: str, path: str, body: Any = None, host: str | None = None
) -> tuple[int, str, bytes]:
    conn = http.client.HTTPConnection("127.0.0.1", srv.server_address[1], timeout=10)
    data = body if isinstance(body, bytes) else None if body is None else json.dumps(body).encode()
    headers = {"Content-Type": "application/json"}
    if host is not None:
        headers["Host"] = host
    conn.request(method, path, body=data, headers=headers)
    r = conn.getresponse()
    out = (r.status, r.getheader("Content-Type") or "", r.read())
    conn.close()
    return out


def solve(srv: UIServer, request: dict[str, Any]) -> tuple[int, dict[str, Any]]:
    status, ctype, body = call(srv, "POST", "/api/solve", request)
    assert ctype.startswith("application/json")
    assert b"Traceback" not in body
    return status, json.loads(body)


def corners4() -> tuple[np.ndarray, np.ndarray]:
    d = json.loads((EXAMPLES / "left13_4pts.json").read_text())
    return np.array(d["object_points"]), np.array(d["image_points"])


def rect_request(img: np.ndarray, w: float = 5, h: float = 4, **options: Any) -> dict[str, Any]:
    return {
        "image_points": np.asarray(img).tolist(),
        "image_size": [640, 480],
        "plane": {"kind": "rectangle", "width": w, "height": h},
        "units": "squares",
        "options": options,
        "photo": "left13.jpg",
    }


def synthetic(
    f: float = 900.0, alpha: float = 1.1, size: tuple[int, int] = (800, 600)
) -> tuple[dict[str, Any], np.ndarray, np.ndarray, np.ndarray]:
    """A 2 x 1.5 m rectangle seen by a known camera (pp at the image centre), noise-free. Its
    pixels are not square (alpha 1.1): the page is told to estimate alpha freely."""
    R = rodrigues([0.6, -0.3, 0.0]) @ rodrigues([0, 0, 0.4])
    t = np.array([-0.8, -0.4, 5.0])
    pp = ((size[0] - 1) / 2, (size[1] - 1) / 2)
    K = np.array([[f, 0, pp[0]], [0, alpha * f, pp[1]], [0, 0, 1]])
    obj = np.array([[0, 0], [2, 0], [2, 1.5], [0, 1.5]], float)
    img = project(K, R, t, np.c_[obj, np.zeros(4)])
    req = {
        "image_points": img.tolist(),
        "image_size": list(size),
        "plane": {"kind": "rectangle", "width": 2, "height": 1.5},
        "units": "m",
        "options": {"sigma": 0.5, "alpha": "free"},
    }
    return req, K, R, t


# --- the page and its files -------------------------------------------------------------------


def test_serves_the_page_its_files_the_config_and_the_photo(server):
    status, ctype, body = call(server, "GET", "/")
    assert status == 200 and ctype.startswith("text/html") and b"/static/app.js" in body
    for name, kind in [("app.js", "javascript"), ("style.css", "text/css")]:
        status, ctype, body = call(server, "GET", f"/static/{name}")
        assert status == 200 and kind in ctype and len(body) > 500
    status, _, body = call(server, "GET", "/api/config")
    assert json.loads(body) == {
        "version": pc.__version__,
        "photo": {"name": "left13.jpg", "url": "/photo"},
    }
    status, ctype, body = call(server, "GET", "/photo")
    assert status == 200 and ctype == "image/jpeg"
    assert body == PHOTO.read_bytes()
    assert server.url.startswith("http://127.0.0.1:")


def test_unknown_paths_traversal_and_foreign_hosts_are_refused(server):
    for path in ("/static/../api.py", "/static/missing.js", "/etc/passwd", "/api/nothing"):
        status, ctype, body = call(server, "GET", path)
        assert status == 404 and ctype.startswith("application/json"), path
        assert json.loads(body)["ok"] is False
    # DNS rebinding: a page on another origin reaching the loopback port sends its own Host.
    status, _, body = call(server, "GET", "/photo", host="evil.example:80")
    assert status == 403 and b"loopback" in body
    status, _, _ = call(server, "POST", "/api/solve", rect_request(corners4()[1]), host="x.y")
    assert status == 403


# --- /api/solve ---------------------------------------------------------------------------------


def test_four_corners_give_the_estimate_of_the_library(server):
    obj, img = corners4()
    status, out = solve(server, rect_request(img, sigma=0.5))
    assert status == 200 and out["ok"] is True
    e = pc.estimate(obj, img, image_size=(640, 480), sigma=0.5)
    r = out["result"]
    assert r["f"] == e.f and r["alpha"] == e.alpha and r["std"] == e.std
    np.testing.assert_array_equal(r["R"], e.R)
    np.testing.assert_array_equal(r["t"], e.t)
    assert r["units"] == "squares" and r["n_points"] == 4
    assert out["summary"]["f"] == {"value": e.f, "std": e.std["f"]}
    assert out["object_points"] == obj.tolist()
    # The points through the estimated camera, by the library's own projection.
    np.testing.assert_allclose(
        out["reprojected"], pc.project_points(obj, e.K, e.dist, e.R, e.t), atol=1e-9
    )
    np.testing.assert_allclose(
        out["residuals"], np.linalg.norm(np.array(out["reprojected"]) - img, axis=1), atol=1e-12
    )
    assert out["principal_point"] == list(e.principal_point)
    assert out["result"]["modes"] == e.modes and out["result"]["dist"] == e.dist.tolist()
    assert out["conditioning"] == pc.solve_p4p(obj, img, image_size=(640, 480)).conditioning
    assert out["warnings"] == list(e.warnings)
    # The plane frame's origin is the first corner; its axes run along the clicked sides.
    ax = out["axes"]
    np.testing.assert_allclose(ax["origin"], out["reprojected"][0], atol=1e-8)
    d_x = np.subtract(ax["x"], ax["origin"])
    d_side = np.subtract(out["reprojected"][1], ax["origin"])
    assert abs(d_x[0] * d_side[1] - d_x[1] * d_side[0]) < 1e-6 * np.linalg.norm(d_side) ** 2


def test_without_sigma_four_points_have_no_std_and_say_why(server):
    status, out = solve(server, rect_request(corners4()[1]))
    assert status == 200
    assert out["summary"]["f"]["std"] is None and out["result"]["std"]["f"] is None
    assert any("pass sigma" in w for w in out["warnings"])


def test_derived_quantities_of_the_solved_camera(server):
    req, K, R0, t0 = synthetic()
    status, out = solve(server, req)
    assert status == 200, out
    q = {k: v["value"] for k, v in out["summary"].items()}
    r = out["result"]
    f, alpha, (cx, cy) = r["f"], r["alpha"], r["principal_point"]
    R, t = np.array(r["R"]), np.array(r["t"])
    assert r["dist"] == [0.0] * 5  # 4 points: no distortion estimated
    assert f == pytest.approx(900, rel=1e-3) and alpha == pytest.approx(1.1, rel=1e-3)
    c = -R.T @ t
    np.testing.assert_allclose([q["x"], q["y"], q["z"]], c, rtol=1e-12)
    np.testing.assert_allclose(c, -R0.T @ t0, rtol=1e-2)
    assert q["distance"] == pytest.approx(np.linalg.norm(c), rel=1e-12)
    assert q["height"] == pytest.approx(abs(c[2]), rel=1e-12)
    # Tilt: angle between the optical axis (the third row of R in the plane frame) and the normal.
    assert q["tilt"] == pytest.approx(math.degrees(math.acos(abs(R[2, 2]))), rel=1e-12)
    # The field of view from the image edges (pixel edges at -0.5 and w - 0.5).
    h_fov = math.atan((cx + 0.5) / f) + math.atan((799.5 - cx) / f)
    v_fov = math.atan((cy + 0.5) / (alpha * f)) + math.atan((599.5 - cy) / (alpha * f))
    assert q["fov_horizontal"] == pytest.approx(math.degrees(h_fov), rel=1e-12)
    assert q["fov_vertical"] == pytest.approx(math.degrees(v_fov), rel=1e-12)
    assert q["f35"] == pytest.approx(f * math.hypot(36, 24) / 1000, rel=1e-12)


def test_a_weakly_tilted_view_warns_that_f_is_poorly_determined(server):
    req, K, R, t = synthetic()
    assert all("conditioning" not in w for w in solve(server, req)[1]["warnings"])
    R = rodrigues([0.08, 0.05, 0.0])
    img = project(
        K,
        R,
        np.array([-1.0, -0.7, 5.0]),
        np.array([[0, 0, 0], [2, 0, 0], [2, 1.5, 0], [0, 1.5, 0]], float),
    )
    req["image_points"] = img.tolist()
    status, out = solve(server, req)
    assert status == 200
    kappa = out["conditioning"]
    n = R[:, 2]
    assert kappa == pytest.approx(
        2 * abs(n[0] * n[1] * n[2]) / ((1 - n[0] ** 2) * (1 - n[1] ** 2)), rel=1e-6
    )
    assert kappa < 0.05
    assert any(
        w.startswith(f"the conditioning kappa = {kappa:.3f} (eq. 11) is small")
        for w in out["warnings"]
    )
    good = solve(server, synthetic()[0])[1]["summary"]["f"]["std"]
    assert out["summary"]["f"]["std"] > 5 * good


def test_grid_lines_lie_on_the_plane_at_the_grid_spacing(server):
    req, K, R, t = synthetic()
    status, out = solve(server, req)
    assert out["spacing"] == 0.2  # a 1-2-5 step near the 2 m extent / 5
    H = K @ np.c_[R[:, :2], t]  # plane (x, y, 1) -> pixels
    Hinv = np.linalg.inv(H)
    assert len(out["lines"]) >= 10
    for line in out["lines"]:
        p = np.c_[np.array(line), np.ones(len(line))] @ Hinv.T
        xy = p[:, :2] / p[:, 2:]
        # Each polyline is a line x = k s or y = k s (pixels are rounded to 1e-3 px).
        on = [
            np.ptp(xy[:, k]) < 1e-3 and abs(xy[0, k] / 0.2 - round(xy[0, k] / 0.2)) < 1e-2
            for k in (0, 1)
        ]
        assert any(on), xy[:3]


def test_the_std_of_derived_quantities_follows_the_covariance(server):
    req, K, R, t = synthetic()
    req["options"] = {"sigma": 1.0}
    _, out = solve(server, req)
    q, r = out["summary"], out["result"]
    # f35 is f scaled: its std is the std of f scaled the same way.
    assert q["f35"]["std"] == pytest.approx(q["f"]["std"] * q["f35"]["value"] / q["f"]["value"])
    # C = -R^T t with R -> exp([r]x) R, t -> t + dt: dC/dr = -R^T [t]x, dC/dt = -R^T.
    names = list(r["std"])
    cov = np.array(r["covariance"], dtype=float)
    R, t = np.array(r["R"]), np.array(r["t"])
    tx = np.array([[0, -t[2], t[1]], [t[2], 0, -t[0]], [-t[1], t[0], 0]])
    J = np.zeros((3, len(names)))
    J[:, [names.index(k) for k in ("rx", "ry", "rz")]] = -R.T @ tx
    J[:, [names.index(k) for k in ("tx", "ty", "tz")]] = -R.T
    std_c = np.sqrt(np.diag(J @ cov @ J.T))
    np.testing.assert_allclose([q[k]["std"] for k in "xyz"], std_c, rtol=1e-4)
    assert min(std_c) > 0


def test_a_grid_of_all_30_corners_gives_the_estimate_with_std(server, corners):
    v = corners["views"]["left13.jpg"]
    req = {
        "image_points": v["image_points"],
        "image_size": v["image_size"],
        "plane": {"kind": "grid", "cols": 6, "rows": 5, "spacing": 1},
        "options": {},
    }
    status, out = solve(server, req)
    assert status == 200
    e = pc.estimate(corners["object_points"], v["image_points"], image_size=v["image_size"])
    assert out["object_points"] == corners["object_points"]
    assert out["result"]["f"] == e.f and out["summary"]["f"]["std"] == e.std["f"]
    assert out["summary"]["reprojection_error"]["value"] == e.reprojection_error
    # A part of the grid (the first 8 points) is allowed too.
    req["image_points"] = v["image_points"][:8]
    assert solve(server, req)[0] == 200


def test_points_with_plane_coordinates_and_a_known_principal_point(server):
    obj, img = corners4()
    req = {
        "image_points": img.tolist(),
        "image_size": [640, 480],
        "plane": {"kind": "points", "object_points": obj.tolist()},
        "options": {"principal_point": "known", "cx": 322.2, "cy": 270.9, "fix_alpha": True},
    }
    status, out = solve(server, req)
    assert status == 200
    e = pc.estimate(obj, img, principal_point=(322.2, 270.9), image_size=(640, 480), fix_alpha=1)
    assert out["result"]["f"] == e.f and out["result"]["alpha"] == 1.0
    assert out["principal_point"] == [322.2, 270.9]
    assert out["exports"]["solve_input"]["principal_point"] == [322.2, 270.9]
    req["plane"]["object_points"][2] = [None, 4]
    status, out = solve(server, req)
    assert status == 422
    assert out["error"]["message"] == "point 3 has no plane coordinates: fill in its x and y"


def test_the_linear_solver_is_the_papers(server):
    obj, img = corners4()
    status, out = solve(server, rect_request(img, solver="linear"))
    assert status == 200
    s = pc.solve_p4p(obj, img, image_size=(640, 480))
    assert out["result"]["f"] == s.f and out["conditioning"] == s.conditioning
    assert "std" not in out["result"] and out["summary"]["f"]["std"] is None
    status, out = solve(server, rect_request(img, solver="linear", fix_alpha=True))
    assert status == 422 and "fix_alpha" in out["error"]["message"]


# --- errors: the library's message, never a stack trace ----------------------------------------


def library_error(*args: Any, **kw: Any) -> pc.PlanecamError:
    with pytest.raises(pc.PlanecamError) as e:
        pc.estimate(*args, **kw)
    return e.value


def test_degenerate_clicks_give_the_library_message(server):
    obj, img = corners4()
    bad = img.copy()
    bad[3] = 0.5 * (img[0] + img[1])  # three collinear clicks
    status, out = solve(server, rect_request(bad))
    err = library_error(obj, bad, image_size=(640, 480))
    assert status == 422
    assert out["error"] == {
        "type": "DegenerateError",
        "message": str(err),
        "reason": "collinear_points",
        "axes": [],
        "conditioning": None,
    }
    # A fronto-parallel square: the plane is parallel to the image.
    square = [[100, 100], [300, 100], [300, 300], [100, 300]]
    status, out = solve(server, rect_request(square, 1, 1))
    assert status == 422 and out["error"]["type"] == "DegenerateError"
    assert out["error"]["reason"] == "fronto_parallel"
    err = library_error([[0, 0], [1, 0], [1, 1], [0, 1]], square, image_size=(640, 480))
    assert out["error"]["message"] == str(err)


@pytest.mark.parametrize(
    ("change", "status", "words"),
    [
        ({"image_points": [[1, 2], [3, 4], [5, 6]]}, 422, "3 points placed: click at least 4"),
        ({"image_size": None}, 422, "load a photo first"),
        ({"plane": {"kind": "circle"}}, 422, "plane.kind must be"),
        ({"plane": {"kind": "rectangle", "width": -1, "height": 1}}, 422, "plane.width"),
        ({"plane": {"kind": "grid", "cols": 2, "rows": 1, "spacing": 1}}, 422, "has 2 points"),
        ({"image_points": [[1, 2], [3, "x"], [5, 6], [7, 9]]}, 422, "image_points[1][1]"),
        ({"options": {"solver": "magic"}}, 422, "solver must be"),
        ({"options": {"sigma": 0}}, 422, "sigma (click precision, px) must be a positive"),
        ({"options": {"principal_point": "known", "cx": 1}}, 422, "cy must be a number"),
    ],
)
def test_bad_requests_name_what_is_wrong(server, change, status, words):
    req = {**rect_request(corners4()[1]), **change}
    got, out = solve(server, req)
    assert got == status and words in out["error"]["message"], out


def test_bad_bodies_are_json_errors(server):
    status, _, body = call(server, "POST", "/api/solve", b"{not json")
    assert status == 422 and b"not valid JSON" in body
    status, _, body = call(server, "POST", "/api/solve", b"[1, 2]")
    assert status == 422 and b"must be a JSON object" in body


# --- options -> estimate's keyword arguments (issue 8's options not there yet) -----------------


def test_estimate_kwargs_maps_the_page_options():
    size = (640.0, 480.0)
    assert estimate_kwargs({}, size) == {"image_size": size, "distortion": "auto"}
    kw = estimate_kwargs(
        {"principal_point": "known", "cx": 300, "cy": 200, "fix_alpha": True, "sigma": 0.5}, size
    )
    assert kw == {
        "image_size": size,
        "principal_point": (300.0, 200.0),
        "fix_alpha": 1.0,
        "sigma": 0.5,
        "distortion": "auto",
    }
    kw = estimate_kwargs(
        {"principal_point": "centre", "principal_point_sigma": 9, "distortion": "k1k2"}, size
    )
    # Square pixels whatever the principal point (the library's default with one is free).
    assert kw == {
        "image_size": size,
        "principal_point": (319.5, 239.5),
        "alpha": "prior",
        "distortion": "k1k2",
    }
    assert estimate_kwargs({"alpha": "free"}, size)["alpha"] == "free"
    assert "alpha" not in estimate_kwargs({"alpha": "free", "principal_point": "centre"}, size)
    assert estimate_kwargs({"alpha": "prior", "alpha_sigma": 0.01}, size)["alpha_sigma"] == 0.01
    kw = estimate_kwargs({"principal_point_sigma": 20, "distortion": "none"}, size)
    assert kw == {"image_size": size, "principal_point_sigma": 20.0, "distortion": "none"}


def test_principal_point_and_distortion_options_reach_estimate(server, corners):
    v = corners["views"]["left13.jpg"]
    base = {
        "image_points": v["image_points"],
        "image_size": v["image_size"],
        "plane": {"kind": "grid", "cols": 6, "rows": 5, "spacing": 1},
    }
    args = (corners["object_points"], v["image_points"])
    cases = [
        ({"principal_point": "centre"}, {"principal_point": (319.5, 239.5), "alpha": "prior"}),
        ({"principal_point": "centre", "solver": "linear"}, None),
        (
            {"principal_point_sigma": 5, "distortion": "k1"},
            {"image_size": (640, 480), "principal_point_sigma": 5.0, "distortion": "k1"},
        ),
        (
            {"principal_point": "known", "cx": 322.2, "cy": 270.9, "distortion": "none"},
            {"principal_point": (322.2, 270.9), "distortion": "none", "alpha": "prior"},
        ),
    ]
    for options, kw in cases:
        status, out = solve(server, {**base, "options": options})
        assert status == 200, out
        if kw is None:  # the paper's solver: principal point alone
            lin = pc.solve_p4p(*args, principal_point=(319.5, 239.5))
            assert out["result"]["f"] == lin.f and out["conditioning"] == lin.conditioning
            continue
        e = pc.estimate(*args, **{"image_size": (640, 480), **kw})
        assert out["result"]["f"] == e.f and out["result"]["modes"] == e.modes, options
        assert out["result"]["dist"] == e.dist.tolist()
        assert out["summary"]["f"]["std"] == e.std["f"]
        np.testing.assert_allclose(
            out["reprojected"],
            pc.project_points(np.array(corners["object_points"], float), e.K, e.dist, e.R, e.t),
            atol=1e-9,
        )
    # A bad name gets the library's message.
    status, out = solve(server, {**base, "options": {"distortion": "fisheye"}})
    with pytest.raises(pc.InvalidInputError) as err:
        pc.estimate(*args, image_size=(640, 480), distortion="fisheye")
    assert status == 422 and out["error"]["message"] == str(err.value)


# --- exports ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "options",
    [
        {},
        {"sigma": 0.5, "distortion": "none", "principal_point_sigma": 5},
        {"principal_point": "known", "cx": 322.2, "cy": 270.9, "fix_alpha": True},
        {"principal_point": "centre", "distortion": "k1"},
        {"solver": "linear"},
    ],
)
def test_the_solve_input_export_round_trips_through_the_command(
    server, corners, tmp_path, capsys, options
):
    v = corners["views"]["left13.jpg"]
    req = {
        "image_points": v["image_points"],
        "image_size": v["image_size"],
        "plane": {"kind": "grid", "cols": 6, "rows": 5, "spacing": 1},
        "options": options,
    }
    _, out = solve(server, req)
    export = out["exports"]["solve_input"]
    path = tmp_path / "clicked.json"
    path.write_text(json.dumps(export))
    command = shlex.split(export["_comment"].split("the same estimate: ")[1])
    assert command[:3] == ["planecam", "solve", "FILE"]
    assert main(["solve", str(path), "--json", *command[3:]]) == 0
    cli = json.loads(capsys.readouterr().out)
    assert cli == {k: v for k, v in out["result"].items() if k != "units"}


class _Recorder(types.SimpleNamespace):
    """Stands in for bpy objects: any attribute chain, records what is set."""

    def __getattr__(self, name: str) -> Any:
        value = _Recorder()
        setattr(self, name, value)
        return value

    def __call__(self, *args: Any, **kw: Any) -> Any:
        return _Recorder(args=args)


def run_blender_script(text: str) -> tuple[Any, Any, np.ndarray, list[Any]]:
    bpy = _Recorder()
    cams: list[Any] = []
    meshes: list[Any] = []

    def new_camera(name: str) -> Any:
        cams.append(_Recorder())
        return cams[-1]

    def new_object(name: str, data: Any) -> Any:
        obj = _Recorder(data=data)
        return obj

    def new_mesh(name: str) -> Any:
        mesh = _Recorder()
        mesh.from_pydata = lambda verts, edges, faces: meshes.append(verts)
        return mesh

    bpy.data.cameras.new = new_camera
    bpy.data.objects.new = new_object
    bpy.data.meshes.new = new_mesh
    mathutils = types.ModuleType("mathutils")
    mathutils.Matrix = lambda rows: np.array(rows, dtype=float)  # type: ignore[attr-defined]
    saved = {k: sys.modules.get(k) for k in ("bpy", "mathutils")}
    sys.modules["bpy"], sys.modules["mathutils"] = bpy, mathutils  # type: ignore[assignment]
    try:
        ns: dict[str, Any] = {}
        exec(compile(text, "blender_camera.py", "exec"), ns)
    finally:
        for k, v in saved.items():
            if v is None:
                sys.modules.pop(k)
            else:
                sys.modules[k] = v
    return bpy.context.scene, cams[0], ns["cam"].matrix_world, meshes[0]


def blender_project(scene: Any, data: Any, world: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Pixels (OpenCV convention) of world points through a Blender camera, following
    BKE_camera_params_compute_viewplane (blenkernel/intern/camera.cc): ycor = yasp / xasp;
    sensor fit HORIZONTAL: viewfac = winx, pixsize = sensor_x / (lens winx) per unit depth;
    the view plane spans x in [-winx / 2, winx / 2] + shiftx viewfac and y in
    [-ycor winy / 2, ycor winy / 2] + shifty viewfac, in units of pixsize; the camera looks
    down its -z axis with y up."""
    r = scene.render
    w, h = r.resolution_x, r.resolution_y
    assert data.sensor_fit == "HORIZONTAL"
    ycor = r.pixel_aspect_y / r.pixel_aspect_x
    pixsize = data.sensor_width / (data.lens * w)
    xmin = -0.5 * w + data.shift_x * w
    ymax = 0.5 * ycor * h + data.shift_y * w
    inv = np.linalg.inv(world)
    pc_ = (np.c_[X, np.ones(len(X))] @ inv.T)[:, :3]
    px = pc_[:, 0] / -pc_[:, 2] / pixsize
    py = pc_[:, 1] / -pc_[:, 2] / pixsize
    return np.c_[px - xmin - 0.5, (ymax - py) / ycor - 0.5]


@pytest.mark.parametrize("alpha", [1.1, 0.9])
def test_the_blender_camera_reproduces_the_view(server, alpha):
    req, K, R, t = synthetic(alpha=alpha)
    req["options"] = {"principal_point": "known", "cx": 420.25, "cy": 280.5, "alpha": "free"}
    img = project(
        np.array([[900, 0, 420.25], [0, alpha * 900, 280.5], [0, 0, 1]]),
        R,
        t,
        np.array([[0, 0, 0], [2, 0, 0], [2, 1.5, 0], [0, 1.5, 0]], float),
    )
    req["image_points"] = img.tolist()
    req["units"] = "cm"
    status, out = solve(server, req)
    assert status == 200, out
    scene, data, world, verts = run_blender_script(out["exports"]["blender"])
    assert (scene.render.resolution_x, scene.render.resolution_y) == (800, 600)
    assert min(scene.render.pixel_aspect_x, scene.render.pixel_aspect_y) == 1.0
    assert world[:3, 3] @ np.array([0, 0, 1]) > 0  # the camera above the plane (z up)
    uv = blender_project(scene, data, world, np.array(verts, dtype=float))
    np.testing.assert_allclose(uv, out["reprojected"], atol=1e-6)  # the solved camera's view
    np.testing.assert_allclose(uv, img, atol=0.05)
    # Centimetres: the points are placed in metres.
    assert np.ptp(np.array(verts)[:, 0]) == pytest.approx(0.02)


def test_ui_command_refuses_a_missing_or_unsupported_photo(tmp_path, capsys):
    assert main(["ui", str(tmp_path / "none.jpg"), "--no-browser"]) == 2
    assert "no such file" in capsys.readouterr().err
    bad = tmp_path / "photo.gif"
    bad.write_bytes(b"GIF89a")
    assert main(["ui", str(bad), "--no-browser"]) == 2
    assert "JPEG and PNG" in capsys.readouterr().err


def test_ui_command_serves_until_interrupted(tmp_path):
    import subprocess
    import urllib.request

    p = subprocess.Popen(
        [sys.executable, "-m", "planecam.cli", "ui", "--no-browser", str(PHOTO)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert p.stdout is not None
        line = p.stdout.readline()
        assert line.startswith("planecam ui: serving on http://127.0.0.1:"), line
        url = line.split()[4]
        with urllib.request.urlopen(url + "api/config", timeout=10) as r:
            assert json.load(r)["photo"]["name"] == "left13.jpg"
        p.send_signal(__import__("signal").SIGINT)
        out, err = p.communicate(timeout=10)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 0, err
    assert "stopped" in out and "Traceback" not in err


def test_the_page_files_ship_in_the_package():
    from importlib import resources

    root = resources.files("planecam.ui").joinpath("static")
    names = {e.name for e in root.iterdir()}
    assert {"index.html", "app.js", "style.css"} <= names
    html = root.joinpath("index.html").read_text()
    # Offline: no file is fetched from anywhere but the server itself.
    for name in names:
        text = root.joinpath(name).read_text()
        assert "http://" not in text.replace("http://127.0.0.1", "") and "https://" not in text
    assert 'src="/static/app.js"' in html
    assert Path(api.__file__).parent.joinpath("static", "app.js").exists()


def test_a_distorted_view_is_drawn_and_measured_through_the_lens(server):
    cv2 = pytest.importorskip("cv2")
    f, pp, dist = 450.0, (412.0, 296.0), np.array([-0.15, 0.0, 0.0, 0.0, 0.0])
    K = np.array([[f, 0, pp[0]], [0, f, pp[1]], [0, 0, 1]])
    R = rodrigues([0.5, -0.35, 0.1])
    t = np.array([-3.0, -2.0, 4.2])  # the points reach 76 % of f from the principal point
    obj = np.array([[i, j] for j in range(5) for i in range(7)], float)
    img = pc.project_points(obj, K, dist, R, t)
    req = {
        "image_points": img.tolist(),
        "image_size": [800, 600],
        "plane": {"kind": "grid", "cols": 7, "rows": 5, "spacing": 1},
        "options": {"principal_point": "known", "cx": pp[0], "cy": pp[1], "distortion": "k1"},
    }
    status, out = solve(server, req)
    assert status == 200, out
    r = out["result"]
    assert r["modes"]["k1"] != "fixed", out["warnings"]
    assert r["f"] == pytest.approx(f, rel=1e-6) and r["dist"][0] == pytest.approx(-0.15, abs=1e-6)
    np.testing.assert_allclose(out["reprojected"], img, atol=1e-6)  # through the lens
    # The field of view between the undistorted rays of the image edges (OpenCV's undistortion).
    edges = np.array([[[-0.5, pp[1]]], [[799.5, pp[1]]]])
    n = cv2.undistortPoints(edges, K, dist, criteria=(3, 100, 1e-12)).reshape(2, 2)
    rays = np.c_[n, np.ones(2)]
    rays /= np.linalg.norm(rays, axis=1, keepdims=True)
    fov = math.degrees(math.acos(rays[0] @ rays[1]))
    assert out["summary"]["fov_horizontal"]["value"] == pytest.approx(fov, rel=1e-6)
    assert fov > math.degrees(math.atan(412.5 / f) + math.atan(387.5 / f)) + 1  # barrel: wider
    # The image corners lie beyond the largest radius this k1 reaches: no diagonal, no error.
    assert out["summary"]["fov_diagonal"] == {"value": None, "std": None}
    assert any("Blender's camera has no lens distortion" in w for w in out["warnings"])
    assert "is not reproduced" in out["exports"]["blender"]


def test_the_std_the_page_shows_covers_the_truth():
    # The page's derived quantities (field of view, camera position, distance, height, tilt)
    # carry std propagated from the estimate's covariance (api.propagate_std): over 300 noisy
    # views of a board by cameras whose principal point and k1 are drawn from the library's
    # priors, with only the image size given (the page's default), each holds the true value
    # within 2 std in about 95 % of the draws.
    rng = np.random.default_rng(11)
    size = (640, 480)
    sigma_pp = pc.PRINCIPAL_POINT_SIGMA_FRACTION * math.hypot(*size)
    board = np.stack(np.meshgrid(np.arange(9.0), np.arange(7.0)), -1).reshape(-1, 2) * 0.03
    board -= board.mean(axis=0)
    names = ("fov_horizontal", "fov_diagonal", "x", "y", "z", "distance", "height", "tilt")
    hits = {k: 0 for k in names}
    valid = {k: 0 for k in names}
    draws = 300
    for _ in range(draws):
        f = rng.uniform(600, 1000)
        pp = (319.5 + rng.normal(0, sigma_pp), 239.5 + rng.normal(0, sigma_pp))
        dist = np.array([rng.normal(0, pc.DISTORTION_SIGMA[0]), 0, 0, 0, 0])
        K = np.array([[f, 0, pp[0]], [0, f, pp[1]], [0, 0, 1]])
        R = rodrigues(np.r_[rng.uniform(-0.6, 0.6, 2), rng.uniform(-np.pi, np.pi)])
        t = np.r_[rng.uniform(-0.03, 0.03, 2), rng.uniform(0.35, 0.5)]
        img = pc.project_points(board, K, dist, R, t) + rng.normal(0, 0.5, (len(board), 2))
        truth = api.Camera(f, 1.0, pp, R, t, size, dist).quantities()
        e = pc.estimate(board, img, image_size=size)
        cam = api.Camera(e.f, e.alpha, e.principal_point, e.R, e.t, size, e.dist)
        values, std = cam.quantities(), api.propagate_std(cam, e.std, e.covariance)
        for k in names:
            s = std[k]
            # A field of view reaching beyond where the estimated lens model is one-to-one
            # is NaN (the page shows none), and so is its std.
            if not math.isfinite(values[k]):
                assert s is None or not math.isfinite(s), k
                continue
            assert s is not None and s > 0, k
            valid[k] += 1
            hits[k] += abs(values[k] - truth[k]) <= 2 * s
    assert all(v >= 0.9 * draws for v in valid.values()), valid
    coverage = {k: hits[k] / valid[k] for k in names}
    assert all(0.9 <= c <= 0.99 for c in coverage.values()), coverage


def test_square_pixels_by_default_and_a_wrong_rectangle_is_flagged(server):
    """The page's default is the square-pixel prior, whatever the principal point; a rectangle
    entered with the wrong width x height leaves residuals far above the click precision, and
    the page says so."""
    req, K, R, t = synthetic(alpha=1.0)
    req["options"] = {"principal_point": "known", "cx": 399.5, "cy": 299.5, "sigma": 0.5}
    status, out = solve(server, req)
    assert status == 200, out
    assert out["result"]["modes"]["alpha"] == "prior"
    assert out["result"]["f"] == pytest.approx(900, rel=1e-3)  # the broad prior on f
    assert not any("width x height" in w for w in out["warnings"]), out["warnings"]
    req["plane"] = {"kind": "rectangle", "width": 2, "height": 1.0}  # the true one is 2 x 1.5
    status, out = solve(server, req)
    assert status == 200, out
    assert any("width x height" in w for w in out["warnings"]), out["warnings"]
    assert np.sqrt(np.mean(np.square(out["residuals"]))) > 3 * 0.5
    req["options"]["alpha"] = "bogus"
    status, out = solve(server, req)
    assert status == 422 and out["error"]["argument"] == "alpha"
