"""The pose filter: prediction, fixes, and the odometry corrections it learns."""

from __future__ import annotations

import math

import numpy as np
import pytest

from floorbot.geometry import Pose2D, compose
from floorbot.localization.filter import MotionNoise, PoseFilter


def test_predict_moves_and_grows_the_uncertainty() -> None:
    f = PoseFilter(Pose2D(1.0, 2.0, math.pi / 2), np.diag([1e-6] * 3))
    f.predict(Pose2D(1.0, 0.0, 0.0))
    assert f.pose == pytest.approx(Pose2D(1.0, 3.0, math.pi / 2))
    assert f.position_std_m > 0.01  # 1 m driven: a few per cent of uncertainty


def test_a_fix_pulls_the_estimate_by_the_relative_confidence() -> None:
    f = PoseFilter(Pose2D(0.0, 0.0, 0.0), np.diag([0.01, 0.01, 0.01]))
    f.update(Pose2D(0.1, 0.0, 0.0), np.diag([0.01, 0.01, 0.01]))
    assert f.pose.x_m == pytest.approx(0.05)
    heading_only = PoseFilter(Pose2D(0.0, 0.0, 0.0), np.diag([0.01, 0.01, 0.01]))
    heading_only.update_heading(0.2, 0.01)
    assert heading_only.pose == pytest.approx(Pose2D(0.0, 0.0, 0.1))


def test_the_filter_learns_a_curving_robot() -> None:
    # the robot turns 0.05 rad per metre more than dead reckoning says; fixes every 10 cm
    true_curvature = 0.05
    f = PoseFilter(Pose2D(0.0, 0.0, 0.0), np.diag([1e-6] * 3), MotionNoise())
    truth = Pose2D(0.0, 0.0, 0.0)
    step = Pose2D(0.1, 0.0, 0.0)
    for _ in range(300):
        truth = compose(truth, Pose2D(0.1, 0.0, true_curvature * 0.1))
        f.predict(step)
        f.update(truth, np.diag([0.02**2, 0.02**2, math.radians(1.0) ** 2]))
    scale, curvature, _spin = f.corrections
    assert curvature == pytest.approx(true_curvature, abs=0.005)
    assert abs(scale) < 0.02
