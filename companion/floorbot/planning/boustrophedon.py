"""Boustrophedon cell decomposition (Choset's BCD on the coverage grid), for comparison.

The grid's turn cells are cut into lines along the lane axis (columns for lanes along v,
rows for lanes along u); a line's **segments** are its maximal runs of cells joined along
the axis. Sweeping across the lines, a segment continues the region of the one segment it
touches in the previous line when that one touches only it; any split or merge (a critical
point: an obstacle starts or ends) starts new regions. Each region is covered by lanes
back and forth, one per line; regions are taken nearest first (shortest path to one of a
region's four corners), and the cells left over (none, normally) are swept greedily.
Both lane axes are planned; the shorter plan is kept (ipa_coverage_planning turns the room
to its main direction instead). No turn costs: transits are plain shortest paths.
"""

from __future__ import annotations

import numpy as np

from floorbot.geometry import Pose2D
from floorbot.planning.coverage_grid import CoverageGrid
from floorbot.planning.graph import nearest_by_path, start_walker
from floorbot.planning.plan import CoveragePlan

Segment = tuple[int, int, int]
"""(line, first, last): cells first..last of one line, joined along the lane axis."""


def plan_boustrophedon(grid: CoverageGrid, start: Pose2D) -> CoveragePlan:
    """The shorter of the two boustrophedon plans (lanes along u, lanes along v)."""
    plans = [_plan(grid, start, along_v) for along_v in (True, False)]
    return min(plans, key=lambda plan: (plan.purpose != "clean", plan.length_m))


def _plan(grid: CoverageGrid, start: Pose2D, along_v: bool) -> CoveragePlan:
    started = start_walker(grid, start)
    if started is None:
        return CoveragePlan(start, purpose="stuck", unreached=int(grid.target.sum()))
    walker, todo_mask = started
    rows, cols = grid.shape
    usable = walker.usable
    regions = _regions(grid, usable & todo_mask, along_v)

    def cell_of(line: int, k: int) -> int:
        return k * cols + line if along_v else line * cols + k

    remaining = list(range(len(regions)))
    while remaining:
        corners: dict[int, tuple[int, bool, bool]] = {}
        for r in remaining:
            first, last = regions[r][0], regions[r][-1]
            for seg, backwards in ((first, False), (last, True)):
                for at_end in (False, True):
                    corners.setdefault(
                        cell_of(seg[0], seg[2] if at_end else seg[1]), (r, backwards, at_end)
                    )
        goal = np.zeros(rows * cols, dtype=np.bool_)
        goal[list(corners)] = True
        if goal[walker.cell]:
            target = walker.cell
        else:
            path = nearest_by_path(walker.graph, walker.cell, goal, walker.usable)
            if path is None:
                break
            target = path[-1]
        region_index, backwards, at_end = corners[target]
        remaining.remove(region_index)
        lines = regions[region_index][::-1] if backwards else regions[region_index]
        upward = not at_end
        for line, lo, hi in lines:
            span = range(lo, hi + 1) if upward else range(hi, lo - 1, -1)
            for k in span:
                walker.go(cell_of(line, k))
            upward = not upward
    walker.sweep_leftovers()
    legs = walker.builder.legs()
    unreached = int(grid.target.sum()) - int(todo_mask.sum())
    return CoveragePlan(start, legs, "clean" if legs else "done", max(unreached, 0))


def _regions(grid: CoverageGrid, usable: np.ndarray, along_v: bool) -> list[list[Segment]]:
    """The decomposition's regions, each a list of segments in consecutive lines."""
    rows, cols = grid.shape
    nbr = grid.neighbours
    lines, length = (cols, rows) if along_v else (rows, cols)
    axis_h = 2 if along_v else 0  # heading along the line, increasing k
    cross_h = 0 if along_v else 2  # heading to the next line

    def cell_of(line: int, k: int) -> int:
        return k * cols + line if along_v else line * cols + k

    segments: list[list[Segment]] = []
    for line in range(lines):
        found, k = [], 0
        while k < length:
            c = cell_of(line, k)
            if not usable[c]:
                k += 1
                continue
            first = k
            while (
                k + 1 < length
                and nbr[cell_of(line, k), axis_h] == cell_of(line, k + 1)
                and usable[cell_of(line, k + 1)]
            ):
                k += 1
            found.append((line, first, k))
            k += 1
        segments.append(found)

    def touching(a: Segment, b: Segment) -> bool:
        lo, hi = max(a[1], b[1]), min(a[2], b[2])
        return any(nbr[cell_of(a[0], k), cross_h] == cell_of(b[0], k) for k in range(lo, hi + 1))

    regions: list[list[Segment]] = []
    open_region: dict[Segment, int] = {}
    for line in range(lines):
        previous = segments[line - 1] if line > 0 else []
        links = {s: [p for p in previous if touching(p, s)] for s in segments[line]}
        back: dict[Segment, list[Segment]] = {p: [] for p in previous}
        for s, ps in links.items():
            for p in ps:
                back[p].append(s)
        current: dict[Segment, int] = {}
        for s in segments[line]:
            ps = links[s]
            if len(ps) == 1 and len(back[ps[0]]) == 1 and ps[0] in open_region:
                index = open_region[ps[0]]
                regions[index].append(s)
            else:
                index = len(regions)
                regions.append([s])
            current[s] = index
        open_region = current
    return regions
