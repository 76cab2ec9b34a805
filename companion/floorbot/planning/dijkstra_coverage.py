"""Dijkstra coverage, seed 002's "Path planning (Dijkstra)": the robot covers every
reachable cell, each time going to the nearest uncleaned area by the shortest path.

The seed: "the robot assigns a cost to each grid cell; it runs Dijkstra's algorithm to find
the shortest path; it moves toward the target while avoiding obstacles", with
d(v) = min(d(u) + w(u, v)). The seed leaves out what the costs are and how targets are
chosen; here (values in :class:`DijkstraCosts`):

- Nodes are states (coverage cell, heading h·45°) of the
  :class:`~floorbot.planning.coverage_grid.CoverageGrid`, so turning has a price: driving
  to the neighbour ahead costs its length times (1 + hug_weight · hug), hug (0..1) rising
  as the cell's anchor nears the inflated obstacles (so paths keep off walls); a 45° turn in
  place costs turn_m_per_rad · π/4 + turn_step_m.
- From where the robot is, Dijkstra over these states looks for the uncleaned cell with the
  lowest score d(v, h) − lane_weight · (the straight run of uncleaned cells from v in
  heading h, up to lane_lookahead cells, in metres) − corner_weight · (v's sides that are
  cleaned or blocked, in cell widths): the nearest uncleaned area, entered in the direction
  of its longest lane, corners and ends first so none is left behind. Dijkstra stops once
  no farther state can score lower.
- While the cell straight ahead is uncleaned the robot keeps going (a lane), without a
  search, unless that would leave a side cell behind with no uncleaned neighbour: that is
  the search's answer whenever the lane ahead is at least as long as any other, and what
  keeps lanes straight otherwise.
- Where a lane ends next to an uncleaned cell (one cell to the side: the nearest
  uncleaned area there is), the robot steps over to it and starts the next lane there in
  the heading with the longest lane less its turns, back the way it came on ties
  (boustrophedon). Only where no side cell is left does the Dijkstra search run, in C
  (scipy.sparse.csgraph), so a plan needs one search per dead end, not per lane.
- Cells are cleaned by axis-aligned moves only (a diagonal move sweeps a strip one cell
  wide across cells √2 wide, leaving gaps): diagonal headings are never targets nor lanes,
  and cells crossed diagonally stay to clean. Every cell crossed along an axis on the way
  is cleaned; the plan ends when no uncleaned target is connected.

After the lanes come the edge runs along walls and furniture (:mod:`floorbot.planning.edge_pass`):
lanes first because they clean most of the floor soonest (time to 95 %), the edge strips
are a few per cent of it, and by then the map (and the localizer) has seen the room.

Frames: poses and waypoints in the map frame [m, rad]; internal points in the grid frame.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from floorbot.geometry import Pose2D
from floorbot.planning.coverage_grid import HEADINGS, CoverageGrid
from floorbot.planning.graph import (
    Entry,
    GraphLists,
    component_targets,
    enter_grid,
    walk_back,
)
from floorbot.planning.plan import CoveragePlan, LegKind, PathBuilder, cells_from_swept

SIDE_STEP_CAP = 200
"""Longest lane [cells] the side step compares."""
LOCAL_POPS = 600
"""States the Python search settles before handing over to the C one."""


@dataclass(frozen=True)
class DijkstraCosts:
    """Costs of the Dijkstra coverage search, in metres of driving.

    Attributes:
        turn_m_per_rad: cost of turning in place [m/rad]; 0.25 makes a 90° turn cost as much
            as 0.39 m of driving (turns cost time, and dead reckoning drifts most on them).
        turn_step_m: extra cost of each 45° turn step [m] (two 45° turns cost more than
            one 90°, so the path turns once and decisively).
        hug_weight: a cell whose anchor is at the turn clearance costs (1 + hug_weight)
            times its length; cells one cell width further out cost their length.
        lane_lookahead: cells of a target's lane the score counts.
        lane_weight: how much a metre of lane at the target is worth [m/m].
        corner_weight: how much each closed side of a target is worth [cell widths]: a cell
            with few uncleaned neighbours is taken before it becomes a leftover that needs a
            trip of its own.
    """

    turn_m_per_rad: float = 0.25
    turn_step_m: float = 0.03
    hug_weight: float = 0.3
    lane_lookahead: int = 6
    lane_weight: float = 0.5
    corner_weight: float = 0.25


class _Coverage:
    """The search state of one plan: the state graph and the cells still to clean."""

    def __init__(self, grid: CoverageGrid, costs: DijkstraCosts, todo: bytearray) -> None:
        self.grid = grid
        self.costs = costs
        self.graph = GraphLists.of(grid)
        self.todo = todo
        self.todo_np = np.frombuffer(todo, dtype=np.uint8)
        self.turn_cost = costs.turn_m_per_rad * math.pi / 4 + costs.turn_step_m
        self.lane_unit = costs.lane_weight * grid.cell_m
        self.corner_unit = costs.corner_weight * grid.cell_m
        self.bonus_max = costs.lane_lookahead * self.lane_unit + 4 * self.corner_unit
        self._states: csr_matrix | None = None
        self.neighbours = grid.neighbours
        self.turn_cells = grid.turn_cell.reshape(-1) & grid.traversable.reshape(-1)
        self.cell_graph = cell_graph(grid, costs, self.turn_cells)

    def closed_sides(self, v: int) -> int:
        """How many of v's four axis neighbours are not left to clean (0..4)."""
        nbr, todo = self.graph.nbr, self.todo
        base = v * HEADINGS
        closed = 0
        for h in (0, 2, 4, 6):
            u = nbr[base + h]
            if u < 0 or not todo[u]:
                closed += 1
        return closed

    def run_length(self, v: int, h: int, cap: int) -> int:
        """Uncleaned cells in a straight line from v (inclusive) in heading h, up to cap."""
        nbr, todo = self.graph.nbr, self.todo
        run, u = 1, v
        while run < cap:
            u = nbr[u * HEADINGS + h]
            if u < 0 or not todo[u]:
                break
            run += 1
        return run

    def leaves_leftover(self, v: int, h: int) -> bool:
        """Driving on from v in heading h would leave behind an uncleaned side cell of v with
        no uncleaned neighbour left (it would need a trip of its own later)."""
        nbr, todo = self.graph.nbr, self.todo
        for side in ((h + 2) & 7, (h + 6) & 7):
            u = nbr[v * HEADINGS + side]
            if u >= 0 and todo[u] and self.closed_sides(u) == 4:
                return True
        return False

    def can_turn(self, v: int, h_from: int, h_to: int) -> bool:
        """Turning in place at v from h_from to h_to (the short way, 45° steps) is allowed."""
        rot = self.graph.rot
        delta = (h_to - h_from) & 7
        if delta == 0:
            return True
        steps = delta if delta <= 4 else delta - 8
        h = h_from
        for _ in range(abs(steps)):
            if steps > 0:
                if not rot[v * HEADINGS + h]:
                    return False
                h = (h + 1) & 7
            else:
                h = (h - 1) & 7
                if not rot[v * HEADINGS + h]:
                    return False
        return True

    def turn_price(self, h_from: int, h_to: int) -> float:
        """Cost [m] of turning from h_from to h_to."""
        delta = (h_to - h_from) & 7
        return self.turn_cost * min(delta, 8 - delta)

    def side_step(self, v: int, h: int) -> list[int] | None:
        """At a lane's end: the uncleaned side neighbour to step to and the heading of the
        lane that starts there (states, as :meth:`search` returns them), or None.

        A side neighbour, one cell away, is the nearest uncleaned area there is; of the two
        sides and the three headings there (back, on, sideways) the longest lane (counted in
        full, up to SIDE_STEP_CAP cells) less its turns wins, the way back on ties
        (boustrophedon).
        """
        nbr, todo = self.graph.nbr, self.todo
        cap = SIDE_STEP_CAP
        best: tuple[float, int, int] | None = None
        for side in ((h + 2) & 7, (h + 6) & 7):
            u = nbr[v * HEADINGS + side]
            if u < 0 or not todo[u] or not self.can_turn(v, h, side):
                continue
            for lane_h, tie in (((h + 4) & 7, 0.0), (h, 1e-6), (side, 2e-6)):
                if lane_h != side and (
                    nbr[u * HEADINGS + lane_h] < 0 or not self.can_turn(u, side, lane_h)
                ):
                    continue
                value = (
                    self.run_length(u, lane_h, cap) * self.grid.cell_m
                    - self.turn_price(side, lane_h)
                    - tie
                )
                if best is None or value > best[0]:
                    best = (value, side, lane_h)
        if best is None:
            return None
        _, side, lane_h = best
        u = nbr[v * HEADINGS + side]
        return [*_turn_states(v, h, side), u * HEADINGS + side, *_turn_states(u, side, lane_h)]

    def search(self, v0: int, h0: int) -> list[int] | None:
        """States (v·8 + h) from (v0, h0), exclusive, to the best uncleaned target, inclusive
        (see the module doc), or None when no uncleaned cell is connected.

        Dijkstra first in Python, for LOCAL_POPS states (most dead ends have uncleaned cells
        close by); beyond that over the whole state graph in C (scipy.sparse.csgraph), out
        to a distance limit that doubles until the best target found cannot be beaten by
        one farther than the limit.
        """
        found, finished = self._local_search(v0, h0)
        if finished:
            return found
        far = self._far_search(v0, h0)
        if far is not None:
            return far
        return self._state_search(v0, h0)

    def _far_search(self, v0: int, h0: int) -> list[int] | None:
        """The best uncleaned turn cell by Dijkstra over the turn cells (in C, turns not
        priced: a long transit over cleaned floor), as states; None when there is none."""
        todo = self.todo_np
        limit = 4.0 * self.grid.cell_m + self.bonus_max
        seen = -1
        while True:
            dist, pred = dijkstra(
                self.cell_graph, indices=v0, limit=limit, return_predecessors=True
            )
            reached = np.nonzero(np.isfinite(dist))[0]
            cand = reached[(todo[reached] == 1) & self.turn_cells[reached]]
            if len(cand):
                heads = self._best_headings(cand)
                score = dist[cand] - self._bonus(cand, heads)
                k = int(np.argmin(score))
                if score[k] <= limit - self.bonus_max or len(reached) == seen:
                    return self._cells_to_states(pred, v0, h0, int(cand[k]), int(heads[k]))
            if len(reached) == seen or limit > 1e7:
                return None
            seen = len(reached)
            limit *= 2.0

    def _best_headings(self, cells: NDArray[np.int64]) -> NDArray[np.int64]:
        """Per cell, the axis heading of its longest uncleaned run (up to the lookahead)."""
        runs = np.stack([self._bonus(cells, np.full(len(cells), h)) for h in (0, 2, 4, 6)], axis=1)
        best: NDArray[np.int64] = 2 * np.argmax(runs, axis=1)
        return best

    def _cells_to_states(
        self, pred: NDArray[np.int32], v0: int, h0: int, target: int, lane_h: int
    ) -> list[int]:
        """States driving the cell path from v0 (heading h0) to ``target``, turning there to
        ``lane_h``."""
        cells = walk_back(pred, v0, target)
        nbr = self.graph.nbr
        states: list[int] = []
        v, h = v0, h0
        for u in cells:
            step_h = next(k for k in range(HEADINGS) if nbr[v * HEADINGS + k] == u)
            states += _turn_states(v, h, step_h)
            states.append(u * HEADINGS + step_h)
            v, h = u, step_h
        return states + _turn_states(v, h, lane_h)

    def _state_search(self, v0: int, h0: int) -> list[int] | None:
        """Dijkstra over the whole state graph (in C), out to a distance limit that doubles."""
        s0 = v0 * HEADINGS + h0
        limit = 4.0 * self.grid.cell_m + self.bonus_max
        todo = self.todo_np
        if self._states is None:
            self._states = state_graph(self.grid, self.costs)
        n_states = self._states.shape[0]
        seen = -1
        while True:
            dist, pred = dijkstra(self._states, indices=s0, limit=limit, return_predecessors=True)
            reached = np.nonzero(np.isfinite(dist))[0]
            cells, heads = reached >> 3, reached & 7
            cand = (todo[cells] == 1) & ((heads & 1) == 0)
            if cand.any():
                states = reached[cand]
                score = dist[states] - self._bonus(states >> 3, states & 7)
                k = int(np.argmin(score))
                if score[k] <= limit - self.bonus_max or len(reached) == n_states:
                    return walk_back(pred, s0, int(states[k]))
            if len(reached) in (n_states, seen) or limit > 1e7:
                return None  # the whole component was searched
            seen = len(reached)
            limit *= 2.0

    def _local_search(self, v0: int, h0: int) -> tuple[list[int] | None, bool]:
        """Dijkstra in Python for at most LOCAL_POPS states: (path, True) when it settled the
        answer (None: nothing left to clean in reach), (None, False) when it ran out."""
        nbr, step, hug, todo = self.graph.nbr, self.graph.step, self.graph.hug, self.todo
        rot = self.graph.rot
        hug_weight, turn = self.costs.hug_weight, self.turn_cost
        bonus_max = self.bonus_max
        s0 = v0 * HEADINGS + h0
        dist = {s0: 0.0}
        parent = {s0: -1}
        heap = [(0.0, s0)]
        best, best_score = -1, math.inf
        pops = 0
        while heap:
            d, s = heapq.heappop(heap)
            if d > dist[s]:
                continue
            if d - bonus_max >= best_score:
                break
            pops += 1
            if pops > LOCAL_POPS:
                return None, False
            v, h = s >> 3, s & 7
            if todo[v] and not h & 1:
                score = d - self.run_length(v, h, self.costs.lane_lookahead) * self.lane_unit
                score -= self.corner_unit * self.closed_sides(v)
                if score < best_score:
                    best, best_score = s, score
            u = nbr[s]
            if u >= 0:
                t = u * HEADINGS + h
                nd = d + step[s] * (1.0 + hug_weight * hug[u])
                if nd < dist.get(t, math.inf):
                    dist[t] = nd
                    parent[t] = s
                    heapq.heappush(heap, (nd, t))
            nd = d + turn
            base = v * HEADINGS
            cw = base + ((h - 1) & 7)
            for t, allowed in ((base + ((h + 1) & 7), rot[s]), (cw, rot[cw])):
                if allowed and nd < dist.get(t, math.inf):
                    dist[t] = nd
                    parent[t] = s
                    heapq.heappush(heap, (nd, t))
        if best < 0:
            return None, True
        return walk_back(parent, s0, best), True

    def to_turn_cell(self, v0: int, h0: int) -> list[int]:
        """States from (v0, h0) to the nearest turn cell (there is one: the grid keeps only
        states that can reach one), breadth first over drives and allowed turns."""
        nbr, rot = self.graph.nbr, self.graph.rot
        s0 = v0 * HEADINGS + h0
        parent = {s0: -1}
        queue = [s0]
        for s in queue:
            v, h = s >> 3, s & 7
            if self.turn_cells[v]:
                return walk_back(parent, s0, s)
            base = v * HEADINGS
            cw = base + ((h - 1) & 7)
            nexts = [(nbr[s] * HEADINGS + h) if nbr[s] >= 0 else -1]
            nexts += [base + ((h + 1) & 7) if rot[s] else -1, cw if rot[cw] else -1]
            for t in nexts:
                if t >= 0 and t not in parent:
                    parent[t] = s
                    queue.append(t)
        return []

    def _bonus(self, v: NDArray[np.int64], h: NDArray[np.int64]) -> NDArray[np.float64]:
        """Lane value + corner value [m] of the target states (v, h), vectorized."""
        nbr, todo = self.neighbours, self.todo_np
        run = np.ones(len(v))
        cur, alive = v.copy(), np.ones(len(v), dtype=np.bool_)
        for _ in range(self.costs.lane_lookahead - 1):
            nxt = nbr[cur, h]
            alive &= nxt >= 0
            alive[alive] &= todo[nxt[alive]] == 1
            run += alive
            cur = np.where(alive, nxt, cur)
        closed = np.zeros(len(v))
        for side in (0, 2, 4, 6):
            u = nbr[v, side]
            closed += (u < 0) | (todo[np.maximum(u, 0)] == 0)
        return run * self.lane_unit + closed * self.corner_unit


