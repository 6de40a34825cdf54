"""End to end: the pitch mode of `planecam ui` in a real browser (Playwright driving Debian's
Chromium, headless), on the shipped broadcast frame (examples/broadcast, its camera known).

Picks elements on the template's diagram and clicks the ends of the visible lines and points
of the visible circles at their true pixels (plus 0.5 px of noise), then checks the f and the
camera position the page shows against `planecam.estimate` on the same clicks and against the
truth within the std; the keyboard (next element, undo, delete), the exports (SoccerNet camera
and annotation, result JSON, Blender) and loading the annotation back. The screenshot goes to
test-artifacts/ui-pitch.png (or $PLANECAM_ARTIFACTS), and to docs/ui-pitch.png with
PLANECAM_DOCS_SCREENSHOT=1.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import planecam as pc
import pytest
from conftest import EXAMPLES, NO_CHROMIUM, chromium
from planecam.broadcast import pitch_observations
from planecam.pitch import PitchCamera, read_soccernet_annotation, soccer_pitch, soccernet_camera

ROOT = Path(__file__).parent.parent
FRAME = EXAMPLES / "broadcast" / "frame.jpg"
TRUTH = json.loads((EXAMPLES / "broadcast" / "truth.json").read_text())
SIZE = (1280, 720)
NOISE = 0.5


sync_api = pytest.importorskip(
    "playwright.sync_api", reason="playwright is not installed (pip install '.[dev]')"
)
CHROMIUM = chromium()
pytestmark = pytest.mark.skipif(
    CHROMIUM is None,
    reason=NO_CHROMIUM,
)


@pytest.fixture(scope="module")
def page() -> Iterator[Any]:
    from planecam.ui import start

    server = start(photo=FRAME)
    errors: list[str] = []
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True)
        pg = browser.new_page(viewport={"width": 1500, "height": 900}, accept_downloads=True)
        pg.on("pageerror", lambda e: errors.append(str(e)))
        pg.goto(server.url)
        pg.wait_for_function("document.getElementById('photo-info').textContent.includes('1280')")
        pg.fill("#sigma", str(NOISE))  # the click precision, px
        pg.select_option("#plane-kind", "pitch")
        pg.wait_for_selector("#pitch-diagram g.el[data-name='Middle line']", state="attached")
        yield pg
        browser.close()
    server.shutdown()
    server.server_close()
    assert errors == [], errors


def _click(pg: Any, u: float, v: float) -> None:
    box = pg.locator("#canvas").bounding_box()
    s = box["width"] / SIZE[0]  # the fitted photo: pixel (u, v) covers [u - 0.5, u + 0.5)
    pg.mouse.click(box["x"] + (u + 0.5) * s, box["y"] + (v + 0.5) * s)


def _pick(pg: Any, name: str) -> None:
    pg.locator(f'#pitch-diagram g.el[data-name="{name}"]').dispatch_event("click")
    assert pg.locator("#pitch-current").get_attribute("data-name") == name


def _held(pg: Any) -> dict[str, np.ndarray]:
    """The clicks the page holds, per element, to full precision."""
    rows = pg.evaluate(
        "[...document.querySelectorAll('#points tbody tr')]"
        ".map(r => [r.dataset.el, +r.dataset.u, +r.dataset.v])"
    )
    out: dict[str, list[list[float]]] = {}
    for name, u, v in rows:
        out.setdefault(name, []).append([u, v])
    return {k: np.array(v) for k, v in out.items()}


def _solved(pg: Any) -> str:
    pg.wait_for_function("['ok', 'error', 'none'].includes(document.body.dataset.solved)")
    return str(pg.evaluate("document.body.dataset.solved"))


def _value(pg: Any, row: str) -> tuple[float, float | None]:
    text = pg.locator(f"#res-{row}").inner_text()
    m = re.fullmatch(r"[^\t]+\t(-?[0-9.]+)\s*(?:px|m|°)?\s*(?:\t± ([0-9.e-]+))?\s*", text)
    assert m, text
    return float(m.group(1)), float(m.group(2)) if m.group(2) else None


def _artifacts() -> Path:
    out = Path(os.environ.get("PLANECAM_ARTIFACTS", ROOT / "test-artifacts"))
    out.mkdir(parents=True, exist_ok=True)
    return out


def _estimate(held: dict[str, np.ndarray]) -> pc.Estimate:
    t = soccer_pitch()
    lines = [
        (t.segments[n] if t.segments[n][:, 2].any() else t.segments[n][:, :2], px)
        for n, px in held.items()
        if n in t.segments
    ]
    circles = [
        (t.arcs[n].centre[:2], t.arcs[n].radius, px) for n, px in held.items() if n in t.arcs
    ]
    return pc.estimate(image_size=SIZE, lines=lines, circles=circles, sigma=NOISE)


def _targets() -> tuple[list[tuple[str, np.ndarray]], list[tuple[str, np.ndarray]]]:
    """The visible lines' ends (an interior point instead where an end is within 25 px of an
    earlier click, which the page would drag) and points along the visible circles, at the true
    camera's pixels with Gaussian noise of NOISE px."""
    cam = PitchCamera(
        np.array(TRUTH["K"]),
        np.array(TRUTH["R"]),
        np.array(TRUTH["t"]),
        np.array(TRUTH["dist"]),
        SIZE,
    )
    obs = pitch_observations(cam, soccer_pitch(), np.random.default_rng(20), noise=NOISE)
    taken: list[np.ndarray] = []

    def take(points: np.ndarray, most: int) -> np.ndarray:
        pick = []
        for p in points:
            inside = 0 <= p[0] <= SIZE[0] - 1 and 0 <= p[1] <= SIZE[1] - 1
            if inside and all(np.hypot(*(p - q)) > 25 for q in taken) and len(pick) < most:
                pick.append(p)
                taken.append(p)
        return np.array(pick)

    lines = []
    for name, seg, px in obs.lines:
        if seg.shape == (2, 3):
            continue  # the goal: its posts are short; the plane's lines are enough here
        lines.append((name, take(px, 2)))  # the ends first, as simulated
    circles = [(name, take(px, 4)) for name, _, _, px in obs.circles]
    return lines, circles


