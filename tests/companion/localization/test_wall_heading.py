"""The heading from the walls' axis: a wall within the gate corrects the heading a little
every frame; walls all lying one angle beyond it for seconds set it back at once (the
relock, ``TrackingParams.relock_window_s``)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.typing import NDArray

from floorbot.geometry import Pose2D
from floorbot.localization.heading import DominantAxis, heading_fix
from floorbot.localization.segments import Segment
from floorbot.localization.tracking import Tracker, TrackingParams
from floorbot.mapping.grid import OccupancyGrid

AXIS = DominantAxis(0.0, 1.0, 5.0)  # walls along x and y


def wall_points(direction_deg: float, n: int = 40) -> NDArray[np.float64]:
    """A straight wall 1.5 m long, 1 m ahead of the robot, running at ``direction_deg``
    in the robot frame: its feet in scan order."""
    d = math.radians(direction_deg)
    s = np.linspace(-0.75, 0.75, n)
    return np.stack([1.0 + s * math.cos(d), s * math.sin(d)], axis=1)


def tracker_with_axis() -> Tracker:
    start = (Pose2D(0.0, 0.0, 0.0), np.diag([1e-4, 1e-4, 1e-4]))
    tracker = Tracker(
        OccupancyGrid(), start, params=TrackingParams(relock=True)
    )  # (off by default)
    tracker._axis, tracker._axis_locked = AXIS, True  # (the axis fixed, as while exploring)
    return tracker


def heading_after(directions_deg: list[float], dt_s: float = 0.25) -> tuple[float, int]:
    """The heading [deg] after frames that each saw one wall at a direction (robot frame),
    the believed heading 0 (so the walls lie at those angles in the map)."""
    tracker = tracker_with_axis()
    for k, direction in enumerate(directions_deg):
        tracker._heading_from_walls(wall_points(direction), k * dt_s)
    return math.degrees(tracker.filter.pose.theta_rad), tracker.relocks


def test_a_wall_within_the_gate_corrects_the_heading() -> None:
    seg = Segment((0.0, 0.0), (math.cos(0.05), math.sin(0.05)), 0.05, 0.01, 30)
    fix = heading_fix([seg], AXIS)
    assert fix is not None and fix.correction_rad == pytest.approx(-0.05, abs=1e-6)
    far = Segment((0.0, 0.0), (math.cos(0.3), math.sin(0.3)), 0.3, 0.01, 30)
    assert heading_fix([far], AXIS) is None  # 17° off: furniture at an angle, not a wall


def test_walls_all_one_angle_off_for_seconds_set_the_heading_back() -> None:
    """A turn no check caught: the believed heading is 25° too far left, so every wall lies
    25° off the axes (1.5 m long, 24 frames over 6 s)."""
    theta, relocks = heading_after([25.0, 24.0, 26.0, -65.0] * 6)
    assert relocks == 1
    assert theta == pytest.approx(-25.0, abs=1.5)


def test_no_relock_while_a_wall_lies_within_the_gate_or_for_a_moment() -> None:
    theta, relocks = heading_after([25.0, 24.0, 26.0, 3.0] * 6)  # one wall fits the axes
    assert relocks == 0 and abs(theta) < 4.0
    theta, relocks = heading_after([25.0] * 12)  # 12 frames (3 s): too few to tell
    assert relocks == 0 and theta == pytest.approx(0.0, abs=1e-9)
    theta, relocks = heading_after([25.0, -10.0] * 12)  # two angles off: no one error
    assert relocks == 0
