"""Explore and clean: what the first run in an unknown home does while its map grows.

The map is the robot's occupancy grid (0 free, 100 occupied, -1 unknown, 1..99 occupancy
probability [%]; ``[row, col]``, row 0 = lowest y). Unknown cells are never free for the
planner, so a free cell next to unknown ones has the clearance of a cell next to a wall:
the robot never plans into space it has not seen (:mod:`floorbot.planning.coverage_grid`).

- **Frontier cells**: known-free fine cells with an unknown 4-neighbour
  (:func:`frontier_cells`); they group into frontiers (8-connected, :func:`frontiers`).
- **Next target** (:func:`next_target`): the nearest uncleaned known-free area by the
  Dijkstra coverage's own search (the path to it and the lane there), or, when none is
  reachable, the nearest place the robot can stand and look at a frontier: a turn cell
  whose anchor is within ``view_m`` of a frontier cell, reached by the shortest path, the
  robot turned to face the frontier at the end. When neither exists, the map is explored
  and cleaned (``purpose == "done"``).

Replanning as the map grows (new free space seen at a frontier, new obstacles) is then:
build the coverage grid of the new map, call :func:`next_target` again. Every known-free
cell becomes cleanable once its clearance is known, every frontier the robot can reach is
looked at, so the loop ends with everything reachable covered.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from floorbot.geometry import Pose2D
from floorbot.mapping.map_file import UNKNOWN
from floorbot.planning.coverage_grid import FREE_MAX_PCT, CoverageGrid
from floorbot.planning.dijkstra_coverage import DijkstraCosts, initial_todo, lanes_to_first_target
from floorbot.planning.graph import GraphLists, enter_grid, nearest_by_path
from floorbot.planning.plan import BOXED_IN, CoveragePlan, PathBuilder, transit_legs

VIEW_M = 0.8
"""A frontier is looked at from at most this far [m] (the camera sees about a metre)."""


@dataclass(frozen=True)
class Frontier:
    """One frontier: its fine cells ``(rows, cols)`` and their centroid (map frame [m])."""

    rows: NDArray[np.int64]
    cols: NDArray[np.int64]
    centroid_xy: tuple[float, float]

    @property
    def size(self) -> int:
        """Number of fine cells."""
        return len(self.rows)


def frontier_cells(
    occupancy: NDArray[np.int8], free_max_pct: int = FREE_MAX_PCT
) -> NDArray[np.bool_]:
    """Known-free fine cells ``[row, col]`` with an unknown 4-neighbour."""
    occ = np.asarray(occupancy)
    free = (occ >= 0) & (occ <= free_max_pct)
    unknown = occ == UNKNOWN
    near_unknown = ndimage.binary_dilation(
        unknown, structure=ndimage.generate_binary_structure(2, 1)
    )
    cells: NDArray[np.bool_] = free & near_unknown
    return cells


def frontiers(grid: CoverageGrid, occupancy: NDArray[np.int8]) -> list[Frontier]:
    """The frontiers of a map (8-connected groups of frontier cells), largest first."""
    cells = frontier_cells(occupancy)
    if grid.zones is not None and grid.zones.no_go:
        cells &= ~grid.zones.no_go_mask(grid.frame, cells.shape)
    labels, count = ndimage.label(cells, structure=np.ones((3, 3), dtype=np.bool_))
    result = []
    for label in range(1, count + 1):
        rows, cols = np.nonzero(labels == label)
        uv = grid.frame.fine_centre(rows, cols).mean(axis=0)
        x, y = grid.frame.to_map(uv)
        result.append(Frontier(rows, cols, (float(x), float(y))))
    return sorted(result, key=lambda f: -f.size)


def next_target(
    grid: CoverageGrid,
    occupancy: NDArray[np.int8],
    pose: Pose2D,
    covered: NDArray[np.bool_] | None = None,
    *,
    swept: NDArray[np.bool_] | None = None,
    costs: DijkstraCosts | None = None,
    view_m: float = VIEW_M,
) -> CoveragePlan:
    """The plan to the next thing to do (see the module doc): ``clean`` (the path to the
    nearest uncleaned cell and its lane), ``explore`` (the path to a frontier view point,
    ``final_heading_rad`` facing it), ``done``, or ``stuck``.

    ``grid`` is the coverage grid of ``occupancy`` (the current map); ``covered`` coverage
    cells ``[i, j]`` and ``swept`` fine cells ``[row, col]`` say what is clean already.
    """
    costs = costs or DijkstraCosts()
    entry = enter_grid(grid, pose)
    if entry is None:
        return CoveragePlan(pose, purpose="stuck")
    todo = initial_todo(grid, entry, covered, swept)
    builder = PathBuilder(grid, entry.start_uv)
    if any(todo):
        lanes_to_first_target(grid, entry, todo, builder, costs)
        plan = CoveragePlan(pose, builder.legs(), "clean")
        if plan.cleans:
            return plan
        # floor left to clean, none of it reachable from this pose (see plan_coverage)
        return CoveragePlan(pose, purpose="stuck", unreached=sum(todo), notes=(BOXED_IN,))
    goal, looking_at = _view_points(grid, occupancy, view_m)
    if not goal.any():
        return CoveragePlan(pose, purpose="done")
    graph = GraphLists.of(grid)
    turn_cells = grid.turn_cell.reshape(-1) & grid.traversable.reshape(-1)
    anchors = grid.anchors_flat()
    if goal[entry.cell]:
        path: list[int] = []
    else:
        found = nearest_by_path(graph, entry.cell, goal, turn_cells)
        if found is None:
            return CoveragePlan(pose, purpose="done")
        path = found
    end = path[-1] if path else entry.cell
    target_uv = looking_at[end]
    d = target_uv - anchors[end]
    heading = grid.frame.heading_to_map(math.atan2(d[1], d[0]))
    legs = transit_legs(grid, entry.start_uv, [entry.cell, *path])
    return CoveragePlan(pose, legs, "explore", final_heading_rad=heading)


def _view_points(
    grid: CoverageGrid, occupancy: NDArray[np.int8], view_m: float
) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
    """Flat mask of turn cells within ``view_m`` of a frontier cell, and per cell the
    nearest frontier cell's centre (grid frame [m])."""
    cells = frontier_cells(occupancy)
    if grid.zones is not None and grid.zones.no_go:
        cells &= ~grid.zones.no_go_mask(grid.frame, cells.shape)
    n = grid.traversable.size
    nearest = np.full((n, 2), np.nan)
    if not cells.any():
        return np.zeros(n, dtype=np.bool_), nearest
    distance, (ir, ic) = ndimage.distance_transform_edt(~cells, return_indices=True)
    usable = grid.turn_cell.reshape(-1) & grid.traversable.reshape(-1)
    anchors = grid.anchors_flat()
    idx = np.nonzero(usable)[0]
    row, col = grid.frame.fine_cell(anchors[idx])
    reach = distance[row, col] * grid.frame.resolution_m <= view_m
    goal = np.zeros(n, dtype=np.bool_)
    goal[idx[reach]] = True
    nearest[idx] = grid.frame.fine_centre(ir[row, col], ic[row, col])
    return goal, nearest