def state_graph(grid: CoverageGrid, costs: DijkstraCosts) -> csr_matrix:
    """The (cell, heading) graph as a sparse matrix over states v·8 + h (see the module doc):
    forward to the joined neighbour, its length × (1 + hug_weight · hug); a 45° turn where
    allowed, turn_m_per_rad · π/4 + turn_step_m."""
    n = grid.neighbours.shape[0]
    states = np.arange(n * HEADINGS)
    nbr = grid.neighbours.reshape(-1)
    ahead = nbr >= 0
    src = [states[ahead]]
    dst = [nbr[ahead].astype(np.int64) * HEADINGS + (states[ahead] & 7)]
    hug = grid.hug[nbr[ahead]]
    weight = [grid.step_m.reshape(-1)[ahead] * (1.0 + costs.hug_weight * hug)]
    turn = costs.turn_m_per_rad * math.pi / 4 + costs.turn_step_m
    rot = grid.rotate_ok.reshape(-1)
    ccw = states[rot]
    ccw_to = (ccw >> 3) * HEADINGS + (((ccw & 7) + 1) & 7)
    src += [ccw, ccw_to]
    dst += [ccw_to, ccw]
    weight += [np.full(len(ccw), turn), np.full(len(ccw), turn)]
    return csr_matrix(
        (np.concatenate(weight), (np.concatenate(src), np.concatenate(dst))),
        shape=(n * HEADINGS, n * HEADINGS),
    )


