"""Edge cleaning: runs along walls and furniture, the robot parallel to them.

Lanes keep the turn clearance (0.178 m for the seed robot), so they leave a strip along
every obstacle (0.01..0.098 m from it for the seed robot). The edge pass drives along the
line at the edge clearance (half the width + margin, :meth:`BodyModel.edge_clearance_m`),
cleaning that strip down to ~0.03 m. It comes after the lanes (see
:mod:`floorbot.planning.dijkstra_coverage` for why).

How the runs are made (grid frame [m], fine cells of the coverage grid):

1. The line: the contours of the fine cells whose clearance is at least the edge
   clearance + 0.3 cell (``cv2.findContours``), simplified by Douglas-Peucker to 0.3 cell,
   so no chord comes nearer than the edge clearance; only contours of free space the lanes
   reach are kept.
2. Each chord is cut into pieces ≤ 0.1 m; a piece is kept when the exact footprint driving
   it touches nothing (:mod:`floorbot.planning.footprint`), a vertex when the turn in place
   there is clear. A run is a maximal stretch of kept pieces and vertices (a whole contour
   when every piece and vertex is kept, e.g. round a freestanding box).
3. A rectangular robot cannot turn in place next to a wall (its corners sweep the reach
   radius), so it joins a run on a **ramp**: from a point at the turn clearance it drives
   in at a falling angle (a few straight legs, each turn in place checked) until it is
   parallel at the edge clearance, a little way along the run; it leaves the same way,
   mirrored, or, where the run ends facing an inside corner, backing out along the
   entry ramp mirrored in time (over floor it has just driven). Where a ramp does not fit,
   the run is shortened until one does: a run starts about 0.5 m from an inside corner
   behind it, and ends with the body a margin short of one ahead.
4. The runs are driven nearest first (shortest path over the coverage grid to the next
   ramp start), each in the direction that lets it be longest.

The uncleaned remainder along a straight wall is the edge clearance − half the cleaning
width (0.11 − 0.08 = 0.03 m for the seed robot on a 0.02 m map), plus the ends near inside
corners.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from floorbot.planning.coverage_grid import CoverageGrid
from floorbot.planning.footprint import FootprintChecker
from floorbot.planning.graph import GraphLists, nearest_by_path
from floorbot.planning.plan import PathBuilder

LINE_TOLERANCE_CELLS = 0.3
"""The line is this far [fine cells] beyond the edge clearance, the simplification's
tolerance."""
PIECE_M = 0.1
"""Chords are checked in pieces of at most this length [m]."""
PLACEMENT_STEP_M = 0.04
"""Ramps are tried this far [m] apart along a run."""
MIN_RUN_M = 0.15
"""Runs shorter than this [m] (between the ramps) are left out."""
RAMP_RATIO = 0.5
"""Each ramp leg ends at this fraction of the height above the line it started at."""


@dataclass(frozen=True)
class EdgeRun:
    """One edge run, ready to drive (grid frame [m]).

    Attributes:
        entry: ramp points, from the start point at the turn clearance to the run's start.
        points: the run along the obstacle, first point = entry[-1], last = exit[0].
        exit: ramp points, from the run's end to the end point at the turn clearance.
        exit_reverse: the exit ramp is driven backwards (an entry ramp mirrored in time),
            for runs that end facing an inside corner.
        entry_cell, exit_cell: the coverage cells whose anchors join the ramp ends
            (straight, turn-safe).
        driven_m: length of ``points`` [m].
    """

    entry: NDArray[np.float64]
    points: NDArray[np.float64]
    exit: NDArray[np.float64]
    entry_cell: int
    exit_cell: int
    driven_m: float
    exit_reverse: bool = False


def ramp_template(grid: CoverageGrid, line_m: float) -> NDArray[np.float64]:
    """The entry ramp in the run's frame: (s along the run [m], y above the line [m]), from
    the start at the turn clearance to the run's start (0, 0).

    For a straight wall, the grown footprint at heading α towards it reaches down
    A·sin α + B·cos α (A, B its grown half length and half width); the checker counts a
    wall cell from its centre, half a cell beyond the wall. Each ramp leg drives at the
    steepest angle that still fits where it ends, each end RAMP_RATIO of the height of the
    previous one, the last one flat enough to meet the line.
    """
    body = grid.body
    res = grid.frame.resolution_m
    checker_grow = body.edge_margin_m + res * math.sqrt(0.5)
    half_a = 0.5 * body.length_m + abs(body.centre_offset_x_m) + checker_grow
    half_b = 0.5 * body.width_m + checker_grow
    safety = 0.05 * res
    top = grid.turn_clearance_m + 0.5 * res - line_m
    if body.round_body:
        # a disc reaches down its radius whatever its heading: one leg at 45°
        return np.array([[-top, top], [0.0, 0.0]])
    alpha_cap = min(math.atan2(half_a, half_b), math.radians(60.0))

    def reach(alpha: float) -> float:
        return half_a * math.sin(alpha) + half_b * math.cos(alpha) - 0.5 * res - line_m + safety

    def steepest(height: float) -> float:
        lo, hi = 0.0, alpha_cap
        if reach(hi) <= height:
            return hi
        if reach(lo) > height:
            return -1.0
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            if reach(mid) <= height:
                lo = mid
            else:
                hi = mid
        return lo

    legs: list[tuple[float, float]] = []  # (alpha, height at the end)
    height = top
    while True:
        nxt = height * RAMP_RATIO
        if nxt < 2.0 * safety:
            alpha = steepest(0.0)
            if alpha <= 0.0:
                return np.zeros((0, 2))
            legs.append((alpha, 0.0))
            break
        alpha = steepest(nxt)
        if alpha <= 0.0:
            return np.zeros((0, 2))
        legs.append((alpha, nxt))
        height = nxt
    points = [(0.0, 0.0)]
    for k in range(len(legs) - 1, -1, -1):
        alpha, end = legs[k]
        start = legs[k - 1][1] if k > 0 else top
        s, _ = points[-1]
        points.append((s - (start - end) / math.tan(alpha), start))
    return np.array(points[::-1])


class _Runs:
    """Finds the edge runs of a grid (see the module doc)."""

    def __init__(self, grid: CoverageGrid, main: NDArray[np.bool_]) -> None:
        self.grid = grid
        self.res = grid.frame.resolution_m
        self.edge_m = grid.body.edge_clearance_m(self.res)
        self.line_m = self.edge_m + LINE_TOLERANCE_CELLS * self.res
        self.checker = FootprintChecker(
            grid.blocked, grid.frame, grid.body, grid.body.edge_margin_m
        )
        self.main = main
        self.template = ramp_template(grid, self.line_m)
        anchors = grid.anchors_flat()
        self.anchor_cells = np.nonzero(main & grid.turn_cell.reshape(-1))[0]
        self.anchor_points = anchors[self.anchor_cells]

    # -- the line ----------------------------------------------------------------------
    def contours(self) -> list[tuple[NDArray[np.float64], bool]]:
        """Simplified contours of the line (grid frame [m]) and whether each is closed."""
        grid = self.grid
        inside = grid.clearance_m >= self.line_m
        labels, _ = ndimage.label(inside)
        row, col = grid.frame.fine_cell(self.anchor_points)
        keep = np.unique(labels[row, col])
        keep = keep[keep > 0]
        region = np.isin(labels, keep).astype(np.uint8)
        found, _ = cv2.findContours(region, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
        result = []
        for contour in found:
            if len(contour) < 3:
                continue
            simple = cv2.approxPolyDP(contour, LINE_TOLERANCE_CELLS, True).reshape(-1, 2)
            uv = (simple.astype(np.float64) + 0.5) * self.res
            if grid.zones is not None and grid.zones.clean:
                inside_zone = grid.zones.clean_contains(grid.frame.to_map(uv))
                for piece in _split(uv, inside_zone, closed=True):
                    result.append((piece, False))
                if inside_zone.all():
                    result.append((uv, True))
                continue
            result.append((uv, True))
        return result

    def runs_of(
        self, polyline: NDArray[np.float64], closed: bool
    ) -> list[tuple[NDArray[np.float64], bool]]:
        """Stretches of ``polyline`` the footprint drives clear: (points, cyclic)."""
        pts = np.vstack([polyline, polyline[:1]]) if closed else polyline
        pieces: list[NDArray[np.float64]] = []
        for a, b in itertools.pairwise(pts):
            n = max(1, math.ceil(math.dist(a, b) / PIECE_M))
            t = np.linspace(0.0, 1.0, n + 1)[:, None]
            chunk = a + t * (b - a)
            pieces.extend(np.stack([chunk[:-1], chunk[1:]], axis=1))
        if not pieces:
            return []
        segments = np.array(pieces)
        ok_piece = self._pieces_clear(segments)
        heading = np.arctan2(*(segments[:, 1] - segments[:, 0])[:, ::-1].T)
        count = len(segments)
        ok_turn = np.ones(count, dtype=np.bool_)  # ok_turn[k]: turn from piece k-1 to k
        prev = np.roll(heading, 1)
        turning = np.abs(np.remainder(heading - prev + math.pi, math.tau) - math.pi) > 1e-9
        if not closed:
            turning[0] = False
        at = np.nonzero(turning)[0]
        if len(at):
            ok_turn[at] = self.checker.turns_clear(segments[at, 0], prev[at], heading[at])
        if closed and ok_piece.all() and ok_turn.all():
            return [(np.vstack([segments[:, 0], segments[-1:, 1]]), True)]
        runs: list[list[int]] = []
        start = 0 if not closed else int(np.argmin(ok_piece & ok_turn))
        order = [(start + k) % count for k in range(count)] if closed else list(range(count))
        current: list[int] = []
        for k in order:
            if ok_piece[k] and (not current or ok_turn[k]):
                current.append(k)
                continue
            if current:
                runs.append(current)
            current = [k] if ok_piece[k] else []
        if current:
            runs.append(current)
        return [
            (np.vstack([segments[run, 0], segments[run[-1], 1][None, :]]), False) for run in runs
        ]

    def _pieces_clear(self, segments: NDArray[np.float64]) -> NDArray[np.bool_]:
        poses, owner = [], []
        for k, (a, b) in enumerate(segments):
            p = self.checker.segment_poses(a, b)
            poses.append(p)
            owner.append(np.full(len(p), k))
        clear = self.checker.poses_clear(np.vstack(poses))
        bad = np.concatenate(owner)[~clear]
        ok = np.ones(len(segments), dtype=np.bool_)
        ok[bad] = False
        return ok

    # -- ramps -------------------------------------------------------------------------
    def make_run(self, points: NDArray[np.float64], cyclic: bool) -> EdgeRun | None:
        """The run along ``points`` with its ramps, or None when no ramps fit."""
        if len(self.template) == 0:
            return None
        if cyclic:
            loop = _arc_length(points)[-1]
            extra = abs(self.template[0, 0]) + 2 * PLACEMENT_STEP_M
            points = _extend_cyclic(points, loop + extra)
        length = _arc_length(points)[-1]
        limit = length - MIN_RUN_M
        for sigma_in in np.arange(
            0.0, min(limit, length if not cyclic else loop), PLACEMENT_STEP_M
        ):
            entry = self._ramp(points, float(sigma_in), entering=True)
            if entry is None:
                continue
            ends = (
                np.arange(sigma_in + loop, length + 1e-9, PLACEMENT_STEP_M)
                if cyclic
                else np.arange(length, sigma_in + MIN_RUN_M, -PLACEMENT_STEP_M)
            )
            for sigma_out in ends:
                reverse = False
                exit_ = self._ramp(points, float(sigma_out), entering=False)
                if exit_ is None and not cyclic:
                    backing = self._ramp(points, float(sigma_out), entering=True)
                    if backing is not None:
                        exit_, reverse = (backing[0][::-1].copy(), backing[1]), True
                if exit_ is None:
                    continue
                (entry_pts, entry_cell), (exit_pts, exit_cell) = entry, exit_
                driven = _cut(points, float(sigma_in), float(sigma_out))
                return EdgeRun(
                    entry_pts,
                    driven,
                    exit_pts,
                    entry_cell,
                    exit_cell,
                    float(sigma_out - sigma_in),
                    reverse,
                )
            return None
        return None

    def _ramp(
        self, points: NDArray[np.float64], sigma: float, *, entering: bool
    ) -> tuple[NDArray[np.float64], int] | None:
        """Ramp points (driving order) joining the run at arc length ``sigma``, and the cell
        that joins its far end, or None when it does not fit."""
        at, theta = _point_at(points, sigma)
        u = np.array([math.cos(theta), math.sin(theta)])
        n = np.array([-u[1], u[0]])
        side = (
            1.0
            if float(self.grid.clearance_at(at + 0.04 * n))
            >= float(self.grid.clearance_at(at - 0.04 * n))
            else -1.0
        )
        s, y = self.template[:, 0], self.template[:, 1]
        if not entering:
            s = -s[::-1]
            y = y[::-1]
        ramp = at + s[:, None] * u + side * y[:, None] * n
        far = ramp[0] if entering else ramp[-1]
        if float(self.grid.clearance_at(far)) < self.grid.turn_clearance_m:
            return None
        if not self.checker.drives_clear(ramp[:-1], ramp[1:]).all():
            return None
        d = np.diff(ramp, axis=0)
        headings = np.arctan2(d[:, 1], d[:, 0])
        where = np.vstack([ramp[1:-1], at[None, :]])
        if entering:
            t_from = np.append(headings[:-1], headings[-1])
            t_to = np.append(headings[1:], theta)
        else:
            t_from = np.append(headings[:-1], theta)
            t_to = np.append(headings[1:], headings[0])
        if not self.checker.turns_clear(where, t_from, t_to).all():
            return None
        cell = self._join(far)
        if cell < 0:
            return None
        return ramp, cell

    def _join(self, point: NDArray[np.float64]) -> int:
        """The nearest main-component cell whose anchor has a turn-safe segment to
        ``point``, or -1."""
        d = np.hypot(*(self.anchor_points - point).T)
        near = np.nonzero(d <= 2.0 * self.grid.cell_m)[0]
        if len(near) == 0:
            return -1
        near = near[np.argsort(d[near])]
        ok = self.grid.segments_turn_safe(
            self.anchor_points[near], np.repeat(point[None, :], len(near), axis=0)
        )
        if not ok.any():
            return -1
        return int(self.anchor_cells[near[int(np.argmax(ok))]])


def edge_runs(grid: CoverageGrid, main: NDArray[np.bool_]) -> list[list[EdgeRun]]:
    """The edge runs of a grid (see the module doc): for each stretch along an obstacle,
    its run in the best direction (both when they are within 0.1 m of each other).
    ``main`` is the flat mask of the cells the runs may join (the robot's component)."""
    finder = _Runs(grid, main)
    result: list[list[EdgeRun]] = []
    for polyline, closed in finder.contours():
        for points, cyclic in finder.runs_of(polyline, closed):
            options = [finder.make_run(points, cyclic)]
            if not cyclic:
                options.append(finder.make_run(points[::-1].copy(), cyclic))
            found = [run for run in options if run is not None]
            if not found:
                continue
            best = max(run.driven_m for run in found)
            result.append([run for run in found if run.driven_m >= best - 0.1])
    return result


def append_edge_runs(
    grid: CoverageGrid,
    builder: PathBuilder,
    cell: int,
    heading: int,
    *,
    swept: NDArray[np.bool_] | None = None,
    costs: object = None,
) -> None:
    """Drive every edge run reachable from ``cell``, nearest first (see the module doc).

    Runs whose points are mostly (90 %) in ``swept`` (fine ``[row, col]``) are done already.
    """
    del heading, costs  # the transits between runs are plain shortest paths
    component = grid.component
    key = ("edge_runs", int(component[cell]))
    if key not in grid.cache:
        grid.cache[key] = edge_runs(grid, component == component[cell])
    runs: list[list[EdgeRun]] = grid.cache[key]  # type: ignore[assignment]
    if swept is not None:
        runs = [options for options in runs if not _done(grid, options[0], swept)]
    if not runs:
        return
    graph = GraphLists.of(grid)
    anchors = grid.anchors_flat()
    cols = grid.shape[1]
    turn_cells = grid.turn_cell.reshape(-1) & grid.traversable.reshape(-1)
    remaining = list(range(len(runs)))
    while remaining:
        goal = np.zeros(grid.traversable.size, dtype=np.bool_)
        for k in remaining:
            for run in runs[k]:
                goal[run.entry_cell] = True
        if goal[cell]:
            path: list[int] = []
        else:
            found = nearest_by_path(graph, cell, goal, turn_cells)
            if found is None:
                return
            path = found
        for v in path:
            builder.move(anchors[v], "transit")
        target = path[-1] if path else cell
        pick = next((k, r) for k in remaining for r in runs[k] if r.entry_cell == target)
        remaining.remove(pick[0])
        run = pick[1]
        for p in run.entry:
            builder.move(p, "approach")
        for p in run.points[1:]:
            i, j = grid.cell_of_uv(p)
            builder.move(p, "edge", int(i) * cols + int(j))
        for p in run.exit[1:]:
            builder.move(p, "approach", reverse=run.exit_reverse)
        builder.move(anchors[run.exit_cell], "transit")
        cell = run.exit_cell


def _done(grid: CoverageGrid, run: EdgeRun, swept: NDArray[np.bool_]) -> bool:
    return float(grid.fine_lookup(swept, run.points).mean()) >= 0.9


def _arc_length(points: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))])


