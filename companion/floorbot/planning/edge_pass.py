"""Edge cleaning: runs along walls and furniture, the robot parallel to them.

Lanes keep the turn clearance (0.178 m for the seed robot), so they leave a strip along
every obstacle (0.01..0.098 m from it for the seed robot). The edge pass drives the line
of :mod:`floorbot.planning.edge_line`, the body half width + edge margin + a fifth of a
cell from the obstacle, and cleans that strip down to the margin. It comes after the lanes
(see :mod:`floorbot.planning.dijkstra_coverage` for why).

A rectangular robot cannot turn in place next to a wall (its corners sweep the reach
radius), so it joins a stretch of the line on a **ramp**: from a point where it may turn
it drives in at falling angles (each leg the steepest the body fits at its lower end,
each turn in place between them checked) until it is parallel on the line; it leaves on a
ramp too. Each end of a stretch has two ramps:

- **forwards**: the ramp lies beyond the stretch's end (the robot comes down onto the line
  driving ahead; it leaves climbing ahead);
- **backwards** (``PlanLeg.reverse``): the ramp lies over the stretch itself, the robot
  backing down onto the line towards the end (and then driving the whole stretch), or
  backing up off it from the end over floor it has just cleaned.

So a stretch that starts or ends in an inside corner (no room for a ramp beyond it) is
still driven into the corner: it starts there backing in, or ends there backing out.
Where no ramp fits at an end, it moves inwards until one does. Each stretch gets its run
in the direction that lets it be longest (both when they are about as long);
:mod:`floorbot.planning.edge_tour` drives them.

The uncleaned remainder along a straight wall is the line offset − half the cleaning
width (0.09 + 0.015 + 0.004 − 0.08 = 0.029 m for the seed robot on a 0.02 m map).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from floorbot.planning.coverage_grid import CoverageGrid
from floorbot.planning.edge_line import (
    TURN_CHECK_CELLS,
    drivable_stretches,
    line_offset_m,
    snapped_line,
    traced_contours,
)
from floorbot.planning.footprint import FootprintChecker

PLACEMENT_STEP_M = 0.04
"""Ramps are tried this far [m] apart along a stretch."""
PLACEMENT_TRIES = 15
"""A ramp is tried at most this many steps in from a stretch's end."""
MIN_RUN_M = 0.15
"""Runs shorter than this [m] (between the ramps) are left out."""
RAMP_RATIO = 0.5
"""Each ramp leg ends at this fraction of the height above the line it started at."""
_FORWARD, _BACKWARD = 0, 1


@dataclass(frozen=True)
class EdgeRun:
    """One edge run, ready to drive (grid frame [m]).

    Attributes:
        entry: ramp points, from the start point where the robot may turn to the run's start.
        points: the run along the obstacle, first point = entry[-1], last = exit[0].
        exit: ramp points, from the run's end to the end point where the robot may turn.
        entry_cell, exit_cell: the coverage cells whose anchors join the ramp ends
            (straight, turn-safe).
        driven_m: length of ``points`` [m].
        exit_reverse: the exit ramp is driven backwards (over the run's end).
        entry_reverse: the entry ramp is driven backwards (over the run's start).
    """

    entry: NDArray[np.float64]
    points: NDArray[np.float64]
    exit: NDArray[np.float64]
    entry_cell: int
    exit_cell: int
    driven_m: float
    exit_reverse: bool = False
    entry_reverse: bool = False