def cell_graph(grid: CoverageGrid, costs: DijkstraCosts, usable: NDArray[np.bool_]) -> csr_matrix:
    """The joins between ``usable`` cells as a sparse matrix: length × (1 + hug_weight · hug)."""
    n = grid.neighbours.shape[0]
    v, h = np.nonzero(grid.neighbours >= 0)
    u = grid.neighbours[v, h]
    keep = usable[v] & usable[u]
    v, h, u = v[keep], h[keep], u[keep]
    weight = grid.step_m[v, h] * (1.0 + costs.hug_weight * grid.hug[u])
    return csr_matrix((weight, (v, u)), shape=(n, n))


def _turn_states(v: int, h_from: int, h_to: int) -> list[int]:
    """States of turning in place at v from h_from to h_to the short way (45° each)."""
    out = []
    delta = (h_to - h_from) & 7
    steps = delta if delta <= 4 else delta - 8
    h = h_from
    for _ in range(abs(steps)):
        h = (h + (1 if steps > 0 else -1)) & 7
        out.append(v * HEADINGS + h)
    return out


def initial_todo(
    grid: CoverageGrid,
    entry: Entry,
    covered: NDArray[np.bool_] | None,
    swept: NDArray[np.bool_] | None,
) -> bytearray:
    """Flat 0/1 of the target cells connected to the entry cell and not yet cleaned."""
    todo = component_targets(grid, entry.cell)
    if covered is not None:
        todo &= ~np.asarray(covered, dtype=np.bool_).reshape(-1)
    if swept is not None:
        todo &= ~cells_from_swept(grid, swept).reshape(-1)
    return bytearray(todo.astype(np.uint8).tobytes())


