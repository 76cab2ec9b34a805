"""Test doubles that read the simulator's ground truth, named for it: ``--perception
oracle`` (a range sensor) and ``--localization oracle`` (the true pose).

``--perception oracle``: a range sensor computed from the world's ground truth.

A test double of the camera pipeline, named for what it is: it casts rays in the
simulator's world raster from where the camera really is, in the direction the pan servo
really points, and reports the obstacles a robot of the profile's height would hit. It
sees what a perfect camera with the same field of view and range would; it knows nothing
the camera could not (no obstacles behind walls, nothing outside the field of view).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from floorbot.geometry import Pose2D
from floorbot.localization.localizer import PoseEstimate
from floorbot.perception import VirtualScan
from floorbot.sim.simulator import Simulator
from floorbot.sim.world.raycast import cast_rays


@dataclass(frozen=True)
class OracleParams:
    """Attributes:
    fov_rad: horizontal field of view of the camera it stands in for [rad]. 90°, a
        wide-angle USB camera: with the 60° of a plain webcam an obstacle at the edge of
        the robot's path leaves the view (36° off axis at 15 cm) before the reactive loop
        would stop for it, and the robot drives into it.
    rays: rays across the field of view (one per 1°: a 3 cm chair leg is hit up to
        1.7 m away).
    max_range_m: [m] seed 002's "large distance" when nothing is seen (250 cm).
    """

    fov_rad: float = math.radians(90.0)
    rays: int = 91
    max_range_m: float = 2.5


class OracleRangeSensor:
    """Ground-truth obstacle scan of a :class:`Simulator` (a Perception)."""

    name = "oracle"

    def __init__(self, simulator: Simulator, params: OracleParams | None = None) -> None:
        self._sim = simulator
        self.params = params or OracleParams()
        self._stops = simulator.raster.blocking_ids(simulator.profile.height_m)
        half = 0.5 * self.params.fov_rad
        self._fan = np.linspace(-half, half, self.params.rays)

    def scan(self) -> VirtualScan:
        """Obstacles in the camera's field of view now, robot frame."""
        sim = self._sim
        bearings = sim.camera_pan_rad + self._fan
        hits = cast_rays(
            sim.raster,
            sim.camera_position(),
            sim.pose.theta_rad + bearings,
            self.params.max_range_m,
            stops=self._stops,
        )
        return VirtualScan(
            origin_xy_m=sim.camera_in_robot(),
            bearings_rad=bearings,
            ranges_m=hits.range_m,
            known=np.ones(bearings.shape, dtype=np.bool_),
            max_range_m=self.params.max_range_m,
        )


class OracleLocalizer:
    """``--localization oracle``: the simulator's true pose as the localizer's answer (a
    test double of :class:`floorbot.localization.localizer.Localizer`, for comparison).

    The map frame of simulated sessions is the world frame, so the true pose is the
    answer as it is; it is always localized, with a covariance of a millimetre.
    """

    name = "oracle"

    def __init__(self, simulator: Simulator) -> None:
        self._sim = simulator
        self.relocalizations = 0
        self.losses = 0
        self.lost_time_s = 0.0

    @property
    def localized(self) -> bool:
        """Always."""
        return True

    def on_scan(self, scan: VirtualScan, odometry: Pose2D, t_s: float) -> PoseEstimate:
        """The true pose now (the scan is ignored)."""
        return PoseEstimate(t_s, self._sim.pose, np.diag([1e-6, 1e-6, 1e-6]), True, "tracking", 1.0)

    def pose_now(self, odometry_now: Pose2D) -> Pose2D:
        """The true pose now."""
        return self._sim.pose
