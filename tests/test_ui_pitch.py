"""`planecam ui`'s pitch mode over HTTP: POST /api/pitch (clicks on template elements in, the
camera, the template drawn back and the per-element residuals out), /api/pitch/template and
/api/pitch/annotation, on the shipped broadcast frame's true camera (examples/broadcast)."""

from __future__ import annotations

import http.client
import json
import math
from collections.abc import Iterator
from typing import Any

import numpy as np
import planecam as pc
import pytest
from conftest import EXAMPLES
from planecam.broadcast import pitch_observations
from planecam.pitch import (
    PitchCamera,
    Template,
    pan_tilt_roll,
    read_soccernet_annotation,
    read_soccernet_camera,
    soccer_pitch,
    soccernet_camera,
    tennis_court,
)
from planecam.ui.server import UIServer, start

TRUTH = json.loads((EXAMPLES / "broadcast" / "truth.json").read_text())
SIZE = (1280, 720)


@pytest.fixture(scope="module")
def server() -> Iterator[UIServer]:
    srv = start(photo=EXAMPLES / "broadcast" / "frame.jpg")
    yield srv
    srv.shutdown()
    srv.server_close()


def post(srv: UIServer, path: str, body: Any) -> tuple[int, dict[str, Any]]:
    conn = http.client.HTTPConnection("127.0.0.1", srv.server_address[1], timeout=20)
    conn.request(
        "POST", path, body=json.dumps(body).encode(), headers={"Content-Type": "application/json"}
    )
    r = conn.getresponse()
    status, ctype, raw = r.status, r.getheader("Content-Type") or "", r.read()
    conn.close()
    assert ctype.startswith("application/json") and b"Traceback" not in raw
    return status, json.loads(raw)


def camera() -> PitchCamera:
    return PitchCamera(
        np.array(TRUTH["K"]),
        np.array(TRUTH["R"]),
        np.array(TRUTH["t"]),
        np.array(TRUTH["dist"]),
        SIZE,
    )


def clicks(noise: float = 0.0, seed: int = 1) -> list[dict[str, Any]]:
    """What an annotator clicks on the frame: each visible line's visible ends and 3 points
    between them, 9 points along each visible circle (the library's simulator, true camera)."""
    obs = pitch_observations(camera(), soccer_pitch(), np.random.default_rng(seed), noise=noise)
    out = [{"name": n, "points": px.tolist()} for n, _, px in obs.lines]
    return out + [{"name": c[0], "points": c[3].tolist()} for c in obs.circles]


def request(elements: list[dict[str, Any]], **options: Any) -> dict[str, Any]:
    return {
        "template": "soccer",
        "image_size": list(SIZE),
        "elements": elements,
        "options": options,
        "photo": "frame.jpg",
    }


def library_estimate(elements: list[dict[str, Any]], **kw: Any) -> pc.Estimate:
    """pc.estimate on the same clicks, straight from the template."""
    t = soccer_pitch()
    lines, circles = [], []
    for el in elements:
        if el["name"] in t.segments:
            seg = t.segments[el["name"]]
            lines.append((seg if seg[:, 2].any() else seg[:, :2], np.array(el["points"])))
        else:
            arc = t.arcs[el["name"]]
            circles.append((arc.centre[:2], arc.radius, np.array(el["points"])))
    return pc.estimate(image_size=SIZE, lines=lines, circles=circles, **kw)


