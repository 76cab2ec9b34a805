"""Localization errors against the truth: world frame, and aligned (the map's own frame)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from floorbot.control.navigation import BeliefSample
from floorbot.geometry import Pose2D
from floorbot.sim.eval.localization import WRONG_M, localization_errors

START = (3.0, 3.6)


def truth_loop(n: int = 200) -> tuple[list[float], list[Pose2D]]:
    """A drive round a 4 m x 2 m rectangle from START, a sample every 0.1 s."""
    t = np.linspace(0.0, 1.0, n, endpoint=False)
    corners = np.array([[0, 0], [4, 0], [4, 2], [0, 2], [0, 0]], dtype=float) + START
    side = np.minimum((t * 4).astype(int), 3)
    f = t * 4 - side
    xy = corners[side] + (corners[side + 1] - corners[side]) * f[:, None]
    theta = side * (math.pi / 2)
    times = [0.1 * i for i in range(n)]
    return times, [
        Pose2D(float(x), float(y), float(h)) for (x, y), h in zip(xy, theta, strict=True)
    ]


def turned_about_start(pose: Pose2D, angle_rad: float) -> Pose2D:
    """``pose`` in a frame turned by ``angle_rad`` about START (a map drawn turned)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    dx, dy = pose.x_m - START[0], pose.y_m - START[1]
    return Pose2D(
        START[0] + c * dx - s * dy, START[1] + s * dx + c * dy, pose.theta_rad + angle_rad
    )


def test_a_belief_right_in_a_turned_frame_is_right_once_aligned() -> None:
    times, poses = truth_loop()
    beliefs = [BeliefSample(t, turned_about_start(p, math.radians(8.0)), True, 0.01)
               for t, p in zip(times, poses, strict=True)]  # fmt: skip
    errors = localization_errors(beliefs, times, poses)
    # the world frame counts the turn: 8° of heading, and up to 4.5 m x sin 8° of position
    assert errors.rms_heading_deg == pytest.approx(8.0, abs=1e-6)
    assert errors.max_position_m > 0.5
    # the poses far from the start are "confident and wrong" there (a chord of 8°)
    chord = 2.0 * math.sin(math.radians(4.0))
    far = sum(1 for p in poses if chord * math.hypot(p.x_m - START[0], p.y_m - START[1]) > WRONG_M)
    assert far > 0
    assert errors.confident_wrong == far
    assert errors.aligned_rms_position_m < 1e-9
    assert errors.aligned_rms_heading_deg < 1e-6
    assert errors.frame_rotation_deg == pytest.approx(-8.0, abs=1e-6)


def test_aligned_errors_keep_what_no_rigid_motion_explains() -> None:
    times, poses = truth_loop()
    rng = np.random.default_rng(1)
    noise = rng.normal(0.0, 0.05, size=(len(poses), 2))
    beliefs = [BeliefSample(t, Pose2D(p.x_m + dx, p.y_m + dy, p.theta_rad), True, 0.05)
               for t, p, (dx, dy) in zip(times, poses, noise, strict=True)]  # fmt: skip
    errors = localization_errors(beliefs, times, poses)
    # 5 cm per axis: 7 cm RMS either way, and no turn to speak of
    assert errors.rms_position_m == pytest.approx(0.05 * math.sqrt(2), rel=0.15)
    assert errors.aligned_rms_position_m == pytest.approx(errors.rms_position_m, rel=0.05)
    assert errors.aligned_rms_position_m <= errors.rms_position_m
    assert abs(errors.frame_rotation_deg) < 1.0


def test_unlocalized_beliefs_are_not_aligned() -> None:
    times, poses = truth_loop(20)
    beliefs = [BeliefSample(t, turned_about_start(p, 1.0), False, 1.0)
               for t, p in zip(times, poses, strict=True)]  # fmt: skip
    errors = localization_errors(beliefs, times, poses)
    assert errors.localized_fraction == 0.0
    assert math.isnan(errors.aligned_rms_position_m)
    assert errors.as_dict()["aligned_rms_position_m"] is None
