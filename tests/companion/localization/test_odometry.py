"""Dead reckoning from telemetry: side duties by the motor map, the motion constants, the
wheels' lag, gaps and reboots."""

from __future__ import annotations

import math

import pytest

from floorbot.geometry import Pose2D
from floorbot.link.codes import PortMapping
from floorbot.link.status import Status, TelemetrySample
from floorbot.localization.odometry import MAX_GAP_S, DeadReckoning, side_duties
from floorbot.robot_profile import SEED_MOTOR_MAP, MotionConstants

MOTION = MotionConstants(0.3, 0.3, 2.0, 2.0)  # no dead band, no lag


def sample(t_s: float, left: float, right: float, uptime_s: float | None = None) -> TelemetrySample:
    """A telemetry sample of the seed robot (M1, M2 right; M3, M4 left)."""
    status = Status(
        uptime_s=t_s if uptime_s is None else uptime_s, target_left_duty=left,
        target_right_duty=right, port_duty=(right, right, left, left), servo_deg=115,
        pan_rad=0.0, pan_settled=True, estop_latched=False, link_ok=True,
        watchdog_stopped=False, motor_test_active=False, telemetry_on=True, link_age_s=0.0,
        frames_ok=0, crc_errors=0, framing_errors=0, command_errors=0, watchdog_trips=0,
        rx_bytes=0, ticks_left=None, ticks_right=None,
    )  # fmt: skip
    return TelemetrySample(t_s, 0, status)


def drive(dr: DeadReckoning, left: float, right: float, seconds: float, t0: float = 0.0) -> float:
    t = t0
    for k in range(round(seconds / 0.02) + 1):
        t = t0 + 0.02 * k
        dr.add(sample(t, left, right))
    return t


def test_side_duties_follow_the_motor_map() -> None:
    assert side_duties((0.5, 0.5, -0.2, -0.2), SEED_MOTOR_MAP) == (-0.2, 0.5)
    inverted = (PortMapping.RIGHT_INVERTED, PortMapping.RIGHT, PortMapping.LEFT, PortMapping.UNUSED)
    assert side_duties((-0.4, 0.4, 0.3, 0.9), inverted) == pytest.approx((0.3, 0.4))


def test_straight_and_spin() -> None:
    dr = DeadReckoning(MOTION, SEED_MOTOR_MAP)
    drive(dr, 1.0, 1.0, 2.0)  # 2 s at 0.3 m/s (the last sample's outputs are not yet used)
    assert dr.pose == pytest.approx(Pose2D(0.6, 0.0, 0.0), abs=1e-9)
    dr = DeadReckoning(MOTION, SEED_MOTOR_MAP)
    drive(dr, -0.5, 0.5, 1.0)  # spin left at half duty: 1 rad/s
    assert dr.pose.theta_rad == pytest.approx(1.0)
    assert math.hypot(dr.pose.x_m, dr.pose.y_m) < 1e-9
    assert dr.rotation_rad == pytest.approx(1.0)


def test_dead_band_and_lag() -> None:
    motion = MotionConstants(0.3, 0.3, 2.0, 2.0, deadband_duty=0.2, response_s=0.1)
    dr = DeadReckoning(motion, SEED_MOTOR_MAP)
    drive(dr, 0.15, 0.15, 1.0)
    assert dr.pose.x_m == 0.0  # below the dead band nothing moves
    dr = DeadReckoning(motion, SEED_MOTOR_MAP)
    drive(dr, 1.0, 1.0, 2.0)
    # a first-order lag of 0.1 s loses 0.1 s of travel at full speed: 0.6 - 0.03 m
    assert dr.pose.x_m == pytest.approx(0.6 - 0.3 * 0.1, abs=1e-3)


def test_a_gap_in_telemetry_is_capped_and_a_reboot_restarts() -> None:
    dr = DeadReckoning(MOTION, SEED_MOTOR_MAP)
    dr.add(sample(0.0, 1.0, 1.0))
    dr.add(sample(3.0, 1.0, 1.0))  # 3 s without telemetry: only MAX_GAP_S is integrated
    assert dr.pose.x_m == pytest.approx(0.3 * MAX_GAP_S)
    assert dr.gaps == 1
    dr.add(sample(3.02, 1.0, 1.0, uptime_s=0.01))  # the firmware rebooted: nothing added
    assert dr.pose.x_m == pytest.approx(0.3 * MAX_GAP_S)


def test_pose_at_interpolates_between_samples_and_extrapolates_after_the_last() -> None:
    dr = DeadReckoning(MOTION, SEED_MOTOR_MAP)
    drive(dr, 1.0, 1.0, 1.0)
    assert dr.pose_at(0.5).x_m == pytest.approx(0.3 * 0.5, abs=1e-9)
    assert dr.pose_at(-1.0) == Pose2D(0.0, 0.0, 0.0)
    # after the newest sample its outputs are held, for at most MAX_GAP_S
    assert dr.pose_at(1.1).x_m == pytest.approx(0.3 * 1.1, abs=1e-9)
    assert dr.pose_at(5.0).x_m == pytest.approx(0.3 * (1.0 + MAX_GAP_S), abs=1e-9)
    assert dr.pose.x_m == pytest.approx(0.3, abs=1e-9)  # extrapolating changes nothing


def test_samples_are_placed_at_their_firmware_time() -> None:
    # decoded 5 ms late, except one 3 ms late: the link's latency floor is 3 ms
    dr = DeadReckoning(MOTION, SEED_MOTOR_MAP)
    for k in range(51):
        late = 0.003 if k == 10 else 0.005
        dr.add(sample(0.02 * k + late, 1.0, 1.0, uptime_s=0.02 * k))
    # the pose at session time 0.503 is the pose at firmware time 0.5
    assert dr.pose_at(0.503).x_m == pytest.approx(0.3 * 0.5, abs=1e-9)