def test_clicking_lines_and_circles_gives_the_estimate_and_the_truth(page):
    pg = page
    lines, circles = _targets()
    assert len(lines) >= 4 and all(len(px) == 2 for _, px in lines)
    for name, px in lines:
        _pick(pg, name)
        for u, v in px:
            _click(pg, u, v)
    assert _solved(pg) == "ok"
    for name, px in circles:
        _pick(pg, name)
        for u, v in px:
            _click(pg, u, v)
    assert _solved(pg) == "ok"
    held = _held(pg)
    for name, px in lines + circles:
        np.testing.assert_allclose(held[name], px, atol=1e-3)  # float32 event coordinates
    e = _estimate(held)
    f, f_std = _value(pg, "f")
    assert abs(f - e.f) < 0.01, (f, e.f)
    assert f_std == float(f"{e.std['f']:.2g}")
    centre = -e.R.T @ e.t
    for k, c in zip("xyz", centre):
        v, std = _value(pg, k)
        assert abs(v - c) < 1e-3, (k, v, c)
        assert std is not None and abs(v - TRUTH["centre"]["xyz".index(k)]) < 3 * std, (k, v)
    assert abs(f - TRUTH["f"]) < 3 * f_std, (f, f_std, TRUTH["f"])
    height, h_std = _value(pg, "height")
    assert abs(height + centre[2]) < 1e-3 and abs(height - TRUTH["height"]) < 3 * (h_std or 0)
    assert "height above the field" in pg.locator("#res-height").inner_text()
    for row in ("f35", "fov-h", "fov-v", "tilt", "pan", "roll"):
        assert pg.locator(f"#res-{row}").count() == 1
    # Every clicked element's residual, none marked; the template is drawn back.
    names = pg.evaluate(
        "[...document.querySelectorAll('#pitch-residuals tbody tr')].map(r => r.dataset.name)"
    )
    assert sorted(names) == sorted(held)
    assert pg.locator("#pitch-residuals tr.flagged").count() == 0
    assert pg.locator("#pitch-diagram g.el.flagged").count() == 0
    drawn = pg.evaluate("document.body.dataset.solved")
    assert drawn == "ok"
    pg.mouse.move(0, 0)  # no loupe in the picture
    pg.screenshot(path=str(_artifacts() / "ui-pitch.png"))
    if os.environ.get("PLANECAM_DOCS_SCREENSHOT") == "1":
        _docs_screenshot(pg, ROOT / "docs" / "ui-pitch.png")


