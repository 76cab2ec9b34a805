"""Ground-truth coverage: what could be cleaned, and what the robot actually cleaned.

Evaluator-style and independent of what the robot believes: it uses the world raster and
the true trajectory only.

Cleanable area (:func:`cleanable_area`), on a coverage grid ``grid[row, col]`` (row = y,
same origin as the raster, default 0.02 m cells): a coverage cell is blocked when any
raster cell inside it blocks a robot of the profile's height (a table top at 0.70 m does
not, its legs do); the robot's reachable poses and what its strip can sweep from them are
:mod:`floorbot.sim.eval.reach`'s: the exact footprint rectangle at 72 headings, so the
cleanable area is what the real rectangle could ever clean (up to the grid's
discretisation): a rectangle's strip does not reach into an inside corner, where an
inscribed disc would.

Covered area (:class:`CoverageTracker`): the cleaning strip is a segment cleaning_width
wide, perpendicular to the heading and centred on the axle centre. Between consecutive
poses it sweeps the quadrilateral of the two segments, filled with cv2.fillConvexPoly
(or, when the robot turned so much the segments cross, two triangles about the crossing).
Across the strip a cell counts when its centre is inside; along the motion the fill is
inclusive, so a pass may cover one cell column more than its length.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.geometry import Pose2D, wrap_angle
from floorbot.robot_profile import RobotProfile
from floorbot.sim.eval.reach import reachable_and_cleanable
from floorbot.sim.world.raster import WorldRaster

SHIFT = 8
_SCALE = float(1 << SHIFT)
_EPS = 1e-9


@dataclass(frozen=True, eq=False)
class CleanableArea:
    """The coverage grid of a world (see the module doc). All masks are ``[row, col]``,
    row = y, read-only.

    Attributes:
        origin_x_m, origin_y_m: world position of the lower-left corner of cell [0, 0] [m].
        resolution_m: cell size [m].
        blocked: the cell blocks the robot (or is off the map).
        reachable: the axle centre can be at the cell centre (at some heading).
        cleanable: the cleaning strip can sweep it.
    """

    origin_x_m: float
    origin_y_m: float
    resolution_m: float
    blocked: NDArray[np.bool_]
    reachable: NDArray[np.bool_]
    cleanable: NDArray[np.bool_]

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols)."""
        rows, cols = self.blocked.shape
        return rows, cols

    @property
    def cell_area_m2(self) -> float:
        """Area of one cell [m^2]."""
        return self.resolution_m * self.resolution_m

    @property
    def cleanable_area_m2(self) -> float:
        """Total cleanable area [m^2]."""
        return int(np.count_nonzero(self.cleanable)) * self.cell_area_m2

    def world_to_cell(self, x_m: float, y_m: float) -> tuple[int, int]:
        """(row, col) of a world point [m] (may be off the grid)."""
        return (
            math.floor((y_m - self.origin_y_m) / self.resolution_m),
            math.floor((x_m - self.origin_x_m) / self.resolution_m),
        )


