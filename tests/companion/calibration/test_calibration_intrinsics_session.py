"""The live intrinsics session: views taken when the board is held still, undone, saved,
solved in the background; and its page in a real browser."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from floorbot.calibration.camera import CameraProfile
from floorbot.calibration.coverage import CaptureGate
from floorbot.calibration.intrinsics import Board
from floorbot.calibration.intrinsics_session import IntrinsicsSession, overlay
from floorbot.cli.calibrate_live import intrinsics_panels, show_status
from floorbot.live import LivePage


def play(path: Path) -> list[np.ndarray]:
    capture = cv2.VideoCapture(str(path))
    frames = []
    while True:
        ok, frame = capture.read()
        if not ok:
            break
        frames.append(frame)
    capture.release()
    return frames


def test_a_film_of_seven_still_holds_gives_seven_views_saved_and_solved(
    board_film: Path, tmp_path: Path
) -> None:
    session = IntrinsicsSession(Board(), tmp_path / "views", CaptureGate(min_sharpness=20.0))
    for k, frame in enumerate(play(board_film)):
        session.offer(frame, k / 10.0)
    assert len(session.views) == 7
    assert sorted(p.name for p in (tmp_path / "views").iterdir()) == [
        f"view-{k:03d}.png" for k in range(1, 8)
    ]
    assert session.undo() and len(session.views) == 6
    assert len(list((tmp_path / "views").iterdir())) == 6
    result = session.finish()
    truth = CameraProfile().scaled(320, 240).intrinsics
    assert abs(result.intrinsics.fx - truth.fx) / truth.fx < 0.02
    assert abs(result.intrinsics.cx - truth.cx) < 3.0


def test_the_session_page_shows_the_frame_and_bars_growing(
    board_film: Path, tmp_path: Path
) -> None:
    from browser import browser_page

    board = Board()
    session = IntrinsicsSession(board, None, CaptureGate(min_sharpness=20.0))
    with LivePage("calibrate intrinsics", poll_ms=50) as page, browser_page() as browser:
        panels = intrinsics_panels(page)
        browser.goto(page.url)
        seen_x: list[float] = []
        versions: list[int] = []
        taken = 0
        for k, frame in enumerate(play(board_film)):
            view, decision = session.offer(frame, k / 10.0)
            show_status(panels, overlay(frame, board, view), session.status())
            if decision.take:
                taken += 1
                # the page catches up with each view taken
                browser.wait_for_function(
                    "[...document.querySelectorAll('#panel-views td')]"
                    f".some(t => t.textContent === '{taken}')"
                )
                x = browser.locator("#panel-coverage .bar[data-label='X'] .fill").get_attribute(
                    "data-value"
                )
                seen_x.append(float(x or 0))
                versions.append(
                    int(browser.locator("#panel-frame img").get_attribute("data-version") or 0)
                )
        assert taken >= 5
        assert seen_x[0] == 0.0 and seen_x[-1] > seen_x[0]  # the X bar grew as views came
        assert versions == sorted(versions) and versions[-1] > versions[0]  # the frame updates
        # the frame decoded at its own size (320 px wide); waited for in one check: the page
        # swaps the image every poll, and between a wait and a separate read the next one
        # may still be loading (naturalWidth 0: a race seen on a loaded machine)
        browser.wait_for_function(
            "(() => { const i = document.querySelector('#panel-frame img');"
            " return i && i.complete && i.naturalWidth === 320; })()"
        )
    session.solver.close()