def _docs_screenshot(pg: Any, path: Path) -> None:
    """The page tall enough to show the diagram, the residuals and the results, in 256
    colours when Pillow is there (a third of the size)."""
    size = pg.viewport_size
    pg.set_viewport_size({"width": 1500, "height": 1500})
    pg.wait_for_timeout(300)
    pg.evaluate("document.querySelector('#points-box').style.maxHeight = '120px'")
    shot = pg.screenshot()
    pg.evaluate("document.querySelector('#points-box').style.maxHeight = ''")
    pg.set_viewport_size(size)
    try:
        import io

        from PIL import Image
    except ImportError:
        path.write_bytes(shot)
        return
    Image.open(io.BytesIO(shot)).convert("RGB").quantize(256).save(path, optimize=True)


def test_the_exports_and_loading_the_annotation_back(page):
    pg = page
    held = _held(pg)
    e = _estimate(held)
    with pg.expect_download() as dl:
        pg.click("#export-sn-camera")
    assert dl.value.suggested_filename == "frame.soccernet_camera.json"
    cam = json.loads(Path(dl.value.path()).read_text())
    expected = soccernet_camera(e.K, e.R, e.t, e.dist, SIZE)
    for k, v in expected.items():
        np.testing.assert_allclose(cam[k], v, rtol=1e-6, atol=1e-9)
    with pg.expect_download() as dl:
        pg.click("#export-sn-annotation")
    annotation = Path(dl.value.path()).read_text()
    obs = read_soccernet_annotation(json.loads(annotation), SIZE)
    back = {n: px for n, _, px in obs.lines} | {c[0]: c[3] for c in obs.circles}
    assert set(back) == set(held)
    for name, px in held.items():
        np.testing.assert_allclose(back[name], px, atol=1e-9)
    with pg.expect_download() as dl:
        pg.click("#export-result")
    result = json.loads(Path(dl.value.path()).read_text())
    assert abs(result["f"] - e.f) < 1e-6 * e.f and result["template"] == "soccer 105 x 68 m"
    with pg.expect_download() as dl:
        pg.click("#export-blender")
    compile(Path(dl.value.path()).read_text(), "frame_blender_camera.py", "exec")
    # Cleared, then the annotation loaded for the open photo: the same clicks, the same camera.
    f_before = _value(pg, "f")[0]
    pg.click("#clear")
    assert _solved(pg) == "none" and pg.locator("#points tbody tr").count() == 0
    path = Path(dl.value.path()).with_name("frame.json")
    path.write_text(annotation)
    pg.set_input_files("#pitch-annotation", str(path))
    pg.wait_for_function(
        f"document.querySelectorAll('#points tbody tr').length === {sum(map(len, held.values()))}"
    )
    assert _solved(pg) == "ok"
    again = _held(pg)
    for name, px in held.items():
        np.testing.assert_allclose(again[name], px, atol=1e-9)
    assert _value(pg, "f")[0] == f_before


