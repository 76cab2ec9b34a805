"""Dijkstra over the coverage grid's states, seed 002's d(v) = min(d(u) + w(u, v)).

States are s = cell·8 + h (cell = i * cols + j, heading h·45° CCW from +u; see
:mod:`floorbot.planning.coverage_grid`). From a state the robot drives to the neighbour
ahead, joined by the grid, costing its length × (1 + hug_weight · hug) (hug 0..1 rises as
the neighbour's anchor nears the inflated obstacles: paths keep off walls), or turns in
place by 45° where the grid allows it, costing turn_m_per_rad · π/4 + turn_step_m. So a
path through a gap too narrow to turn in goes straight through it.

:meth:`StateSearch.nearest` finds the cheapest path to the nearest target state: first in
Python (most targets are close: the search stops at the first one it settles), beyond
:data:`LOCAL_POPS` states over the whole state graph in C (scipy.sparse.csgraph), out to a
distance limit that doubles until a target is inside it.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from floorbot.planning.coverage_grid import HEADINGS, CoverageGrid
from floorbot.planning.graph import GraphLists, walk_back

LOCAL_POPS = 3000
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
    """

    turn_m_per_rad: float = 0.25
    turn_step_m: float = 0.03
    hug_weight: float = 0.3

    @property
    def turn_step_cost_m(self) -> float:
        """Cost [m] of one 45° turn in place."""
        return self.turn_m_per_rad * math.pi / 4 + self.turn_step_m


def state_graph(grid: CoverageGrid, costs: DijkstraCosts) -> csr_matrix:
    """The state graph as a sparse matrix over states v·8 + h (see the module doc)."""
    key = ("state_graph", costs)
    cached = grid.cache.get(key)
    if isinstance(cached, csr_matrix):
        return cached
    n = grid.neighbours.shape[0]
    states = np.arange(n * HEADINGS)
    nbr = grid.neighbours.reshape(-1)
    ahead = nbr >= 0
    src = [states[ahead]]
    dst = [nbr[ahead].astype(np.int64) * HEADINGS + (states[ahead] & 7)]
    hug = grid.hug[nbr[ahead]]
    weight = [grid.step_m.reshape(-1)[ahead] * (1.0 + costs.hug_weight * hug)]
    turn = costs.turn_step_cost_m
    rot = grid.rotate_ok.reshape(-1)
    ccw = states[rot]
    ccw_to = (ccw >> 3) * HEADINGS + (((ccw & 7) + 1) & 7)
    src += [ccw, ccw_to]
    dst += [ccw_to, ccw]
    weight += [np.full(len(ccw), turn), np.full(len(ccw), turn)]
    graph = csr_matrix(
        (np.concatenate(weight), (np.concatenate(src), np.concatenate(dst))),
        shape=(n * HEADINGS, n * HEADINGS),
    )
    grid.cache[key] = graph
    return graph


class StateSearch:
    """Shortest paths over the states of one grid (see the module doc)."""

    def __init__(self, grid: CoverageGrid, costs: DijkstraCosts) -> None:
        self.grid = grid
        self.costs = costs
        self.graph = GraphLists.of(grid)
        self.turn_cost = costs.turn_step_cost_m
        self._weights: list[float] | None = None

    def _step_weights(self) -> list[float]:
        """Per state, the cost of the drive ahead (length × (1 + hug_weight · hug))."""
        if self._weights is None:
            grid = self.grid
            nbr = grid.neighbours.reshape(-1)
            hug = np.where(nbr >= 0, grid.hug[np.maximum(nbr, 0)], 0.0)
            step = np.where(np.isfinite(grid.step_m.reshape(-1)), grid.step_m.reshape(-1), 0.0)
            self._weights = (step * (1.0 + self.costs.hug_weight * hug)).tolist()
        return self._weights

    def nearest(
        self,
        v0: int,
        h0: int,
        target: NDArray[np.bool_] | bytearray,
        *,
        bonus: dict[int, float] | None = None,
        pops: int = LOCAL_POPS,
    ) -> list[int] | None:
        """States from (v0, h0), exclusive, to the best state s with ``target[s]`` (flat
        over states), inclusive: the nearest, or with ``bonus`` (state → [m], at most a
        few metres) the one of lowest distance − bonus; None when none is connected. The
        start itself is never the answer."""
        found, finished = self._local(v0, h0, target, bonus or {}, pops)
        if finished:
            return found
        return self._far(v0 * HEADINGS + h0, target, bonus or {})

    def _local(
        self,
        v0: int,
        h0: int,
        target: NDArray[np.bool_] | bytearray,
        bonus: dict[int, float],
        pops: int,
    ) -> tuple[list[int] | None, bool]:
        """Dijkstra in Python for at most ``pops`` states: (path, True) when it settled the
        answer (None: no target connected), (None, False) when it ran out."""
        nbr, rot = self.graph.nbr, self.graph.rot
        weight = self._step_weights()
        turn = self.turn_cost
        s0 = v0 * HEADINGS + h0
        dist = {s0: 0.0}
        parent = {s0: -1}
        heap = [(0.0, s0)]
        settled = 0
        most = max(bonus.values(), default=0.0)
        best, best_score = -1, math.inf
        while heap:
            d, s = heapq.heappop(heap)
            if d > dist[s]:
                continue
            if d - most >= best_score:
                break
            if s != s0 and target[s]:
                score = d - bonus.get(s, 0.0)
                if score < best_score:
                    best, best_score = s, score
                if most == 0.0:
                    break
            settled += 1
            if settled > pops:
                return None, False
            v, h = s >> 3, s & 7
            u = nbr[s]
            if u >= 0:
                t = u * HEADINGS + h
                nd = d + weight[s]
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

    def _far(
        self, s0: int, target: NDArray[np.bool_] | bytearray, bonus: dict[int, float]
    ) -> list[int] | None:
        """Dijkstra over the whole state graph in C, out to a doubling distance limit."""
        graph = state_graph(self.grid, self.costs)
        goal = np.frombuffer(target, dtype=np.bool_) if isinstance(target, bytearray) else target
        most = max(bonus.values(), default=0.0)
        limit = 8.0 * self.grid.cell_m + most
        seen = -1
        while True:
            dist, pred = dijkstra(graph, indices=s0, limit=limit, return_predecessors=True)
            reached = np.nonzero(np.isfinite(dist))[0]
            hits = reached[goal[reached] & (reached != s0)]
            if len(hits):
                score = dist[hits] - np.array([bonus.get(int(s), 0.0) for s in hits])
                k = int(np.argmin(score))
                if score[k] <= limit - most or len(reached) == seen:
                    return walk_back(pred, s0, int(hits[k]))
            if len(reached) == seen or limit > 1e7:
                return None
            seen = len(reached)
            limit *= 2.0


