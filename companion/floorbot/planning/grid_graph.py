"""The states and joins of a coverage grid (see :mod:`floorbot.planning.coverage_grid`).

Flat arrays are ``[cell, h]`` with cell = i * cols + j and heading h·45° CCW from +u.
A state survives only when it can be reached from a turn cell and a turn cell can be
reached from it (driving forward, turning where allowed): the robot never drives into a
place it cannot leave.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from floorbot.planning.coverage_grid import HEADINGS, STEPS, segments_clear
from floorbot.planning.footprint import FootprintChecker

if TYPE_CHECKING:
    from floorbot.planning.coverage_grid import CoverageGrid

_ALIGNED_RAD = 1e-6
"""A drive this close to its state's heading [rad] needs no turn at its ends."""


@dataclass(frozen=True)
class GridGraph:
    """States, turns and joins of a coverage grid (all read-only, flat ``[cell, h]``)."""

    state_ok: NDArray[np.bool_]
    rotate_ok: NDArray[np.bool_]
    neighbours: NDArray[np.int32]
    step_m: NDArray[np.float64]
    component: NDArray[np.int32]


def build_graph(grid: CoverageGrid, usable: NDArray[np.bool_]) -> GridGraph:
    """The graph of ``grid`` over the cells ``usable`` ``[i, j]`` (see the module doc of
    :mod:`floorbot.planning.coverage_grid`)."""
    rows, cols = usable.shape
    n = rows * cols
    anchors = grid.anchor_uv.reshape(-1, 2)
    ok = usable.reshape(-1)
    turn = grid.turn_cell.reshape(-1) & ok
    lane = ok & ~turn
    checker = FootprintChecker(grid.blocked, grid.frame, grid.body, grid.body.turn_margin_m)
    theta = np.arange(HEADINGS) * (math.pi / 4)

    state_ok = np.zeros((n, HEADINGS), dtype=np.bool_)
    state_ok[turn] = True
    rotate_ok = np.zeros((n, HEADINGS), dtype=np.bool_)
    rotate_ok[turn] = True
    lanes = np.nonzero(lane)[0]
    if len(lanes):
        poses = np.column_stack(
            [np.repeat(anchors[lanes], HEADINGS, axis=0), np.tile(theta, len(lanes))]
        )
        state_ok[lanes] = checker.poses_clear(poses).reshape(-1, HEADINGS)
        both = state_ok[lanes] & np.roll(state_ok[lanes], -1, axis=1)
        cell_k, h_k = np.nonzero(both)
        if len(cell_k):
            where = anchors[lanes[cell_k]]
            rotate_ok[lanes[cell_k], h_k] = checker.turns_clear(
                where, theta[h_k], theta[h_k] + math.pi / 4
            )

    neighbours = np.full((n, HEADINGS), -1, dtype=np.int32)
    step = np.full((n, HEADINGS), np.inf)
    res = grid.frame.resolution_m
    clearance = np.full(n, -np.inf)
    clearance[ok] = grid.clearance_at(anchors[ok])
    lane_clear = grid.clearance_m >= grid.lane_clearance_m
    index = np.arange(n).reshape(rows, cols)
    for h in range(HEADINGS // 2):
        di, dj = STEPS[h]
        a = index[max(0, -di) : rows - max(0, di), max(0, -dj) : cols - max(0, dj)].reshape(-1)
        b = a + di * cols + dj
        keep = ok[a] & ok[b]
        a, b = a[keep], b[keep]
        forward = np.zeros(len(a), dtype=np.bool_)
        fast = turn[a] & turn[b]
        # every point of a segment is within half its length of an end: ends that clear
        # the turn clearance by that much (and half a cell) clear the whole segment
        length = np.hypot(*(anchors[b] - anchors[a]).T)
        slack = grid.turn_clearance_m + 0.5 * length + res * math.sqrt(0.5)
        surely = fast & (clearance[a] >= slack) & (clearance[b] >= slack)
        check = fast & ~surely
        fast[check] = grid.segments_turn_safe(anchors[a[check]], anchors[b[check]])
        forward[fast] = True
        backward = forward.copy()
        rest = np.nonzero(~fast)[0]
        rest = rest[segments_clear(lane_clear, res, anchors[a[rest]], anchors[b[rest]])]
        if len(rest):
            fwd, bwd = _drives(checker, anchors, a[rest], b[rest], theta[h], lane, state_ok, h)
            forward[rest], backward[rest] = fwd, bwd
        fa, fb = a[forward], b[forward]
        neighbours[fa, h], step[fa, h] = fb, length[forward]
        ba, bb = a[backward], b[backward]
        neighbours[bb, h + 4], step[bb, h + 4] = ba, length[backward]

    state_ok = _escapable(state_ok, rotate_ok, neighbours, turn)
    state_ok = _enterable(state_ok, rotate_ok, neighbours, turn)
    rotate_ok &= state_ok & np.roll(state_ok, -1, axis=1)
    joined = neighbours >= 0
    cell_k, h_k = np.nonzero(joined)
    arrive_ok = state_ok[neighbours[cell_k, h_k], h_k] & state_ok[cell_k, h_k]
    neighbours[cell_k[~arrive_ok], h_k[~arrive_ok]] = -1
    step[neighbours < 0] = np.inf
    component = _components(neighbours, np.asarray(state_ok.any(axis=1), dtype=np.bool_))
    for array in (state_ok, rotate_ok, neighbours, step, component):
        array.setflags(write=False)
    return GridGraph(state_ok, rotate_ok, neighbours, step, component)


def cut_graph(grid: CoverageGrid, cells: NDArray[np.bool_]) -> GridGraph:
    """``grid``'s graph without the cells ``cells`` (flat): their states and the joins into
    them go, and the states that could only be reached or left through them."""
    state_ok = grid.state_ok & ~cells[:, None]
    neighbours = grid.neighbours.copy()
    joined = neighbours >= 0
    into = np.zeros_like(joined)
    into[joined] = cells[neighbours[joined]]
    neighbours[into | cells[:, None]] = -1
    turn = grid.turn_cell.reshape(-1) & state_ok.any(axis=1)
    rotate_ok = grid.rotate_ok & state_ok
    state_ok = _escapable(state_ok, rotate_ok, neighbours, turn)
    state_ok = _enterable(state_ok, rotate_ok, neighbours, turn)
    rotate_ok &= state_ok & np.roll(state_ok, -1, axis=1)
    cell_k, h_k = np.nonzero(neighbours >= 0)
    arrive_ok = state_ok[neighbours[cell_k, h_k], h_k] & state_ok[cell_k, h_k]
    neighbours[cell_k[~arrive_ok], h_k[~arrive_ok]] = -1
    step = np.where(neighbours >= 0, grid.step_m, np.inf)
    component = _components(neighbours, np.asarray(state_ok.any(axis=1), dtype=np.bool_))
    for array in (state_ok, rotate_ok, neighbours, step, component):
        array.setflags(write=False)
    return GridGraph(state_ok, rotate_ok, neighbours, step, component)


def _drives(
    checker: FootprintChecker,
    anchors: NDArray[np.float64],
    a: NDArray[np.int64],
    b: NDArray[np.int64],
    theta_h: float,
    lane: NDArray[np.bool_],
    state_ok: NDArray[np.bool_],
    h: int,
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Which drives a→b (heading h) and b→a (heading h + 4) the exact footprint makes."""
    pa, pb = anchors[a], anchors[b]
    seg = np.arctan2(pb[:, 1] - pa[:, 1], pb[:, 0] - pa[:, 0])
    clear = checker.drives_clear(pa, pb)
    result = []
    for start, end, start_p, end_p, heading, seg_heading, hh in (
        (a, b, pa, pb, theta_h, seg, h),
        (b, a, pb, pa, theta_h + math.pi, seg + math.pi, h + 4),
    ):
        ok = clear & state_ok[start, hh] & state_ok[end, hh]
        off = (
            np.abs(np.remainder(seg_heading - heading + math.pi, math.tau) - math.pi) > _ALIGNED_RAD
        )
        for cells, points, t_from, t_to in (
            (start, start_p, heading, seg_heading),
            (end, end_p, seg_heading, heading),
        ):
            need = ok & off & lane[cells]
            if need.any():
                t_from_k = np.broadcast_to(t_from, seg.shape)[need]
                t_to_k = np.broadcast_to(t_to, seg.shape)[need]
                ok[need] = checker.turns_clear(points[need], t_from_k, t_to_k)
        result.append(ok)
    return result[0], result[1]


def _escapable(
    state_ok: NDArray[np.bool_],
    rotate_ok: NDArray[np.bool_],
    neighbours: NDArray[np.int32],
    turn: NDArray[np.bool_],
) -> NDArray[np.bool_]:
    """The valid states from which some turn cell can be reached driving forward and turning
    where allowed."""
    return _closure(state_ok, rotate_ok, neighbours.astype(np.int64), turn)


def _enterable(
    state_ok: NDArray[np.bool_],
    rotate_ok: NDArray[np.bool_],
    neighbours: NDArray[np.int32],
    turn: NDArray[np.bool_],
) -> NDArray[np.bool_]:
    """The valid states that can be reached from a turn cell driving forward and turning
    where allowed (a narrow pocket can be driven into, not out of: it is neither)."""
    behind = np.full(neighbours.shape, -1, dtype=np.int64)
    cell_k, h_k = np.nonzero(neighbours >= 0)
    behind[neighbours[cell_k, h_k], h_k] = cell_k
    return _closure(state_ok, rotate_ok, behind, turn)


def _closure(
    state_ok: NDArray[np.bool_],
    rotate_ok: NDArray[np.bool_],
    linked: NDArray[np.int64],
    turn: NDArray[np.bool_],
) -> NDArray[np.bool_]:
    """Every state of a turn cell, and the valid lane-cell states joined to one by a chain
    of drives (state (v, h) to (linked[v, h], h)) and allowed turns (rotations in place go
    both ways, so the closure is the same forwards and backwards in time)."""
    reached = state_ok & turn[:, None]
    lanes = np.nonzero(state_ok.any(axis=1) & ~turn)[0]
    if len(lanes) == 0:
        return reached
    sub_ok = state_ok[lanes]
    sub_rot = rotate_ok[lanes]
    sub_link = linked[lanes]
    heads = np.broadcast_to(np.arange(HEADINGS), sub_link.shape)
    has = sub_link >= 0
    sub = reached[lanes]
    while True:
        along = np.zeros_like(sub)
        along[has] = reached[sub_link[has], heads[has]]
        ccw = sub_rot & np.roll(sub, -1, axis=1)  # h and h + 1
        cw = np.roll(sub_rot, 1, axis=1) & np.roll(sub, 1, axis=1)  # h and h - 1
        grown = sub | (sub_ok & (along | ccw | cw))
        if np.array_equal(grown, sub):
            return reached
        sub = grown
        reached[lanes] = sub


def _components(neighbours: NDArray[np.int32], traversable: NDArray[np.bool_]) -> NDArray[np.int32]:
    n = len(neighbours)
    cell_k, h_k = np.nonzero(neighbours >= 0)
    graph = coo_matrix(
        (np.ones(len(cell_k), dtype=np.int8), (cell_k, neighbours[cell_k, h_k])), shape=(n, n)
    )
    _, labels = connected_components(graph, directed=False)
    return np.where(traversable, labels, -1).astype(np.int32)