def ramp_template(grid: CoverageGrid) -> NDArray[np.float64]:
    """The forward entry ramp in the run's frame: (s along the run [m], y above the line
    [m]), from the top, where the robot may turn in place, down to the run's start (0, 0).

    For a straight wall the line offset from it, the grown footprint at heading α away from
    the wall reaches A·sin α + B·cos α below the axle (A, B its half length and half width
    with the margin and the turn check's slack): a leg may drive at α where that fits at
    the leg's lower end. Each leg ends at RAMP_RATIO of the height of the previous one, the
    last one, from below the line's slack, on the line. A rectangle peels off a wall the way
    y' = (y + slack)/A does: the ramp is about A·ln(top/slack) long (0.5 m for the seed
    robot on a 0.02 m map).
    """
    body = grid.body
    res = grid.frame.resolution_m
    offset = line_offset_m(grid)
    # the turns on the ramp are checked with the body grown by the turn check's slack
    grow = TURN_CHECK_CELLS * res
    half_a = 0.5 * body.length_m + abs(body.centre_offset_x_m) + body.edge_margin_m + grow
    half_b = 0.5 * body.width_m + body.edge_margin_m + grow
    safety = 0.01 * res
    top = grid.turn_clearance_m + 0.5 * res - offset
    if body.round_body:
        # a disc reaches down its radius whatever its heading: one leg at 45°
        return np.array([[-top, top], [0.0, 0.0]])
    alpha_cap = min(math.atan2(half_a, half_b), math.radians(60.0))

    def reach(alpha: float) -> float:
        return half_a * math.sin(alpha) + half_b * math.cos(alpha) - offset + safety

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
        if nxt < offset - half_b - safety:  # below the line's slack: straight down to it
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


class _Ramps:
    """Places the ramps of the stretches of one grid (see the module doc)."""

    def __init__(self, grid: CoverageGrid, checker: FootprintChecker, main: NDArray[np.bool_]):
        self.grid = grid
        self.checker = checker
        self.template = ramp_template(grid)
        anchors = grid.anchors_flat()
        self.anchor_cells = np.nonzero(main & grid.turn_cell.reshape(-1))[0]
        self.anchor_points = anchors[self.anchor_cells]
        self.tree = cKDTree(self.anchor_points) if len(self.anchor_points) else None

    def ramps(
        self,
        at: NDArray[np.float64],
        theta: NDArray[np.float64],
        entering: bool,
        kind: int,
    ) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.int64]]:
        """Ramps of one kind at the line points ``at`` (m, 2) where the run heads ``theta``
        (m,): (fits (m,), points (m, J + 1, 2) in driving order, joining cell (m,))."""
        tpl = self.template
        m = len(at)
        count = len(tpl)
        if m == 0 or count == 0:
            return np.zeros(m, dtype=np.bool_), np.zeros((m, count, 2)), np.full(m, -1)
        u = np.column_stack([np.cos(theta), np.sin(theta)])
        left = np.column_stack([-u[:, 1], u[:, 0]])
        grid = self.grid
        probe = 2.0 * grid.frame.resolution_m
        side = np.where(
            grid.clearance_at(at + probe * left) >= grid.clearance_at(at - probe * left), 1.0, -1.0
        )
        free = side[:, None] * left
        s, y = tpl[:, 0], tpl[:, 1]
        if not entering:  # mirrored in time: from the line up to the top
            s, y = -s[::-1], y[::-1]
        if kind == _BACKWARD:
            s = -s
        pts = (
            at[:, None, :] + s[None, :, None] * u[:, None, :] + y[None, :, None] * free[:, None, :]
        )
        top = pts[:, 0] if entering else pts[:, -1]
        fits = grid.clearance_at(top) >= grid.turn_clearance_m
        reverse = kind == _BACKWARD
        a = pts[:, :-1].reshape(-1, 2)
        b = pts[:, 1:].reshape(-1, 2)
        fits &= self.checker.drives_clear(a, b, reverse=reverse).reshape(m, count - 1).all(axis=1)
        d = pts[:, 1:] - pts[:, :-1]
        body = np.arctan2(d[..., 1], d[..., 0]) + (math.pi if reverse else 0.0)
        # turns in place: between ramp legs, and between the ramp and the run at the line
        if entering:
            where = pts[:, 1:]
            t_from = body
            t_to = np.column_stack([body[:, 1:], theta])
        else:
            where = pts[:, :-1]
            t_from = np.column_stack([theta, body[:, :-1]])
            t_to = body
        slack = TURN_CHECK_CELLS * grid.frame.resolution_m
        turns = self.checker.turns_clear(
            where.reshape(-1, 2), t_from.reshape(-1), t_to.reshape(-1), slack_m=slack
        )
        fits &= turns.reshape(m, -1).all(axis=1)
        cells = np.full(m, -1, dtype=np.int64)
        idx = np.nonzero(fits)[0]
        if len(idx):
            cells[idx] = self._join(top[idx])
        fits &= cells >= 0
        return fits, pts, cells

    def _join(self, points: NDArray[np.float64]) -> NDArray[np.int64]:
        """Per point, the nearest main-component turn cell whose anchor has a turn-safe
        segment to it within two cells, or -1."""
        out = np.full(len(points), -1, dtype=np.int64)
        if self.tree is None:
            return out
        k = min(8, len(self.anchor_points))
        dist, index = self.tree.query(points, k=k)
        dist = dist.reshape(len(points), k)
        index = index.reshape(len(points), k)
        near = dist <= 2.0 * self.grid.cell_m
        owner, slot = np.nonzero(near)
        if len(owner) == 0:
            return out
        ok = self.grid.segments_turn_safe(self.anchor_points[index[owner, slot]], points[owner])
        # the first (nearest) passing slot per point
        best = np.full(len(points), k, dtype=np.int64)
        np.minimum.at(best, owner[ok], slot[ok])
        found = best < k
        out[found] = self.anchor_cells[index[found, best[found]]]
        return out