def lanes(
    grid: CoverageGrid,
    entry: Entry,
    todo: bytearray,
    builder: PathBuilder,
    costs: DijkstraCosts,
    max_targets: int | None = None,
) -> tuple[int, int]:
    """Drive the Dijkstra coverage from ``entry`` until nothing in ``todo`` is connected
    (or, with ``max_targets``, until the lane of that many targets ends).

    Appends the moves to ``builder``, clears ``todo``; returns the final (cell, heading).
    """
    search = _Coverage(grid, costs, todo)
    nbr = search.graph.nbr
    anchors = grid.anchors_flat()
    v, h = entry.cell, entry.heading
    targets = 1 if todo[v] else 0
    builder.move(anchors[v], "lane" if todo[v] else "transit", v if todo[v] else -1)
    todo[v] = 0
    carry: list[int] = []  # a cell reached diagonally, cleaned on the lane that leaves it
    while True:
        u = nbr[v * HEADINGS + h]
        if u >= 0 and todo[u] and not h & 1 and not search.leaves_leftover(v, h):
            builder.move(anchors[u], "lane", [*carry, u])
            carry = []
            todo[u] = 0
            v = u
            continue
        if max_targets is not None and targets >= max_targets:
            break
        path = search.side_step(v, h) if not h & 1 else None
        if path is None:
            path = search.search(v, h)
        if path is None:
            break
        targets += 1
        for s in path:
            u, h = s >> 3, s & 7
            if u != v:
                fresh = bool(todo[u]) and not h & 1
                kind: LegKind = "lane" if fresh or carry else "transit"
                builder.move(anchors[u], kind, carry + ([u] if fresh else []))
                carry = []
                if fresh:
                    todo[u] = 0
                v = u
        if todo[v] and not h & 1:
            # arrived across a diagonal and turned onto an axis: the lane from here cleans it
            todo[v] = 0
            carry = [v]
    if carry:
        builder.move(builder.position, "lane", carry)
    if not search.turn_cells[v]:
        # end where the robot may turn: drive on out of the lane cells
        for s in search.to_turn_cell(v, h):
            u, h = s >> 3, s & 7
            if u != v:
                builder.move(anchors[u], "transit")
                v = u
    return v, h


