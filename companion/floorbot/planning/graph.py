"""Shared moves on the coverage grid: getting from a pose onto the grid, and the plain
shortest path (no turn costs) the comparison planners travel between their lanes.

Cells are flat indices ``i * cols + j``; points are grid-frame [m] (see
:mod:`floorbot.planning.grid_frame`).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from floorbot.geometry import Pose2D
from floorbot.planning.coverage_grid import HEADINGS, CoverageGrid, segments_clear

ENTRY_SEARCH_M = 0.6
"""How far [m] from the pose an entry anchor is looked for."""


@dataclass(frozen=True)
class Entry:
    """Where a pose joins the grid: the cell, the heading h (0..7) it arrives with, and the
    pose's own grid-frame position [m]."""

    cell: int
    heading: int
    start_uv: NDArray[np.float64]


def walk_back(parent: Mapping[int, int] | NDArray[np.int32], source: int, target: int) -> list[int]:
    """The nodes from ``source`` (exclusive) to ``target`` (inclusive), following
    ``parent[node]`` (a search's predecessors) back from ``target``."""
    path = []
    node = target
    while node != source:
        path.append(node)
        node = int(parent[node])
    return path[::-1]


def heading_index(theta_rad: float) -> int:
    """The grid heading h (0..7, h·45°) nearest a grid-frame heading [rad]."""
    return round(theta_rad / (math.pi / 4)) % HEADINGS


def enter_grid(grid: CoverageGrid, pose: Pose2D) -> Entry | None:
    """The cell a robot at ``pose`` (map frame) drives to first, or None when none is safe.

    Candidates are turn cells' anchors within :data:`ENTRY_SEARCH_M`; the straight drive
    there must keep the clearance the robot has now (up to the turn clearance), so a robot
    close to a wall after an edge run is not sent closer, and where the robot is too near an
    obstacle to spin freely, the turn towards it must be clear (footprint check). The
    nearest wins, turns counted at 0.1 m/rad.
    """
    uv = grid.frame.to_grid(np.array([pose.x_m, pose.y_m]))
    theta = grid.frame.heading_to_grid(pose.theta_rad)
    anchors = grid.anchors_flat()
    ok = grid.traversable.reshape(-1) & grid.turn_cell.reshape(-1)
    candidates = np.nonzero(ok & (np.hypot(*(anchors - uv).T) <= ENTRY_SEARCH_M))[0]
    if len(candidates) == 0:
        return None
    here = float(grid.clearance_at(uv))
    res = grid.frame.resolution_m
    if here <= 0.0:
        return None
    need = min(here, grid.turn_clearance_m) - res
    clear = grid.clearance_m >= need
    targets = anchors[candidates]
    reachable = segments_clear(clear, res, np.repeat(uv[None, :], len(targets), axis=0), targets)
    if not reachable.any():
        return None
    candidates, targets = candidates[reachable], targets[reachable]
    delta = targets - uv
    distance = np.hypot(*delta.T)
    direction = np.arctan2(delta[:, 1], delta[:, 0])
    if here < grid.turn_clearance_m:
        # too near an obstacle to spin freely: only where the turn towards it is clear
        from floorbot.planning.footprint import FootprintChecker

        checker = FootprintChecker(grid.blocked, grid.frame, grid.body, grid.body.turn_margin_m)
        points = np.repeat(uv[None, :], len(targets), axis=0)
        ok = checker.turns_clear(points, np.full(len(targets), theta), direction)
        ok |= distance < 1e-9
        if not ok.any():
            return None
        candidates, targets = candidates[ok], targets[ok]
        distance, direction = distance[ok], direction[ok]
    turn = np.abs(np.angle(np.exp(1j * (direction - theta))))
    turn[distance < 1e-9] = 0.0
    best = int(np.argmin(distance + 0.1 * turn))
    heading_theta = float(direction[best]) if distance[best] > 1e-9 else theta
    return Entry(int(candidates[best]), heading_index(heading_theta), uv)


def component_targets(grid: CoverageGrid, cell: int) -> NDArray[np.bool_]:
    """Flat mask of the target cells connected to ``cell``."""
    component = grid.component
    mask: NDArray[np.bool_] = grid.target.reshape(-1) & (component == component[cell])
    return mask


@dataclass(frozen=True)
class GraphLists:
    """The grid's joins as flat Python lists (fast scalar access in the search loops):
    ``nbr[v * 8 + h]`` the cell heading h reaches from v (-1: none), ``step[v * 8 + h]`` its
    length [m], ``rot[v * 8 + h]`` turning from h to h + 1 at v is allowed, ``hug[v]`` the
    cell's obstacle nearness 0..1."""

    nbr: list[int]
    step: list[float]
    rot: list[bool]
    hug: list[float]

    @classmethod
    def of(cls, grid: CoverageGrid) -> GraphLists:
        """The lists of ``grid``."""
        step = np.where(np.isfinite(grid.step_m), grid.step_m, 0.0)
        return cls(
            grid.neighbours.reshape(-1).tolist(),
            step.reshape(-1).tolist(),
            grid.rotate_ok.reshape(-1).tolist(),
            grid.hug.tolist(),
        )


