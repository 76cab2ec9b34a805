"""The live page in a real browser: panels appear, update, and buttons reach the command."""

from __future__ import annotations

import json
import urllib.request

import cv2
import numpy as np
import pytest
from browser import browser_page

from floorbot.live import LivePage


def frame(value: int) -> np.ndarray:
    image = np.full((120, 160, 3), value, dtype=np.uint8)
    cv2.putText(image, str(value), (10, 60), cv2.FONT_HERSHEY_SIMPLEX, 1.0, (0, 0, 255), 2)
    return image


def test_state_lists_panels_in_order_and_versions_count_updates() -> None:
    page = LivePage("t")
    bars = page.bars("coverage", "Coverage")
    page.values("figures", "Figures").update({"fx": "320 px"})
    bars.update([("X", 0.5, "50 %")])
    bars.update([("X", 2.0, "full")])  # clipped to 1
    panels = [p.state() for p in page.panels()]
    assert [p["name"] for p in panels] == ["coverage", "figures"]
    assert panels[0]["version"] == 2
    assert panels[0]["data"] == [{"label": "X", "value": 1.0, "text": "full"}]
    assert panels[1]["data"] == [["fx", "320 px"]]
    with pytest.raises(ValueError, match="already on the page"):
        page.bars("coverage", "again")
    with pytest.raises(ValueError, match="lower-case"):
        page.lines("Bad Name", "x")


def test_routes_serve_state_images_and_actions() -> None:
    pressed: list[str] = []
    with LivePage("routes") as page:
        image = page.image("frame", "Camera")
        page.buttons("actions", "Actions", [("undo", "Undo")], pressed.append)
        base = page.url
        assert base.startswith("http://127.0.0.1:")
        with pytest.raises(urllib.error.HTTPError) as missing:
            urllib.request.urlopen(base + "image/frame")
        assert missing.value.code == 404
        image.update_frame(frame(40))
        with urllib.request.urlopen(base + "image/frame") as reply:
            assert reply.headers["Content-Type"] == "image/jpeg"
            decoded = cv2.imdecode(np.frombuffer(reply.read(), np.uint8), cv2.IMREAD_COLOR)
            assert decoded is not None and decoded.shape == (120, 160, 3)
        with urllib.request.urlopen(base + "state") as reply:
            assert json.loads(reply.read())["title"] == "routes"
        request = urllib.request.Request(base + "action/undo", method="POST")
        with urllib.request.urlopen(request) as reply:
            assert reply.status == 200
        assert pressed == ["undo"]
        with pytest.raises(urllib.error.HTTPError):
            urllib.request.urlopen(urllib.request.Request(base + "action/nope", method="POST"))
        with urllib.request.urlopen(base) as reply:
            html = reply.read().decode()
        assert "http://" not in html and "https://" not in html  # nothing from elsewhere


def test_the_frame_and_the_bars_appear_and_update_in_a_browser() -> None:
    pressed: list[str] = []
    with LivePage("floorbot test page", poll_ms=100) as page, browser_page() as browser:
        image = page.image("frame", "Camera")
        bars = page.bars("coverage", "Coverage")
        lines = page.lines("enough", "Still missing")
        page.buttons("actions", "Actions", [("undo", "Undo the last view")], pressed.append)
        image.update_frame(frame(30))
        bars.update([("X", 0.25, "25 %"), ("Y", 1.0, "100 %")])
        lines.update(["views: 1 of at least 10"])
        browser.goto(page.url)
        browser.wait_for_selector("#panel-frame img[data-version='1']")
        fill = browser.locator("#panel-coverage .bar[data-label='X'] .fill")
        fill.wait_for()
        assert fill.get_attribute("data-value") == "0.25"
        assert "full" in (
            browser.locator("#panel-coverage .bar[data-label='Y'] .fill").get_attribute("class")
            or ""
        )
        assert browser.locator("#panel-enough li").inner_text() == "views: 1 of at least 10"
        # the frame really loaded, at its size (one check: a separate read after the wait
        # can race the page's next swap of the image)
        browser.wait_for_function(
            "(() => { const i = document.querySelector('#panel-frame img');"
            " return i && i.complete && i.naturalWidth === 160; })()"
        )
        # the command updates: the page follows
        image.update_frame(frame(200))
        bars.update([("X", 0.75, "75 %"), ("Y", 1.0, "100 %")])
        browser.wait_for_selector("#panel-frame img[data-version='2']")
        browser.wait_for_function(
            "document.querySelector(\"#panel-coverage .bar[data-label='X'] .fill\")"
            ".dataset.value === '0.75'"
        )
        assert browser.locator("#status").inner_text() == "live"
        browser.click("button[data-action='undo']")
        browser.wait_for_function("true")  # let the POST go
        for _ in range(50):
            if pressed:
                break
            browser.wait_for_timeout(20)
        assert pressed == ["undo"]