_End = tuple[float, int, NDArray[np.float64], int]
"""A placed run end: (arc length [m], ramp kind, ramp points in driving order, cell)."""


def _place(
    ramps: _Ramps, stretches: list[tuple[NDArray[np.float64], bool]]
) -> list[tuple[int, EdgeRun]]:
    """(index of the stretch, its run with ramps) for each stretch where ramps fit (see the
    module doc). All stretches are placed together, one step inwards at a time: at step k,
    a backward ramp meeting the line k steps in (the robot backs along the line to the
    end), then a forward one k steps in (the run shortened by as much)."""
    step = PLACEMENT_STEP_M
    prepared = []
    for points, cyclic in stretches:
        if cyclic:
            loop = float(_arc_length(points)[-1])
            extra = abs(float(ramps.template[0, 0])) + 2 * step if len(ramps.template) else 0.0
            points = _extend_cyclic(points, loop + extra)
        else:
            loop = 0.0
        prepared.append((points, cyclic, loop, float(_arc_length(points)[-1])))
    n = len(prepared)
    entry: list[_End | None] = [None] * n
    exit_: list[_End | None] = [None] * n
    for entering, ends in ((True, entry), (False, exit_)):
        options = [
            _end_options(prepared[r], entry[r], entering)
            if entering or entry[r] is not None
            else []
            for r in range(n)
        ]
        for k in range(max((len(o) for o in options), default=0)):
            tries = [
                (r, *options[r][k]) for r in range(n) if ends[r] is None and k < len(options[r])
            ]
            for kind in (_BACKWARD, _FORWARD):
                batch = [t for t in tries if t[2] == kind]
                if not batch:
                    continue
                which = [t[0] for t in batch]
                sign = 1.0 if entering else -1.0
                meet = np.array([t[1] + sign * t[3] for t in batch])
                at, theta = _points_at(prepared, which, meet)
                fits, pts, cells = ramps.ramps(at, theta, entering, kind)
                for i, (r, sigma, _, inset) in enumerate(batch):
                    if not fits[i] or ends[r] is not None:
                        continue
                    path = pts[i]
                    if inset > 0.0:  # backing along the line between the end and the ramp
                        line = _cut(prepared[r][0], min(sigma, meet[i]), max(sigma, meet[i]))
                        path = np.vstack(
                            [path, line[::-1][1:]] if entering else [line[::-1], path[1:]]
                        )
                    ends[r] = (sigma, kind, path, int(cells[i]))
    runs = []
    for r in range(n):
        e, x = entry[r], exit_[r]
        if e is None or x is None:
            continue
        points = prepared[r][0]
        run = EdgeRun(
            e[2],
            _cut(points, e[0], x[0]),
            x[2],
            e[3],
            x[3],
            x[0] - e[0],
            exit_reverse=x[1] == _BACKWARD,
            entry_reverse=e[1] == _BACKWARD,
        )
        runs.append((r, run))
    return runs