def test_noise_free_clicks_recover_the_true_camera(server):
    els = clicks()
    assert len(els) >= 10  # lines on the plane, goal posts and crossbar, two circles
    # The principal point known and square pixels: nothing but the clicks decides (the
    # defaults' priors would pull a noise-free fit off the truth by their weight).
    cx, cy = TRUTH["principal_point"]
    # A small click precision: k1's prior weighs nothing beside the clicks.
    opts = {"sigma": 0.01, "principal_point": "known", "cx": cx, "cy": cy, "alpha": "fixed"}
    status, a = post(server, "/api/pitch", request(els, **opts, distortion="k1"))
    assert status == 200 and a["ok"], a
    q = a["summary"]
    assert abs(q["f"]["value"] - TRUTH["f"]) < 1e-7 * TRUTH["f"]
    assert a["result"]["dist"][0] == pytest.approx(TRUTH["dist"][0], abs=1e-6)
    centre = [q[k]["value"] for k in ("x", "y", "z")]
    np.testing.assert_allclose(centre, TRUTH["centre"], atol=1e-5)
    assert abs(q["height"]["value"] - TRUTH["height"]) < 1e-5
    pan, tilt, roll = (math.degrees(v) for v in pan_tilt_roll(np.array(TRUTH["R"])))
    assert abs(q["pan"]["value"] - pan) < 1e-3 and abs(q["tilt"]["value"] - tilt) < 1e-3
    assert abs(q["roll"]["value"] - roll) < 1e-3
    assert q["f35"]["value"] == pytest.approx(
        q["f"]["value"] * math.hypot(36, 24) / math.hypot(*SIZE)
    )
    # Every clicked element, by name, with the library's residual (zero here), none marked.
    got = {r["name"]: r for r in a["element_residuals"]}
    assert set(got) == {el["name"] for el in els}
    assert all(r["rms"] < 1e-3 and not r["flagged"] for r in got.values())
    assert got["Circle central"]["kind"] == "circle" and got["Circle central"]["count"] == 9


def test_the_page_shows_the_library_estimate_of_the_same_clicks(server):
    els = clicks(noise=0.7, seed=3)
    status, a = post(server, "/api/pitch", request(els, sigma=0.7))
    assert status == 200, a
    e = library_estimate(els, sigma=0.7)
    assert a["summary"]["f"]["value"] == pytest.approx(e.f, rel=1e-9)
    assert a["summary"]["f"]["std"] == pytest.approx(e.std["f"], rel=1e-9)
    centre = -e.R.T @ e.t
    np.testing.assert_allclose([a["summary"][k]["value"] for k in "xyz"], centre, rtol=1e-9)
    assert a["result"]["f"] == pytest.approx(e.f, rel=1e-9) and a["result"]["units"] == "m"
    assert a["result"]["elements"]["Side line top"] == next(
        el["points"] for el in els if el["name"] == "Side line top"
    )
    rms = {r["name"]: r["rms"] for r in a["element_residuals"]}
    lib = e.element_residuals
    assert sorted(rms.values()) == pytest.approx(sorted(float(r["rms"]) for r in lib), rel=1e-12)
    # And the truth lies within the std (3 sigma) of what the page shows.
    for k, truth in (("f", TRUTH["f"]), ("height", TRUTH["height"])):
        v = a["summary"][k]
        assert abs(v["value"] - truth) < 3 * v["std"], (k, v, truth)


def test_the_whole_template_is_drawn_back_through_the_lens(server):
    status, a = post(server, "/api/pitch", request(clicks(), sigma=0.5))
    assert status == 200
    t = soccer_pitch()
    drawn = {d["name"]: d for d in a["drawing"]}
    assert set(drawn) == set(t.segments) | set(t.arcs) | set(t.keypoints)
    r = a["result"]
    cam = PitchCamera(
        np.array(r["K"]), np.array(r["R"]), np.array(r["t"]), np.array(r["dist"]), SIZE
    )
    assert r["dist"][0] != 0
    # A line of the pitch drawn where the solved camera sees it (the distortion bends it):
    # each vertex is the projection of a point of the segment.
    seg = t.segments["Big rect. right main"]
    pts = seg[0] + np.linspace(0, 1, 48)[:, None] * (seg[1] - seg[0])
    expected = pc.project_points(pts, cam.K, cam.dist, cam.R, cam.t)
    (poly,) = drawn["Big rect. right main"]["polylines"]
    np.testing.assert_allclose(poly, expected[: len(poly)], atol=1e-3)
    assert abs(np.polyfit(expected[:, 0], expected[:, 1], 2)[0]) > 1e-6  # bent
    # A keypoint in view, at its projection; elements behind the camera side are not drawn
    # where they would fold back.
    kp = drawn["R_PENALTY_MARK"]["point"]
    ref = pc.project_points(t.keypoints["R_PENALTY_MARK"][None], cam.K, cam.dist, cam.R, cam.t)
    np.testing.assert_allclose(kp, ref[0], atol=1e-3)
    assert drawn["Goal right crossbar"]["kind"] == "line"
    assert drawn["Goal right crossbar"]["polylines"], "the goal in view is drawn"
    assert drawn["Circle central"]["kind"] == "circle"


