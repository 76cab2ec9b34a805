"""The cleaning session's panels on the live page (``floorbot clean --live``), the same on
the robot and in simulation: the camera frame with the floor it found, the virtual scan,
the robot's map with its believed pose and its plan, the floor it believes it cleaned,
the link's state and counters, and an emergency-stop button.

:class:`SessionPanels` is a :class:`~floorbot.session.wiring.SessionMonitor`: the session's
thread draws the pictures (OpenCV, a few milliseconds) at most every ``PAGE_PERIOD_S`` of
wall time; the button only asks (:class:`~floorbot.session.loop.SessionControl`), and the
session acts on it within 50 ms of session time.

Pictures: the map is drawn with +y up (the map frame as people read it: ROS map_server
files flip the same way), one map cell a square of pixels; the scan is a top view of the
robot frame, x forward up the picture, y left to the left.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.control.coverage import CoverageStrategy
from floorbot.control.navigation import Navigation
from floorbot.live.server import LivePage
from floorbot.perception import VirtualScan
from floorbot.session.loop import SessionControl
from floorbot.session.wiring import SessionResult, SessionView
from floorbot.vision.frame import FloorMask
from floorbot.vision.overlay import mask_labels, overlay

PAGE_PERIOD_S = 0.3  # [s] of wall time between updates of the page
MAP_SIDE_PX = 480  # [px] the longer side of the map picture
SCAN_SIDE_PX = 320  # [px] the scan picture's side
SCAN_RANGE_M = 2.5  # [m] how far the scan picture reaches
ESTOP = "estop"

BGR = tuple[int, int, int]
FREE: BGR = (255, 255, 255)
OCCUPIED: BGR = (40, 40, 40)
UNKNOWN: BGR = (150, 150, 150)
SWEPT: BGR = (150, 215, 140)
PATH: BGR = (153, 59, 31)
PLAN: BGR = (0, 140, 255)
ROBOT: BGR = (0, 0, 220)


class SessionPanels:
    """The session's panels on ``page`` (module docstring).

    Args:
        page: the live page (started or not).
        control: where the emergency-stop button's press goes.
        wall: the wall clock [s].
    """

    def __init__(
        self,
        page: LivePage,
        control: SessionControl,
        wall: Callable[[], float] = time.monotonic,
    ) -> None:
        self.page = page
        self._wall = wall
        self._next_s = -math.inf
        self.camera = page.image("camera", "Camera: the floor it sees (green)")
        self.scan = page.image("scan", "Virtual scan (top view, x forward)")
        self.map = page.image("map", "The robot's map, its pose and its plan")
        self.coverage = page.bars("coverage", "Floor cleaned (as the robot believes)")
        self.link = page.values("session", "Session and link")
        self.controls = page.buttons(
            "controls",
            "Robot",
            [(ESTOP, "EMERGENCY STOP")],
            lambda action: control.request_estop("the live page's button"),
        )

    def start(self, view: SessionView) -> None:
        """The session is connected: the first update."""
        self._update(view)

    def tick(self, view: SessionView) -> None:
        """An update, at most every PAGE_PERIOD_S of wall time."""
        now = self._wall()
        if now >= self._next_s:
            self._next_s = now + PAGE_PERIOD_S
            self._update(view)

    def close(self, view: SessionView, result: SessionResult | None) -> None:
        """The last update, saying how the session ended."""
        self._update(view, None if result is None else result.outcome.reason)

    def _update(self, view: SessionView, ended: str | None = None) -> None:
        frame = None if view.tap is None else view.tap.last
        mask = getattr(view.perception, "last_mask", None)
        if frame is not None and isinstance(mask, FloorMask):
            self._camera_frame(frame, mask)
        if view.scans.last is not None:
            self.scan.update_frame(draw_scan(view.scans.last))
        nav = view.navigation
        if nav is not None:
            plan = None
            if isinstance(view.strategy, CoverageStrategy) and view.strategy.plan is not None:
                plan = view.strategy.plan.waypoints()
            self.map.update_frame(draw_map(nav, plan))
            believed = view.believed_coverage_percent() or 0.0
            self.coverage.update([("believed", believed / 100.0, f"{believed:.1f} %")])
        self.link.update(session_values(view, ended))

    def _camera_frame(self, frame: NDArray[np.uint8], mask: FloorMask) -> None:
        if mask.floor.shape == frame.shape[:2]:
            self.camera.update_frame(overlay(frame, mask_labels(mask)))


def session_values(view: SessionView, ended: str | None = None) -> dict[str, str]:
    """The session and link figures the page shows."""
    c = view.robot.counters
    hello = view.hello
    values = {
        "state": f"ended: {ended}" if ended is not None else view.state_text(),
        "session time": f"{view.elapsed_s():.0f} of {view.config.duration_s:.0f} s",
        "link": "closed" if ended is not None else view.link_text(),
        "firmware": "—"
        if hello is None
        else f"{hello.firmware_version} (protocol {hello.protocol_version})",
        "frames received": str(c.frames_received),
        "retries, timeouts": f"{c.retries}, {c.timeouts}",
        "CRC, framing errors": f"{c.crc_errors}, {c.framing_errors}",
        "disconnects, reconnects": f"{c.disconnects}, {c.reconnects}",
        "watchdog stops": str(view.log.count_detail("link", "the firmware's watchdog")),
    }
    if view.truth is not None:
        values["simulator"] = view.truth.progress_text()
    return values


def draw_map(nav: Navigation, plan_xy: NDArray[np.float64] | None = None) -> NDArray[np.uint8]:
    """The robot's map (free white, occupied dark, unknown grey, swept green), its
    believed path, its plan (orange) and its pose (red), +y up; BGR."""
    grid = nav.map
    rows, cols = grid.shape
    scale = max(1, MAP_SIDE_PX // max(rows, cols))
    image = np.empty((rows, cols, 3), dtype=np.uint8)
    image[:] = UNKNOWN
    image[grid.free()] = FREE
    swept = nav.swept
    if swept.shape == (rows, cols):
        image[swept & ~grid.occupied()] = SWEPT
    image[grid.occupied()] = OCCUPIED
    image = np.ascontiguousarray(
        cv2.resize(image[::-1], (cols * scale, rows * scale), interpolation=cv2.INTER_NEAREST)
    )

    def px(x_m: float, y_m: float) -> tuple[int, int]:
        col = (x_m - grid.origin_x_m) / grid.resolution_m
        row = rows - (y_m - grid.origin_y_m) / grid.resolution_m
        return round(col * scale), round(row * scale)

    path = [px(b.pose.x_m, b.pose.y_m) for b in nav.trajectory[-2000:]]
    if len(path) > 1:
        cv2.polylines(image, [np.array(path, np.int32)], False, PATH, 1, cv2.LINE_AA)
    if plan_xy is not None and len(plan_xy) > 1:
        points = np.array([px(float(x), float(y)) for x, y in plan_xy], np.int32)
        cv2.polylines(image, [points], False, PLAN, 2, cv2.LINE_AA)
    pose = nav.pose_now()
    tip = px(pose.x_m + 0.25 * math.cos(pose.theta_rad), pose.y_m + 0.25 * math.sin(pose.theta_rad))
    here = px(pose.x_m, pose.y_m)
    cv2.circle(image, here, max(3, scale * 3), ROBOT, -1, cv2.LINE_AA)
    cv2.arrowedLine(image, here, tip, ROBOT, 2, cv2.LINE_AA, tipLength=0.3)
    return image


def draw_scan(scan: VirtualScan) -> NDArray[np.uint8]:
    """A top view of the scan in the robot frame (x forward up, the robot at the bottom
    centre): rays green where clear, ending in a red dot at an obstacle, grey where
    unknown (up to where the floor was seen); rings every 0.5 m; BGR."""
    side = SCAN_SIDE_PX
    image = np.full((side, side, 3), 245, dtype=np.uint8)
    per_m = (side - 20) / SCAN_RANGE_M
    origin = (side // 2, side - 10)

    def px(x_m: float, y_m: float) -> tuple[int, int]:
        return round(origin[0] - y_m * per_m), round(origin[1] - x_m * per_m)

    for ring_m in np.arange(0.5, SCAN_RANGE_M + 1e-9, 0.5):
        cv2.circle(image, origin, round(ring_m * per_m), (215, 215, 215), 1, cv2.LINE_AA)
    ox, oy = scan.origin_xy_m
    start = px(ox, oy)
    for bearing, range_m, known in zip(scan.bearings_rad, scan.ranges_m, scan.known, strict=True):
        reach = min(float(range_m), SCAN_RANGE_M)
        end = px(ox + reach * math.cos(bearing), oy + reach * math.sin(bearing))
        if not known:
            cv2.line(image, start, end, (170, 170, 170), 1, cv2.LINE_AA)
        elif range_m < scan.max_range_m:
            cv2.line(image, start, end, (120, 200, 120), 1, cv2.LINE_AA)
            cv2.circle(image, end, 3, (0, 0, 220), -1, cv2.LINE_AA)
        else:
            cv2.line(image, start, end, (120, 200, 120), 1, cv2.LINE_AA)
    cv2.rectangle(image, (origin[0] - 9, origin[1] - 6), (origin[0] + 9, origin[1] + 6),
                  (60, 60, 60), -1)  # fmt: skip
    return image
