"""Wavefront / distance-transform coverage (Zelinsky et al., 1993), for comparison.

A distance transform spreads from a goal cell over the grid's turn cells (breadth first,
each join one step); the robot starts at the cell farthest from the goal... in Zelinsky's
method the start is given and the goal chosen; here the goal is the cell farthest from the
start, so the path runs from the start to it without coming back. Each step goes to the
uncleaned axis neighbour with the largest distance (ties: straight ahead first), so the
robot sweeps the far parts first and arrives at the goal last; where no neighbour is left
uncleaned it takes the shortest path to the nearest uncleaned cell (the usual completion,
e.g. PythonRobotics' wavefront_cpp). No turn costs.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from floorbot.geometry import Pose2D
from floorbot.planning.coverage_grid import HEADINGS, CoverageGrid
from floorbot.planning.graph import nearest_by_path, start_walker
from floorbot.planning.plan import CoveragePlan


def plan_wavefront(grid: CoverageGrid, start: Pose2D) -> CoveragePlan:
    """The wavefront coverage plan from ``start`` (map frame)."""
    started = start_walker(grid, start)
    if started is None:
        return CoveragePlan(start, purpose="stuck", unreached=int(grid.target.sum()))
    walker, todo_mask = started
    usable = walker.usable
    nbr, todo = walker.graph.nbr, walker.todo
    from_start = _transform(nbr, usable, walker.cell)
    goal = int(np.argmax(np.where(from_start >= 0, from_start, -1)))
    wave = _transform(nbr, usable, goal)
    while True:
        base = walker.cell * HEADINGS
        best, best_key = -1, (-1, -1)
        for h in range(0, HEADINGS, 2):
            u = nbr[base + h]
            if u >= 0 and todo[u] and usable[u]:
                key = (int(wave[u]), 1 if h == walker.heading else 0)
                if key > best_key:
                    best, best_key = u, key
        if best >= 0:
            walker.go(best)
            continue
        path = nearest_by_path(walker.graph, walker.cell, todo, usable)
        if path is None:
            break
        walker.go(path[-1])
    legs = walker.builder.legs()
    unreached = int(grid.target.sum()) - int(todo_mask.sum())
    return CoveragePlan(start, legs, "clean" if legs else "done", max(unreached, 0))


def _transform(nbr: list[int], usable: np.ndarray, source: int) -> np.ndarray:
    """Breadth-first steps from ``source`` over the joins (-1: not reached)."""
    distance = np.full(len(usable), -1, dtype=np.int64)
    distance[source] = 0
    queue = deque([source])
    while queue:
        v = queue.popleft()
        for s in range(v * HEADINGS, v * HEADINGS + HEADINGS):
            u = nbr[s]
            if u >= 0 and usable[u] and distance[u] < 0:
                distance[u] = distance[v] + 1
                queue.append(u)
    return distance
