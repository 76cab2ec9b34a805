"""Rows: how the Dijkstra coverage lays out its lanes.

The cells to clean (a flat mask over the coverage grid, see
:mod:`floorbot.planning.coverage_grid`) are cut into **pieces**, each covered by straight
rows back and forth (boustrophedon), every row along one axis of the grid:

1. A **segment** is a maximal run of cells to clean, consecutive along an axis (u: along
   a grid row, headings 0/4; v: along a grid column, headings 2/6) and joined both ways.
2. Choset's boustrophedon cell decomposition along u: sweeping across the lines, a
   segment continues the piece of the one segment it is joined to in the line before when
   that one is joined to it alone; any split or merge (an obstacle starts or ends) starts
   new pieces, and so does an abrupt change of width (the rows of an L-shaped room's two
   arms are best laid out along each arm).
3. Each piece keeps its rows along u, or turns them along v when its cells make fewer
   segments along v (fewer rows: fewer turns, seed 002's "costs discourage turns so the
   path comes out as long straight lanes"); the cells that turn are decomposed again
   along v, so the rows of neighbouring pieces that turned join up.

Cells in no segment cannot be left on an axis both ways (a one-way pocket, a cell
reached only across a diagonal): the coverage cleans them one by one afterwards.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from floorbot.planning.coverage_grid import HEADINGS, CoverageGrid

END_SHIFT_CELLS = 2
"""A piece goes on into the next line when its segment's ends move by at most this many
cells, or :data:`END_SHIFT_SHARE` of its length."""
END_SHIFT_SHARE = 0.25
AXIS_HEADING = (0, 2)
"""Heading of increasing cell order along each axis (0: along u, 1: along v)."""


@dataclass(frozen=True)
class Piece:
    """Rows along one axis, consecutive across it; each row lists its cells in the order of
    heading ``AXIS_HEADING[axis]``."""

    axis: int
    rows: tuple[tuple[int, ...], ...]


def _lines(grid: CoverageGrid, axis: int) -> NDArray[np.int64]:
    """Cell indices as (lines, positions): lines across the axis, positions along it."""
    rows, cols = grid.shape
    index = np.arange(rows * cols).reshape(rows, cols)
    return index if axis == 0 else index.T.copy()


def _joined(grid: CoverageGrid, cells: NDArray[np.bool_], axis: int) -> NDArray[np.bool_]:
    """Flat: the cell and the next one along the axis are both in ``cells`` and joined
    both ways."""
    h = AXIS_HEADING[axis]
    nbr = grid.neighbours
    ahead = nbr[:, h].astype(np.int64)
    ok = cells & (ahead >= 0)
    back = np.full(len(ahead), -1, dtype=np.int64)
    back[ok] = nbr[ahead[ok], h + 4]
    ok &= back == np.arange(len(ahead))
    ok[ok] &= cells[ahead[ok]]
    return ok


def segments(
    grid: CoverageGrid, cells: NDArray[np.bool_], axis: int
) -> list[list[tuple[int, ...]]]:
    """Per line across ``axis``, its segments of ``cells`` (flat mask), each as its cells
    in order along the axis."""
    lines = _lines(grid, axis)
    joined = _joined(grid, cells, axis)
    out: list[list[tuple[int, ...]]] = []
    for line in lines:
        inside = cells[line]
        found: list[tuple[int, ...]] = []
        if inside.any():
            link = joined[line]
            k, n = 0, len(line)
            while k < n:
                if not inside[k]:
                    k += 1
                    continue
                start = k
                while k + 1 < n and link[k]:
                    k += 1
                found.append(tuple(int(c) for c in line[start : k + 1]))
                k += 1
        out.append(found)
    return out


def decompose(grid: CoverageGrid, cells: NDArray[np.bool_], axis: int) -> list[Piece]:
    """The boustrophedon decomposition of ``cells`` (flat mask) along ``axis`` (module doc)."""
    per_line = segments(grid, cells, axis)
    cross = AXIS_HEADING[1 - axis]  # heading to the next line
    nbr = grid.neighbours
    pieces: list[list[tuple[int, ...]]] = []
    open_piece: dict[tuple[int, ...], int] = {}
    previous: list[tuple[int, ...]] = []
    for found in per_line:
        # which segment of the previous line each cell's cross neighbour back belongs to
        owner: dict[int, int] = {}
        for k, seg in enumerate(previous):
            for c in seg:
                owner[c] = k
        links: list[set[int]] = []
        for seg in found:
            touched = set()
            for c in seg:
                back = int(nbr[c, (cross + 4) % HEADINGS])
                if back >= 0 and back in owner and int(nbr[back, cross]) == c:
                    touched.add(owner[back])
            links.append(touched)
        count_back = [0] * len(previous)
        for touched in links:
            for k in touched:
                count_back[k] += 1
        current: dict[tuple[int, ...], int] = {}
        for seg, touched in zip(found, links, strict=True):
            if len(touched) == 1:
                (k,) = touched
                if (
                    count_back[k] == 1
                    and previous[k] in open_piece
                    and _similar(grid, previous[k], seg, axis)
                ):
                    index = open_piece[previous[k]]
                    pieces[index].append(seg)
                    current[seg] = index
                    continue
            current[seg] = len(pieces)
            pieces.append([seg])
        open_piece = current
        previous = found
    return [Piece(axis, tuple(rows)) for rows in pieces]


def _similar(grid: CoverageGrid, a: tuple[int, ...], b: tuple[int, ...], axis: int) -> bool:
    """Segments of consecutive lines that end near each other (each end within
    :data:`END_SHIFT_CELLS`, or that share of the longer one): a piece stops where it
    widens or narrows abruptly (an L-shaped room is two pieces, each with its own axis)."""
    cols = grid.shape[1]

    def position(c: int) -> int:
        return c % cols if axis == 0 else c // cols

    tolerance = max(END_SHIFT_CELLS, END_SHIFT_SHARE * max(len(a), len(b)))
    return (
        abs(position(a[0]) - position(b[0])) <= tolerance
        and abs(position(a[-1]) - position(b[-1])) <= tolerance
    )


def pieces(grid: CoverageGrid, cells: NDArray[np.bool_]) -> list[Piece]:
    """The pieces of ``cells`` (flat mask), each along the axis that needs fewer rows
    (module doc)."""
    along_u = decompose(grid, cells, 0)
    label = np.full(len(cells), -1, dtype=np.int64)
    for k, piece in enumerate(along_u):
        for row in piece.rows:
            label[list(row)] = k
    # segments along v within each piece: cells whose neighbour back along v is not in the
    # same piece (or not joined to them) start one
    joined_v = _joined(grid, cells, 1)
    prev = np.full(len(cells), -1, dtype=np.int64)
    ahead = grid.neighbours[:, AXIS_HEADING[1]].astype(np.int64)
    has = joined_v & (ahead >= 0)
    prev[ahead[has]] = np.nonzero(has)[0]
    in_piece = label >= 0
    continues = in_piece & (prev >= 0)
    continues[continues] &= label[prev[continues]] == label[continues]
    starts = in_piece & ~continues
    rows_v = np.bincount(label[starts], minlength=len(along_u))
    rows_u = np.array([len(p.rows) for p in along_u], dtype=np.int64)
    turn = rows_v < rows_u
    to_v = np.zeros(len(cells), dtype=np.bool_)
    to_v[in_piece] = turn[label[in_piece]]
    kept = [p for k, p in enumerate(along_u) if not turn[k]]
    return kept + decompose(grid, to_v, 1)
