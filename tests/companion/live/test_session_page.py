"""``floorbot clean --live``: the session's panels on the live page, and its emergency-stop
button ending a simulated clean with the robot stopped (end "estop")."""

from __future__ import annotations

import json
import threading
import urllib.request
from typing import Any

import numpy as np
from browser import browser_page

from floorbot.live import LivePage
from floorbot.live.session import ESTOP, SessionPanels, draw_scan
from floorbot.perception import VirtualScan
from floorbot.session.loop import SessionControl
from floorbot.session.wiring import SessionResult, SessionView
from floorbot.sim.run import SimRunConfig, SimulatedRun, simulate
from floorbot.sim.world.model import World

PRESS_AT_S = 3.0  # [s] session time when the test presses the button


class _PressAt:
    """A monitor that, once the session is PRESS_AT_S old, calls ``press`` (which presses
    the button) and then waits until the press has reached the session."""

    def __init__(self, control: SessionControl, press: threading.Event) -> None:
        self.control = control
        self.press = press
        self.pressed_at_s: float | None = None

    def start(self, view: SessionView) -> None:
        """Nothing to do."""

    def tick(self, view: SessionView) -> None:
        """Press once, at PRESS_AT_S."""
        if self.pressed_at_s is None and view.elapsed_s() >= PRESS_AT_S:
            self.pressed_at_s = view.elapsed_s()
            self.press.set()
            # the session's thread waits for the button (the page serves from its own)
            for _ in range(600):
                if self.control.estop_requested:
                    return
                threading.Event().wait(0.1)

    def close(self, view: SessionView, result: SessionResult | None) -> None:
        """Nothing to do."""


def _session(page: LivePage, control: SessionControl, press: threading.Event) -> SimulatedRun:
    config = SimRunConfig(World.named("empty_room"), seed=1, duration_s=30.0)
    panels = SessionPanels(page, control)
    return simulate(config, monitors=[panels, _PressAt(control, press)], control=control)


def _post(url: str) -> int:
    with urllib.request.urlopen(urllib.request.Request(url, method="POST")) as reply:
        return int(reply.status)


def test_the_button_stops_a_simulated_clean_and_the_panels_are_filled() -> None:
    control = SessionControl()
    press = threading.Event()
    with LivePage("floorbot clean") as page:
        press_thread = threading.Thread(
            target=lambda: press.wait(120.0) and _post(page.url + "action/" + ESTOP)
        )
        press_thread.start()
        run = _session(page, control, press)
        press_thread.join(10.0)
        state = page.state()
    assert run.outcome.end == "estop"
    assert not run.outcome.completed
    assert "the live page's button" in run.outcome.reason
    assert run.log.count("estop") == 1
    assert run.robot.estop_requested  # the firmware's latch, not only a stop
    assert run.sim.now_s < 30.0  # it ended early
    listed: list[dict[str, Any]] = state["panels"]  # type: ignore[assignment]
    panels = {p["name"]: p for p in listed}
    assert list(panels) == ["camera", "scan", "map", "coverage", "session", "controls"]
    for name in ("camera", "scan", "map"):
        assert panels[name]["version"] >= 1, name
    session = dict(panels["session"]["data"])
    assert session["state"].startswith("ended: emergency stop")
    assert session["link"] == "closed"
    json.dumps(state)  # what /state serves


def test_the_button_in_a_browser_stops_the_clean() -> None:
    control = SessionControl()
    press = threading.Event()
    with LivePage("floorbot clean", poll_ms=100) as page, browser_page() as browser:
        runs: list[SimulatedRun] = []
        session = threading.Thread(target=lambda: runs.append(_session(page, control, press)))
        session.start()
        try:
            assert press.wait(120.0), "the session never got to the press"
            browser.goto(page.url)
            browser.wait_for_selector("#panel-map img[data-version]")
            browser.wait_for_selector("#panel-camera img[data-version]")
            browser.click(f"button[data-action='{ESTOP}']")
        finally:
            session.join(120.0)
        [run] = runs
        assert run.outcome.end == "estop"
        assert "the live page's button" in run.outcome.reason
        browser.wait_for_function(
            "document.querySelector('#panel-session').innerText.includes('ended: emergency')"
        )


def test_the_scan_picture_puts_an_obstacle_ahead_above_the_robot() -> None:
    scan = VirtualScan(
        bearings_rad=np.array([0.0, np.pi / 2]),
        ranges_m=np.array([1.0, 4.0]),
        known=np.array([True, True]),
        max_range_m=4.0,
        origin_xy_m=(0.0, 0.0),
    )
    image = draw_scan(scan)
    side = image.shape[0]
    per_m = (side - 20) / 2.5
    row, col = round(side - 10 - 1.0 * per_m), side // 2  # 1 m ahead: straight up
    assert tuple(image[row, col]) == (0, 0, 220)  # the red dot of the obstacle
