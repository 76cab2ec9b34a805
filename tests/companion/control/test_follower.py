"""The path follower: twists to duties by the motion constants, turning in place at
corners, pure pursuit on legs, the blocked rule, reverse legs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from floorbot.control.follower import PathFollower, duties_for_twist
from floorbot.geometry import Pose2D, integrate_arc
from floorbot.robot_profile import MotionConstants

MOTION = MotionConstants(0.3, 0.3, 3.0, 3.0, deadband_duty=0.1)


def test_duties_invert_the_motion_constants() -> None:
    for v, omega in [(0.2, 0.0), (0.0, 1.5), (0.15, -0.5), (-0.1, 0.3)]:
        left, right = duties_for_twist(v, omega, MOTION)
        assert MOTION.twist(left, right) == pytest.approx((v, omega), abs=1e-9)


def drive(
    follower: PathFollower, pose: Pose2D, seconds: float, gap: float = math.inf
) -> tuple[Pose2D, list[str]]:
    """Integrate the follower's commands on the ideal motion model, 20 ms steps."""
    states = []
    for _ in range(round(seconds / 0.02)):
        command = follower.command(pose, gap)
        states.append(command.state)
        if command.state in ("arrived", "blocked"):
            break
        v, omega = MOTION.twist(command.left_duty, command.right_duty)
        pose = integrate_arc(pose, v, omega, 0.02)
    return pose, states


def test_an_l_shaped_path_is_driven_with_a_turn_in_place_at_the_corner() -> None:
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    end, states = drive(PathFollower(path, MOTION), Pose2D(0.0, 0.0, 0.0), 20.0)
    assert states[-1] == "arrived"
    assert math.hypot(end.x_m - 1.0, end.y_m - 1.0) < 0.06
    assert "turn" in states  # the 90° corner is turned in place
    assert abs(math.remainder(end.theta_rad - math.pi / 2, math.tau)) < math.radians(10.0)


def test_an_obstacle_before_the_legs_end_blocks_one_beyond_it_does_not() -> None:
    path = np.array([[0.0, 0.0], [1.0, 0.0]])
    _, states = drive(PathFollower(path, MOTION), Pose2D(0.0, 0.0, 0.0), 1.0, gap=0.5)
    assert states[0] == "blocked"  # 0.5 m ahead of the front, 1 m of leg left
    _, states = drive(PathFollower(path, MOTION), Pose2D(0.0, 0.0, 0.0), 1.0, gap=1.2)
    assert states[0] == "drive"  # the wall the lane ends at


def test_a_reverse_leg_is_driven_backwards() -> None:
    path = np.array([[1.0, 0.0], [0.4, 0.0]])
    follower = PathFollower(path, MOTION, reverse=np.array([True]))
    end, states = drive(follower, Pose2D(1.0, 0.0, 0.0), 10.0)
    assert states[-1] == "arrived"
    assert end.x_m == pytest.approx(0.4, abs=0.06)
    assert abs(math.remainder(end.theta_rad, math.tau)) < math.radians(5.0)  # still facing +x