def test_an_element_picked_wrong_is_marked(server):
    els = clicks(noise=0.3, seed=5)
    # The penalty area's and the goal area's near sides swapped, as a hurried annotator does:
    # no camera fits, and the two are the worst of the marked elements.
    swap = {"Big rect. right bottom": "Small rect. right bottom"}
    swap |= {v: k for k, v in swap.items()}
    for el in els:
        el["name"] = swap.get(el["name"], el["name"])
    status, a = post(server, "/api/pitch", request(els, sigma=0.5))
    assert status == 200, a
    worst = sorted(a["element_residuals"], key=lambda r: -r["rms"])
    assert {r["name"] for r in worst[:2]} == set(swap)
    assert all(r["flagged"] for r in worst[:2]) and worst[1]["rms"] > 10 * 0.5
    marked = next(w for w in a["warnings"] if "3 times the click precision (0.5 px)" in w)
    assert all(name in marked for name in swap)
    good = clicks(noise=0.3, seed=5)
    status, b = post(server, "/api/pitch", request(good, sigma=0.5))
    assert [r for r in b["element_residuals"] if r["flagged"]] == []
    assert not any("click precision" in w for w in b["warnings"])


def test_keypoints_on_and_off_the_plane(server):
    t = soccer_pitch()
    cam = camera()
    plane = [k for k, v in t.keypoints.items() if v[2] == 0 and k.startswith("R_")]
    off = [k for k, v in t.keypoints.items() if v[2] != 0 and k.startswith("R_")]
    pts = np.array([t.keypoints[k] for k in plane + off])
    px = pc.project_points(pts, cam.K, cam.dist, cam.R, cam.t)
    w, h = SIZE
    inside = (px[:, 0] >= 0) & (px[:, 0] <= w - 1) & (px[:, 1] >= 0) & (px[:, 1] <= h - 1)
    names = [k for k, ok in zip(plane + off, inside) if ok]
    assert sum(k in off for k in names) >= 1 and sum(k in plane for k in names) >= 4
    els = [{"name": k, "points": [p.tolist()]} for k, p in zip(plane + off, px) if k in names]
    status, a = post(server, "/api/pitch", request(els, sigma=0.5, distortion="none"))
    assert status == 200, a
    res = {r["name"]: r for r in a["element_residuals"]}
    assert set(res) == set(names) and all(r["kind"] == "keypoint" for r in res.values())
    assert a["exports"]["annotation"][names[0]] == [
        {"x": px[0, 0] / (w - 1), "y": px[0, 1] / (h - 1)}
    ]


def test_the_annotation_export_reads_back_as_the_same_clicks(server):
    els = clicks(noise=0.5, seed=7)
    els.append(
        {"name": "R_PENALTY_MARK", "points": [[905.25, 318.5]]}
    )  # a keypoint too: a list of its one point
    status, a = post(server, "/api/pitch", request(els))
    assert status == 200, a
    ann = a["exports"]["annotation"]
    assert set(ann) == {el["name"] for el in els}
    obs = read_soccernet_annotation(ann, SIZE)
    back = {n: px for n, _, px in obs.lines} | {c[0]: c[3] for c in obs.circles}
    back |= {n: px[None] for n, _, px in obs.keypoints}
    for el in els:
        np.testing.assert_allclose(back[el["name"]], el["points"], rtol=0, atol=1e-9)
    # The page loads it back for the open photo: the same elements as clicks.
    status, loaded = post(
        server,
        "/api/pitch/annotation",
        {"annotation": {**ann, "Line unknown": [], "Spectators": [{"x": 0.1, "y": 0.2}]}}
        | {"image_size": list(SIZE), "template": "soccer"},
    )
    assert status == 200, loaded
    assert loaded["skipped"] == ["Spectators"]
    got = {el["name"]: el["points"] for el in loaded["elements"]}
    assert set(got) == set(back)
    for el in els:
        np.testing.assert_allclose(got[el["name"]], el["points"], atol=1e-9)


