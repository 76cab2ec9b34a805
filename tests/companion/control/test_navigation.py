"""Navigation: dead reckoning from telemetry, mapping at the localized pose, the swept floor."""

from __future__ import annotations

import math

from synthetic_scans import polygon_room, scan_from

from floorbot.control.navigation import Navigation
from floorbot.geometry import Pose2D
from floorbot.link.status import Status, TelemetrySample
from floorbot.robot_profile import MotionConstants, RobotProfile

PROFILE = RobotProfile(measured_motion=MotionConstants(0.3, 0.3, 3.0, 3.0))


def telemetry(t_s: float, duty: float) -> TelemetrySample:
    status = Status(
        uptime_s=t_s, target_left_duty=duty, target_right_duty=duty,
        port_duty=(duty, duty, duty, duty), servo_deg=115, pan_rad=0.0, pan_settled=True,
        estop_latched=False, link_ok=True, watchdog_stopped=False, motor_test_active=False,
        telemetry_on=True, link_age_s=0.0, frames_ok=0, crc_errors=0, framing_errors=0,
        command_errors=0, watchdog_trips=0, rx_bytes=0, ticks_left=None, ticks_right=None,
    )  # fmt: skip
    return TelemetrySample(t_s, 0, status)


def test_driving_down_a_room_maps_it_localizes_and_sweeps_the_strip() -> None:
    room = polygon_room([(0.3, 0.3), (4.3, 0.3), (4.3, 2.3), (0.3, 2.3)], (4.6, 2.6))
    start = Pose2D(1.0, 1.3, 0.0)
    nav = Navigation(PROFILE, start=start)
    t = 0.0
    for k in range(76):  # 1.5 s at half duty: 0.15 m/s * 1.5 s = 0.225 m
        t = 0.02 * k
        nav.on_telemetry(telemetry(t, 0.5))
        if k % 4 == 0:
            true = Pose2D(start.x_m + 0.15 * t, start.y_m, 0.0)
            estimate = nav.on_scan(scan_from(room, true), t)
    assert estimate.localized
    assert math.hypot(estimate.pose.x_m - (1.0 + 0.15 * t), estimate.pose.y_m - 1.3) < 0.03
    assert nav.map.occupied().any() and nav.map.free().any()
    # the strip swept: about 0.2 m along x, the cleaning width across
    assert abs(nav.swept_area_m2() - 0.21 * PROFILE.cleaning_width_m) < 0.02
    assert len(nav.trajectory) == 19