class CellSearch:
    """The cheap search of a plan with many targets (pieces of rows, leftover cells): the
    nearest target cell by Dijkstra over the cells, each cell reached once, in the
    direction its cheapest path arrives in (the drive costs of :class:`StateSearch`, a turn
    priced where the path changes direction: one state per cell instead of eight, so the
    cost of a turn is the one its path arrives with). The path is then turned into states;
    where it would turn in a cell the robot may not turn in, there is none, and the exact
    :class:`StateSearch` is the one to ask."""

    def __init__(self, states: StateSearch) -> None:
        self.states = states
        self.turn_cost = states.turn_cost

    def nearest(
        self,
        v0: int,
        h0: int,
        target: bytearray | NDArray[np.bool_],
        heading_ok: NDArray[np.bool_] | None = None,
        *,
        bonus: dict[int, float] | None = None,
        pops: int = 20_000,
    ) -> list[int] | None:
        """States from (v0, h0), exclusive, to the target cell (``target[cell]``) nearest
        (with ``bonus`` (cell → [m]): of lowest distance − bonus), ending in the first
        heading ``heading_ok[cell, h]`` allows (any when None), inclusive; None when there
        is no target within ``pops`` cells or the path cannot be driven (module doc)."""
        bonus = bonus or {}
        most = max(bonus.values(), default=0.0)
        turn = self.turn_cost
        dist = {v0: 0.0}
        came = {v0: h0}
        parent = {v0: -1}
        heap = [(0.0, v0)]
        nbr = self.states.graph.nbr
        weight = self.states._step_weights()
        price = [turn * min(k, 8 - k) for k in range(HEADINGS)]
        settled = 0
        best, best_score = -1, math.inf
        while heap:
            d, v = heapq.heappop(heap)
            if d > dist[v]:
                continue
            if d - most >= best_score:
                break
            if target[v]:
                score = d - bonus.get(v, 0.0)
                if score < best_score:
                    best, best_score = v, score
            settled += 1
            if settled > pops:
                break
            h_in = came[v]
            base = v * HEADINGS
            for k in range(HEADINGS):
                u = nbr[base + k]
                if u < 0:
                    continue
                nd = d + weight[base + k] + price[(k - h_in) & 7]
                if nd < dist.get(u, math.inf):
                    dist[u] = nd
                    came[u] = k
                    parent[u] = v
                    heapq.heappush(heap, (nd, u))
        if best < 0:
            return None
        return self._states(v0, h0, walk_back(parent, v0, best), came, heading_ok)

    def _states(
        self,
        v0: int,
        h0: int,
        cells: list[int],
        came: dict[int, int],
        heading_ok: NDArray[np.bool_] | None,
    ) -> list[int] | None:
        """The states driving ``cells`` from (v0, h0), or None where a turn is not allowed."""
        rot = self.states.graph.rot
        out: list[int] = []
        v, h = v0, h0
        for u in cells:
            k = came[u]
            if not can_turn(rot, v, h, k):
                return None
            out += turn_states(v, h, k)
            out.append(u * HEADINGS + k)
            v, h = u, k
        if heading_ok is not None and not heading_ok[v, h]:
            for k in range(HEADINGS):
                if heading_ok[v, k] and can_turn(rot, v, h, k):
                    out += turn_states(v, h, k)
                    return out
            return None
        return out


def turn_states(v: int, h_from: int, h_to: int) -> list[int]:
    """States of turning in place at v from h_from to h_to the short way (45° each)."""
    out = []
    delta = (h_to - h_from) & 7
    steps = delta if delta <= 4 else delta - 8
    h = h_from
    for _ in range(abs(steps)):
        h = (h + (1 if steps > 0 else -1)) & 7
        out.append(v * HEADINGS + h)
    return out


def can_turn(rot: list[bool], v: int, h_from: int, h_to: int) -> bool:
    """Turning in place at v from h_from to h_to (the short way, 45° steps) is allowed."""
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
