"""The visual gyro on rendered frames of the simulated apartment: turns read from the image
alone, blank views and pan moves give no angle, and the tracker takes the image's turn
only where the wheels' disagrees."""

from __future__ import annotations

import dataclasses
import math
from functools import lru_cache

import numpy as np
import pytest
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile
from floorbot.geometry import Pose2D
from floorbot.localization.tracking import Tracker, TrackingParams
from floorbot.mapping.grid import OccupancyGrid
from floorbot.perception import KeyView, VirtualScan
from floorbot.sim.render.camera import RenderConditions, render_view
from floorbot.sim.world.model import World
from floorbot.sim.world.raster import WorldRaster, rasterize_world
from floorbot.vision.visual_yaw import VisualYaw, pixels_per_rad

CAMERA = CameraProfile().scaled(320, 240)


@lru_cache(maxsize=1)
def apartment() -> tuple[World, WorldRaster]:
    world = World.named("apartment")
    return world, rasterize_world(world, 0.01)


def frame(pose: Pose2D, seed: int) -> NDArray[np.uint8]:
    world, raster = apartment()
    rotation, centre = CAMERA.pose_in_robot(0.0)
    c, s = math.cos(pose.theta_rad), math.sin(pose.theta_rad)
    rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    position = np.array([pose.x_m, pose.y_m, 0.0]) + rz @ centre
    rng = np.random.default_rng(seed)  # fresh sensor noise per frame, as a camera's
    return render_view(
        raster, world, CAMERA, rz @ rotation, position, RenderConditions(), rng
    ).image_bgr


def measured(start: Pose2D, end: Pose2D) -> float | None:
    gyro = VisualYaw(CAMERA)
    assert gyro.step(frame(start, 1), 0.0) is None  # the first frame: nothing to compare
    return gyro.step(frame(end, 2), 0.0)


def test_pixels_per_radian_of_a_level_camera_is_fx() -> None:
    tilted = CameraProfile()
    level = dataclasses.replace(
        tilted, mount=dataclasses.replace(tilted.mount, tilt_rad=0.0, roll_rad=0.0)
    )
    assert pixels_per_rad(level, 640, 480) == pytest.approx(level.intrinsics.fx, rel=1e-3)
    # tilted down by 25°: the centre row moves by fx · cos(25°)
    expected = tilted.intrinsics.fx * math.cos(tilted.mount.tilt_rad)
    assert pixels_per_rad(tilted, 640, 480) == pytest.approx(expected, rel=0.02)


@pytest.mark.parametrize(
    "where", [Pose2D(3.0, 3.6, 0.0), Pose2D(5.0, 2.0, 1.6), Pose2D(3.0, 4.2, 3.1)]
)
@pytest.mark.parametrize("turn_deg", [-3.0, 1.0, 4.0])
def test_a_turn_in_place_is_read_from_the_image(where: Pose2D, turn_deg: float) -> None:
    end = Pose2D(where.x_m, where.y_m, where.theta_rad + math.radians(turn_deg))
    yaw = measured(where, end)
    assert yaw is not None
    assert math.degrees(yaw) == pytest.approx(turn_deg, rel=0.2, abs=0.2)


def test_driving_straight_reads_almost_no_turn() -> None:
    start = Pose2D(3.0, 3.6, 0.0)
    yaw = measured(start, Pose2D(3.03, 3.6, 0.0))
    assert yaw is not None and abs(math.degrees(yaw)) < 0.5


def test_a_blank_view_gives_no_angle() -> None:
    inside_the_bed = Pose2D(1.0, 1.0, 0.5)  # the frame is the bed's cover, edge to edge
    assert measured(inside_the_bed, Pose2D(1.0, 1.0, 0.55)) is None


def test_frames_at_different_pans_are_not_compared() -> None:
    gyro = VisualYaw(CAMERA)
    pose = Pose2D(3.0, 3.6, 0.0)
    gyro.step(frame(pose, 1), 0.0)
    assert gyro.step(frame(pose, 2), 0.5) is None


