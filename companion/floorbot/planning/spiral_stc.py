"""Spiral-STC (Gabriely & Rimon, 2001), for comparison.

The grid's turn cells are grouped in 2 x 2 **mega cells** (usable when all four are joined
in a square). A spanning tree of the usable mega cells is grown depth first from the
robot's, each cell taking its neighbours counterclockwise from the one it was reached from
(the spiral); the robot then goes round the tree, keeping it on its left, through every
sub-cell once. Sub-cells of partly blocked mega cells, and mega cells the tree cannot
reach, are covered afterwards as nobleo/full_coverage_path_planner does: the shortest path
to the nearest one left, a new spiral there if it starts a usable mega cell, else a greedy
sweep. No turn costs.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from floorbot.geometry import Pose2D
from floorbot.planning.coverage_grid import CoverageGrid
from floorbot.planning.graph import CellWalker, nearest_by_path, start_walker
from floorbot.planning.plan import CoveragePlan

# corners of a mega cell, counterclockwise: (di, dj) of the sub-cell
CORNERS = ((0, 0), (0, 1), (1, 1), (1, 0))  # SW, SE, NE, NW
# the mega neighbour across the side from corner k to corner k + 1, as (dI, dJ)
SIDES = ((-1, 0), (0, 1), (1, 0), (0, -1))  # S, E, N, W


def plan_spiral_stc(grid: CoverageGrid, start: Pose2D) -> CoveragePlan:
    """The Spiral-STC plan from ``start`` (map frame)."""
    started = start_walker(grid, start)
    if started is None:
        return CoveragePlan(start, purpose="stuck", unreached=int(grid.target.sum()))
    walker, todo_mask = started
    rows, cols = grid.shape
    usable = walker.usable
    mega = _mega_cells(grid, usable.reshape(rows, cols) & todo_mask.reshape(rows, cols))
    visited = np.zeros(mega.shape, dtype=np.bool_)
    while True:
        i, j = divmod(walker.cell, cols)
        if mega[i // 2, j // 2] and not visited[i // 2, j // 2]:
            _spiral(grid, walker, mega, visited, (i // 2, j // 2), CORNERS.index((i % 2, j % 2)))
            continue
        goal = _unvisited_mega_cells(mega, visited, rows, cols)
        path = nearest_by_path(walker.graph, walker.cell, goal, usable) if goal.any() else None
        if path is None:
            break
        walker.go(path[-1])
    walker.sweep_leftovers()
    legs = walker.builder.legs()
    unreached = int(grid.target.sum()) - int(todo_mask.sum())
    return CoveragePlan(start, legs, "clean" if legs else "done", max(unreached, 0))


def _mega_cells(grid: CoverageGrid, usable: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """``mega[I, J]``: the four sub-cells are usable and joined in a square."""
    rows, cols = grid.shape
    nbr = grid.neighbours
    mega = np.zeros((rows // 2, cols // 2), dtype=np.bool_)
    for big_i in range(rows // 2):
        for big_j in range(cols // 2):
            sw = 2 * big_i * cols + 2 * big_j
            se, nw = sw + 1, sw + cols
            ne = nw + 1
            cells = (sw, se, ne, nw)
            if not all(usable.reshape(-1)[c] for c in cells):
                continue
            mega[big_i, big_j] = (
                nbr[sw, 0] == se and nbr[nw, 0] == ne and nbr[sw, 2] == nw and nbr[se, 2] == ne
            )
    return mega


def _mega_joined(grid: CoverageGrid, a: tuple[int, int], side: int) -> bool:
    """The mega cell ``a`` and its neighbour across ``side`` share two joins."""
    cols = grid.shape[1]
    nbr = grid.neighbours
    (ci, cj), (di, dj) = a, SIDES[side]
    k0, k1 = CORNERS[side], CORNERS[(side + 1) % 4]
    heading = {(-1, 0): 6, (0, 1): 0, (1, 0): 2, (0, -1): 4}[(di, dj)]
    for dk in (k0, k1):
        c = (2 * ci + dk[0]) * cols + 2 * cj + dk[1]
        if nbr[c, heading] != c + (di * cols + dj):
            return False
    return True


def _spiral(
    grid: CoverageGrid,
    walker: CellWalker,
    mega: NDArray[np.bool_],
    visited: NDArray[np.bool_],
    root: tuple[int, int],
    corner: int,
) -> None:
    """Grow the spanning tree from ``root`` and drive round it from sub-cell ``corner``."""
    big_rows, big_cols = mega.shape
    children: dict[tuple[int, int], list[tuple[int, int]]] = {root: []}
    visited[root] = True
    # depth first; a cell tries its sides counterclockwise from the one it was reached across
    stack = [(root, (corner + 3) % 4, 0)]  # (cell, side it was reached across, next try)
    while stack:
        cell, came, tried = stack[-1]
        tries = 4 if cell == root else 3
        if tried >= tries:
            stack.pop()
            continue
        stack[-1] = (cell, came, tried + 1)
        side = (came + tried + (0 if cell == root else 1)) % 4
        di, dj = SIDES[side]
        nxt = (cell[0] + di, cell[1] + dj)
        if not (0 <= nxt[0] < big_rows and 0 <= nxt[1] < big_cols):
            continue
        if not mega[nxt] or visited[nxt] or not _mega_joined(grid, cell, side):
            continue
        visited[nxt] = True
        children[cell].append(nxt)
        children[nxt] = []
        stack.append((nxt, (side + 2) % 4, 0))
    cols = grid.shape[1]

    def sub(cell: tuple[int, int], k: int) -> int:
        di, dj = CORNERS[k]
        return (2 * cell[0] + di) * cols + 2 * cell[1] + dj

    # go round the tree: at each corner, cross to a child on the side ahead, else move on
    plan: list[tuple[tuple[int, int], int, int]] = [(root, corner, 4)]  # (cell, corner, moves left)
    while plan:
        cell, k, left = plan.pop()
        walker.go(sub(cell, k))
        if left == 0:
            continue
        side = k  # the side from corner k to corner k + 1
        di, dj = SIDES[side]
        child = (cell[0] + di, cell[1] + dj)
        if child in children[cell]:
            # corner across the side in the child: mirror the row or the column bit
            ck = CORNERS[k]
            mirrored = (1 - ck[0], ck[1]) if di else (ck[0], 1 - ck[1])
            plan.append((cell, (k + 1) % 4, left - 1))
            plan.append((child, CORNERS.index(mirrored), 3))
        elif not (cell == root and left == 1):
            # (the root's last side leads back to where it started: only for a child)
            plan.append((cell, (k + 1) % 4, left - 1))


def _unvisited_mega_cells(
    mega: NDArray[np.bool_], visited: NDArray[np.bool_], rows: int, cols: int
) -> NDArray[np.bool_]:
    """Flat mask of the sub-cells of usable mega cells not yet visited."""
    goal = np.zeros((rows, cols), dtype=np.bool_)
    big = mega & ~visited
    for di, dj in CORNERS:
        goal[di : 2 * big.shape[0] : 2, dj : 2 * big.shape[1] : 2] |= big
    return goal.reshape(-1)
