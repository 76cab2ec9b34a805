"""What the robot believes and remembers while it cleans: its pose, its map, the floor it
has cleaned.

:class:`Navigation` ties together dead reckoning (fed by the firmware's telemetry), the
localizer, the occupancy grid the robot builds, and the ``swept`` layer of that grid (the
floor the cleaning strip has passed over, by the believed pose). Two ways to start:

* **exploring** (no map given, the first run in a home): the map frame is the robot's
  pose at the start (x forward, y left of where it stood); the map grows as it drives and
  is also what the localizer matches against (the robot maps and localizes together);
* **with a map** (``floorbot map`` made one, or a floor plan): the map file is the global
  map the localizer matches against, and stays as it was; the robot's own grid starts as
  a copy of it and takes in what the camera sees (a chair moved since), for planning. The
  start pose is given, or unknown (then the localizer relocalizes first).

Nothing here reads the simulator: a session hands in telemetry and scans.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.geometry import Pose2D, transform_points
from floorbot.link.status import TelemetrySample
from floorbot.localization.filter import MotionNoise
from floorbot.localization.localizer import (
    Localizer,
    LocalizerParams,
    LocalizerState,
    PoseEstimate,
)
from floorbot.localization.odometry import DeadReckoning, OdometryState
from floorbot.localization.relocalize import GlobalRelocalizer
from floorbot.mapping.grid import GridParams, GridState, OccupancyGrid
from floorbot.mapping.map_file import OccupancyPlan
from floorbot.perception import VirtualScan
from floorbot.robot_profile import RobotProfile

ORIGIN = Pose2D(0.0, 0.0, 0.0)
SWEPT = "swept"


class PoseSource(Protocol):
    """What navigation needs of a localizer (:class:`Localizer`, or a simulator's named
    test double that reads the true pose)."""

    @property
    def localized(self) -> bool:
        """True when the pose may be used."""
        ...

    def on_scan(self, scan: VirtualScan, odometry: Pose2D, t_s: float) -> PoseEstimate:
        """Take a new scan seen at dead reckoning's ``odometry`` at time ``t_s`` [s]."""
        ...

    def pose_now(self, odometry_now: Pose2D) -> Pose2D:
        """The pose now, moved on by dead reckoning since the last scan."""
        ...


@dataclass(frozen=True)
class BeliefSample:
    """The believed pose at a scan: time [s], pose (map frame), localized or not, the
    position std [m], and dead reckoning's pose then (its own odometry frame)."""

    t_s: float
    pose: Pose2D
    localized: bool
    position_std_m: float
    odometry: Pose2D = ORIGIN


@dataclass(frozen=True)
class NavigationState:
    """The small part of what :class:`Navigation` carries, to save and restore it (a
    resumed session); the robot's grid (:meth:`Navigation.map_state`) is saved apart, less
    often, and the believed trajectory is the run record's.

    Attributes:
        odometry: dead reckoning's.
        localizer: the localizer's, None when a test double stands in for it.
        scans, grid_updates: counts so far.
    """

    odometry: OdometryState
    localizer: LocalizerState | None
    scans: int
    grid_updates: int


#: [m], [rad] stds added to a restored pose: what the robot may have moved between the
#: last saved state and the firmware's watchdog stopping it (``resume_uncertainty``).
RESUME_FLOOR_M = 0.02
RESUME_FLOOR_RAD = math.radians(2.0)


