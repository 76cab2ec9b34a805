"""The localizer: the robot's pose in the map, whether it can be trusted, and seed 002's
global relocalization when it cannot.

While **localized**, every scan goes to the tracker (:mod:`floorbot.localization.tracking`:
dead reckoning, scan-to-map refinement, the walls' axes). The pose is localized while the
filter's uncertainty is small (``localized_std_m``, ``localized_std_rad``) and a scan fitted
the map within the last ``lost_after_s`` (while the robot builds its map, only the
second: the map shares the pose's uncertainty).

A robot carried elsewhere (kidnapped) does not move by its wheels, so its uncertainty
stays small: what gives it away is that the scans stop fitting the map (at least ten scans
that saw what the map knows, and none fitted, for ``lost_after_s``). After that, or when
the uncertainty grew too large, the pose is **lost**: an
event goes to the session log, and a fresh **submap** (:mod:`floorbot.localization.submap`)
collects the scans from then on. Every ``relocalize_every_s``, once the submap holds
enough (``submap_min_scans`` scans, having turned ``submap_min_turn_rad`` or driven
``submap_min_distance_m``), seed 002's global relocalization
(:mod:`floorbot.localization.relocalize`) matches it against the global map; a confident
answer puts the pose back (event "relocalized") and tracking resumes. A start at an unknown
pose is a robot lost from the first scan.

Frames: map frame [m, rad]; dead reckoning's odometry frame for the ``odometry`` inputs.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from floorbot.geometry import Pose2D
from floorbot.localization.filter import MotionNoise
from floorbot.localization.submap import Submap
from floorbot.localization.tracking import FixSource, Tracker, TrackerState, TrackingParams
from floorbot.mapping.grid import OccupancyGrid
from floorbot.perception import VirtualScan

#: A global relocalizer: from the submap of the scans since the robot got lost, the pose
#: now (map frame), or None when it cannot tell.
Relocalizer = Callable[[Submap], "Relocalization | None"]


@dataclass(frozen=True)
class Relocalization:
    """A global relocalization's answer: the pose now, its covariance (3, 3), the share of
    the submap's rays that agree with the global map, and a line for the log."""

    pose: Pose2D
    covariance: NDArray[np.float64]
    agreement: float
    detail: str


@dataclass(frozen=True)
class LocalizerParams:
    """Attributes:
    lost_after_s: [s] without a scan fitting the map for this long, the pose is lost.
    localized_std_m: [m] above this position std the pose is lost.
    localized_std_rad: [rad] above this heading std the pose is lost.
    relocalize_every_s: [s] how often relocalization is tried while lost.
    submap_min_scans: scans the submap needs before relocalization is tried.
    submap_min_turn_rad, submap_min_distance_m: [rad], [m] and how far the robot must have
        turned or driven since it got lost (one view of one wall says little).
    submap_max_scans: a submap this full is started afresh (its errors grow).
    reanchor_after_s: [s] while the robot builds its map (no map file), lost this long
        without a relocalization, it goes on from where dead reckoning says it is: the
        map is its own, drawn from these very poses, so there is no other frame to be
        right in, and standing still for good cleans nothing. The map may show a wall
        twice where it was re-anchored; the event log says so.
    reanchor_grace_s: [s] after a re-anchoring, scans that do not fit do not make the
        robot lost again for this long (the map takes in the walls seen from the new
        pose meanwhile).
    tracking: the tracker's parameters.
    """

    lost_after_s: float = 4.0
    localized_std_m: float = 0.10
    localized_std_rad: float = math.radians(5.0)
    relocalize_every_s: float = 1.0
    submap_min_scans: int = 20
    submap_min_turn_rad: float = math.radians(150.0)
    submap_min_distance_m: float = 1.0
    submap_max_scans: int = 600
    reanchor_after_s: float = 30.0
    reanchor_grace_s: float = 15.0
    tracking: TrackingParams = field(default_factory=TrackingParams)