def _point_at(points: NDArray[np.float64], sigma: float) -> tuple[NDArray[np.float64], float]:
    """The point at arc length ``sigma`` [m] and the heading of the segment holding it."""
    s = _arc_length(points)
    k = int(np.clip(np.searchsorted(s, sigma, side="right") - 1, 0, len(points) - 2))
    a, b = points[k], points[k + 1]
    span = s[k + 1] - s[k]
    t = 0.0 if span <= 0.0 else (sigma - s[k]) / span
    return a + t * (b - a), math.atan2(b[1] - a[1], b[0] - a[0])


def _cut(points: NDArray[np.float64], lo: float, hi: float) -> NDArray[np.float64]:
    """The part of a polyline between arc lengths ``lo`` and ``hi`` [m]."""
    s = _arc_length(points)
    inner = points[(s > lo) & (s < hi)]
    start, _ = _point_at(points, lo)
    end, _ = _point_at(points, hi)
    return np.vstack([start[None, :], inner, end[None, :]])


def _extend_cyclic(points: NDArray[np.float64], length: float) -> NDArray[np.float64]:
    """A closed polyline (first point = last) walked round until ``length`` [m]."""
    loop = points
    out = [points]
    total = _arc_length(points)[-1]
    while total < length:
        out.append(loop[1:])
        total += _arc_length(loop)[-1]
    return np.vstack(out)


def _split(
    points: NDArray[np.float64], keep: NDArray[np.bool_], *, closed: bool
) -> list[NDArray[np.float64]]:
    """Maximal stretches of consecutive kept points (at least two) of a polyline."""
    if keep.all():
        return []
    n = len(points)
    start = int(np.argmin(keep)) if closed else 0
    order = [(start + k) % n for k in range(n)] if closed else list(range(n))
    pieces, current = [], []
    for k in order:
        if keep[k]:
            current.append(points[k])
        else:
            if len(current) >= 2:
                pieces.append(np.array(current))
            current = []
    if len(current) >= 2:
        pieces.append(np.array(current))
    return pieces
