"""Phase 2 of seed 002's calibration: the floor -> robot roto-translation T.

Phase 1 maps the image to the camera's own floor frame F (origin at the camera's foot
point, x along its yaw). T places F in the robot frame (x forward, y left, origin at the
centre of the axle): the camera's yaw α and its foot point (Δx, Δy) at the servo's centre
preset. The seed fixes the square on the floor, moves the robot to several poses and
solves T from the square's vertices and the odometry, "a roto-translation matrix, where
non-linear conditions should hold: a² + c² = 1, b² + d² = 1, ab + cd = 0". Here T is
parametrised by its one angle and its translation, which meets those conditions by
construction (and, unlike them, excludes reflections), and solved by least squares.

Seed 002's robot has no encoders, so there is no odometry to read. What the robot's
motion does give, whatever its speed, is its shape: skid-steer wheels roll along the
robot's x axis, so a motion at constant duties is an arc whose chord leaves at half its
turn (robot frame: the translation t of a motion that turns by φ is along angle φ/2), and
a spin in place turns about a point of the axle (x = 0). With C the camera frame's motion
between two stops, seen through the fixed square (C = S_i S_{i+1}⁻¹ for the square's
poses S in F), the robot's motion is B = T C T⁻¹, and:

- each straight run gives one equation, the chord condition ``e⊥(φ/2) · t_B = 0``, which
  fixes α (and Δx, through the turn of the run);
- each spin gives two, ``t_B = (I − R(φ)) c`` for the spin centre c = (0, y_c): it fixes
  the foot point given α.

The centre of the axle is where a spin turns only if both sides are equally strong; with
the measured motion constants the spin centre sits at y_c = κ W² / 4 (κ the curvature of
a straight run, W = 2 v / ω the effective track; :func:`spin_centre_y_m`), else y_c = 0.
Residuals are reported in millimetres of robot motion.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from floorbot.calibration.floor import CalibrationError
from floorbot.calibration.pinhole import seed_floor_to_robot
from floorbot.calibration.rigid2d import compose, inverse
from floorbot.geometry import Pose2D
from floorbot.robot_profile import MotionConstants

F64 = NDArray[np.float64]
MotionKind = Literal["spin", "straight"]


@dataclass(frozen=True)
class ObservedMotion:
    """A motion between two stops: its kind, and the camera floor frame's motion C
    (F at the second stop, in F at the first) as the fixed square showed it."""

    kind: MotionKind
    camera_motion: Pose2D


@dataclass(frozen=True)
class FloorToRobot:
    """T: F (the camera's floor frame at the centre preset) in the robot frame.

    Attributes:
        yaw_rad: the camera's yaw α at the centre preset [rad], + = left.
        x_m, y_m: the camera's foot point in the robot frame [m].
        residual_mm: RMS of the motion equations' residuals [mm].
        motions: how many motions were used.
    """

    yaw_rad: float
    x_m: float
    y_m: float
    residual_mm: float = 0.0
    motions: int = 0

    @property
    def pose(self) -> Pose2D:
        """T as a rigid motion (F -> robot)."""
        return Pose2D(self.x_m, self.y_m, self.yaw_rad)

    def seed_matrix(self) -> F64:
        """The seed's 4×4 T (its α turns clockwise: α_seed = −yaw)."""
        return seed_floor_to_robot(-self.yaw_rad, self.x_m, self.y_m)


def spin_centre_y_m(motion: MotionConstants) -> float:
    """[m] where on the axle a spin turns, from the motion constants (module docstring):
    y_c = κ W² / 4 with W = 2 v / ω; 0 for an ideal (symmetric) drive."""
    spin = 0.5 * (motion.spin_left_rad_s_at_full + motion.spin_right_rad_s_at_full)
    track = 2.0 * motion.forward_m_s_at_full / spin
    return motion.straight_curvature_rad_per_m * track * track / 4.0


def robot_motion(t: Pose2D, camera_motion: Pose2D) -> Pose2D:
    """B = T C T⁻¹: the robot's motion for the camera frame's motion C."""
    return compose(compose(t, camera_motion), inverse(t))


def _residuals(x: F64, motions: Sequence[ObservedMotion], spin_y: float) -> F64:
    t = Pose2D(float(x[1]), float(x[2]), float(x[0]))
    out: list[float] = []
    for m in motions:
        b = robot_motion(t, m.camera_motion)
        phi = m.camera_motion.theta_rad
        if m.kind == "straight":
            out.append(-math.sin(0.5 * phi) * b.x_m + math.cos(0.5 * phi) * b.y_m)
        else:
            c, s = math.cos(phi), math.sin(phi)
            # (I − R(φ)) (0, y_c)
            out.append(b.x_m - s * spin_y)
            out.append(b.y_m - (1.0 - c) * spin_y)
    return np.asarray(out, dtype=np.float64)


def solve_floor_to_robot(
    motions: Sequence[ObservedMotion],
    guess: FloorToRobot,
    spin_y_m: float = 0.0,
) -> FloorToRobot:
    """Solve T (module docstring) from the motions seen.

    Args:
        motions: at least one straight run and one spin, each turning or moving enough to
            be seen (a spin of at least 5°, a run of at least 5 cm).
        guess: where the profile believes the camera is (the start of the solve).
        spin_y_m: [m] where on the axle the robot spins (:func:`spin_centre_y_m`).

    Raises:
        CalibrationError: no straight run or no spin.
    """
    straight = [m for m in motions if m.kind == "straight"]
    spins = [m for m in motions if m.kind == "spin"]
    if not straight or not spins:
        raise CalibrationError(
            "the mount needs at least one straight run and one spin with the square in "
            "view: give the robot about 40 cm of free floor in front of it"
        )
    fit = least_squares(
        _residuals,
        np.array([guess.yaw_rad, guess.x_m, guess.y_m]),
        args=(list(motions), spin_y_m),
        method="lm",
    )
    yaw, x, y = (float(v) for v in fit.x)
    rms = float(np.sqrt(np.mean(fit.fun**2))) if fit.fun.size else 0.0
    return FloorToRobot(math.remainder(yaw, math.tau), x, y, 1000.0 * rms, len(motions))
