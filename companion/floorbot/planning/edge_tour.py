"""Driving the edge runs (:mod:`floorbot.planning.edge_pass`): which are left to do, what
they clean, and the tour that drives them.

- A run is done when 90 % of its points lie in the area swept so far (``swept``, fine
  ``[row, col]``).
- What the runs still to do will clean: the fine cells their cleaning strip passes over
  (ramps included). A coverage cell 90 % of whose floor lies in that strip is theirs: the
  lanes leave it out, and the run that passes nearest lists it as cleaned.
- The tour: from where the lanes end, Dijkstra over the grid's states
  (:class:`~floorbot.planning.search.StateSearch`) to the nearest start of a run still to
  do, the run (entry ramp, the run, exit ramp), and on from its end.

Grid frame [m] for points; cells are flat coverage-cell indices.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from floorbot.planning.coverage_grid import HEADINGS, CoverageGrid
from floorbot.planning.edge_pass import EdgeRun, cached_edge_runs
from floorbot.planning.plan import PathBuilder, cells_from_swept
from floorbot.planning.search import DijkstraCosts, StateSearch

DONE_FRACTION = 0.9
"""A run with this share of its points in the swept area is done."""
COVERED_FRACTION = 0.9
"""A coverage cell with this share of its floor in the runs' strip is theirs."""


@dataclass(frozen=True)
class EdgeTour:
    """The edge runs still to do from one component, and what they clean.

    Attributes:
        runs: per stretch, its run options (directions).
        strip: fine cells ``[row, col]`` the runs' cleaning strip passes over.
        cells: per stretch, the coverage cells its run cleans (see the module doc), each
            with the index of the run point nearest it.
    """

    runs: list[list[EdgeRun]]
    strip: NDArray[np.bool_]
    cells: list[list[tuple[int, int]]]

    @property
    def covered(self) -> NDArray[np.int64]:
        """Every coverage cell the runs clean (flat indices)."""
        return np.array([c for group in self.cells for c, _ in group], dtype=np.int64)


def edge_tour(
    grid: CoverageGrid, cell: int, swept: NDArray[np.bool_] | None = None
) -> EdgeTour | None:
    """The runs of the component of ``cell`` not done per ``swept``, or None (module doc)."""
    runs = cached_edge_runs(grid, cell)
    if swept is not None:
        runs = [options for options in runs if not _done(grid, options[0], swept)]
    if not runs:
        return None
    strips = _strips(grid, cell)
    every = cached_edge_runs(grid, cell)
    index = {id(options[0]): k for k, options in enumerate(every)}
    strip = np.zeros(grid.blocked.shape, dtype=np.bool_)
    for options in runs:
        strip |= strips[index[id(options[0])]]
    theirs = np.nonzero(cells_from_swept(grid, strip, COVERED_FRACTION).reshape(-1))[0]
    cells: list[list[tuple[int, int]]] = [[] for _ in runs]
    if len(theirs):
        points = [options[0].points for options in runs]
        owner = np.concatenate([np.full(len(p), k) for k, p in enumerate(points)])
        slot = np.concatenate([np.arange(len(p)) for p in points])
        tree = cKDTree(np.vstack(points))
        i, j = np.divmod(theirs, grid.shape[1])
        _, nearest = tree.query(grid.cell_centre_uv(i, j))
        for c, k in zip(theirs.tolist(), np.asarray(nearest).tolist(), strict=True):
            cells[int(owner[k])].append((c, int(slot[k])))
    return EdgeTour(runs, strip, cells)


def _strips(grid: CoverageGrid, cell: int) -> list[NDArray[np.bool_]]:
    """Per stretch of the component of ``cell``, the fine cells its run's strip sweeps
    (computed once per grid)."""
    key = ("edge_strips", int(grid.component[cell]))
    cached = grid.cache.get(key)
    if isinstance(cached, list):
        return cached
    from floorbot.planning.metrics import polyline_swept

    width = grid.body.cleaning_width_m
    strips = []
    for options in cached_edge_runs(grid, cell):
        run = options[0]
        path = np.vstack([run.entry, run.points[1:], run.exit[1:]])
        strips.append(polyline_swept(grid.frame, path, grid.blocked.shape, width))
    grid.cache[key] = strips
    return strips


def append_edge_runs(
    grid: CoverageGrid,
    builder: PathBuilder,
    cell: int,
    heading: int,
    *,
    swept: NDArray[np.bool_] | None = None,
    costs: DijkstraCosts | None = None,
    tour: EdgeTour | None = None,
) -> None:
    """Drive every edge run reachable from ``cell`` (arrived at in ``heading``) still to
    do, nearest first (module doc). ``tour``: :func:`edge_tour`'s, when already made."""
    tour = tour or edge_tour(grid, cell, swept)
    if tour is None:
        return
    runs = tour.runs
    search = StateSearch(grid, costs or DijkstraCosts())
    anchors = grid.anchors_flat()
    cols = grid.shape[1]
    n = grid.traversable.size
    remaining = set(range(len(runs)))
    v, h = cell, heading
    while remaining:
        goal = bytearray(n * HEADINGS)
        for k in remaining:
            for run in runs[k]:
                goal[run.entry_cell * HEADINGS : (run.entry_cell + 1) * HEADINGS] = b"\x01" * 8
        if goal[v * HEADINGS]:
            path: list[int] = []
        else:
            found = search.nearest(v, h, goal)
            if found is None:
                return
            path = found
        for s in path:
            u, h = s >> 3, s & 7
            if u != v:
                builder.move(anchors[u], "transit")
                v = u
        k, run = next((k, r) for k in sorted(remaining) for r in runs[k] if r.entry_cell == v)
        remaining.discard(k)
        reversed_run = run is not runs[k][0]
        extra: dict[int, list[int]] = {}
        last = len(runs[k][0].points) - 1
        for c, slot in tour.cells[k]:
            extra.setdefault(last - slot if reversed_run else slot, []).append(c)
        builder.move(run.entry[0], "approach")
        for p in run.entry[1:]:
            builder.move(p, "approach", reverse=run.entry_reverse)
        builder.move(run.points[0], "edge", extra.get(0, []))
        for slot, p in enumerate(run.points[1:], start=1):
            i, j = grid.cell_of_uv(p)
            builder.move(p, "edge", [int(i) * cols + int(j), *extra.get(slot, [])])
        for p in run.exit[1:]:
            builder.move(p, "approach", reverse=run.exit_reverse)
        builder.move(anchors[run.exit_cell], "transit")
        v = run.exit_cell
        d = anchors[v] - run.exit[-1]
        h = round(math.atan2(d[1], d[0]) / (math.pi / 4)) % HEADINGS if np.hypot(*d) > 1e-9 else h


def _done(grid: CoverageGrid, run: EdgeRun, swept: NDArray[np.bool_]) -> bool:
    return float(grid.fine_lookup(swept, run.points).mean()) >= DONE_FRACTION