def test_the_turn_since_the_key_frame_is_measured_at_once_and_the_key_moves_on() -> None:
    """Turning in place 3° a frame: each frame is compared with the key (the first), the
    readings grow with the turn, and the key moves on to the frame whose turn since it
    reached 10° (VisualYawParams.rekey_rad)."""
    gyro = VisualYaw(CAMERA)
    start = Pose2D(3.0, 3.6, 0.0)
    keys = []
    for k in range(7):
        gyro.step(frame(Pose2D(start.x_m, start.y_m, math.radians(3.0 * k)), k), 0.0)
        keys.append(gyro.last_key)
    assert keys[0] == KeyView(1, 1, 0.0)  # the first textured frame is the key
    for k in (1, 2, 3, 4):  # 3°, 6°, 9°, 12° since frame 1
        key = keys[k]
        assert key is not None and key.key_frame == 1 and key.yaw_rad is not None
        assert math.degrees(key.yaw_rad) == pytest.approx(3.0 * k, rel=0.25)
    # frame 5 (12°) became the key: frames 6 and 7 are 3° and 6° from it
    for k, turned in ((5, 3.0), (6, 6.0)):
        key = keys[k]
        assert key is not None and key.key_frame == 5 and key.yaw_rad is not None
        assert math.degrees(key.yaw_rad) == pytest.approx(turned, rel=0.25)


def test_a_blank_view_keeps_the_key_for_when_the_camera_sees_again() -> None:
    """Pinned with the lens against a plain face: the blank frames are not compared and do
    not become the key; the first view after them is compared with the one before."""
    gyro = VisualYaw(CAMERA)
    room = Pose2D(3.0, 3.6, 0.0)
    gyro.step(frame(room, 1), 0.0)
    for k in range(4):
        gyro.step(frame(Pose2D(1.0, 1.0, 0.5), 10 + k), 0.0)  # the bed's cover, edge to edge
        assert gyro.last_key == KeyView(2 + k, 1, None)
    gyro.step(frame(room, 20), 0.0)
    key = gyro.last_key
    assert key is not None and key.key_frame == 1 and key.yaw_rad is not None
    assert abs(math.degrees(key.yaw_rad)) < 0.5
    # another pan: nothing to compare with, the frame is the key
    gyro.step(frame(room, 21), 0.4)
    assert gyro.last_key == KeyView(7, 7, 0.0)


def scan_seeing(
    view_yaw_rad: float | None = None,
    view_advance_m: float | None = None,
    view_change_levels: float = 5.0,
) -> VirtualScan:
    """A scan of nothing near, with the camera's view measures (by default the view
    changing)."""
    bearings = np.linspace(-0.5, 0.5, 11)
    return VirtualScan((0.1, 0.0), bearings, np.full(11, 3.0), np.ones(11, dtype=bool), 3.0,
                       view_change_levels=view_change_levels, view_yaw_rad=view_yaw_rad,
                       view_advance_m=view_advance_m)  # fmt: skip


def scan_viewing(view: str, change: float) -> VirtualScan:
    """A scan without the image's angle or distance whose view changed by ``change`` [grey
    levels]: "blank" (no known ray), "free" (every ray free to the camera's reach: a face
    taken for floor) or "room" (a wall 1.5 m ahead)."""
    scan = scan_seeing(None, None, change)
    if view == "blank":
        return dataclasses.replace(scan, known=np.zeros_like(scan.known))
    if view == "room":
        return dataclasses.replace(scan, ranges_m=np.full_like(scan.ranges_m, 1.5))
    return scan


