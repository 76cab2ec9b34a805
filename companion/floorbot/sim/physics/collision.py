"""The robot's rectangular footprint against the raster's blocking mask.

The footprint (robot frame: x forward, y left, rectangle centred ``centre_offset_x_m``
ahead of the axle) is represented by sample points: its perimeter every half cell and its
interior every cell. A pose collides when any sample falls in a blocking cell (points off
the grid are clamped onto the outside ring, which blocks). Because the raster marks every
cell an obstacle touches and obstacles are at least a cell wide, a free verdict means the
true rectangle is clear of the true obstacle (up to a sliver thinner than half a cell at a
corner).

:meth:`CollisionChecker.resolve_motion` walks a motion in sub-steps no longer than half a
cell (at the footprint's farthest corner, so turns count too), so nothing is tunnelled
through whatever the step; at the first colliding sub-step it bisects back to the last
free pose to within :data:`BISECTION_TOLERANCE_M`. The robot never ends a step in collision.

Contacts are counted as events (:class:`ContactState`): one begins when a motion collides
while not already in contact, and ends only once the footprint grown by
``release_margin_m`` is free, so a robot grinding along a wall counts one contact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.geometry import Pose2D, interpolate_pose, wrap_angle
from floorbot.robot_profile import Footprint, RobotProfile
from floorbot.sim.world.raster import WorldRaster

BISECTION_TOLERANCE_M = 0.001
"""The stop pose is within this distance [m] of the first contact along the motion."""


@dataclass(frozen=True)
class MotionResult:
    """Where a motion ended and whether it was stopped by a collision."""

    pose: Pose2D
    collided: bool


@dataclass(frozen=True)
class ContactState:
    """Contact-event bookkeeping (explicit state, updated by :meth:`after`).

    Attributes:
        events: contacts begun so far.
        in_contact: touching, or not yet ``release_margin_m`` clear since the last touch.
        started: the last update began a new contact.
    """

    events: int = 0
    in_contact: bool = False
    started: bool = False

    def after(self, collided: bool, separated: bool) -> ContactState:
        """The state after one motion that ``collided`` (or not) and ended ``separated``."""
        if collided:
            new = not self.in_contact
            return ContactState(self.events + int(new), True, new)
        return ContactState(self.events, self.in_contact and not separated, False)


def footprint_samples(
    footprint: Footprint, spacing_m: float, margin_m: float = 0.0
) -> NDArray[np.float64]:
    """Robot-frame sample points (K, 2) [m] of the footprint grown by ``margin_m``:
    the perimeter every ``spacing_m / 2`` and the interior every ``spacing_m``."""
    half_l = 0.5 * footprint.length_m + margin_m
    half_w = 0.5 * footprint.width_m + margin_m
    cx = footprint.centre_offset_x_m

    def ticks(half: float, step: float) -> NDArray[np.float64]:
        count = max(1, math.ceil(2.0 * half / step))
        return np.linspace(-half, half, count + 1)

    us, vs = ticks(half_l, 0.5 * spacing_m), ticks(half_w, 0.5 * spacing_m)
    perimeter = [
        np.stack([us, np.full_like(us, -half_w)], axis=1),
        np.stack([us, np.full_like(us, half_w)], axis=1),
        np.stack([np.full_like(vs, -half_l), vs], axis=1),
        np.stack([np.full_like(vs, half_l), vs], axis=1),
    ]
    gu, gv = np.meshgrid(ticks(half_l, spacing_m)[1:-1], ticks(half_w, spacing_m)[1:-1])
    interior = np.stack([gu.ravel(), gv.ravel()], axis=1)
    points = np.concatenate([*perimeter, interior], axis=0)
    points[:, 0] += cx
    return np.unique(points, axis=0)


class CollisionChecker:
    """Footprint-vs-mask checks for one robot in one raster (no mutable state)."""

    def __init__(
        self,
        blocking_mask: NDArray[np.bool_],
        origin_x_m: float,
        origin_y_m: float,
        resolution_m: float,
        footprint: Footprint,
        *,
        release_margin_m: float = 0.01,
    ) -> None:
        """``blocking_mask[row, col]`` (row = y) with the grid geometry of its raster."""
        self.resolution_m = resolution_m
        self.footprint = footprint
        self._points = footprint_samples(footprint, resolution_m)
        self._release_points = footprint_samples(footprint, resolution_m, release_margin_m)
        self._reach_m = footprint.reach_radius_m
        # A blocked border wider than the footprint's reach (plus the release margin):
        # every sample of a pose whose centre is on the grid then indexes inside the
        # padded mask, so no clipping is needed on this hot path.
        pad = math.ceil((self._reach_m + release_margin_m) / resolution_m) + 2
        padded = np.pad(blocking_mask, pad, mode="constant", constant_values=True)
        self._rows, self._cols = padded.shape
        self._mask = np.ascontiguousarray(padded).ravel()
        self._origin = (origin_x_m - pad * resolution_m, origin_y_m - pad * resolution_m)
        # [cells] from each cell's centre to the nearest blocking cell's centre: a pose whose
        # centre cell is farther than a sample's reach + sqrt(2) cells from everything that
        # blocks has every sample in a free cell (the sample and the centre each lie within
        # half a diagonal of their cells' centres), so most checks need no sample at all
        clearance = cv2.distanceTransform(
            (~padded).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE
        )
        self._clearance = np.asarray(clearance, dtype=np.float32).ravel()
        self._clear_body, self._clear_release = (
            float(np.hypot(points[:, 0], points[:, 1]).max()) / resolution_m + 1.5
            for points in (self._points, self._release_points)
        )
        rows, cols = blocking_mask.shape
        self._centre_box = (
            origin_x_m,
            origin_y_m,
            origin_x_m + cols * resolution_m,
            origin_y_m + rows * resolution_m,
        )

    @classmethod
    def for_robot(cls, raster: WorldRaster, profile: RobotProfile) -> CollisionChecker:
        """Checker for ``profile``'s footprint against what blocks a robot of its height."""
        return cls(
            raster.blocking_mask(profile.height_m),
            raster.origin_x_m,
            raster.origin_y_m,
            raster.resolution_m,
            profile.footprint,
        )

    def _hits(self, pose: Pose2D, points: NDArray[np.float64], clear_cells: float) -> bool:
        x0, y0, x1, y1 = self._centre_box
        if not (x0 <= pose.x_m < x1 and y0 <= pose.y_m < y1):
            return True  # the axle centre is off the world: outside everything
        inv = 1.0 / self.resolution_m
        centre = int((pose.y_m - self._origin[1]) * inv) * self._cols + int(
            (pose.x_m - self._origin[0]) * inv
        )
        if self._clearance[centre] > clear_cells:
            return False  # nothing that blocks within the samples' reach
        c, s = math.cos(pose.theta_rad), math.sin(pose.theta_rad)
        u = points[:, 0]
        v = points[:, 1]
        col = ((pose.x_m - self._origin[0] + c * u - s * v) * inv).astype(np.int64)
        row = ((pose.y_m - self._origin[1] + s * u + c * v) * inv).astype(np.int64)
        return bool(self._mask[row * self._cols + col].any())

    def collides(self, pose: Pose2D) -> bool:
        """True when the footprint at ``pose`` overlaps a blocking cell (or leaves the grid)."""
        return self._hits(pose, self._points, self._clear_body)

    def is_separated(self, pose: Pose2D) -> bool:
        """True when the footprint grown by the release margin is clear."""
        return not self._hits(pose, self._release_points, self._clear_release)

    def travel_m(self, pose_from: Pose2D, pose_to: Pose2D) -> float:
        """Upper bound of how far any footprint point moves between the poses [m]."""
        turn = abs(wrap_angle(pose_to.theta_rad - pose_from.theta_rad))
        shift = math.hypot(pose_to.x_m - pose_from.x_m, pose_to.y_m - pose_from.y_m)
        return shift + turn * self._reach_m

    def resolve_motion(
        self, pose_from: Pose2D, pose_to: Pose2D, *, from_is_free: bool = False
    ) -> MotionResult:
        """Move from ``pose_from`` towards ``pose_to``; stop at the last free pose on contact.

        A ``pose_from`` already in collision (a bad start, a door shut on the robot) can
        only move to a free ``pose_to``; otherwise it stays where it is. A caller that
        knows ``pose_from`` is free (the result of the last motion) says so with
        ``from_is_free`` and saves that check.
        """
        if not from_is_free and self.collides(pose_from):
            if self.collides(pose_to):
                return MotionResult(pose_from, True)
            return MotionResult(pose_to, False)
        travel = self.travel_m(pose_from, pose_to)
        steps = max(1, math.ceil(travel / (0.5 * self.resolution_m)))
        free_fraction = 0.0
        for index in range(1, steps + 1):
            fraction = index / steps
            pose = pose_to if index == steps else interpolate_pose(pose_from, pose_to, fraction)
            if self.collides(pose):
                return MotionResult(
                    self._bisect(pose_from, pose_to, free_fraction, fraction, travel), True
                )
            free_fraction = fraction
        return MotionResult(pose_to, False)

    def _bisect(
        self, pose_from: Pose2D, pose_to: Pose2D, free: float, blocked: float, travel: float
    ) -> Pose2D:
        while (blocked - free) * travel > BISECTION_TOLERANCE_M:
            middle = 0.5 * (free + blocked)
            if self.collides(interpolate_pose(pose_from, pose_to, middle)):
                blocked = middle
            else:
                free = middle
        return pose_from if free == 0.0 else interpolate_pose(pose_from, pose_to, free)

    def move(
        self,
        pose_from: Pose2D,
        pose_to: Pose2D,
        contact: ContactState,
        *,
        from_is_free: bool = False,
    ) -> tuple[MotionResult, ContactState]:
        """:meth:`resolve_motion` plus the contact-event update."""
        result = self.resolve_motion(pose_from, pose_to, from_is_free=from_is_free)
        separated = False
        if not result.collided and contact.in_contact:
            separated = self.is_separated(result.pose)
        return result, contact.after(result.collided, separated)
