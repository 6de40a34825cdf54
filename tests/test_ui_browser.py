"""End to end: `planecam ui` in a real browser (Playwright driving Debian's Chromium, headless).

Loads a real photo through the page's file picker, clicks the four outer chessboard corners at
their known pixel positions, and checks the f the page shows against `planecam.estimate` on the
same points; then a collinear click must show the library's message. The screenshot is written
to test-artifacts/ui.png (or $PLANECAM_ARTIFACTS/ui.png).
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import planecam as pc
import pytest
from conftest import EXAMPLES, NO_CHROMIUM, chromium

ROOT = Path(__file__).parent.parent
PHOTO = EXAMPLES / "chessboard" / "left13.jpg"  # its corners: examples/left13.json


sync_api = pytest.importorskip(
    "playwright.sync_api", reason="playwright is not installed (pip install '.[dev]')"
)
CHROMIUM = chromium()
pytestmark = pytest.mark.skipif(
    CHROMIUM is None,
    reason=NO_CHROMIUM,
)


@pytest.fixture(scope="module")
def page() -> Iterator[object]:
    from planecam.ui import start

    server = start()
    errors: list[str] = []
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True)
        pg = browser.new_page(viewport={"width": 1400, "height": 860})
        pg.on("pageerror", lambda e: errors.append(str(e)))
        pg.goto(server.url)
        pg.errors = errors  # type: ignore[attr-defined]
        yield pg
        browser.close()
    server.shutdown()
    server.server_close()
    assert errors == [], errors


def _corners() -> tuple[np.ndarray, np.ndarray]:
    data = json.loads((EXAMPLES / "left13_4pts.json").read_text())
    return np.array(data["object_points"]), np.array(data["image_points"])


def _click(pg, u: float, v: float) -> None:  # type: ignore[no-untyped-def]
    box = pg.locator("#canvas").bounding_box()
    # The canvas is the fitted photo: a pixel (u, v) covers [u - 0.5, u + 0.5) at scale s.
    s = box["width"] / 640
    pg.mouse.click(box["x"] + (u + 0.5) * s, box["y"] + (v + 0.5) * s)


def _held(pg) -> np.ndarray:  # type: ignore[no-untyped-def]
    """The points the page holds, to full precision."""
    return np.array(
        pg.evaluate(
            "[...document.querySelectorAll('#points tbody tr')]"
            ".map(r => [+r.dataset.u, +r.dataset.v])"
        )
    )


def _solved(pg) -> str:  # type: ignore[no-untyped-def]
    pg.wait_for_function("['ok', 'error'].includes(document.body.dataset.solved)")
    return str(pg.evaluate("document.body.dataset.solved"))


def test_clicking_the_chessboard_corners_gives_the_estimate(page):  # type: ignore[no-untyped-def]
    pg = page
    pg.set_input_files("#file", str(PHOTO))
    pg.wait_for_function("document.getElementById('photo-info').textContent.includes('640')")
    assert "left13.jpg, 640 × 480 px" in pg.locator("#photo-info").inner_text()
    pg.fill("#rect-w", "5")
    pg.fill("#rect-h", "4")
    pg.fill("#units", "squares")
    pg.fill("#sigma", "0.5")
    obj, img = _corners()
    for u, v in img:
        _click(pg, u, v)
    assert _solved(pg) == "ok"
    # The points the page holds are the clicked pixels (to float32 event coordinates).
    np.testing.assert_allclose(_held(pg), img, atol=1e-3)
    text = pg.locator("#res-f").inner_text()
    m = re.fullmatch(r"f\s+([0-9.]+) px\s+± ([0-9.]+)", text)
    assert m, text
    f_page, f_std = float(m.group(1)), float(m.group(2))
    e = pc.estimate(obj, img, image_size=(640, 480), sigma=0.5)
    assert abs(f_page - e.f) < 0.01, (f_page, e.f)
    assert f_std == float(f"{e.std['f']:.2g}")
    alpha = float(pg.locator("#res-alpha .v").inner_text().split()[0])
    assert abs(alpha - e.alpha) < 1e-5
    rms = pg.locator("#res-rms .v").inner_text()
    assert rms == f"{e.reprojection_error:.3f} px", rms
    # The exports download: the clicked points as `planecam solve` input, and Blender Python.
    with pg.expect_download() as dl:
        pg.click("#export-input")
    assert dl.value.suggested_filename == "left13.planecam.json"
    exported = json.loads(Path(dl.value.path()).read_text())
    assert exported["object_points"] == obj.tolist() and exported["image_size"] == [640, 480]
    np.testing.assert_array_equal(exported["image_points"], _held(pg))
    with pg.expect_download() as dl:
        pg.click("#export-blender")
    compile(Path(dl.value.path()).read_text(), "left13_blender_camera.py", "exec")
    out = Path(os.environ.get("PLANECAM_ARTIFACTS", ROOT / "test-artifacts"))
    out.mkdir(parents=True, exist_ok=True)
    pg.mouse.move(0, 0)  # no loupe in the picture
    pg.screenshot(path=str(out / "ui.png"))
    print(f"screenshot: {out / 'ui.png'}")


def test_a_collinear_click_shows_the_library_message(page):  # type: ignore[no-untyped-def]
    pg = page
    obj, img = _corners()
    pg.keyboard.press("Control+z")  # the fourth corner off again
    pg.wait_for_function("document.body.dataset.solved === 'none'")
    assert pg.locator("#points tbody tr").count() == 3
    assert "3 of at least 4 points placed" in pg.locator("#method").inner_text()
    _click(pg, *(0.5 * (img[0] + img[1])))  # on the line through the first two corners
    assert _solved(pg) == "error"
    # Clicks land to float32 precision, a hair off the line; typed coordinates are exact.
    bad = _held(pg)
    bad[3] = 0.5 * (bad[0] + bad[1])
    row = pg.locator("#points tbody tr").nth(3)
    row.locator("td.u input").fill(repr(float(bad[3, 0])))
    row.locator("td.v input").fill(repr(float(bad[3, 1])))
    row.locator("td.v input").press("Enter")
    row.locator("td.v input").blur()
    pg.wait_for_function("document.getElementById('error').textContent.includes('collinear')")
    with pytest.raises(pc.DegenerateError) as e:
        pc.estimate(obj, bad, image_size=(640, 480), sigma=0.5)
    box = pg.locator("#error")
    assert box.is_visible()
    assert box.inner_text() == f"Degenerate configuration: {e.value}"
    assert "Traceback" not in pg.content()
    assert pg.locator("#export-blender").is_disabled()
