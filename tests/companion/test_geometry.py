"""Pose helpers: angle wrapping and interpolation the short way round."""

from __future__ import annotations

import math

import pytest

from floorbot.geometry import Pose2D, interpolate_pose, wrap_angle


@pytest.mark.parametrize(
    ("angle", "wrapped"),
    [
        (0.0, 0.0),
        (math.pi, math.pi),
        (-math.pi, math.pi),
        (3 * math.pi / 2, -math.pi / 2),
        (-5 * math.pi / 2, -math.pi / 2),
        (4 * math.pi + 0.1, 0.1),
    ],
)
def test_wrap_angle(angle: float, wrapped: float) -> None:
    assert wrap_angle(angle) == pytest.approx(wrapped)


def test_from_degrees() -> None:
    assert Pose2D.from_degrees(1.0, 2.0, 90.0) == (1.0, 2.0, math.pi / 2)


def test_interpolation_turns_the_short_way() -> None:
    start = Pose2D(0.0, 0.0, math.radians(170))
    end = Pose2D(1.0, 2.0, math.radians(-170))
    middle = interpolate_pose(start, end, 0.5)
    assert middle == (0.5, 1.0, pytest.approx(math.pi))
    assert interpolate_pose(start, end, 0.0) == start
