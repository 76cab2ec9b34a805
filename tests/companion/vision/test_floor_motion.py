"""The visual speedometer on rendered frames of the simulated apartment: forward motion
read from the floor's texture, nothing read where the floor cannot show it, and the
tracker takes the floor's distance only where the wheels drove and the floor did not."""

from __future__ import annotations

import math

import numpy as np
import pytest

from floorbot.geometry import Pose2D
from floorbot.localization.tracking import Tracker, TrackingParams
from floorbot.mapping.grid import OccupancyGrid
from floorbot.vision.floor_motion import FloorMotion, FloorMotionParams

from .test_visual_yaw import CAMERA, frame, scan_seeing, scan_viewing

# wood seen across its grain, wood at a slant, hallway tiles, kitchen tiles
READABLE = [
    Pose2D(3.0, 3.6, 0.8),
    Pose2D(3.0, 4.2, 3.1),
    Pose2D(3.8, 1.5, 1.0),
    Pose2D(6.0, 2.0, 0.5),
]


def advance(start: Pose2D, forward_m: float, pan_rad: float = 0.0) -> float | None:
    meter = FloorMotion(CAMERA)
    assert meter.step(frame(start, 1), 0.0) is None  # the first frame: nothing to compare
    c, s = math.cos(start.theta_rad), math.sin(start.theta_rad)
    end = Pose2D(start.x_m + forward_m * c, start.y_m + forward_m * s, start.theta_rad)
    return meter.step(frame(end, 2), pan_rad)


@pytest.mark.parametrize("where", READABLE)
@pytest.mark.parametrize("forward_m", [0.0, 0.015, -0.02])
def test_a_drive_is_read_from_the_floor(where: Pose2D, forward_m: float) -> None:
    moved = advance(where, forward_m)
    assert moved is not None
    assert moved == pytest.approx(forward_m, abs=0.003)


def test_a_grain_along_the_robot_hides_forward_motion() -> None:
    along_the_planks = Pose2D(3.0, 3.6, 0.0)
    assert advance(along_the_planks, 0.015) is None


def test_frames_at_different_pans_are_not_compared() -> None:
    assert advance(READABLE[0], 0.015, pan_rad=0.5) is None


def test_bad_patch_parameters_are_refused() -> None:
    with pytest.raises(ValueError, match="near_m < far_m"):
        FloorMotionParams(near_m=0.4, far_m=0.3)


def test_the_tracker_takes_the_floors_distance_where_the_wheels_disagree() -> None:
    def x_after(view_advance_m: float | None, wheels_m: float) -> tuple[float, int]:
        tracker = Tracker(OccupancyGrid(), (Pose2D(0.0, 0.0, 0.0), np.diag([1e-6] * 3)))
        tracker.on_scan(scan_seeing(), Pose2D(0.0, 0.0, 0.0), 0.0)
        seen = scan_seeing(view_advance_m=view_advance_m)
        tracker.on_scan(seen, Pose2D(wheels_m, 0.0, 0.0), 0.07)
        return tracker.filter.pose.x_m, tracker.visual_advances

    # pinned: the wheels drove 1.2 cm, the floor moved 0.5 mm
    x, overrides = x_after(0.0005, 0.012)
    assert x == pytest.approx(0.0005, abs=1e-9) and overrides == 1
    # backing into something: the wheels 1.2 cm back, the floor still
    x, overrides = x_after(0.0, -0.012)
    assert x == pytest.approx(0.0, abs=1e-9) and overrides == 1
    # agreeing within the gate: the wheels' distance stands
    x, overrides = x_after(0.011, 0.012)
    assert x == pytest.approx(0.012) and overrides == 0
    # no distance from the floor, or too little driven to judge: the wheels'
    for seen, wheels in ((None, 0.012), (0.0, 0.004)):
        x, overrides = x_after(seen, wheels)
        assert x == pytest.approx(wheels) and overrides == 0


def test_a_pinned_body_stays_pinned_while_the_camera_cannot_tell() -> None:
    tracker = Tracker(OccupancyGrid(), (Pose2D(0.0, 0.0, 0.0), np.diag([1e-6] * 3)))
    wheels = 0.0
    seen: list[float | None] = [None, 0.0, None, None, None]  # pinned, then two blanks
    xs = []
    for k, advance in enumerate(seen):
        tracker.on_scan(scan_seeing(view_advance_m=advance), Pose2D(wheels, 0.0, 0.0), 0.07 * k)
        xs.append(tracker.filter.pose.x_m)
        wheels += 0.012
    # frame 1: pinned (the floor did not move); frames 2-3: no reading, still pinned
    # (TrackingParams.pinned_hold_frames = 2); frame 4: the wheels' 1.2 cm again
    assert xs[1] == pytest.approx(0.0, abs=1e-9)
    assert xs[2] == pytest.approx(0.0, abs=1e-9) and xs[3] == pytest.approx(0.0, abs=1e-9)
    assert xs[4] == pytest.approx(0.012)


def test_a_drive_the_blank_view_does_not_follow_did_not_happen() -> None:
    """Pushing with the lens against a plain face (the frame all unknown, or every ray free
    to the camera's reach: the face taken for floor), no distance from the floor, and the
    view changing by under 2 grey levels a frame (TrackingParams.still_advance_levels):
    the wheels' 1.2 cm a frame are not applied. The view changing as a drive changes it,
    a frame that sees the room, or too little driven to judge: the wheels' distance."""

    def x_after(changes: list[float], step_m: float, view: str = "blank") -> tuple[float, int]:
        start = (Pose2D(0.0, 0.0, 0.0), np.diag([1e-6] * 3))
        tracker = Tracker(OccupancyGrid(), start, params=TrackingParams(still_advance_levels=2.0))
        wheels = 0.0
        for k, change in enumerate([5.0, *changes]):
            tracker.on_scan(scan_viewing(view, change), Pose2D(wheels, 0.0, 0.0), 0.07 * k)
            wheels += step_m
        return tracker.filter.pose.x_m, tracker.still_advances

    x, still = x_after([0.9, 1.1, 0.8, 1.2], 0.012)
    assert x == pytest.approx(0.0, abs=1e-9) and still == 4
    x, still = x_after([0.9, 1.1, 0.8], 0.012, view="free")
    assert x == pytest.approx(0.0, abs=1e-9) and still == 3
    x, still = x_after([6.0, 7.5, 6.5], 0.012)
    assert x == pytest.approx(3 * 0.012) and still == 0
    x, still = x_after([0.9, 1.1, 0.8], 0.012, view="room")
    assert x == pytest.approx(3 * 0.012) and still == 0
    x, still = x_after([0.9, 1.1, 0.8], 0.004)  # under the 6 mm gate
    assert x == pytest.approx(3 * 0.004) and still == 0
    # off (the default): the wheels' distance
    tracker = Tracker(OccupancyGrid(), (Pose2D(0.0, 0.0, 0.0), np.diag([1e-6] * 3)))
    for k, change in enumerate([5.0, 0.9, 1.1]):
        tracker.on_scan(scan_viewing("blank", change), Pose2D(0.012 * k, 0.0, 0.0), 0.07 * k)
    assert tracker.filter.pose.x_m == pytest.approx(0.024) and tracker.still_advances == 0
