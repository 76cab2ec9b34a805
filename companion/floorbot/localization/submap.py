"""The local map of the last metres, built by scan matching: what relocalization compares
with the global map.

Placing the recent scans by dead reckoning alone smears the local map: a robot that spins
in place to look around turns a few per cent more or less than its odometry says, so
after a turn the first walls and the last ones disagree by ten degrees and more, and the
corners between them are lost. The submap is a small SLAM of its own instead: every scan
is matched against the submap built so far (the same tracking as the localizer's, on a
grid of its own, starting at the robot's pose when the submap began), then added to it.
Consecutive views of a slow turn overlap, so the submap stays consistent even where dead
reckoning is not.

Frames: the submap's frame is the robot's pose at its first scan (x forward, y left);
:meth:`Submap.history` re-expresses everything in the robot's frame at the latest scan.
"""

from __future__ import annotations

import math

import numpy as np

from floorbot.geometry import Pose2D, compose, inverse, relative
from floorbot.localization.filter import MotionNoise
from floorbot.localization.tracking import SeenPoints, Tracker, TrackingParams, scan_points
from floorbot.mapping.grid import GridParams, OccupancyGrid
from floorbot.perception import VirtualScan

ORIGIN = Pose2D(0.0, 0.0, 0.0)


class Submap:
    """See the module docstring.

    Args:
        noise: dead reckoning's noise (the localizer's).
        grid_params: the submap's grid.
        params: tracking parameters (no wall axes: a submap of a few metres holds too few
            walls to know the home's axes).
        hit_range_m: [m] obstacle points farther than this are not kept.
    """

    def __init__(
        self,
        noise: MotionNoise | None = None,
        grid_params: GridParams | None = None,
        params: TrackingParams | None = None,
        hit_range_m: float = 1.8,
    ) -> None:
        self.grid = OccupancyGrid(grid_params, origin_xy_m=(-3.0, -3.0), shape=(200, 200))
        tracking = params or TrackingParams(use_wall_axes=False)
        self._tracker = Tracker(self.grid, (ORIGIN, np.diag([1e-6] * 3)), noise, tracking)
        self._odometry0: Pose2D | None = None
        self._seen: list[SeenPoints] = []  # poses in the submap's frame
        self.hit_range_m = hit_range_m
        self.distance_m = 0.0
        self.rotation_rad = 0.0

    @property
    def scans(self) -> int:
        """Scans added."""
        return len(self._seen)

    @property
    def pose(self) -> Pose2D:
        """The robot's pose at the latest scan, in the submap's frame."""
        return self._tracker.filter.pose

    def add(self, scan: VirtualScan, odometry: Pose2D, t_s: float) -> None:
        """Match and add one scan, seen with dead reckoning at ``odometry``."""
        if self._odometry0 is None:
            self._odometry0 = odometry
        before = self.pose
        self._tracker.on_scan(scan, relative(self._odometry0, odometry), t_s)
        pose = self.pose
        step = relative(before, pose)
        self.distance_m += math.hypot(step.x_m, step.y_m)
        self.rotation_rad += abs(step.theta_rad)
        self.grid.update(scan, pose)
        points = scan_points(scan, self.hit_range_m)
        self._seen.append(SeenPoints(pose, scan.origin_xy_m, points))

    def history(self) -> list[SeenPoints]:
        """Every scan's points with its pose relative to the latest scan."""
        to_latest = inverse(self.pose)
        return [
            SeenPoints(compose(to_latest, seen.pose), seen.origin_xy_m, seen.points)
            for seen in self._seen
        ]

    def seen(self) -> list[SeenPoints]:
        """Every scan's points with its pose in the submap's frame."""
        return list(self._seen)