class Navigation:
    """See the module docstring.

    Args:
        profile: the robot (motion constants, motor map, cleaning width).
        prior: the global map, or None to explore.
        start: the start pose in the map frame; None = unknown (only with a prior map).
        grid_params: the robot's grid (exploring; with a map, its resolution is the map's).
        localizer_params: the localizer's.
        log: called with (kind, detail) for events.
        pose_source: replaces the localizer (a simulator's ground-truth test double, for
            comparison); None = seed 002's localizer.
    """

    def __init__(
        self,
        profile: RobotProfile,
        prior: OccupancyPlan | None = None,
        start: Pose2D | None = ORIGIN,
        grid_params: GridParams | None = None,
        localizer_params: LocalizerParams | None = None,
        log: Callable[[str, str], None] | None = None,
        pose_source: PoseSource | None = None,
    ) -> None:
        if prior is None and start is None:
            raise ValueError("exploring needs a start pose: the map frame is where it stands")
        self.profile = profile
        self.dead_reckoning = DeadReckoning(profile.motion, profile.motor_map)
        if prior is None:
            assert start is not None
            self.map = OccupancyGrid(grid_params, origin_xy_m=(start.x_m - 2.0, start.y_m - 2.0))
            reference = self.map
        else:
            self.map = OccupancyGrid.from_plan(prior, grid_params)
            reference = OccupancyGrid.from_plan(prior, grid_params)
        self.exploring = prior is None
        noise = MotionNoise.for_motion(profile.motion.measured)
        tiny = np.diag([1e-6, 1e-6, 1e-6])
        self.localizer: PoseSource = pose_source or Localizer(
            reference,
            None if start is None else (start, tiny),
            noise,
            localizer_params,
            GlobalRelocalizer(reference),
            log,
            building_map=prior is None,
        )
        self.trajectory: list[BeliefSample] = []
        self.last_estimate: PoseEstimate | None = None
        self._last_swept: Pose2D | None = None
        self.scans = 0
        self.grid_updates = 0
        self.localize_ms: list[float] = []  # [ms] wall time of each localization update
        self.grid_ms: list[float] = []  # [ms] wall time of each grid update

    # --- inputs -----------------------------------------------------------------------

    def on_telemetry(self, sample: TelemetrySample) -> None:
        """Dead reckoning takes every telemetry sample (a Robot's ``on_telemetry``)."""
        self.dead_reckoning.add(sample)

    def on_scan(
        self, scan: VirtualScan, t_s: float, odometry: Pose2D | None = None
    ) -> PoseEstimate:
        """A new scan seen at session time ``t_s`` [s]: localize, then map and mark the
        swept floor at the pose if it can be trusted. ``odometry``: dead reckoning's pose
        at the scan when it comes from elsewhere (a recording replayed); None: this
        navigation's dead reckoning at ``t_s``."""
        if odometry is None:
            odometry = self.dead_reckoning.pose_at(t_s)
        t0 = time.perf_counter()
        estimate = self.localizer.on_scan(scan, odometry, t_s)
        t1 = time.perf_counter()
        self.localize_ms.append(1e3 * (t1 - t0))
        self.scans += 1
        if estimate.localized:
            self.map.update(scan, estimate.pose)
            self.grid_ms.append(1e3 * (time.perf_counter() - t1))
            # the floor under the robot is free (it stands there), though the camera,
            # looking ahead, never sees it
            self.map.mark_free_polygon(self._body_corners(estimate.pose))
            self.grid_updates += 1
            self._mark_swept(estimate.pose)
        else:
            self._last_swept = None
        self.last_estimate = estimate
        self.trajectory.append(
            BeliefSample(t_s, estimate.pose, estimate.localized, estimate.position_std_m, odometry)
        )
        return estimate

    # --- state (a resumed session) -----------------------------------------------------

    def to_state(self) -> NavigationState:
        """The small part of the belief (see :class:`NavigationState`)."""
        localizer = self.localizer.to_state() if isinstance(self.localizer, Localizer) else None
        return NavigationState(
            self.dead_reckoning.to_state(), localizer, self.scans, self.grid_updates
        )

    def map_state(self) -> GridState:
        """The robot's grid, with its layers (the swept floor)."""
        return self.map.to_state()

    def restore(
        self,
        state: NavigationState,
        grid: GridState,
        trajectory: list[BeliefSample],
        unseen_s: float = 0.0,
    ) -> None:
        """Carry a saved belief again.

        The pose's uncertainty grows by what the robot may have done unseen after the
        state was saved: ``unseen_s`` [s] at the twist it was last driven with (dead
        reckoning's wheels then), plus the floor ``RESUME_FLOOR_M`` / ``RESUME_FLOOR_RAD``.

        Raises:
            ValueError: the grid's resolution is not this map's.
        """
        self.map.restore(grid)
        self.dead_reckoning.restore(state.odometry)
        if state.localizer is not None and isinstance(self.localizer, Localizer):
            self.localizer.restore(state.localizer)
            v, omega = self.profile.motion.twist_of_effective(*state.odometry.wheels)
            std_m = RESUME_FLOOR_M + abs(v) * unseen_s
            std_rad = RESUME_FLOOR_RAD + abs(omega) * unseen_s
            self.localizer.tracker.filter.inflate((std_m**2, std_m**2, std_rad**2))
        self.scans, self.grid_updates = state.scans, state.grid_updates
        self.trajectory = list(trajectory)
        self.last_estimate = None
        self._last_swept = None

    # --- what strategies read ---------------------------------------------------------

    @property
    def localized(self) -> bool:
        """True when the pose may be used."""
        return self.localizer.localized

    def pose_now(self) -> Pose2D:
        """The believed pose now (the last scan's estimate moved on by dead reckoning)."""
        return self.localizer.pose_now(self.dead_reckoning.pose)

    @property
    def swept(self) -> NDArray[np.bool_]:
        """The floor cleaned so far, a mask over the robot's grid ``[row, col]``."""
        return self.map.layer(SWEPT)

    def swept_area_m2(self) -> float:
        """[m²] the floor cleaned so far, as the robot believes."""
        return float(self.swept.sum()) * self.map.resolution_m**2

    def _body_corners(self, pose: Pose2D) -> NDArray[np.float64]:
        """The footprint rectangle's corners at ``pose``, map frame [m]."""
        fp = self.profile.footprint
        hx, hy = 0.5 * fp.length_m, 0.5 * fp.width_m
        body = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
        body[:, 0] += fp.centre_offset_x_m
        return transform_points(pose, body)

    def _mark_swept(self, pose: Pose2D) -> None:
        """The cleaning strip from the last marked pose to ``pose``: a quadrilateral of the
        cleaning width, swept by the head across the robot's x axis."""
        previous = self._last_swept or pose
        self._last_swept = pose
        half = 0.5 * self.profile.cleaning_width_m
        corners = []
        for p, side in ((previous, 1.0), (pose, 1.0), (pose, -1.0), (previous, -1.0)):
            nx, ny = -math.sin(p.theta_rad), math.cos(p.theta_rad)
            corners.append((p.x_m + side * half * nx, p.y_m + side * half * ny))
        grid = self.map
        xs = np.array([c[0] for c in corners])
        ys = np.array([c[1] for c in corners])
        grid.ensure_contains(float(xs.min()), float(xs.max()), float(ys.min()), float(ys.max()))
        res = grid.resolution_m
        polygon = np.stack(
            [(xs - grid.origin_x_m) / res - 0.5, (ys - grid.origin_y_m) / res - 0.5], axis=1
        )
        swept = self.swept.view(np.uint8)
        cv2.fillPoly(
            swept, [np.round(polygon * 16).astype(np.int32)], 1, lineType=cv2.LINE_8, shift=4
        )
