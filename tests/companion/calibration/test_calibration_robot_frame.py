"""Phase 2: T from the robot's own motions (chord condition of runs, centre of spins)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from floorbot.calibration.floor import CalibrationError
from floorbot.calibration.rigid2d import apply, compose, fit_rigid, inverse
from floorbot.calibration.robot_frame import (
    FloorToRobot,
    ObservedMotion,
    solve_floor_to_robot,
    spin_centre_y_m,
)
from floorbot.geometry import Pose2D
from floorbot.robot_profile import MotionConstants

T = Pose2D(0.118, 0.004, math.radians(1.7))


def arc(curvature: float, length: float) -> Pose2D:
    phi = curvature * length
    if abs(phi) < 1e-12:
        return Pose2D(length, 0.0, 0.0)
    r = 1.0 / curvature
    return Pose2D(r * math.sin(phi), r * (1 - math.cos(phi)), phi)


def spin(phi: float, centre_y: float) -> Pose2D:
    return Pose2D(centre_y * math.sin(phi), centre_y * (1 - math.cos(phi)), phi)


def observed(robot_motions: list[tuple[str, Pose2D]], noise_m: float = 0.0) -> list[ObservedMotion]:
    rng = np.random.default_rng(1)
    out = []
    for kind, b in robot_motions:
        c = compose(compose(inverse(T), b), T)  # C = T⁻¹ B T
        c = Pose2D(
            c.x_m + rng.normal(0, noise_m),
            c.y_m + rng.normal(0, noise_m),
            c.theta_rad + rng.normal(0, noise_m),
        )
        out.append(ObservedMotion(kind, c))  # type: ignore[arg-type]
    return out


MOTIONS = [
    ("straight", arc(0.05, 0.12)),
    ("straight", arc(0.05, -0.24)),
    ("spin", spin(0.45, 0.002)),
    ("spin", spin(-0.9, 0.002)),
    ("spin", spin(0.45, 0.002)),
    ("straight", arc(0.05, 0.12)),
]


def test_exact_motions_give_t() -> None:
    t = solve_floor_to_robot(observed(MOTIONS), FloorToRobot(0.0, 0.12, 0.0), spin_y_m=0.002)
    assert t.yaw_rad == pytest.approx(T.theta_rad, abs=1e-9)
    assert (t.x_m, t.y_m) == pytest.approx((T.x_m, T.y_m), abs=1e-9)
    assert t.residual_mm < 1e-6
    m = t.seed_matrix()
    a, b, c, d = m[0, 0], m[0, 1], m[1, 0], m[1, 1]
    assert a * a + c * c == pytest.approx(1.0) and b * b + d * d == pytest.approx(1.0)
    assert a * b + c * d == pytest.approx(0.0)


def test_noisy_motions_give_t_within_a_millimetre_and_a_tenth_of_a_degree() -> None:
    t = solve_floor_to_robot(
        observed(MOTIONS, noise_m=2e-4), FloorToRobot(0.0, 0.12, 0.0), spin_y_m=0.002
    )
    assert abs(t.yaw_rad - T.theta_rad) < math.radians(0.1)
    assert math.hypot(t.x_m - T.x_m, t.y_m - T.y_m) < 1e-3


def test_runs_alone_or_spins_alone_cannot_give_t() -> None:
    with pytest.raises(CalibrationError, match="straight run and one spin"):
        solve_floor_to_robot(observed(MOTIONS[:2]), FloorToRobot(0.0, 0.12, 0.0))


def test_the_spin_centre_from_the_motion_constants() -> None:
    symmetric = MotionConstants.ideal(0.3, 0.15)
    assert spin_centre_y_m(symmetric) == 0.0
    drifting = MotionConstants(0.3, 0.3, 2.0, 2.0, straight_curvature_rad_per_m=-0.2)
    assert spin_centre_y_m(drifting) == pytest.approx(-0.2 * 0.3**2 / 4)


def test_fit_rigid_recovers_a_rotation_and_shift() -> None:
    """The 2-D Kabsch fit (also the simulator's aligned localization errors)."""
    rng = np.random.default_rng(2)
    points = rng.uniform(-3.0, 3.0, size=(50, 2))
    truth = Pose2D(0.4, -1.2, math.radians(-23.0))
    fit = fit_rigid(points, apply(truth, points))
    assert fit.theta_rad == pytest.approx(truth.theta_rad, abs=1e-9)
    assert (fit.x_m, fit.y_m) == pytest.approx((0.4, -1.2), abs=1e-9)
