"""The occupancy grid the robot builds: log-odds evidence from each virtual scan.

Grid layout: ``log_odds[row, col]``; row 0 is the LOWEST y, column 0 the lowest x; cell
(row, col) covers x in ``[origin_x + col * res, origin_x + (col + 1) * res)`` and likewise y
(map frame, metres). Map files store the highest y first; only
:mod:`floorbot.mapping.map_file` flips rows.

Resolution: 3 cm (``GridParams.resolution_m``). The camera's range error near the robot is
3-5 cm (median, docs/vision.md), so finer cells only spread the same evidence thinner; the
coverage planner's cells are 16 cm (the cleaning width), so coarser cells would blur the
walls the localizer matches.

Update rule (the inverse sensor model of a range sensor, in log-odds so evidence adds):

* each ray of a :class:`~floorbot.perception.VirtualScan` clears the cells it crosses from
  the camera up to where it stops (``l_free`` once per cell per scan, however many rays
  cross it); a ray that saw an obstacle marks the cell of the obstacle's foot
  (``l_hit``) — only within ``hit_range_m``, where the camera's ranges are good enough;
* a ray that is not ``known`` clears up to where the floor was seen and marks nothing:
  "unknown" changes nothing beyond that;
* a clear ray clears only up to ``free_range_m``: the far floor is where the segmenter
  errs most;
* the evidence is clamped to ``±clamp``, so a cell seen free many times outweighs one
  phantom obstacle, and a moved chair is forgotten after a few scans.

A cell is occupied above ``occupied_log_odds`` (two agreeing hits on an unknown cell:
one phantom frame never blocks the plan) and free below ``free_log_odds``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.geometry import Pose2D, transform_points
from floorbot.mapping.map_file import OccupancyPlan
from floorbot.perception import VirtualScan

#: The ``source`` of a plan made from a grid the robot built.
BUILT_BY_ROBOT = Path("<built by the robot>")


@dataclass(frozen=True)
class GridParams:
    """The grid's resolution and its inverse sensor model (module docstring).

    Attributes:
        resolution_m: [m] cell size.
        l_hit: log-odds added to the cell of an obstacle's foot.
        l_free: log-odds added (negative) to a cell a ray crosses.
        clamp: evidence stays within ±clamp.
        occupied_log_odds: above this a cell is occupied.
        free_log_odds: below this a cell is free.
        hit_range_m: [m] obstacles farther than this from the camera are not marked.
        free_range_m: [m] a ray clears at most this far from the camera.
        grow_margin_m: [m] the grid grows (by at least this) when a scan reaches within
            this of its edge.
    """

    resolution_m: float = 0.03
    l_hit: float = 0.9
    l_free: float = -0.4
    clamp: float = 5.0
    occupied_log_odds: float = 1.2
    free_log_odds: float = -0.7
    hit_range_m: float = 1.5
    free_range_m: float = 1.6
    grow_margin_m: float = 2.0

    def __post_init__(self) -> None:
        if not self.resolution_m > 0:
            raise ValueError(f"resolution_m must be > 0, got {self.resolution_m}")
        if not (self.l_hit > 0 > self.l_free and self.clamp > 0):
            raise ValueError("l_hit must be > 0, l_free < 0 and clamp > 0")
        if not self.free_log_odds < self.occupied_log_odds:
            raise ValueError("free_log_odds must be below occupied_log_odds")


@dataclass(frozen=True)
class GridState:
    """What an :class:`OccupancyGrid` holds, to save and restore it (a resumed session).

    Attributes:
        resolution_m: [m] cell size (checked on restore: the parameters are the grid's).
        origin_xy_m: [m] map-frame position of cell (0, 0)'s lower-left corner.
        log_odds: the evidence ``[row, col]``.
        layers: the masks that grow with the grid, by name, each ``[row, col]``.
        solid: a map file's grid (see :attr:`OccupancyGrid.solid`).
    """

    resolution_m: float
    origin_xy_m: tuple[float, float]
    log_odds: NDArray[np.float32]
    layers: dict[str, NDArray[np.bool_]]
    solid: bool


@dataclass(frozen=True)
class ScanFootprint:
    """What one scan did to the grid: the cells it cleared and marked (flat indices into
    the grid as it was after the update), for the localizer's local map and for tests."""

    cleared: NDArray[np.int64]
    marked: NDArray[np.int64]


class OccupancyGrid:
    """A log-odds occupancy grid that grows as the robot explores (module docstring).

    Args:
        params: resolution and sensor model.
        origin_xy_m: [m] map-frame position of the lower-left corner of cell (0, 0).
        shape: (rows, cols) to start with.
    """

    def __init__(
        self,
        params: GridParams | None = None,
        origin_xy_m: tuple[float, float] = (-2.0, -2.0),
        shape: tuple[int, int] = (134, 134),
    ) -> None:
        self.params = params or GridParams()
        self.origin_x_m, self.origin_y_m = float(origin_xy_m[0]), float(origin_xy_m[1])
        self.log_odds = np.zeros(shape, dtype=np.float32)
        self.layers: dict[str, NDArray[np.bool_]] = {}  # masks that grow with the grid
        #: True for a map file's grid (walls fill their cells), False for the grid the robot
        #: builds (a wall cell is a cell an obstacle foot fell in)
        self.solid = False
        self.version = 0  # increases with every change (caches key on it)

    # --- geometry ---------------------------------------------------------------------

    @property
    def resolution_m(self) -> float:
        """[m] cell size."""
        return self.params.resolution_m

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols)."""
        rows, cols = self.log_odds.shape
        return int(rows), int(cols)

    def extent_m(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the grid [m]."""
        rows, cols = self.shape
        res = self.resolution_m
        return (
            self.origin_x_m,
            self.origin_x_m + cols * res,
            self.origin_y_m,
            self.origin_y_m + rows * res,
        )

    def cells_of(
        self, x_m: NDArray[np.float64], y_m: NDArray[np.float64]
    ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """(rows, cols) of the cells holding map-frame points (may lie outside the grid)."""
        res = self.resolution_m
        rows = np.floor((np.asarray(y_m) - self.origin_y_m) / res).astype(np.int64)
        cols = np.floor((np.asarray(x_m) - self.origin_x_m) / res).astype(np.int64)
        return rows, cols

    def cell_centres(
        self, rows: NDArray[np.int64], cols: NDArray[np.int64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Map-frame (x, y) [m] of cell centres."""
        res = self.resolution_m
        x = self.origin_x_m + (np.asarray(cols, dtype=np.float64) + 0.5) * res
        y = self.origin_y_m + (np.asarray(rows, dtype=np.float64) + 0.5) * res
        return x, y

    def ensure_contains(self, x_min: float, x_max: float, y_min: float, y_max: float) -> None:
        """Grow the grid (unknown cells) so the box [m] lies inside it with the margin."""
        res, margin = self.resolution_m, self.params.grow_margin_m
        gx0, gx1, gy0, gy1 = self.extent_m()
        pad_left = max(0, math.ceil((gx0 - (x_min - res)) / res))
        pad_right = max(0, math.ceil((x_max + res - gx1) / res))
        pad_bottom = max(0, math.ceil((gy0 - (y_min - res)) / res))
        pad_top = max(0, math.ceil((y_max + res - gy1) / res))
        if not (pad_left or pad_right or pad_bottom or pad_top):
            return
        step = math.ceil(margin / res)  # grow in chunks, not a cell at a time
        pads = [p + step if p else 0 for p in (pad_bottom, pad_top, pad_left, pad_right)]
        widths = ((pads[0], pads[1]), (pads[2], pads[3]))
        self.log_odds = np.pad(self.log_odds, widths, constant_values=0.0)
        for name, layer in self.layers.items():
            self.layers[name] = np.pad(layer, widths, constant_values=False)
        self.origin_x_m -= pads[2] * res
        self.origin_y_m -= pads[0] * res
        self.version += 1

    def layer(self, name: str) -> NDArray[np.bool_]:
        """A boolean mask ``[row, col]`` over the grid that grows with it (e.g. the floor
        cleaned so far), created all False on first use."""
        if name not in self.layers:
            self.layers[name] = np.zeros(self.shape, dtype=np.bool_)
        return self.layers[name]

    # --- state ------------------------------------------------------------------------

    def to_state(self) -> GridState:
        """A copy of what the grid holds."""
        return GridState(
            self.resolution_m,
            (self.origin_x_m, self.origin_y_m),
            self.log_odds.copy(),
            {name: layer.copy() for name, layer in self.layers.items()},
            self.solid,
        )

    def restore(self, state: GridState) -> None:
        """Hold ``state`` again (its arrays are copied).

        Raises:
            ValueError: another resolution, or layers of another shape than the evidence.
        """
        if abs(state.resolution_m - self.resolution_m) > 1e-12:
            raise ValueError(
                f"grid state at {state.resolution_m} m cells, this grid has {self.resolution_m} m"
            )
        shape = state.log_odds.shape
        if len(shape) != 2 or any(layer.shape != shape for layer in state.layers.values()):
            raise ValueError(f"grid state: layers must match the evidence's shape {shape}")
        self.origin_x_m, self.origin_y_m = map(float, state.origin_xy_m)
        self.log_odds = np.array(state.log_odds, dtype=np.float32)
        self.layers = {name: np.array(m, dtype=np.bool_) for name, m in state.layers.items()}
        self.solid = state.solid
        self.version += 1

    # --- evidence ---------------------------------------------------------------------

    def occupied(self) -> NDArray[np.bool_]:
        """Cells believed occupied, ``[row, col]``."""
        return self.log_odds > self.params.occupied_log_odds

    def free(self) -> NDArray[np.bool_]:
        """Cells believed free, ``[row, col]``."""
        return self.log_odds < self.params.free_log_odds

    def surface(self, min_log_odds: float | None = None) -> NDArray[np.bool_]:
        """Occupied cells (above ``min_log_odds``, default the occupied threshold) with a
        free cell among their 8 neighbours: the faces of walls and furniture that a camera
        can see. A wall drawn 10 cm thick in a map file has two faces 10 cm apart; a wall
        the robot mapped has only the face it saw. Matching faces with faces keeps half a
        wall's thickness of error out of the pose."""
        threshold = self.params.occupied_log_odds if min_log_odds is None else min_log_odds
        return surface_of(self.log_odds > threshold, self.free())

    def probability(self) -> NDArray[np.float64]:
        """Occupancy probability of every cell (0.5 = never seen)."""
        return 1.0 / (1.0 + np.exp(-self.log_odds.astype(np.float64)))

    def to_plan(self) -> OccupancyPlan:
        """The grid as a trinary occupancy plan (0 free, 100 occupied, -1 unknown)."""
        occupancy = np.full(self.shape, -1, dtype=np.int8)
        occupancy[self.free()] = 0
        occupancy[self.occupied()] = 100
        occupancy.setflags(write=False)
        res, x0, y0 = self.resolution_m, self.origin_x_m, self.origin_y_m
        return OccupancyPlan(occupancy, res, x0, y0, 0.0, source=BUILT_BY_ROBOT)

    @classmethod
    def from_plan(cls, plan: OccupancyPlan, params: GridParams | None = None) -> OccupancyGrid:
        """A grid holding a map file's occupancy as settled evidence (``±clamp``), at the
        map's own resolution; a map rotated against its frame is refused."""
        if abs(plan.origin_yaw_rad) > 1e-9:
            raise ValueError(
                f"{plan.source}: a map rotated against its frame (origin yaw "
                f"{plan.origin_yaw_rad:g} rad) is not supported; expected yaw 0"
            )
        base = params or GridParams()
        grid = cls(
            GridParams(**{**base.__dict__, "resolution_m": plan.resolution_m}),
            (plan.origin_x_m, plan.origin_y_m),
            plan.occupancy.shape,
        )
        occ = plan.occupancy
        clamp = grid.params.clamp
        grid.log_odds[occ == 0] = -clamp
        grid.log_odds[occ >= 65] = clamp
        between = (occ > 0) & (occ < 65)
        p = np.clip(occ[between].astype(np.float64) / 100.0, 0.01, 0.99)
        grid.log_odds[between] = np.log(p / (1.0 - p)).astype(np.float32)
        grid.solid = True
        return grid

    def mark_free_disc(self, x_m: float, y_m: float, radius_m: float) -> None:
        """The floor under the robot is free (it stands there): clear a disc [m]."""
        self.ensure_contains(x_m - radius_m, x_m + radius_m, y_m - radius_m, y_m + radius_m)
        res = self.resolution_m
        r0, c0 = self.cells_of(np.array([x_m]), np.array([y_m]))
        span = math.ceil(radius_m / res)
        rows, cols = np.mgrid[-span : span + 1, -span : span + 1]
        keep = (rows * res) ** 2 + (cols * res) ** 2 <= radius_m**2
        rr, cc = rows[keep] + int(r0[0]), cols[keep] + int(c0[0])
        cells = self.log_odds[rr, cc]
        self.log_odds[rr, cc] = np.maximum(cells + self.params.l_free, -self.params.clamp)
        self.version += 1

    def mark_free_polygon(self, corners_xy_m: NDArray[np.float64]) -> None:
        """The floor inside a convex polygon (the robot's body, map frame [m]) is free."""
        xs, ys = corners_xy_m[:, 0], corners_xy_m[:, 1]
        self.ensure_contains(float(xs.min()), float(xs.max()), float(ys.min()), float(ys.max()))
        res = self.resolution_m
        pixels = np.stack(
            [(xs - self.origin_x_m) / res - 0.5, (ys - self.origin_y_m) / res - 0.5], axis=1
        )
        inside = np.zeros(self.shape, dtype=np.uint8)
        cv2.fillConvexPoly(inside, np.round(pixels * 16).astype(np.int32), 1, cv2.LINE_8, 4)
        cells = inside.astype(np.bool_)
        self.log_odds[cells] = np.maximum(
            self.log_odds[cells] + self.params.l_free, -self.params.clamp
        )
        self.version += 1

    def update(self, scan: VirtualScan, pose: Pose2D) -> ScanFootprint:
        """Integrate one scan taken with the robot at ``pose`` (map frame)."""
        p = self.params
        origin = transform_points(pose, np.array([scan.origin_xy_m]))[0]
        angles = pose.theta_rad + scan.bearings_rad
        ranges = np.asarray(scan.ranges_m, dtype=np.float64)
        hit = scan.known & (ranges < scan.max_range_m) & (ranges <= p.hit_range_m)
        clear_to = np.minimum(ranges, p.free_range_m)
        reach = float(clear_to.max(initial=0.0)) + p.resolution_m
        self.ensure_contains(
            origin[0] - reach, origin[0] + reach, origin[1] - reach, origin[1] + reach
        )
        cols = self.shape[1]
        res = p.resolution_m
        # free cells: samples every half cell along each ray, up to half a cell before the
        # ray's end (so the end cell of a hit is not also cleared)
        step = 0.5 * res
        n_steps = math.ceil(reach / step)
        t = (np.arange(n_steps) + 0.5) * step
        cos, sin = np.cos(angles), np.sin(angles)
        along = t[None, :] < (clear_to[:, None] - 0.5 * res)
        xs = origin[0] + cos[:, None] * t[None, :]
        ys = origin[1] + sin[:, None] * t[None, :]
        fr, fc = self.cells_of(xs[along], ys[along])
        cleared = np.unique(fr * cols + fc)
        hx = origin[0] + cos[hit] * ranges[hit]
        hy = origin[1] + sin[hit] * ranges[hit]
        hr, hc = self.cells_of(hx, hy)
        marked = np.unique(hr * cols + hc)
        cleared = np.setdiff1d(cleared, marked, assume_unique=True)
        flat = self.log_odds.reshape(-1)
        flat[cleared] = np.maximum(flat[cleared] + p.l_free, -p.clamp)
        flat[marked] = np.minimum(flat[marked] + p.l_hit, p.clamp)
        self.version += 1
        return ScanFootprint(cleared, marked)


def surface_of(occupied: NDArray[np.bool_], free: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Occupied cells ``[row, col]`` with a free cell among their 8 neighbours."""
    kernel = np.ones((3, 3), dtype=np.uint8)
    near_free = cv2.dilate(free.astype(np.uint8), kernel, borderType=cv2.BORDER_CONSTANT) > 0
    return np.asarray(occupied & near_free, dtype=np.bool_)
