"""The line the edge pass drives: parallel to walls and furniture, as close as the exact
footprint lets it, and the stretches of it the robot can drive.

Grid frame [m] throughout (see :mod:`floorbot.planning.grid_frame`).

1. **Trace**: the contours of the fine cells with at least half the body width + the edge
   margin of clearance (``cv2.findContours``; so a strip just wide enough for the body has
   one too), simplified by Douglas-Peucker to :data:`SIMPLIFY_CELLS`; only the free space
   the robot's component reaches.
2. **Snap**: each simplified segment is moved sideways until the body, parallel to it, is
   :data:`LINE_SLACK_CELLS` of a cell off the nearest blocked cell beside it (the exact
   distance from the line to the cells' squares that lie alongside the segment): the body
   half width + the edge margin + that slack from the obstacle. Neighbouring segments meet
   where their lines cross (or halfway, where they are nearly parallel).
3. **Drive**: the line is cut into pieces of at most :data:`PIECE_M`; a piece is kept when
   the exact footprint driving it touches nothing, a vertex when the turn in place there
   is clear. A stretch is a maximal run of kept pieces and vertices, its ends pushed out
   into the first blocked piece as far as the body fits (the body's front stops the
   margin short of a wall ahead in an inside corner). A contour all of whose pieces and
   vertices are kept (round a table leg, a freestanding box) is one cyclic stretch.

The slack lets the body turn in place by a degree or two on the line (a kink in a wall);
a rectangle cannot turn at all with its side on a wall: any turn swings a corner into it.
"""

from __future__ import annotations

import itertools
import math

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from floorbot.planning.coverage_grid import CoverageGrid
from floorbot.planning.footprint import FootprintChecker

SIMPLIFY_CELLS = 1.0
"""Douglas-Peucker tolerance of the traced contours [fine cells]."""
LINE_SLACK_CELLS = 0.2
"""The line keeps this much [fine cells] beyond the body's half width + edge margin."""
PIECE_M = 0.1
"""The line is checked in pieces of at most this length [m]."""
TURN_CHECK_CELLS = 0.05
"""Turns on the line are checked with the body grown by this much [fine cells]."""
_BISECTIONS = 12


def line_offset_m(grid: CoverageGrid) -> float:
    """Distance [m] the line keeps from the obstacle beside it: half the width + the edge
    margin + the slack."""
    body = grid.body
    return 0.5 * body.width_m + body.edge_margin_m + LINE_SLACK_CELLS * grid.frame.resolution_m