def downsample_blocked(mask: NDArray[np.bool_], factor: int) -> NDArray[np.bool_]:
    """Block-OR ``mask`` by an integer ``factor``; a partial block at the edge is blocked."""
    rows, cols = mask.shape
    out_rows, out_cols = -(-rows // factor), -(-cols // factor)
    padded = np.ones((out_rows * factor, out_cols * factor), dtype=np.bool_)
    padded[:rows, :cols] = mask
    blocks = padded.reshape(out_rows, factor, out_cols, factor)
    return np.asarray(blocks.any(axis=(1, 3)), dtype=np.bool_)


def cleanable_area(
    raster: WorldRaster,
    profile: RobotProfile,
    start: Pose2D,
    resolution_m: float = 0.02,
) -> CleanableArea:
    """The cleanable area of ``raster`` for ``profile`` starting at ``start`` (module doc).

    ``resolution_m`` must be a whole multiple of the raster's. Raises ValueError when no
    free pose lies within the footprint's reach of the start pose.
    """
    ratio = resolution_m / raster.resolution_m
    factor = round(ratio)
    if factor < 1 or abs(ratio - factor) > 1e-6:
        raise ValueError(
            f"coverage resolution {resolution_m} m is not a whole multiple of the raster's "
            f"{raster.resolution_m} m"
        )
    blocked = downsample_blocked(raster.blocking_mask(profile.height_m), factor)
    reachable, cleanable = reachable_and_cleanable(
        blocked,
        resolution_m,
        (raster.origin_x_m, raster.origin_y_m),
        (start.x_m, start.y_m),
        start.theta_rad,
        profile.footprint,
        profile.cleaning_width_m,
    )
    for array in (blocked, reachable, cleanable):
        array.setflags(write=False)
    return CleanableArea(
        raster.origin_x_m, raster.origin_y_m, resolution_m, blocked, reachable, cleanable
    )


@dataclass(frozen=True)
class CoverageReport:
    """Coverage figures.

    Attributes:
        fraction: covered cleanable area / cleanable area (0..1).
        covered_area_m2: cleanable area swept by the strip [m^2].
        cleanable_area_m2: see :func:`cleanable_area` [m^2].
        path_length_m: distance travelled by the axle centre [m].
        turns: turns as defined by :class:`CoverageTracker`.
    """

    fraction: float
    covered_area_m2: float
    cleanable_area_m2: float
    path_length_m: float
    turns: int


@dataclass(frozen=True)
class TrackerState:
    """What a :class:`CoverageTracker` holds, to save and restore it (a resumed session).

    Attributes:
        covered: ``[row, col]`` 1 where the strip swept the cell (uint8).
        last_pose: the last pose added, or None.
        path_length_m: [m] so far.
        turns: so far.
        episode: the turning episode under way: direction (-1, 0, +1), angle [rad], and
            whether it was counted.
    """

    covered: NDArray[np.uint8]
    last_pose: Pose2D | None
    path_length_m: float
    turns: int
    episode: tuple[int, float, bool]


class CoverageTracker:
    """Marks the cleaning strip along the true trajectory and counts length and turns.

    Turns: a step is *turning* when the heading changes and either the axle centre stays
    put (an in-place rotation) or the path curvature |dtheta| / ds is at least
    ``turn_curvature_per_m`` (default 2 /m, a radius of 0.5 m or tighter). Consecutive
    turning steps in the same direction form one turning episode (steps where the robot
    does not move at all neither end nor extend it; a straight step or a turn the other
    way ends it). An episode counts as ONE turn once its accumulated heading change
    exceeds ``turn_angle_rad`` (default 45 deg): a 90 deg corner, a 180 deg U-turn and a
    full spin in place are each one turn; drifting, gentle curves and wiggles are none.

    State is explicit: the covered mask, the last pose, and the counters below.
    """

    def __init__(
        self,
        area: CleanableArea,
        cleaning_width_m: float,
        *,
        turn_angle_rad: float = math.pi / 4,
        turn_curvature_per_m: float = 2.0,
    ) -> None:
        self.area = area
        self.cleaning_width_m = cleaning_width_m
        self.turn_angle_rad = turn_angle_rad
        self.turn_curvature_per_m = turn_curvature_per_m
        self._covered = np.zeros(area.shape, dtype=np.uint8)
        # lateral edges pulled in half a cell: a cell counts when its centre is in the strip
        self._half_px = max(0.5 * cleaning_width_m / area.resolution_m - 0.5, 0.0)
        self.last_pose: Pose2D | None = None
        self.path_length_m = 0.0
        self.turns = 0
        self._episode_direction = 0
        self._episode_angle_rad = 0.0
        self._episode_counted = False

    @property
    def covered(self) -> NDArray[np.bool_]:
        """``covered[row, col]``: the strip swept the cell (a copy)."""
        mask: NDArray[np.bool_] = self._covered != 0
        return mask

    def to_state(self) -> TrackerState:
        """A copy of what the tracker holds."""
        episode = (self._episode_direction, self._episode_angle_rad, self._episode_counted)
        return TrackerState(
            self._covered.copy(), self.last_pose, self.path_length_m, self.turns, episode
        )

    def restore(self, state: TrackerState) -> None:
        """Hold ``state`` again.

        Raises:
            ValueError: a coverage mask of another shape than this area's.
        """
        if state.covered.shape != self._covered.shape:
            raise ValueError(
                f"coverage state of shape {state.covered.shape}, the area is {self._covered.shape}"
            )
        self._covered = np.array(state.covered, dtype=np.uint8)
        self.last_pose = None if state.last_pose is None else Pose2D(*state.last_pose)
        self.path_length_m, self.turns = state.path_length_m, state.turns
        direction, angle, counted = state.episode
        self._episode_direction, self._episode_angle_rad = direction, angle
        self._episode_counted = counted

    def _strip_px(self, pose: Pose2D) -> tuple[float, float, float, float]:
        """Left and right strip ends in pixel units (cell centres on integers)."""
        res = self.area.resolution_m
        cx = (pose.x_m - self.area.origin_x_m) / res - 0.5
        cy = (pose.y_m - self.area.origin_y_m) / res - 0.5
        nx, ny = -math.sin(pose.theta_rad) * self._half_px, math.cos(pose.theta_rad) * self._half_px
        return (cx + nx, cy + ny, cx - nx, cy - ny)

    def update(self, pose: Pose2D) -> None:
        """Add the motion from the last pose to ``pose`` (the first call only sets the start)."""
        last = self.last_pose
        self.last_pose = pose
        if last is None:
            return
        step_m = math.hypot(pose.x_m - last.x_m, pose.y_m - last.y_m)
        turn_rad = wrap_angle(pose.theta_rad - last.theta_rad)
        if step_m < _EPS and abs(turn_rad) < _EPS:
            return
        self.path_length_m += step_m
        self._count_turn(step_m, turn_rad)
        self._sweep(self._strip_px(last), self._strip_px(pose))

    def _count_turn(self, step_m: float, turn_rad: float) -> None:
        turning = abs(turn_rad) >= _EPS and (
            step_m < 1e-6 or abs(turn_rad) >= self.turn_curvature_per_m * step_m
        )
        if not turning:
            self._episode_direction = 0
            return
        direction = 1 if turn_rad > 0 else -1
        if direction != self._episode_direction:
            self._episode_direction = direction
            self._episode_angle_rad = 0.0
            self._episode_counted = False
        self._episode_angle_rad += abs(turn_rad)
        if not self._episode_counted and self._episode_angle_rad > self.turn_angle_rad:
            self.turns += 1
            self._episode_counted = True

    def _sweep(
        self, a: tuple[float, float, float, float], b: tuple[float, float, float, float]
    ) -> None:
        l0, r0, l1, r1 = (a[0], a[1]), (a[2], a[3]), (b[0], b[1]), (b[2], b[3])
        crossing = _segment_crossing(l0, r0, l1, r1)
        if crossing is None:
            quad = [l0, r0, r1, l1]
            pixels = _fixed(quad)
            if _is_convex(quad):
                cv2.fillConvexPoly(self._covered, pixels, 1, cv2.LINE_8, SHIFT)
            else:
                cv2.fillPoly(self._covered, [pixels], 1, cv2.LINE_8, SHIFT)
            return
        for triangle in ([l0, l1, crossing], [r0, r1, crossing]):
            cv2.fillConvexPoly(self._covered, _fixed(triangle), 1, cv2.LINE_8, SHIFT)

    def report(self) -> CoverageReport:
        """The coverage figures so far."""
        cleanable = self.area.cleanable
        covered_cells = int(np.count_nonzero((self._covered != 0) & cleanable))
        cleanable_cells = int(np.count_nonzero(cleanable))
        return CoverageReport(
            fraction=covered_cells / cleanable_cells if cleanable_cells else 0.0,
            covered_area_m2=covered_cells * self.area.cell_area_m2,
            cleanable_area_m2=cleanable_cells * self.area.cell_area_m2,
            path_length_m=self.path_length_m,
            turns=self.turns,
        )


def _fixed(points: list[tuple[float, float]]) -> NDArray[np.int32]:
    """Fixed-point pixel coordinates for OpenCV (``SHIFT`` fractional bits)."""
    return np.array([round(v * _SCALE) for p in points for v in p], dtype=np.int32).reshape(-1, 2)


def _cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _segment_crossing(
    p0: tuple[float, float],
    p1: tuple[float, float],
    q0: tuple[float, float],
    q1: tuple[float, float],
) -> tuple[float, float] | None:
    """The point where segments p0-p1 and q0-q1 properly cross, or None."""
    d1, d2 = _cross(q0, q1, p0), _cross(q0, q1, p1)
    if d1 * d2 >= 0.0:
        return None
    d3, d4 = _cross(p0, p1, q0), _cross(p0, p1, q1)
    if d3 * d4 >= 0.0:
        return None
    t = d1 / (d1 - d2)
    return (p0[0] + t * (p1[0] - p0[0]), p0[1] + t * (p1[1] - p0[1]))


def _is_convex(quad: list[tuple[float, float]]) -> bool:
    a, b, c, d = quad
    signs = (_cross(a, b, c), _cross(b, c, d), _cross(c, d, a), _cross(d, a, b))
    return min(signs) >= 0.0 or max(signs) <= 0.0
