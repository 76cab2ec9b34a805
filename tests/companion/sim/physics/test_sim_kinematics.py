"""Skid-steer physics: wheel model, wiring truth, lag, exact arcs, faults, seeded noise."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from floorbot.geometry import Pose2D, integrate_arc
from floorbot.link.codes import PortMapping
from floorbot.robot_profile import RobotProfile
from floorbot.sim.physics.kinematics import (
    DriveState,
    SimRobotHardware,
    step_drive,
    wheel_target_speed,
)

IDEAL = SimRobotHardware(motor_time_constant_s=0.0)
FULL = (255, 255, 255, 255)
TURN_TRACK_M = 0.15 * 1.4


def run(
    hardware: SimRobotHardware,
    outputs: tuple[int, int, int, int],
    seconds: float,
    dt: float = 0.01,
    rng: np.random.Generator | None = None,
) -> DriveState:
    state = DriveState(Pose2D(0.0, 0.0, 0.0))
    for _ in range(round(seconds / dt)):
        state = step_drive(hardware, state, outputs, dt, rng)
    return state


def test_wheel_speed_deadband_and_scale() -> None:
    hw = SimRobotHardware()
    assert wheel_target_speed(hw, 0, 0) == 0.0
    assert wheel_target_speed(hw, 0, 30) == 0.0
    assert wheel_target_speed(hw, 0, -30) == 0.0
    assert wheel_target_speed(hw, 0, 31) == pytest.approx(0.30 / 225)
    assert wheel_target_speed(hw, 0, 255) == pytest.approx(0.30)
    assert wheel_target_speed(hw, 0, -255) == pytest.approx(-0.30)
    assert wheel_target_speed(hw, 0, 400) == pytest.approx(0.30)  # clamped to the PWM range
    assert wheel_target_speed(hw, 0, 142) == pytest.approx(0.30 * 112 / 225)


def test_wiring_inversion_gain_and_stuck_ports() -> None:
    hw = SimRobotHardware(
        port_inverted=(True, False, False, False),
        port_gain=(1.0, 1.05, 1.0, 1.0),
        stuck_ports=frozenset({2}),
    )
    assert wheel_target_speed(hw, 0, 255) == pytest.approx(-0.30)
    assert wheel_target_speed(hw, 1, 255) == pytest.approx(0.315)
    assert wheel_target_speed(hw, 2, 255) == 0.0


def test_arc_integration_is_exact() -> None:
    assert integrate_arc(Pose2D(1.0, 2.0, 0.0), 0.3, 0.0, 2.0) == Pose2D(1.6, 2.0, 0.0)
    # a quarter circle of radius 2 / pi, starting along +x, turning left
    end = integrate_arc(Pose2D(0.0, 0.0, 0.0), 1.0, math.pi / 2, 1.0)
    r = 2.0 / math.pi
    assert end == (pytest.approx(r), pytest.approx(r), pytest.approx(math.pi / 2))
    spin = integrate_arc(Pose2D(0.5, 0.5, 1.0), 0.0, 2.0, 0.5)
    assert spin == (0.5, 0.5, pytest.approx(2.0))
    # many short arcs land where one long arc does
    pose = Pose2D(0.0, 0.0, 0.3)
    for _ in range(100):
        pose = integrate_arc(pose, 0.2, -0.7, 0.01)
    assert pose == pytest.approx(integrate_arc(Pose2D(0.0, 0.0, 0.3), 0.2, -0.7, 1.0))


def test_full_forward_for_one_second_goes_0_30_m() -> None:
    state = run(IDEAL, FULL, 1.0)
    assert state.pose == (pytest.approx(0.30), pytest.approx(0.0), pytest.approx(0.0))
    assert (state.v_m_s, state.omega_rad_s) == (pytest.approx(0.30), pytest.approx(0.0))


def test_seed_wiring_right_ports_turn_left() -> None:
    # M1, M2 are the right side: right wheels forward only -> forward and CCW
    state = step_drive(IDEAL, DriveState(Pose2D(0, 0, 0)), (255, 255, 0, 0), 0.01)
    assert state.v_m_s == pytest.approx(0.15)
    assert state.omega_rad_s == pytest.approx(0.30 / TURN_TRACK_M)


def test_spin_in_place_uses_the_effective_track() -> None:
    # the seed's turnRight drives M1, M2 (its right side) forward and M3, M4 backward:
    # right wheels forward, left backward spins the robot CCW, i.e. to the LEFT
    state = run(IDEAL, (255, 255, -255, -255), 0.5)
    assert state.pose.x_m == pytest.approx(0.0, abs=1e-12)
    assert state.pose.theta_rad == pytest.approx(0.5 * 0.60 / TURN_TRACK_M)


def test_a_miswired_motor_makes_the_robot_veer() -> None:
    hw = replace(IDEAL, port_inverted=(True, False, False, False))
    state = step_drive(hw, DriveState(Pose2D(0, 0, 0)), FULL, 0.01)
    # right side = mean(-0.3, 0.3) = 0, left 0.3: half speed, turning clockwise
    assert state.v_m_s == pytest.approx(0.15)
    assert state.omega_rad_s == pytest.approx(-0.30 / TURN_TRACK_M)


def test_a_stuck_wheel_halves_its_side() -> None:
    hw = replace(IDEAL, stuck_ports=frozenset({2}))
    state = step_drive(hw, DriveState(Pose2D(0, 0, 0)), FULL, 0.01)
    assert state.v_m_s == pytest.approx(0.225)
    assert state.omega_rad_s == pytest.approx(0.15 / TURN_TRACK_M)
    assert state.wheel_speed_m_s[2] == 0.0


def test_gain_asymmetry_curves_the_path() -> None:
    hw = replace(IDEAL, port_gain=(1.05, 1.05, 1.0, 1.0))
    state = run(hw, FULL, 1.0)
    assert state.omega_rad_s == pytest.approx(0.015 / TURN_TRACK_M)
    assert state.pose.y_m > 0.0


def test_first_order_lag() -> None:
    hw = SimRobotHardware(motor_time_constant_s=0.08)
    state = step_drive(hw, DriveState(Pose2D(0, 0, 0)), FULL, 0.08)
    blend = 1.0 - math.exp(-1.0)
    assert state.wheel_speed_m_s == pytest.approx((0.3 * blend,) * 4)
    # the step moves at the mean lagged speed: v * (1 - tau / dt * blend)
    mean_v = 0.3 * (1.0 - blend)
    assert state.v_m_s == pytest.approx(mean_v)
    assert state.pose.x_m == pytest.approx(mean_v * 0.08)
    # splitting the step changes nothing: the lag is discretised exactly
    fine = DriveState(Pose2D(0, 0, 0))
    for _ in range(8):
        fine = step_drive(hw, fine, FULL, 0.01)
    assert fine.wheel_speed_m_s == pytest.approx(state.wheel_speed_m_s)
    assert fine.pose.x_m == pytest.approx(state.pose.x_m)


def test_zero_dt_changes_nothing() -> None:
    state = DriveState(Pose2D(1, 2, 3), (0.1, 0.1, 0.1, 0.1))
    after = step_drive(SimRobotHardware(), state, FULL, 0.0)
    assert after.pose == state.pose
    assert after.wheel_speed_m_s == state.wheel_speed_m_s


def test_slip_noise_is_seeded_and_needs_a_generator() -> None:
    noisy = replace(IDEAL, slip_noise_std=0.05)
    a = run(noisy, FULL, 1.0, rng=np.random.default_rng(7))
    b = run(noisy, FULL, 1.0, rng=np.random.default_rng(7))
    c = run(noisy, FULL, 1.0, rng=np.random.default_rng(8))
    assert a == b
    assert a.pose != c.pose
    assert a.pose.x_m == pytest.approx(0.30, abs=0.01)
    with pytest.raises(ValueError, match="rng"):
        step_drive(noisy, DriveState(Pose2D(0, 0, 0)), FULL, 0.01)


def test_hardware_matching_a_profile() -> None:
    profile = RobotProfile(
        motor_map=(PortMapping(2), PortMapping(1), PortMapping(4), PortMapping(0)),
        track_width_m=0.2,
    )
    hw = SimRobotHardware.matching(profile, deadband_pwm=10)
    assert hw.port_side == ("left", "right", "right", "left")
    assert hw.port_inverted == (True, False, False, False)
    assert hw.stuck_ports == frozenset({2})
    assert (hw.track_width_m, hw.deadband_pwm) == (0.2, 10)
    assert SimRobotHardware.matching(RobotProfile()) == SimRobotHardware()


@pytest.mark.parametrize(
    "fields",
    [
        {"deadband_pwm": 255},
        {"motor_time_constant_s": -1.0},
        {"track_width_m": 0.0},
        {"stuck_ports": frozenset({4})},
        {"port_side": ("left", "left", "left", "left")},
    ],
)
def test_invalid_hardware(fields: dict[str, object]) -> None:
    with pytest.raises(ValueError):
        SimRobotHardware(**fields)  # type: ignore[arg-type]


def test_slip_drawn_in_batches_is_the_slip_drawn_step_by_step() -> None:
    noisy = replace(IDEAL, slip_noise_std=0.05)
    outputs = (200, 180, 120, 255)
    by_step = run(noisy, outputs, 1.0, rng=np.random.default_rng(11))
    draws = np.random.default_rng(11).normal(0.0, 0.05, size=(100, 2)).tolist()
    state = DriveState(Pose2D(0.0, 0.0, 0.0))
    for left, right in draws:
        state = step_drive(noisy, state, outputs, 0.01, slip=(left, right))
    assert state == by_step