def traced_contours(grid: CoverageGrid, main: NDArray[np.bool_]) -> list[NDArray[np.float64]]:
    """Closed simplified contours (grid frame [m], first point not repeated) round the free
    space the body fits in (see the module doc) that holds an anchor of the cells ``main``
    (flat mask)."""
    res, body = grid.frame.resolution_m, grid.body
    inside = grid.clearance_m >= 0.5 * body.width_m + body.edge_margin_m
    labels, _ = ndimage.label(inside)
    anchors = grid.anchors_flat()[main & grid.turn_cell.reshape(-1)]
    if len(anchors) == 0:
        return []
    row, col = grid.frame.fine_cell(anchors)
    keep = np.unique(labels[row, col])
    keep = keep[keep > 0]
    region = np.isin(labels, keep).astype(np.uint8)
    found, _ = cv2.findContours(region, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
    result = []
    for contour in found:
        if len(contour) < 3:
            continue
        simple = cv2.approxPolyDP(contour, SIMPLIFY_CELLS, True).reshape(-1, 2)
        if len(simple) < 2:
            continue
        result.append((simple.astype(np.float64) + 0.5) * res)
    return result


def snapped_line(
    grid: CoverageGrid, checker: FootprintChecker, contour: NDArray[np.float64]
) -> NDArray[np.float64]:
    """The closed contour's segments moved sideways to the line offset from the obstacle
    beside them, joined where their lines cross (see the module doc)."""
    res = grid.frame.resolution_m
    offset = line_offset_m(grid)
    p = contour
    q = np.roll(contour, -1, axis=0)
    d = q - p
    length = np.hypot(d[:, 0], d[:, 1])
    good = length > 1e-9
    p, q, d, length = p[good], q[good], d[good], length[good]
    if len(p) < 2:
        return p
    u = d / length[:, None]
    left = np.column_stack([-u[:, 1], u[:, 0]])
    mid = 0.5 * (p + q)
    probe = 1.5 * res
    lower_left = grid.clearance_at(mid + probe * left) < grid.clearance_at(mid - probe * left)
    # a contour has its obstacle on one side all round: the side most segments see
    side = 1.0 if lower_left.mean() >= 0.5 else -1.0
    n = side * left  # towards the obstacle
    reach = offset + 3.0 * res
    lo = np.minimum(p, q) - reach
    hi = np.maximum(p, q) + reach
    owner, cells = checker.cells_in_boxes(lo, hi)
    h = 0.5 * res
    rel = cells - p[owner]
    t = (rel * u[owner]).sum(axis=1)
    along_ext = h * (np.abs(u[owner, 0]) + np.abs(u[owner, 1]))
    lat = (rel * n[owner]).sum(axis=1) - h * (np.abs(n[owner, 0]) + np.abs(n[owner, 1]))
    beside = (t > -along_ext) & (t < length[owner] + along_ext) & (lat > -res) & (lat < reach)
    nearest = np.full(len(p), np.inf)
    np.minimum.at(nearest, owner[beside], lat[beside])
    shift = np.where(np.isfinite(nearest), nearest - offset, 0.0)
    a = p + shift[:, None] * n
    b = q + shift[:, None] * n
    # joints: where consecutive lines cross, or halfway when they are nearly parallel
    prev_b, prev_u = np.roll(b, 1, axis=0), np.roll(u, 1, axis=0)
    cross = prev_u[:, 0] * u[:, 1] - prev_u[:, 1] * u[:, 0]
    w = a - prev_b
    with np.errstate(divide="ignore", invalid="ignore"):
        t_cross = (w[:, 0] * u[:, 1] - w[:, 1] * u[:, 0]) / cross
        meet = prev_b + t_cross[:, None] * prev_u  # not finite for parallel lines: halfway
    halfway = 0.5 * (prev_b + a)
    near = np.hypot(*(meet - halfway).T) <= 3.0 * res + np.abs(shift)
    use_meet = (np.abs(cross) > 0.02) & np.isfinite(t_cross) & near
    joints: NDArray[np.float64] = np.where(use_meet[:, None], meet, halfway)
    return joints


def drivable_stretches(
    checker: FootprintChecker, line: NDArray[np.float64], closed: bool
) -> list[tuple[NDArray[np.float64], bool]]:
    """Stretches of ``line`` the footprint drives clear, forwards: (points, cyclic) (see
    the module doc)."""
    pts = np.vstack([line, line[:1]]) if closed else line
    pieces: list[NDArray[np.float64]] = []
    for a, b in itertools.pairwise(pts):
        count = max(1, math.ceil(math.dist(a, b) / PIECE_M))
        t = np.linspace(0.0, 1.0, count + 1)[:, None]
        chunk = a + t * (b - a)
        pieces.extend(np.stack([chunk[:-1], chunk[1:]], axis=1))
    if not pieces:
        return []
    seg = np.array(pieces)
    count = len(seg)
    ok_piece = checker.drives_clear(seg[:, 0], seg[:, 1])
    heading = np.arctan2(*(seg[:, 1] - seg[:, 0])[:, ::-1].T)
    ok_turn = np.ones(count, dtype=np.bool_)  # ok_turn[k]: the turn from piece k-1 to k
    prev = np.roll(heading, 1)
    turning = np.abs(np.remainder(heading - prev + math.pi, math.tau) - math.pi) > 1e-9
    if not closed:
        turning[0] = False
    at = np.nonzero(turning)[0]
    if len(at):
        slack = TURN_CHECK_CELLS * checker.resolution_m
        ok_turn[at] = checker.turns_clear(seg[at, 0], prev[at], heading[at], slack_m=slack)
    if closed and ok_piece.all() and ok_turn.all():
        return [(np.vstack([seg[:, 0], seg[-1:, 1]]), True)]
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
    # push each end into the blocked piece beyond it, as far as the body fits
    heads: list[tuple[int, int]] = []  # (run, piece before its first piece)
    tails: list[tuple[int, int]] = []  # (run, piece after its last piece)
    for r, run in enumerate(runs):
        before, after = run[0] - 1, run[-1] + 1
        if closed:
            before, after = before % count, after % count
        if 0 <= before < count and not ok_piece[before] and ok_turn[run[0]]:
            heads.append((r, before))
        if 0 <= after < count and not ok_piece[after] and ok_turn[after]:
            tails.append((r, after))
    head: list[NDArray[np.float64] | None] = [None] * len(runs)
    tail: list[NDArray[np.float64] | None] = [None] * len(runs)
    if tails:
        at = np.array([piece for _, piece in tails])
        reach = _reach(checker, seg[at, 0], seg[at, 1])
        for (r, _), far in zip(tails, reach, strict=True):
            tail[r] = far
    if heads:
        at = np.array([piece for _, piece in heads])
        reach = _reach(checker, seg[at, 1], seg[at, 0], reverse=True)
        for (r, _), far in zip(heads, reach, strict=True):
            head[r] = far
    result = []
    for r, run in enumerate(runs):
        parts: list[NDArray[np.float64]] = [seg[k, 0] for k in run] + [seg[run[-1], 1]]
        first, last = head[r], tail[r]
        if first is not None and math.dist(first, parts[0]) > 1e-6:
            parts.insert(0, first)
        if last is not None and math.dist(last, parts[-1]) > 1e-6:
            parts.append(last)
        result.append((np.array(parts), False))
    return result


def _reach(
    checker: FootprintChecker,
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    *,
    reverse: bool = False,
) -> NDArray[np.float64]:
    """Per piece a→b (a clear), the farthest point towards b the body gets to, driving
    from a along the piece (``reverse``: the body faces a, as on a stretch that ends at a:
    the extension of its start backwards)."""
    lo = np.zeros(len(a))
    hi = np.ones(len(a))
    d = b - a
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        ok = checker.drives_clear(a, a + mid[:, None] * d, reverse=reverse)
        lo = np.where(ok, mid, lo)
        hi = np.where(ok, hi, mid)
    far: NDArray[np.float64] = a + lo[:, None] * d
    return far
