"""The report in a real browser: headless Chromium opens report.html with no console error, and every
figure is there on the screenshot, as its PNG drawn at the size the page gives it."""
from __future__ import annotations

import base64
import io

import numpy as np
import pytest
from PIL import Image

from support.browser import BrowserError, chromium, open_page

# the paper run, its animation and its report are made once per worker: these modules share a worker
pytestmark = pytest.mark.xdist_group("paper_run")

FIGURE_IDS = ("tracking", "trajectory3d", "errors", "cables", "thrusts", "animation")
INKED = 0.01      # at least this fraction of an image's pixels is not white
REDRAWN = 8.0     # mean |difference| (of 255) between a figure on screen and its PNG resampled to that size


def _open(url: str):
    if chromium() is None:
        pytest.fail("chromium is not installed; scripts/setup.sh installs it (Debian package chromium) when run "
                    "as root", pytrace=False)
    try:
        return open_page(url)
    except BrowserError as e:
        pytest.fail(f"chromium: {e}", pytrace=False)


def _crop(screenshot: Image.Image, box: dict) -> np.ndarray:
    x, y = round(box["x"]), round(box["y"])
    return np.asarray(screenshot.crop((x, y, x + box["width"], y + box["height"])).convert("RGB")).astype(float)


def inked(pixels: np.ndarray) -> float:
    return float(np.mean(np.abs(pixels - 255).max(axis=-1) > 30))


def test_report_opens_in_chromium_without_errors_and_its_figures_render(paper_run, paper_report):
    report, _ = paper_report
    page = _open(report.as_uri())
    assert page.errors == []
    shot_path = paper_run / "report_screenshot.png"
    shot_path.write_bytes(page.screenshot)
    screenshot = Image.open(io.BytesIO(page.screenshot))
    assert screenshot.size == (1100, page.height)
    boxes = {i["id"]: i for i in page.images}
    assert set(FIGURE_IDS) <= set(boxes)
    lines = []
    for name in FIGURE_IDS:
        box = boxes[name]
        assert box["complete"] and box["natural"] > 0 and box["width"] > 300, box
        on_screen = _crop(screenshot, box)
        assert inked(on_screen) > INKED, name
        if name != "animation":   # a GIF shows whichever frame it is at
            with Image.open(paper_run / f"{name}.png") as png:
                drawn = np.asarray(png.convert("RGB").resize(on_screen.shape[1::-1], Image.Resampling.LANCZOS))
            difference = float(np.mean(np.abs(on_screen - drawn)))
            assert difference < REDRAWN, (name, difference)
            lines.append(f"{name} {difference:.2f}")
        else:
            lines.append(f"{name} inked {inked(on_screen):.3f}")
    print(f"\n{shot_path} ({screenshot.size[0]} x {screenshot.size[1]}); mean |screen - PNG|: " + ", ".join(lines))


def _png(pixels: np.ndarray) -> str:
    buffer = io.BytesIO()
    Image.fromarray(pixels.astype(np.uint8)).save(buffer, format="PNG")
    return "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode()


def test_the_browser_check_sees_console_errors_failed_loads_and_blank_images(tmp_path):
    blank, lined = np.full((60, 200, 3), 255), np.full((60, 200, 3), 255)
    lined[20:40, :] = 0
    page_file = tmp_path / "bad.html"
    page_file.write_text('<!DOCTYPE html><html><body><script>console.error("deliberate")</script>'
                         f'<figure id="blank"><img src="{_png(blank)}"></figure>'
                         f'<figure id="lined"><img src="{_png(lined)}"></figure>'
                         '<img src="missing.png"><script>throw new Error("thrown on purpose")</script></body></html>')
    page = _open(page_file.as_uri())
    assert any("deliberate" in e for e in page.errors)
    assert any("thrown on purpose" in e for e in page.errors)
    assert any("missing.png" in e for e in page.errors)
    boxes = {i["id"]: i for i in page.images}
    screenshot = Image.open(io.BytesIO(page.screenshot))
    assert inked(_crop(screenshot, boxes["blank"])) == 0.0
    assert inked(_crop(screenshot, boxes["lined"])) == pytest.approx(1 / 3, abs=0.02)
    assert [b["natural"] for b in page.images if not b["id"]] == [0]     # the missing one did not load
