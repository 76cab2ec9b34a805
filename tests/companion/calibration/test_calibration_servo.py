"""The presets' yaw from a square seen from two presets; the pan axis; the servo's line."""

from __future__ import annotations

import math

import pytest

from floorbot.calibration.floor import CalibrationError
from floorbot.calibration.rigid2d import compose, inverse
from floorbot.calibration.servo import PresetView, PresetYaw, pan_axis, preset_yaw, servo_line
from floorbot.geometry import Pose2D

AXIS, OFFSET = (0.097, 0.004), 0.022


def frame_at(yaw: float) -> Pose2D:
    return Pose2D(AXIS[0] + OFFSET * math.cos(yaw), AXIS[1] + OFFSET * math.sin(yaw), yaw)


def test_a_preset_seen_through_two_squares() -> None:
    centre, left = frame_at(0.025), frame_at(math.radians(52.8))
    squares = [Pose2D(0.5, 0.27, 0.3), Pose2D(0.75, 0.48, -0.2)]
    views = [PresetView(compose(inverse(centre), s), compose(inverse(left), s)) for s in squares]
    # each square's turn is known only to 90°: a quarter turn off changes nothing
    views[1] = PresetView(
        views[1].at_centre,
        Pose2D(
            views[1].at_preset.x_m,
            views[1].at_preset.y_m,
            views[1].at_preset.theta_rad + math.pi / 2,
        ),
    )
    measured = preset_yaw(centre, 170, views, expected_yaw_rad=math.radians(55.0))
    assert measured.yaw_rad == pytest.approx(math.radians(52.8), abs=1e-9)
    assert measured.foot_m == pytest.approx((left.x_m, left.y_m), abs=1e-9)
    with pytest.raises(CalibrationError, match="both at the centre preset"):
        preset_yaw(centre, 170, [], 1.0)


def test_the_pan_axis_and_the_servo_line_through_three_presets() -> None:
    presets = [
        PresetYaw(deg, yaw, (frame_at(yaw).x_m, frame_at(yaw).y_m), 1)
        for deg, yaw in ((50, -1.0616), (115, 0.0251), (170, 0.9466))
    ]
    x, y, r = pan_axis(presets)
    assert (x, y, r) == pytest.approx((AXIS[0], AXIS[1], OFFSET), abs=1e-9)
    centre_deg, sign, gain = servo_line(presets)
    assert sign == 1
    assert gain == pytest.approx(0.96, abs=0.01)
    assert centre_deg == pytest.approx(113.5, abs=0.5)
    with pytest.raises(CalibrationError):
        pan_axis(presets[:1])
