"""Planar poses and frame transforms, shared by the companion and the simulator.

World/map frame: x, y [m], theta [rad] counter-clockwise from +x. A robot's pose is that of
the robot frame's origin, the centre of the axle (robot frame: x forward, y left). A pose
is also a frame transform: ``compose(a, b)`` is b (given in a's frame) in a's parent frame.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray


class Pose2D(NamedTuple):
    """A pose in the world frame: position [m] and heading [rad], CCW from +x."""

    x_m: float
    y_m: float
    theta_rad: float

    @classmethod
    def from_degrees(cls, x_m: float, y_m: float, yaw_deg: float) -> Pose2D:
        """Build a pose from a heading in degrees."""
        return cls(x_m, y_m, math.radians(yaw_deg))


def wrap_angle(angle_rad: float) -> float:
    """The same angle in (-pi, pi] [rad]."""
    wrapped = math.remainder(angle_rad, math.tau)
    return math.pi if wrapped == -math.pi else wrapped


def wrap_angles(angles_rad: NDArray[np.float64]) -> NDArray[np.float64]:
    """The same angles in [-pi, pi) [rad] (an array's :func:`wrap_angle`, but for -pi)."""
    return np.asarray(np.mod(angles_rad + math.pi, math.tau) - math.pi, dtype=np.float64)


def interpolate_pose(start: Pose2D, end: Pose2D, fraction: float) -> Pose2D:
    """The pose a ``fraction`` (0..1) of the way from ``start`` to ``end``.

    Position moves on the straight segment; heading turns the short way round.
    """
    turn = wrap_angle(end.theta_rad - start.theta_rad)
    return Pose2D(
        start.x_m + (end.x_m - start.x_m) * fraction,
        start.y_m + (end.y_m - start.y_m) * fraction,
        start.theta_rad + turn * fraction,
    )


def compose(a: Pose2D, b: Pose2D) -> Pose2D:
    """``a ∘ b``: the pose ``b``, given in the frame of ``a``, in the frame ``a`` is given in."""
    c, s = math.cos(a.theta_rad), math.sin(a.theta_rad)
    return Pose2D(
        a.x_m + c * b.x_m - s * b.y_m,
        a.y_m + s * b.x_m + c * b.y_m,
        a.theta_rad + b.theta_rad,
    )


def inverse(a: Pose2D) -> Pose2D:
    """The pose ``a⁻¹``: where the outer frame's origin is, seen from ``a``."""
    c, s = math.cos(a.theta_rad), math.sin(a.theta_rad)
    return Pose2D(-c * a.x_m - s * a.y_m, s * a.x_m - c * a.y_m, -a.theta_rad)


def relative(a: Pose2D, b: Pose2D) -> Pose2D:
    """``a⁻¹ ∘ b``: pose ``b`` seen from pose ``a`` (both in the same frame); the motion
    from ``a`` to ``b`` in ``a``'s own frame (x forward, y left)."""
    return compose(inverse(a), b)


def transform_points(pose: Pose2D, points_xy_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """(N, 2) points given in the frame of ``pose``, in the frame the pose is given in [m]."""
    c, s = math.cos(pose.theta_rad), math.sin(pose.theta_rad)
    rotation = np.array([[c, -s], [s, c]])
    moved: NDArray[np.float64] = np.asarray(points_xy_m, dtype=np.float64) @ rotation.T
    moved += np.array([pose.x_m, pose.y_m])
    return moved


def integrate_arc(pose: Pose2D, v_m_s: float, omega_rad_s: float, dt_s: float) -> Pose2D:
    """Pose after moving at constant v [m/s] and omega [rad/s] for dt [s] (exact arc)."""
    theta = pose.theta_rad
    turn = omega_rad_s * dt_s
    if abs(turn) < 1e-9:
        # (nearly) straight: the chord of an arc leaves at half the turn
        mid = theta + 0.5 * turn
        dist = v_m_s * dt_s
        return Pose2D(
            pose.x_m + dist * math.cos(mid), pose.y_m + dist * math.sin(mid), theta + turn
        )
    radius = v_m_s / omega_rad_s
    return Pose2D(
        pose.x_m + radius * (math.sin(theta + turn) - math.sin(theta)),
        pose.y_m - radius * (math.cos(theta + turn) - math.cos(theta)),
        theta + turn,
    )
