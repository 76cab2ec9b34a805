"""The pan presets' real yaw, and where the pan axis is, from the square seen at each.

The robot stands still with the square on the floor where the camera sees it both at the
centre preset and at the left (or right) one. A square fixed on the floor satisfies
T_c S_c = T_p S_p (T the preset's floor frame in the robot frame, S the square's pose in
that floor frame), so T_p = T_c S_c S_p⁻¹: the preset's camera yaw ψ_p and its foot point,
with T_c from phase 2 (:mod:`floorbot.calibration.robot_frame`). A servo whose 170° is
not exactly +55° shows it here.

The foot points of the presets lie on a circle about the pan axis, of radius the optical
centre's offset ahead of the axis: f = a + r (cos ψ, sin ψ), linear in (a_x, a_y, r) for
the measured ψ (:func:`pan_axis`). The servo's scale (degrees -> yaw) is fitted as a line
through the presets (:func:`servo_line`); the profile keeps the measured yaws as well, so
a servo that is not linear is followed through the presets exactly.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from floorbot.calibration.floor import CalibrationError
from floorbot.calibration.rigid2d import compose, fit_rigid, nearest_turn
from floorbot.calibration.tracking import corners_of
from floorbot.geometry import Pose2D


@dataclass(frozen=True)
class PresetView:
    """A square seen from the centre preset (``at_centre``) and from another preset
    (``at_preset``): its poses in the two floor frames."""

    at_centre: Pose2D
    at_preset: Pose2D


@dataclass(frozen=True)
class PresetYaw:
    """A preset measured: its servo position [deg], the camera's yaw [rad, + = left] and
    foot point (x, y) [m] in the robot frame, and how many squares showed it."""

    servo_deg: int
    yaw_rad: float
    foot_m: tuple[float, float]
    squares: int


def preset_yaw(
    centre: Pose2D, servo_deg: int, views: Sequence[PresetView], expected_yaw_rad: float
) -> PresetYaw:
    """T_p = T_c S_c S_p⁻¹ for the squares seen from both presets, all their corners fitted
    at once (a square's turn is known to 90°: the one nearest ``expected_yaw_rad``, the
    profile's belief, is taken).

    Raises:
        CalibrationError: no square was seen from both.
    """
    if not views:
        raise CalibrationError(
            f"no square was seen both at the centre preset and at {servo_deg}°: lay it on "
            "the floor halfway between the two views (about 30° to that side, 40 cm away)"
        )
    quarter = 0.5 * math.pi
    seen, target = [], []
    for v in views:
        in_robot = compose(centre, v.at_centre)
        # yaw_p = θ_robot − θ_p: unwrap θ_p so that yaw_p is nearest the belief
        theta = nearest_turn(v.at_preset.theta_rad, in_robot.theta_rad - expected_yaw_rad, quarter)
        seen.append(Pose2D(v.at_preset.x_m, v.at_preset.y_m, theta))
        target.append(in_robot)
    t_p = fit_rigid(corners_of(seen), corners_of(target))
    return PresetYaw(
        servo_deg, math.remainder(t_p.theta_rad, math.tau), (t_p.x_m, t_p.y_m), len(views)
    )


def pan_axis(presets: Sequence[PresetYaw]) -> tuple[float, float, float]:
    """(axis x, axis y, offset r) [m]: the circle f = a + r (cos ψ, sin ψ) through the
    presets' foot points (least squares; at least two presets with different yaws).

    Raises:
        CalibrationError: fewer than two presets, or their yaws too alike (< 10°).
    """
    yaws = [p.yaw_rad for p in presets]
    if len(presets) < 2 or max(yaws) - min(yaws) < math.radians(10.0):
        raise CalibrationError("the pan axis needs two presets at least 10° apart")
    rows, rhs = [], []
    for p in presets:
        rows.append([1.0, 0.0, math.cos(p.yaw_rad)])
        rhs.append(p.foot_m[0])
        rows.append([0.0, 1.0, math.sin(p.yaw_rad)])
        rhs.append(p.foot_m[1])
    solution, *_ = np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)
    return float(solution[0]), float(solution[1]), float(solution[2])


def servo_line(presets: Sequence[PresetYaw]) -> tuple[float, int, float]:
    """(centre_deg, sign, gain) of ``yaw = sign × radians(deg − centre_deg) × gain``, the
    least-squares line through the presets (at least two)."""
    if len(presets) < 2:
        raise CalibrationError("the servo's scale needs at least two presets")
    deg = np.array([p.servo_deg for p in presets], dtype=np.float64)
    yaw = np.array([p.yaw_rad for p in presets], dtype=np.float64)
    slope, intercept = np.polyfit(deg, yaw, 1)
    if slope == 0.0:
        raise CalibrationError("the camera did not turn between the presets: is the servo on?")
    sign = 1 if slope > 0 else -1
    gain = abs(float(slope)) * 180.0 / math.pi
    return float(-intercept / slope), sign, gain