def test_the_camera_exports(server):
    els = clicks(noise=0.5, seed=9)
    status, a = post(server, "/api/pitch", request(els))
    assert status == 200
    e = library_estimate(els)
    expected = soccernet_camera(e.K, e.R, e.t, e.dist, SIZE)
    assert set(a["exports"]["soccernet_camera"]) == set(expected)
    for k, v in expected.items():
        np.testing.assert_allclose(a["exports"]["soccernet_camera"][k], v, rtol=1e-9, atol=1e-12)
    K, R, t, dist = read_soccernet_camera(a["exports"]["soccernet_camera"], SIZE)
    np.testing.assert_allclose(K, e.K, rtol=1e-9)
    np.testing.assert_allclose(R, e.R, atol=1e-12)
    np.testing.assert_allclose(t, e.t, rtol=1e-9)
    np.testing.assert_allclose(dist[:5], e.dist, atol=1e-15)
    script = a["exports"]["blender"]
    compile(script, "frame_blender_camera.py", "exec")
    assert "data.lens" in script and "'frame.jpg'" in script


def test_the_template_endpoint(server):
    status, a = post(server, "/api/pitch/template", {"template": "soccer"})
    assert status == 200 and a["template"] == soccer_pitch().to_dict()
    assert a["kinds"]["Middle line"] == "line" and a["kinds"]["Circle central"] == "circle"
    assert a["kinds"]["CENTER_MARK"] == "keypoint"
    mine = {"name": "five", "segments": {"Half": [[0, -10], [0, 10]]}, "arcs": {}}
    status, b = post(server, "/api/pitch/template", {"template": mine})
    assert status == 200 and Template.from_dict(b["template"]).to_dict() == b["template"]
    assert b["template"]["segments"]["Half"] == [[0.0, -10.0, 0.0], [0.0, 10.0, 0.0]]
    status, c = post(server, "/api/pitch/template", {"template": "tennis"})
    assert c["template"] == tennis_court().to_dict()


def test_a_user_template_solves(server):
    t = tennis_court()
    data = t.to_dict()
    # A camera behind the court's baseline side, 10 m up, looking at its centre.
    from planecam.broadcast import rotation_from_pan_tilt_roll

    R = rotation_from_pan_tilt_roll(0.0, 65.0, 0.0)
    tt = -R @ np.array([0.0, 22.0, -10.0])
    K = np.array([[1500.0, 0, 640], [0, 1500.0, 360], [0, 0, 1]])
    els = []
    for name, seg in t.segments.items():
        if seg[:, 2].any():
            continue
        pts = seg[0] + np.array([[0.2], [0.8]]) * (seg[1] - seg[0])
        px = pc.project_points(pts, K, None, R, tt)
        if np.all((px >= 0) & (px < [1280, 720])):
            els.append({"name": name, "points": px.tolist()})
    assert len(els) >= 6
    opts = {"principal_point": "known", "cx": 640, "cy": 360, "alpha": "fixed"}
    req = request(els, distortion="none", sigma=0.01, **opts) | {"template": data}
    status, a = post(server, "/api/pitch", req)
    assert status == 200, a
    assert a["summary"]["f"]["value"] == pytest.approx(1500.0, rel=1e-9)
    np.testing.assert_allclose([a["summary"][k]["value"] for k in "xyz"], [0, 22, -10], atol=1e-6)
    assert a["result"]["template"] == t.name