def test_the_tracker_takes_the_image_turn_where_the_wheels_disagree() -> None:
    def heading_after(view_yaw_rad: float | None, wheels_rad: float) -> tuple[float, int]:
        tracker = Tracker(OccupancyGrid(), (Pose2D(0.0, 0.0, 0.0), np.diag([1e-6] * 3)))
        tracker.on_scan(scan_seeing(None), Pose2D(0.0, 0.0, 0.0), 0.0)
        tracker.on_scan(scan_seeing(view_yaw_rad), Pose2D(0.0, 0.0, wheels_rad), 0.07)
        return tracker.filter.pose.theta_rad, tracker.visual_turns

    # pinned: the wheels turned 4°, the room did not
    theta, overrides = heading_after(0.0, math.radians(4.0))
    assert theta == pytest.approx(0.0, abs=1e-9) and overrides == 1
    # agreeing within the gate: the wheels' turn stands
    theta, overrides = heading_after(math.radians(4.6), math.radians(4.0))
    assert theta == pytest.approx(math.radians(4.0)) and overrides == 0
    # no angle from the image: the wheels' turn
    theta, overrides = heading_after(None, math.radians(4.0))
    assert theta == pytest.approx(math.radians(4.0)) and overrides == 0


def test_a_pinned_turn_stays_pinned_while_the_image_cannot_tell() -> None:
    tracker = Tracker(OccupancyGrid(), (Pose2D(0.0, 0.0, 0.0), np.diag([1e-6] * 3)))
    wheels = 0.0
    headings = []
    for k, yaw in enumerate([None, 0.0, None, None, None]):
        tracker.on_scan(scan_seeing(yaw), Pose2D(0.0, 0.0, wheels), 0.07 * k)
        headings.append(tracker.filter.pose.theta_rad)
        wheels += math.radians(6.0)
    # frame 1: pinned (the image did not turn); frames 2-3: no angle, still pinned
    # (TrackingParams.pinned_hold_frames = 2); frame 4: the wheels' 6° again
    assert headings[1] == pytest.approx(0.0, abs=1e-9)
    assert headings[3] == pytest.approx(0.0, abs=1e-9)
    assert headings[4] == pytest.approx(math.radians(6.0))


def test_a_turn_the_view_does_not_follow_did_not_happen() -> None:
    """Pinned with the lens against a face: the frame all unknown (or every ray free to
    the camera's reach: the face taken for floor), no angle from the image, and the view
    changing by under 2 grey levels a frame (TrackingParams.
    still_turn_levels), more than the zero-velocity update's 0.5. The wheels' 1.7° a
    frame are not applied, and the turn after the body gets free (the view changing) is.
    A frame that sees the room is not checked so: a plain room's turn changes the view
    little (the empty room's sessions)."""

    def heading_after(
        changes: list[float], turn_deg: float, view: str = "blank"
    ) -> tuple[float, int]:
        tracker = Tracker(OccupancyGrid(), (Pose2D(0.0, 0.0, 0.0), np.diag([1e-6] * 3)))
        wheels = 0.0
        for k, change in enumerate([5.0, *changes]):
            tracker.on_scan(scan_viewing(view, change), Pose2D(0.0, 0.0, wheels), 0.1 * k)
            wheels += math.radians(turn_deg)
        return tracker.filter.pose.theta_rad, tracker.still_turns

    theta, still = heading_after([0.8, 0.7, 0.8, 0.7, 0.8], 1.7)
    assert theta == pytest.approx(0.0, abs=1e-9) and still == 5
    # the view changing as a turn changes it: the wheels' turn stands
    theta, still = heading_after([6.0, 7.0, 6.5], 1.7)
    assert theta == pytest.approx(math.radians(3 * 1.7)) and still == 0
    # a still view while the wheels hardly turn (under 1° a frame): nothing to check
    theta, still = heading_after([0.8, 0.8, 0.8], 0.5)
    assert theta == pytest.approx(math.radians(3 * 0.5)) and still == 0
    # every ray free as far as the camera reaches, and the view still: a plain face at
    # the lens taken for floor (apartment, seed 3: 60° of heading in 2 s), not a room
    theta, still = heading_after([0.8, 0.7, 0.8], 1.7, view="free")
    assert theta == pytest.approx(0.0, abs=1e-9) and still == 3
    # a frame that sees the room: its little change is not checked
    theta, still = heading_after([0.8, 0.7, 0.8], 1.7, view="room")
    assert theta == pytest.approx(math.radians(3 * 1.7)) and still == 0