@dataclass(frozen=True)
class PoseEstimate:
    """The localizer's belief at the time of a scan.

    Attributes:
        t_s: [s] session clock time of the scan.
        pose: map frame.
        covariance: (3, 3) over (x [m], y [m], theta [rad]).
        localized: True when the pose may be used.
        source: what the last change of the pose came from.
        inlier_fraction: share of the scan's points on walls at the pose (NaN: no fix).
    """

    t_s: float
    pose: Pose2D
    covariance: NDArray[np.float64]
    localized: bool
    source: FixSource
    inlier_fraction: float

    @property
    def position_std_m(self) -> float:
        """[m] std of the position along its worst direction."""
        return math.sqrt(max(float(np.linalg.eigvalsh(self.covariance[:2, :2]).max()), 0.0))

    @property
    def heading_std_rad(self) -> float:
        """[rad] std of the heading."""
        return math.sqrt(max(float(self.covariance[2, 2]), 0.0))


@dataclass(frozen=True)
class LocalizerState:
    """What a :class:`Localizer` carries, to save and restore it (a resumed session). The
    submap of a lost robot is not kept: a restored lost robot starts a fresh one.

    Attributes:
        tracker: the tracker's state (the pose filter in it).
        localized: whether the pose could be used.
        last_attempt_s, lost_since_s: [s] session times of the last relocalization
            attempt and of the loss (None: not lost).
        relocalizations, losses: counts so far.
        lost_time_s: [s] time spent lost so far.
        reanchors: re-anchorings so far; grace_until_s: [s] the end of the last one's
            grace (``LocalizerParams.reanchor_grace_s``).
    """

    tracker: TrackerState
    localized: bool
    last_attempt_s: float
    lost_since_s: float | None
    relocalizations: int
    losses: int
    lost_time_s: float
    reanchors: int = 0
    grace_until_s: float = -math.inf


