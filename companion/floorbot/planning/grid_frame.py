"""The one place where grid cells become metres and back.

Frames:

- **map frame**: the frame of the occupancy plan and of every waypoint the planner outputs:
  x, y [m], θ [rad] counter-clockwise (the world frame in simulation).
- **grid frame**: the occupancy grid's own axes, u along the columns and v along the rows
  [m], origin at the lower-left corner of cell [0, 0]. ``map = origin + R(yaw) · (u, v)``
  (``yaw`` = the plan's ``origin_yaw_rad``, 0 for every map we ship).

Fine cells (the occupancy grid, ``[row, col]``, row 0 = lowest v): cell (r, c) covers
u ∈ [c·res, (c+1)·res), v ∈ [r·res, (r+1)·res). Coverage cells (cleaning-width squares,
:mod:`floorbot.planning.coverage_grid`) are laid out the same way with their own size.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from floorbot.mapping.map_file import OccupancyPlan


@dataclass(frozen=True)
class GridFrame:
    """Placement of a grid in the map frame.

    Attributes:
        resolution_m: fine cell size [m].
        origin_x_m, origin_y_m: map position of the lower-left corner of cell [0, 0] [m].
        origin_yaw_rad: rotation of the grid about that corner [rad], CCW.
    """

    resolution_m: float
    origin_x_m: float = 0.0
    origin_y_m: float = 0.0
    origin_yaw_rad: float = 0.0

    @classmethod
    def of_plan(cls, plan: OccupancyPlan) -> GridFrame:
        """The frame of an occupancy plan."""
        return cls(plan.resolution_m, plan.origin_x_m, plan.origin_y_m, plan.origin_yaw_rad)

    def to_map(self, uv: ArrayLike) -> NDArray[np.float64]:
        """Map-frame points [m] (..., 2) of grid-frame points [m] (..., 2)."""
        p = np.asarray(uv, dtype=np.float64)
        c, s = math.cos(self.origin_yaw_rad), math.sin(self.origin_yaw_rad)
        x = self.origin_x_m + c * p[..., 0] - s * p[..., 1]
        y = self.origin_y_m + s * p[..., 0] + c * p[..., 1]
        return np.stack([x, y], axis=-1)

    def to_grid(self, xy: ArrayLike) -> NDArray[np.float64]:
        """Grid-frame points [m] (..., 2) of map-frame points [m] (..., 2)."""
        p = np.asarray(xy, dtype=np.float64)
        c, s = math.cos(self.origin_yaw_rad), math.sin(self.origin_yaw_rad)
        dx, dy = p[..., 0] - self.origin_x_m, p[..., 1] - self.origin_y_m
        return np.stack([c * dx + s * dy, -s * dx + c * dy], axis=-1)

    def heading_to_map(self, theta_grid_rad: float) -> float:
        """Map-frame heading [rad] of a grid-frame heading [rad]."""
        return theta_grid_rad + self.origin_yaw_rad

    def heading_to_grid(self, theta_map_rad: float) -> float:
        """Grid-frame heading [rad] of a map-frame heading [rad]."""
        return theta_map_rad - self.origin_yaw_rad

    def fine_cell(self, uv: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """(row, col) of the fine cells holding grid-frame points [m]; may be off the grid."""
        p = np.asarray(uv, dtype=np.float64)
        col = np.floor(p[..., 0] / self.resolution_m).astype(np.int64)
        row = np.floor(p[..., 1] / self.resolution_m).astype(np.int64)
        return row, col

    def fine_centre(self, row: ArrayLike, col: ArrayLike) -> NDArray[np.float64]:
        """Grid-frame centres [m] (..., 2) of fine cells."""
        u = (np.asarray(col, dtype=np.float64) + 0.5) * self.resolution_m
        v = (np.asarray(row, dtype=np.float64) + 0.5) * self.resolution_m
        return np.stack([u, v], axis=-1)