@pytest.mark.parametrize(
    ("change", "argument", "words"),
    [
        (lambda r: r["elements"].append({"name": "Goal line", "points": [[1, 2], [3, 4]]}),
         "Goal line", ["'Goal line'", "not in the template"]),
        (lambda r: r["elements"].append({"name": "Middle line", "points": [[10, 20]]}),
         "Middle line", ["line 'Middle line' has 1 click", "at least 2"]),
        (lambda r: r["elements"].append({"name": "Circle left", "points": [[1, 2], [3, 4]]}),
         "Circle left", ["circle 'Circle left' has 2 clicks", "at least 3"]),
        (lambda r: r["elements"].append({"name": "CENTER_MARK", "points": [[1, 2], [3, 4]]}),
         "CENTER_MARK", ["keypoint 'CENTER_MARK' has 2 clicks", "exactly 1"]),
        (lambda r: r["elements"].append(dict(r["elements"][0])),
         "Side line top", ["'Side line top' is given twice"]),
        (lambda r: r["elements"][0].update(points=[[1, 2], [3, "x"]]),
         "Side line top", ["element 'Side line top'[1][1] must be a number"]),
        (lambda r: r["elements"].clear(), "elements", ["pick an element on the diagram"]),
        (lambda r: r.update(template="rugby"), "template", ["soccer, basketball, tennis"]),
        (lambda r: r.update(template={"segments": {"a": [[0, 0], [0, 0]]}}), "template",
         ["the template file", "zero length"]),
        (lambda r: r.update(image_size=[1280.5, 720]), "image_size", ["whole pixels"]),
        (lambda r: r["options"].update(solver="linear"), "solver", ["maximum-likelihood"]),
        (lambda r: r["options"].update(alpha="square"), "alpha", ["alpha"]),
    ],
)  # fmt: skip
def test_bad_requests_are_typed_errors_naming_the_element(server, change, argument, words):
    req = request(clicks(noise=0.5))
    change(req)
    status, a = post(server, "/api/pitch", req)
    assert status == 422 and a["ok"] is False, a
    assert a["error"]["type"] == "InvalidInputError"
    assert a["error"]["argument"] == argument, a
    for w in words:
        assert w in a["error"]["message"], a["error"]["message"]


def test_too_few_elements_get_the_library_message(server):
    els = [el for el in clicks() if el["name"] in ("Side line top", "Big rect. right main")]
    status, a = post(server, "/api/pitch", request(els))
    assert status == 422
    with pytest.raises(pc.InvalidInputError) as e:
        library_estimate(els)
    assert a["error"]["message"] == str(e.value) and "add 2 more" in str(e.value)
    # Four lines, all parallel on the pitch: the library's degeneracy, not a crash.
    par = [
        el for el in clicks() if el["name"].endswith(("top", "bottom")) and "Goal" not in el["name"]
    ]
    status, b = post(server, "/api/pitch", request(par[:4]))
    assert status == 422 and b["error"]["type"] == "DegenerateError", b


def test_bad_annotations_are_typed_errors(server):
    base = {"image_size": list(SIZE), "template": "soccer"}
    status, a = post(server, "/api/pitch/annotation", base | {"annotation": [1, 2]})
    assert status == 422 and a["error"]["argument"] == "annotation"
    bad = {"Middle line": [{"x": 0.5, "y": 0.2}]}
    status, a = post(server, "/api/pitch/annotation", base | {"annotation": bad})
    assert status == 422 and a["error"]["argument"] == "Middle line"
    assert "at least 2" in a["error"]["message"]
    far = {"Middle line": [{"x": 0.5, "y": 0.2}, {"x": 7.0, "y": 0.3}]}
    status, a = post(server, "/api/pitch/annotation", base | {"annotation": far})
    assert status == 422 and "normalised" in a["error"]["message"]