def nearest_by_path(
    graph: GraphLists,
    source: int,
    goal: NDArray[np.bool_] | bytearray,
    usable: NDArray[np.bool_] | None = None,
) -> list[int] | None:
    """Cells from ``source`` (exclusive) to the nearest cell with ``goal[cell]`` true
    (inclusive), by the shortest path over the grid's joins (Dijkstra, d(v) = min(d(u) +
    w(u, v)) with w the step length), through cells with ``usable[cell]`` only (all when
    None: then pass turn cells only, a path that turns anywhere), or None when no goal is
    connected."""
    nbr, step = graph.nbr, graph.step
    dist = {source: 0.0}
    parent = {source: -1}
    heap = [(0.0, source)]
    while heap:
        d, v = heapq.heappop(heap)
        if d > dist[v]:
            continue
        if goal[v] and v != source:
            return walk_back(parent, source, v)
        base = v * HEADINGS
        for s in range(base, base + HEADINGS):
            u = nbr[s]
            if u < 0 or (usable is not None and not usable[u]):
                continue
            nd = d + step[s]
            if nd < dist.get(u, math.inf):
                dist[u] = nd
                parent[u] = v
                heapq.heappush(heap, (nd, u))
    return None


def start_walker(grid: CoverageGrid, start: Pose2D) -> tuple[CellWalker, NDArray[np.bool_]] | None:
    """A comparison planner's start: the walker at the entry cell of ``start`` and the flat
    mask of the turn cells it is to clean, or None when the pose has no way onto the grid."""
    entry = enter_grid(grid, start)
    if entry is None:
        return None
    usable = grid.turn_cell.reshape(-1) & grid.traversable.reshape(-1)
    todo_mask = component_targets(grid, entry.cell) & usable
    return CellWalker(grid, entry, bytearray(todo_mask.astype(np.uint8).tobytes())), todo_mask


class CellWalker:
    """Drives a comparison planner's cell sequence (turn cells only, no turn costs): moves to
    joined neighbours, shortest paths elsewhere, and a greedy sweep for leftovers.

    ``todo[cell]`` is 1 for cells still to clean; cells passed on the way are cleaned when
    entered along an axis (as in the Dijkstra coverage, a diagonal move sweeps too little),
    the cell moved to always.
    """

    def __init__(self, grid: CoverageGrid, entry: Entry, todo: bytearray) -> None:
        from floorbot.planning.plan import PathBuilder

        self.grid = grid
        self.graph = GraphLists.of(grid)
        self.usable = grid.turn_cell.reshape(-1) & grid.traversable.reshape(-1)
        self.anchors = grid.anchors_flat()
        self.todo = todo
        self.builder = PathBuilder(grid, entry.start_uv)
        self.cell = entry.cell
        self.heading = entry.heading
        self._arrive(entry.cell, axis=True)

    def _arrive(self, cell: int, *, axis: bool) -> None:
        fresh = axis and bool(self.todo[cell])
        self.builder.move(self.anchors[cell], "lane" if fresh else "transit", cell if fresh else -1)
        if fresh:
            self.todo[cell] = 0
        self.cell = cell

    def step_heading(self, cell: int) -> int:
        """The heading h of the join from the current cell to ``cell``, or -1."""
        base = self.cell * HEADINGS
        for h in range(HEADINGS):
            if self.graph.nbr[base + h] == cell:
                return h
        return -1

    def go(self, cell: int) -> bool:
        """Move to ``cell``: one step when joined, else the shortest path; False when it is
        not reachable."""
        if cell == self.cell:
            return True
        h = self.step_heading(cell)
        if h >= 0:
            self.heading = h
            self._arrive(cell, axis=True)
            return True
        goal = np.zeros(len(self.usable), dtype=np.bool_)
        goal[cell] = True
        path = nearest_by_path(self.graph, self.cell, goal, self.usable)
        if path is None:
            return False
        self._follow(path)
        return True

    def _follow(self, path: list[int]) -> None:
        for k, v in enumerate(path):
            h = self.step_heading(v)
            self.heading = h
            self._arrive(v, axis=not h & 1 or k == len(path) - 1)

    def sweep_leftovers(self) -> None:
        """Clean what is left: an uncleaned axis neighbour (straight ahead first), else the
        nearest uncleaned cell by the shortest path."""
        nbr, todo = self.graph.nbr, self.todo
        while True:
            base = self.cell * HEADINGS
            moved = False
            for h in (
                self.heading,
                (self.heading + 2) & 7,
                (self.heading + 6) & 7,
                (self.heading + 4) & 7,
            ):
                if h & 1:
                    continue
                u = nbr[base + h]
                if u >= 0 and todo[u] and self.usable[u]:
                    self.heading = h
                    self._arrive(u, axis=True)
                    moved = True
                    break
            if moved:
                continue
            path = nearest_by_path(self.graph, self.cell, todo, self.usable)
            if path is None:
                return
            self._follow(path)