def test_the_keyboard_next_element_undo_and_delete(page):
    pg = page
    n = pg.locator("#points tbody tr").count()
    _pick(pg, "Middle line")
    pg.locator("#canvas").focus()
    pg.keyboard.press("n")
    order = pg.evaluate(
        "[...document.querySelectorAll('#pitch-diagram g.el')].map(g => g.dataset.name)"
    )
    following = order[order.index("Middle line") + 1]
    assert pg.locator("#pitch-current").get_attribute("data-name") == following
    pg.keyboard.press("Shift+N")
    assert pg.locator("#pitch-current").get_attribute("data-name") == "Middle line"
    # One click of the middle line (out of view: a click far off its image) is incomplete:
    # it is not sent, the camera stays solved; then it is undone.
    _click(pg, 640, 650)
    assert pg.locator("#points tbody tr").count() == n + 1
    assert _solved(pg) == "ok"
    pg.keyboard.press("Control+z")
    assert pg.locator("#points tbody tr").count() == n
    # Delete the selected click: the last line's second end.
    _click(pg, 640, 650)
    pg.keyboard.press("Delete")
    assert pg.locator("#points tbody tr").count() == n
    # A wrong click on a line: that element is marked, on the diagram and in the table.
    _pick(pg, "Side line bottom")
    _click(pg, 300, 560)
    assert _solved(pg) == "ok"
    pg.wait_for_function(
        "document.querySelector('#pitch-diagram g.el.flagged[data-name=\"Side line bottom\"]')"
    )
    assert pg.locator('#pitch-residuals tr.flagged[data-name="Side line bottom"]').count() == 1
    assert "Side line bottom" in pg.locator("#warnings").inner_text()
    pg.keyboard.press("Control+z")
    assert _solved(pg) == "ok"
    assert pg.locator("#pitch-residuals tr.flagged").count() == 0


def test_the_other_modes_keep_their_own_clicks(page):
    pg = page
    n = pg.locator("#points tbody tr").count()
    assert n > 0
    pg.select_option("#plane-kind", "rectangle")
    assert pg.locator("#points tbody tr").count() == 0
    assert pg.locator("#pitch-diagram").is_hidden() and pg.locator("#export-input").is_visible()
    _click(pg, 100, 100)
    assert pg.locator("#points tbody tr").count() == 1
    assert "1 of at least 4 points placed" in pg.locator("#method").inner_text()
    pg.select_option("#plane-kind", "pitch")
    assert pg.locator("#points tbody tr").count() == n and _solved(pg) == "ok"
    assert pg.locator("#export-input").is_hidden()
    # Another template: its own diagram (the clicks go; undo brings them back).
    pg.select_option("#pitch-template", "basketball")
    pg.wait_for_selector("#pitch-diagram g.el[data-name='Centre circle']", state="attached")
    assert pg.locator("#points tbody tr").count() == 0
    kinds = pg.evaluate(
        "[...document.querySelectorAll('#pitch-diagram g.el')].map(g => g.dataset.kind)"
    )
    assert {"line", "circle", "keypoint"} <= set(kinds)
    pg.locator("#pitch-diagram").screenshot(path=str(_artifacts() / "ui-pitch-basketball.png"))
    pg.select_option("#pitch-template", "soccer")
    pg.wait_for_selector("#pitch-diagram g.el[data-name='Middle line']", state="attached")
    pg.keyboard.press("Control+z")
    assert pg.locator("#points tbody tr").count() == n and _solved(pg) == "ok"


def test_a_template_file(page, tmp_path):
    pg = page
    mine = tmp_path / "five.json"
    mine.write_text(
        json.dumps(
            {
                "name": "five-a-side 40 x 20 m",
                "segments": {"Half": [[0, -10], [0, 10]], "Side": [[-20, 10], [20, 10]]},
                "arcs": {"Centre": {"centre": [0, 0], "radius": 3}},
                "keypoints": {"SPOT": [0, 0, 0]},
            }
        )
    )
    pg.set_input_files("#pitch-template-file", str(mine))
    pg.wait_for_selector("#pitch-diagram g.el[data-name='Half']", state="attached")
    assert pg.locator("#pitch-diagram g.el").count() == 4
    assert pg.locator("#pitch-template").input_value() == "file"
    assert pg.locator("#pitch-template-name").inner_text() == "five-a-side 40 x 20 m"
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"segments": {"Half": [[0, 0], [0, 0]]}}))
    pg.set_input_files("#pitch-template-file", str(bad))
    pg.wait_for_function("!document.getElementById('error').hidden")
    assert "zero length" in pg.locator("#error").inner_text()
    assert pg.locator("#pitch-diagram g.el").count() == 4  # the good one stays