class Localizer:
    """See the module docstring.

    Args:
        reference: the global map (a map file's grid, or the grid the robot is building;
            read, never written here).
        start: the start pose and its covariance, or None for an unknown start.
        noise: dead reckoning's noise.
        params: see :class:`LocalizerParams`.
        relocalize: seed 002's global relocalization, or None (then a lost robot stays
            lost: its pose is reported, never as localized).
        log: called with (kind, detail) for events ("lost", "relocalized").
        building_map: the reference is the map the robot is building from these poses
            (exploring): the pose is then lost only when the scans stop fitting it, never
            for its uncertainty alone (the map shares it).
    """

    def __init__(
        self,
        reference: OccupancyGrid,
        start: tuple[Pose2D, NDArray[np.float64]] | None,
        noise: MotionNoise | None = None,
        params: LocalizerParams | None = None,
        relocalize: Relocalizer | None = None,
        log: Callable[[str, str], None] | None = None,
        building_map: bool = False,
    ) -> None:
        self.params = params or LocalizerParams()
        self.building_map = building_map
        self._noise = noise
        self._relocalize = relocalize
        self._log = log or (lambda kind, detail: None)
        pose, cov = start if start is not None else (Pose2D(0.0, 0.0, 0.0), np.diag([1e4] * 3))
        self.tracker = Tracker(
            reference, (pose, cov), noise, self.params.tracking, self._log, building_map
        )
        self._localized = start is not None
        self._submap: Submap | None = None
        self._last_attempt_s = -math.inf
        self._lost_since_s: float | None = None
        self.last: PoseEstimate | None = None
        self.relocalizations = 0
        self.losses = 0
        self.lost_time_s = 0.0
        self.reanchors = 0
        self._grace_until_s = -math.inf

    @property
    def localized(self) -> bool:
        """True when the current pose may be used."""
        return self._localized

    @property
    def reference(self) -> OccupancyGrid:
        """The global map."""
        return self.tracker.reference

    def pose_now(self, odometry_now: Pose2D) -> Pose2D:
        """The pose now: the last estimate moved on by dead reckoning since its scan."""
        return self.tracker.pose_now(odometry_now)

    def on_scan(self, scan: VirtualScan, odometry: Pose2D, t_s: float) -> PoseEstimate:
        """Take a new scan, seen with the robot at ``odometry`` (dead reckoning's pose at
        the scan's time), at session time ``t_s`` [s]."""
        if self.last is not None and not self._localized:
            self.lost_time_s += max(0.0, t_s - self.last.t_s)
        result = self.tracker.on_scan(scan, odometry, t_s)
        source, inliers = result.source, result.inlier_fraction
        if self._localized:
            self._check_still_localized(t_s)
        if not self._localized:
            found = self._while_lost(scan, odometry, t_s)
            if found is not None:
                source, inliers = "relocalized", found
        f = self.tracker.filter
        self.last = PoseEstimate(t_s, f.pose, f.covariance.copy(), self._localized, source, inliers)
        return self.last

    def to_state(self) -> LocalizerState:
        """What the localizer carries (see :class:`LocalizerState`)."""
        return LocalizerState(
            self.tracker.to_state(), self._localized, self._last_attempt_s,
            self._lost_since_s, self.relocalizations, self.losses, self.lost_time_s,
            self.reanchors, self._grace_until_s,
        )  # fmt: skip

    def restore(self, state: LocalizerState) -> None:
        """Carry ``state`` again (the reference map is restored by its owner)."""
        self.tracker.restore(state.tracker)
        self._localized = state.localized
        self._last_attempt_s, self._lost_since_s = state.last_attempt_s, state.lost_since_s
        self.relocalizations, self.losses = state.relocalizations, state.losses
        self.lost_time_s = state.lost_time_s
        self.reanchors, self._grace_until_s = state.reanchors, state.grace_until_s
        self._submap = None
        self.last = None

    def _check_still_localized(self, t_s: float) -> None:
        p = self.params
        f = self.tracker.filter
        since = self.tracker.misfit_since_s
        if t_s < self._grace_until_s:
            return
        if since is not None and t_s - since > p.lost_after_s and self.tracker.misfits >= 10:
            why = f"the scans have not fitted the map for {t_s - since:.0f} s"
        elif self.building_map:
            # the map is built from these poses: its own drift is no reason to be lost
            return
        elif f.position_std_m > p.localized_std_m or f.heading_std_rad > p.localized_std_rad:
            why = (
                f"dead reckoning alone too long (±{100 * f.position_std_m:.0f} cm, "
                f"±{math.degrees(f.heading_std_rad):.0f}°)"
            )
        else:
            return
        self._localized = False
        self.losses += 1
        self._submap = None
        self._lost_since_s = t_s
        self._log("lost", f"{why}: relocalizing")

    def _while_lost(self, scan: VirtualScan, odometry: Pose2D, t_s: float) -> float | None:
        """Feed the submap; try seed 002's relocalization when it holds enough."""
        p = self.params
        if self._submap is None or self._submap.scans >= p.submap_max_scans:
            self._submap = Submap(self._noise, hit_range_m=self.params.tracking.hit_range_m)
        submap = self._submap
        submap.add(scan, odometry, t_s)
        lost_since = self._lost_since_s
        if self.building_map and lost_since is not None and t_s - lost_since >= p.reanchor_after_s:
            self._localized = True
            self._submap = None
            self.reanchors += 1
            self._grace_until_s = t_s + p.reanchor_grace_s
            self.tracker.misfit_since_s, self.tracker.misfits = None, 0
            self._log(
                "relocalized",
                f"not relocalized in {p.reanchor_after_s:.0f} s: going on from dead "
                "reckoning (the map is the robot's own; it may show walls twice here)",
            )
            return math.nan
        if self._relocalize is None or t_s - self._last_attempt_s < p.relocalize_every_s:
            return None
        enough_motion = (
            submap.rotation_rad >= p.submap_min_turn_rad
            or submap.distance_m >= p.submap_min_distance_m
        )
        if submap.scans < p.submap_min_scans or not enough_motion:
            return None
        self._last_attempt_s = t_s
        found = self._relocalize(submap)
        if found is None:
            return None
        self.tracker.reset(found.pose, found.covariance)
        self.tracker.last_fix_s = t_s
        self._localized = True
        self._submap = None
        self.relocalizations += 1
        self._log("relocalized", found.detail)
        return found.agreement