def test_a_turn_the_key_frame_does_not_show_did_not_happen() -> None:
    """Pinned at a corner, the wheels turning 6° a frame, the view wobbling (it changes, it
    sees the room, no frame-to-frame angle): no pair check can judge those frames, and
    the wheels' turn went through (apartment: 35-110° in 2-4 s). The view against its
    key frame shows no turn: the heading is the key frame's (TrackingParams.
    key_view_gate_rad). A key view that follows the wheels changes nothing."""

    def heading_after(seen_deg_per_frame: float | None) -> tuple[float, int]:
        tracker = Tracker(OccupancyGrid(), (Pose2D(0.0, 0.0, 0.0), np.diag([1e-6] * 3)))
        wheels = 0.0
        for k in range(8):
            scan = scan_seeing(None, None, 6.0)
            scan = dataclasses.replace(scan, ranges_m=np.full_like(scan.ranges_m, 1.5))
            if seen_deg_per_frame is not None:
                yaw = math.radians(seen_deg_per_frame * k)
                scan = dataclasses.replace(scan, view_key=KeyView(k + 1, 1, yaw))
            tracker.on_scan(scan, Pose2D(0.0, 0.0, wheels), 0.08 * k)
            wheels += math.radians(6.0)
        return math.degrees(tracker.filter.pose.theta_rad), tracker.key_turns

    theta, fired = heading_after(None)  # no key view: the wheels' 42°
    assert theta == pytest.approx(42.0) and fired == 0
    theta, fired = heading_after(0.0)  # the view did not turn
    assert abs(theta) < 6.0 and fired >= 1  # (then held pinned: pinned_hold_frames)
    theta, fired = heading_after(6.6)  # the view turned with the wheels (reading 10 % long)
    assert theta == pytest.approx(42.0) and fired == 0


def test_a_view_that_stops_changing_after_a_key_frame_fix_keeps_the_fix() -> None:
    """The zero-velocity update goes back to the pose of five frames before when the view
    stops changing; after the key frame's check took back a turn, those poses hold the
    turn, and going back to one would bring it back (TrackingParams.key_view_drops_still,
    off by default)."""
    params = TrackingParams(key_view_drops_still=True)
    tracker = Tracker(OccupancyGrid(), (Pose2D(0.0, 0.0, 0.0), np.diag([1e-6] * 3)), params=params)
    wheels = 0.0
    for k in range(1, 11):
        change = 5.0 if k <= 7 else 0.1  # frames 8-10: the view no longer changes
        scan = scan_seeing(None, None, change)
        scan = dataclasses.replace(scan, ranges_m=np.full_like(scan.ranges_m, 1.5))
        yaw = None if k in (2, 3, 4, 10) else 0.0  # (no reading against the key)
        scan = dataclasses.replace(scan, view_key=KeyView(k, 1, yaw))
        tracker.on_scan(scan, Pose2D(0.0, 0.0, wheels), 0.08 * k)
        wheels += math.radians(6.0)
    assert tracker.key_turns >= 1
    assert abs(math.degrees(tracker.filter.pose.theta_rad)) < 3.0


def test_a_relocalization_forgets_the_key_frames_pose() -> None:
    """A key frame seen before a relocalization has its pose in the frame just left: the
    view not having turned since says nothing against the heading found."""
    tracker = Tracker(OccupancyGrid(), (Pose2D(0.0, 0.0, 0.0), np.diag([1e-6] * 3)))
    scan = scan_seeing(None, None, 6.0)
    scan = dataclasses.replace(scan, ranges_m=np.full_like(scan.ranges_m, 1.5))
    tracker.on_scan(dataclasses.replace(scan, view_key=KeyView(1, 1, 0.0)), Pose2D(0, 0, 0), 0.0)
    tracker.reset(Pose2D(0.0, 0.0, math.radians(40.0)), np.diag([1e-4] * 3))
    tracker.on_scan(dataclasses.replace(scan, view_key=KeyView(2, 1, 0.0)), Pose2D(0, 0, 0), 0.08)
    assert tracker.key_turns == 0
    assert math.degrees(tracker.filter.pose.theta_rad) == pytest.approx(40.0)
