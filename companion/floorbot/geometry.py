"""Planar poses and frame transforms, shared by the companion and the simulator.

World frame: x, y [m], theta [rad] counter-clockwise from +x. The pose is that of the
robot frame's origin, the centre of the axle (robot frame: x forward, y left).
"""

from __future__ import annotations

import math
from typing import NamedTuple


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