def lanes_to_first_target(
    grid: CoverageGrid, entry: Entry, todo: bytearray, builder: PathBuilder, costs: DijkstraCosts
) -> tuple[int, int]:
    """The path to the nearest uncleaned area and its lane (one step of :func:`lanes`)."""
    return lanes(grid, entry, todo, builder, costs, max_targets=1)


def plan_coverage(
    grid: CoverageGrid,
    start: Pose2D,
    *,
    covered: NDArray[np.bool_] | None = None,
    swept: NDArray[np.bool_] | None = None,
    costs: DijkstraCosts | None = None,
    edge_pass: bool = True,
) -> CoveragePlan:
    """The whole coverage plan from ``start`` (map frame): lanes, then the edge runs.

    ``covered`` (coverage cells ``[i, j]``) and ``swept`` (fine ``[row, col]``: the area
    cleaned so far) leave out what is clean already (``swept`` also finished edge runs).
    """
    from floorbot.planning.edge_pass import append_edge_runs

    costs = costs or DijkstraCosts()
    entry = enter_grid(grid, start)
    if entry is None:
        return CoveragePlan(start, purpose="stuck", unreached=int(grid.target.sum()))
    todo = initial_todo(grid, entry, covered, swept)
    reachable = int(sum(todo))
    builder = PathBuilder(grid, entry.start_uv)
    cell, heading = lanes(grid, entry, todo, builder, costs)
    if edge_pass:
        append_edge_runs(grid, builder, cell, heading, swept=swept, costs=costs)
    legs = builder.legs()
    remaining = grid.target.reshape(-1).copy()
    if covered is not None:
        remaining &= ~np.asarray(covered, dtype=np.bool_).reshape(-1)
    unreached = int(remaining.sum()) - reachable
    return CoveragePlan(start, legs, "clean" if legs else "done", max(unreached, 0))


def replan_coverage(
    grid: CoverageGrid,
    pose: Pose2D,
    covered: NDArray[np.bool_],
    *,
    swept: NDArray[np.bool_] | None = None,
    costs: DijkstraCosts | None = None,
    edge_pass: bool = True,
) -> CoveragePlan:
    """The plan for what is left, from where the robot is (map frame), on an updated grid
    (new obstacles in its map, cells made untraversable with ``CoverageGrid.without_cells``)."""
    return plan_coverage(grid, pose, covered=covered, swept=swept, costs=costs, edge_pass=edge_pass)