def _end_options(
    prepared: tuple[NDArray[np.float64], bool, float, float], entry: _End | None, entering: bool
) -> list[tuple[float, int, float]]:
    """The ramps to try at one end of a stretch, best first: (arc length of the run's end
    [m], ramp kind, inset [m] of a backward ramp's foot from it). Forward at the very end;
    then, step by step inwards, a backward ramp with the run still reaching the end, and a
    forward one with the run shortened; beyond PLACEMENT_TRIES steps, backward ramps only,
    further and further in (out of a dead end the robot backs along the whole run)."""
    _, cyclic, loop, length = prepared
    step = PLACEMENT_STEP_M
    out: list[tuple[float, int, float]] = []
    if entering:
        limit = loop if cyclic else length - MIN_RUN_M
        for k in range(PLACEMENT_TRIES):
            if k * step > limit:
                break
            if k > 0 and not cyclic:
                out.append((0.0, _BACKWARD, k * step))
            out.append((k * step, _FORWARD, 0.0))
        inset = PLACEMENT_TRIES * step
        while not cyclic and inset <= length:
            out.append((0.0, _BACKWARD, inset))
            inset += 4 * step
        sigma = PLACEMENT_TRIES * step
        while cyclic and sigma < loop:  # a loop can be joined anywhere
            out.append((sigma, _FORWARD, 0.0))
            sigma += 4 * step
        return out
    assert entry is not None
    start = entry[0]
    for k in range(PLACEMENT_TRIES):
        sigma = start + loop + k * step if cyclic else length - k * step
        if sigma > length + 1e-9 or (not cyclic and sigma < start + MIN_RUN_M):
            break
        if k > 0 and not cyclic:
            out.append((length, _BACKWARD, k * step))
        out.append((sigma, _FORWARD, 0.0))
    inset = PLACEMENT_TRIES * step
    while not cyclic and inset <= length - start:
        out.append((length, _BACKWARD, inset))
        inset += 4 * step
    return out


def _points_at(
    prepared: list[tuple[NDArray[np.float64], bool, float, float]],
    which: list[int],
    sigma: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The points at arc lengths ``sigma`` of the stretches ``which`` and their headings."""
    at = np.zeros((len(which), 2))
    theta = np.zeros(len(which))
    for i, r in enumerate(which):
        p, t = _point_at(prepared[r][0], float(sigma[i]))
        at[i], theta[i] = p, t
    return at, theta


def edge_runs(grid: CoverageGrid, main: NDArray[np.bool_]) -> list[list[EdgeRun]]:
    """The edge runs of a grid (see the module doc): for each stretch along an obstacle,
    its run in the best direction (both when they are within 0.1 m of each other).
    ``main`` is the flat mask of the cells the runs may join (the robot's component)."""
    body = grid.body
    checker = FootprintChecker(grid.blocked, grid.frame, body, body.edge_margin_m, grid.clearance_m)
    ramps = _Ramps(grid, checker, main)
    stretches: list[tuple[NDArray[np.float64], bool]] = []
    owner: list[int] = []  # which stretch group (a stretch and its reverse share one)
    for contour in traced_contours(grid, main):
        line = snapped_line(grid, checker, contour)
        if len(line) < 2:
            continue
        pieces: list[tuple[NDArray[np.float64], bool]] = []
        if grid.zones is not None and grid.zones.clean:
            inside = grid.zones.clean_contains(grid.frame.to_map(line))
            if not inside.all():
                for part in _split(line, inside, closed=True):
                    pieces += drivable_stretches(checker, part, False)
            else:
                pieces += drivable_stretches(checker, line, True)
        else:
            pieces += drivable_stretches(checker, line, True)
        for points, cyclic in pieces:
            group = owner[-1] + 1 if owner else 0
            stretches.append((points, cyclic))
            owner.append(group)
            if not cyclic:
                stretches.append((points[::-1].copy(), False))
                owner.append(group)
    by_group: dict[int, list[EdgeRun]] = {}
    for index, run in _place(ramps, stretches):
        by_group.setdefault(owner[index], []).append(run)
    result = []
    for group in sorted(by_group):
        found = by_group[group]
        best = max(run.driven_m for run in found)
        result.append([run for run in found if run.driven_m >= best - 0.1])
    return result


def cached_edge_runs(grid: CoverageGrid, cell: int) -> list[list[EdgeRun]]:
    """The edge runs of the component of ``cell``, computed once per grid."""
    component = grid.component
    key = ("edge_runs", int(component[cell]))
    if key not in grid.cache:
        grid.cache[key] = edge_runs(grid, component == component[cell])
    runs: list[list[EdgeRun]] = grid.cache[key]  # type: ignore[assignment]
    return runs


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
