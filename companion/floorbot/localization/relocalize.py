"""Global relocalization, seed 002's self-localization: the local map of the last metres
against the global map, by the angles between walls.

1. **Local map**: the submap of the scans since the robot got lost
   (:mod:`floorbot.localization.submap`: built by scan matching, so it is consistent
   where dead reckoning is not), its occupied cells and its free floor.
2. **Segments and corners** of the local map and of the global map
   (:mod:`floorbot.localization.segments`, :mod:`floorbot.localization.corners`).
3. **Voting** (:mod:`floorbot.localization.voting`): roto-translations proposed by pairs
   of corners of compatible angle, Gaussian weights, the best-supported bins.
4. **Refinement by segment matching** (:mod:`floorbot.localization.refine`) of each
   hypothesis, finished by point-to-line least squares of all the submap's obstacle points
   against the global map's wall faces (the tracker's matcher,
   :func:`floorbot.localization.likelihood.match_points`), then **verification** by the
   rays of the recent scans placed at the refined pose: a ray agrees when it ends within
   ``inlier_m`` of a global wall and does not cross one on its way (the camera saw floor
   there). Its share of agreeing rays is a hypothesis' score. Ends near walls alone are
   not enough: in a furnished home there is a wall near almost anything; a wrong pose
   shows itself by rays that run through walls.
5. **Decision**: the best-verified hypothesis is taken only when its share is at least
   ``min_inliers``, its walls run in two directions at least (a corridor's walls fix
   nothing along it), the robot would stand on free floor there, and no other hypothesis
   (at least 0.3 m or 10° away) verifies nearly as well (``min_margin`` below it): in a
   room with two identical corners the robot says "not localized" rather than guess. A
   confident wrong pose is what this step must never produce.

Frames: the submap's own frame for the local map (votes and refinement give the pose of
that frame in the global map); the answer is the robot's pose now, in the global map.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from floorbot.geometry import Pose2D, compose, transform_points
from floorbot.localization.corners import Corner, find_corners
from floorbot.localization.likelihood import DistanceField, MatchParams, match_points
from floorbot.localization.localizer import Relocalization
from floorbot.localization.refine import RefineParams, refine_by_segments
from floorbot.localization.segments import Segment, SegmentParams, segments_from_grid
from floorbot.localization.submap import Submap
from floorbot.localization.tracking import SeenPoints
from floorbot.localization.voting import VotingParams, vote
from floorbot.localization.walls import WallField
from floorbot.mapping.grid import OccupancyGrid


@dataclass(frozen=True)
class RelocalizeParams:
    """Attributes:
    min_local_cells: fewer wall cells in the submap: do not try.
    local_reach_m: [m] how far beyond their ends two of the submap's walls may meet to
        make a corner (the global map's must meet within 0.3 m).
    inlier_m: [m] a local point this close to a global wall verifies.
    min_inliers: the share of agreeing rays a pose needs (a right pose has nearly all;
        wrong ones that pass the margin were seen at 0.78 on hand-made rooms).
    min_margin: the best pose's share must exceed every other hypothesis' by this.
    min_directions: distinct wall directions the refinement must have matched.
    clearance_m: [m] the pose must be at least this far from the global map's walls
        (half the robot's width: it cannot stand closer).
    refresh_s: [s] the global map's features are recomputed at most this often (while
        the robot builds it).
    verify_rays: at most this many rays verify a hypothesis (evenly subsampled).
    ray_step_m: [m] spacing of the samples along a ray in the verification.
    """

    min_local_cells: int = 40
    local_reach_m: float = 1.0
    inlier_m: float = 0.08
    min_inliers: float = 0.85
    min_margin: float = 0.08
    min_directions: int = 2
    clearance_m: float = 0.09
    refresh_s: float = 5.0
    verify_rays: int = 800
    ray_step_m: float = 0.03
    segments: SegmentParams = field(default_factory=lambda: SegmentParams(min_length_m=0.4))
    voting: VotingParams = field(default_factory=VotingParams)
    refine: RefineParams = field(default_factory=RefineParams)
    coarse_match: MatchParams = field(
        default_factory=lambda: MatchParams(correlation=1.0, gate_m=0.3, huber_m=0.1)
    )
    match: MatchParams = field(default_factory=lambda: MatchParams(correlation=1.0))


@dataclass(frozen=True)
class GlobalFeatures:
    """The global map's segments, corners and distance field, from one map version."""

    segments: list[Segment]
    corners: list[Corner]
    distance: DistanceField
    walls: WallField
    version: int


def grid_features(
    grid: OccupancyGrid, params: RelocalizeParams, reach_m: float = 0.3
) -> tuple[list[Segment], list[Corner]]:
    """The wall segments and corners of a grid (its frame), each corner told whether the
    floor inside its opening is free."""
    occupied = grid.occupied()
    free = grid.free()
    origin = (grid.origin_x_m, grid.origin_y_m)
    faces = grid.surface()
    segments = segments_from_grid(faces, grid.resolution_m, origin, params.segments)
    rows, cols = grid.shape

    def is_free(x: float, y: float) -> bool | None:
        r, c = grid.cells_of(np.array([x]), np.array([y]))
        rr, cc = int(r[0]), int(c[0])
        if not (0 <= rr < rows and 0 <= cc < cols):
            return None
        if free[rr, cc]:
            return True
        return False if occupied[rr, cc] else None

    return segments, find_corners(segments, reach_m=reach_m, is_free=is_free)


def global_features(grid: OccupancyGrid, params: RelocalizeParams) -> GlobalFeatures:
    """Segments, corners and distance field of the global map."""
    segments, corners = grid_features(grid, params)
    origin = (grid.origin_x_m, grid.origin_y_m)
    distance = DistanceField.of(grid.occupied(), grid.resolution_m, origin, 0.5)
    walls = WallField.of(
        grid.surface(), grid.resolution_m, origin, free=grid.free(), solid=grid.solid
    )
    return GlobalFeatures(segments, corners, distance, walls, grid.version)


def local_rays(history: Sequence[SeenPoints]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Every ray of the history in the history's frame: (N, 2) origins and ends [m]."""
    origins, ends = [], []
    for seen in history:
        if not len(seen.points):
            continue
        ends.append(transform_points(seen.pose, seen.points))
        o = transform_points(seen.pose, np.array([seen.origin_xy_m]))
        origins.append(np.repeat(o, len(seen.points), axis=0))
    if not ends:
        return np.zeros((0, 2)), np.zeros((0, 2))
    return np.concatenate(origins), np.concatenate(ends)


class GlobalRelocalizer:
    """Seed 002's self-localization against ``reference`` (a
    :data:`floorbot.localization.localizer.Relocalizer`)."""

    def __init__(self, reference: OccupancyGrid, params: RelocalizeParams | None = None) -> None:
        self.reference = reference
        self.params = params or RelocalizeParams()
        self._features: GlobalFeatures | None = None
        self._features_at = -math.inf
        self.attempts = 0
        self.last_reason = ""
        self.last_candidates: list[tuple[float, Pose2D]] = []  # (share, pose), best first

    def features(self, now_s: float = math.inf) -> GlobalFeatures:
        """The global map's features, recomputed when the map changed (at most every
        ``refresh_s``)."""
        f = self._features
        stale = f is None or (
            f.version != self.reference.version
            and now_s - self._features_at >= self.params.refresh_s
        )
        if stale or f is None:
            f = global_features(self.reference, self.params)
            self._features, self._features_at = f, now_s
        return f

    def __call__(self, submap: Submap) -> Relocalization | None:
        """Relocalize from the submap (module docstring); None: not localized."""
        p = self.params
        self.attempts += 1
        walls = int(submap.grid.occupied().sum())
        if walls < p.min_local_cells:
            self.last_reason = f"local map too small ({walls} wall cells)"
            return None
        # the submap saw the walls only as far as the camera reaches: two walls that stop
        # short of meeting still make the corner they meet at (``local_reach_m``)
        local_segments, local_corners = grid_features(submap.grid, p, p.local_reach_m)
        features = self.features()
        if not local_corners or not features.corners:
            self.last_reason = "no corner between walls seen"
            return None
        hypotheses = vote(local_corners, features.corners, p.voting)
        origins, ends = local_rays(submap.seen())
        if len(ends) > p.verify_rays:  # a subsample verifies as well, much faster
            keep = np.linspace(0, len(ends) - 1, p.verify_rays).astype(np.int64)
            origins, ends = origins[keep], ends[keep]
        scored: list[tuple[float, Pose2D, NDArray[np.float64], int]] = []
        points = ends if len(ends) else np.zeros((0, 2))
        wide = np.diag([0.1**2, 0.1**2, math.radians(5.0) ** 2])
        for hyp in hypotheses:
            refined = refine_by_segments(local_segments, features.segments, hyp.pose, p.refine)
            if refined is None:
                continue
            frame = refined.pose  # the submap's frame in the global map
            for stage in (p.coarse_match, p.match):  # wide gate first, then the fine one
                fine = match_points(points, features.walls, frame, wide, stage, origins)
                if fine is not None and fine.inlier_fraction >= 0.5:
                    frame = fine.pose
            robot = compose(frame, submap.pose)
            clearance = features.distance.lookup(np.array([robot.x_m]), np.array([robot.y_m]))[0]
            if float(clearance[0]) < p.clearance_m:
                continue  # the robot cannot stand inside an obstacle
            share = self._verify(origins, ends, frame, features)
            scored.append((share, robot, refined.covariance, refined.directions))
        self.last_candidates = sorted(((s[0], s[1]) for s in scored), key=lambda s: -s[0])
        if not scored:
            self.last_reason = "no hypothesis survived the segment matching"
            return None
        scored.sort(key=lambda s: -s[0])
        share, pose, cov, directions = scored[0]
        rivals = [
            s[0]
            for s in scored[1:]
            if math.hypot(s[1].x_m - pose.x_m, s[1].y_m - pose.y_m) > 0.3
            or abs(math.remainder(s[1].theta_rad - pose.theta_rad, math.tau)) > math.radians(10.0)
        ]
        margin = share - max(rivals, default=0.0)
        if share < p.min_inliers:
            self.last_reason = f"best pose fits only {share:.0%} of the local map"
            return None
        if directions < p.min_directions:
            self.last_reason = "the walls seen run in one direction only"
            return None
        if margin < p.min_margin:
            self.last_reason = f"ambiguous: another pose fits {share - margin:.0%} vs {share:.0%}"
            return None
        floor = np.diag([0.03**2, 0.03**2, math.radians(1.5) ** 2])
        detail = (
            f"at ({pose.x_m:.2f}, {pose.y_m:.2f}) m, "
            f"{math.degrees(math.remainder(pose.theta_rad, math.tau)):.0f}°: "
            f"{share:.0%} of the local map's rays agree, next best {share - margin:.0%}, "
            f"{len(local_corners)} corners seen, {len(hypotheses)} hypotheses"
        )
        self.last_reason = "relocalized"
        return Relocalization(pose, cov + floor, share, detail)

    def _verify(
        self,
        origins: NDArray[np.float64],
        ends: NDArray[np.float64],
        pose: Pose2D,
        features: GlobalFeatures,
    ) -> float:
        """The share of rays that agree with the global map at ``pose`` (module doc)."""
        p = self.params
        o = transform_points(pose, origins)
        e = transform_points(pose, ends)
        d, _, _ = features.distance.lookup(e[:, 0], e[:, 1])
        near = d <= p.inlier_m
        # samples along each ray, up to ``inlier_m`` before its end
        length = np.hypot(*(e - o).T)
        steps = np.arange(0.0, float(length.max(initial=0.0)), p.ray_step_m)
        along = steps[None, :] < (length - p.inlier_m)[:, None]
        unit = (e - o) / np.maximum(length, 1e-9)[:, None]
        xs = o[:, 0:1] + unit[:, 0:1] * steps[None, :]
        ys = o[:, 1:2] + unit[:, 1:2] * steps[None, :]
        dist, _, _ = features.distance.lookup(xs.reshape(-1), ys.reshape(-1))
        inside = (dist.reshape(xs.shape) < 0.5 * p.ray_step_m) & along
        crossed = inside.any(axis=1)
        return float(np.mean(near & ~crossed))
