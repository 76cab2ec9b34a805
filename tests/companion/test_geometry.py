"""Pose helpers: angle wrapping, interpolation the short way round, frame transforms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from floorbot.geometry import (
    Pose2D,
    compose,
    interpolate_pose,
    inverse,
    relative,
    transform_points,
    wrap_angle,
)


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


def test_compose_inverse_relative() -> None:
    a = Pose2D(1.0, 2.0, math.pi / 2)
    b = Pose2D(0.5, 0.0, 0.1)
    ab = compose(a, b)  # half a metre ahead of a, which faces +y
    assert ab == pytest.approx(Pose2D(1.0, 2.5, math.pi / 2 + 0.1))
    assert compose(a, inverse(a)) == pytest.approx(Pose2D(0.0, 0.0, 0.0))
    assert relative(a, ab) == pytest.approx(b)
    points = transform_points(a, np.array([[1.0, 0.0], [0.0, 1.0]]))
    np.testing.assert_allclose(points, [[1.0, 3.0], [0.0, 2.0]], atol=1e-12)
