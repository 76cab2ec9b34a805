"""Crossings: floor the map shows beyond a thin line that may be only a floor marking.

Seed 002's floor model is the colour in front of the robot, so where another material
begins — wood to the hallway's tiles in a doorway, the edge of a rug — the camera sees an
"obstacle" lying on the floor. The parallax check (:mod:`floorbot.vision.parallax`) clears
such a line only where the floor beyond has texture; plain tiles give it nothing, so the
line stays in the map. In the simulated apartment the tiles begin exactly in the two
openings of the living room's wall: the map closed both, and the robot cleaned the two
upper rooms and called the floor clean.

Yet the map holds its own evidence that the line is flat: floor seen *beyond* it (rays
that passed it in the frames where the check cleared it, or over its ends), a part of the
map the robot cannot reach with cleanable floor in it. A wall the camera sees has only
its face in the map and nothing mapped behind it.

:func:`find_crossing` looks for such a place: a cleanable part of the map (at least
``min_cells`` target cells) in another connected component of the coverage grid than the
robot's, whose nearest target cell lies within ``max_cross_m`` of a turn cell the robot
can reach, with a straight line between the two that meets no more than ``max_line_m`` of
not-free cells. The session (:mod:`floorbot.control.coverage`) drives there and across,
slowly, trusting its stall rule (the seed's robot has no bumper): a line that stops the
body was an obstacle, and is not tried again; a line the body crossed was floor, and the
strip it drove is floor in the map from then on (:func:`corridor_mask`).

What is crossed must also *look* like a marking: the drive meets an occupied cell of the
map that lies on a straight run of occupied cells reaching ``edge_min_m / 2`` either side
of where it is met (:func:`edge_through`), at ``edge_min_angle_rad`` or more to the drive.
The edge of a material is such a line, the width of the opening it spans; the corner of a
box, met at the end of its face, is not. A way squeezed between
furniture legs is not: the first crossings in the simulated apartment (seed 1) were gaps
between the dining chairs' legs, the part "beyond" the floor under the chairs, which the
planner had cut off because the body does not fit; driven into with the camera ignored,
the robot wedged there for the rest of the session (87 collisions, 11.8 % cleaned against
17.4 % without crossings). A gap no occupied cell lies on is not a line.

Except a way the body has driven: when the drive lies wholly on ``driven`` cells (where the
axle's cleaning strip has been), the body passed there, whatever the map shows now. With
the line rule alone, the same session ended at 797 s, "clean", boxed into a pocket among
the dining chairs whose legs the camera had mapped behind it, 241 cells of the living room
uncleaned beyond them.

Frames: map frame [m] for what is returned; the coverage grid's cells, flat ``i * cols +
j``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from floorbot.geometry import Pose2D
from floorbot.planning.coverage_grid import CoverageGrid
from floorbot.planning.graph import GraphLists, enter_grid, nearest_by_path
from floorbot.planning.grid_frame import GridFrame


@dataclass(frozen=True)
class CrossingParams:
    """Attributes:
    min_cells: the part beyond must hold this many target cells (16 cm cells: 6 ≈ 0.15 m²).
    max_cross_m: [m] the longest straight drive across (anchor to anchor).
    max_line_m: [m] the longest run of not-free cells on the way: a marking the camera
        mapped is a line of a cell or three; furniture is deeper.
    tried_radius_m: [m] a crossing whose middle lies this close to one that stopped the
        body is not tried again.
    edge_min_m: [m] the occupied cells the drive meets must lie on a straight run of
        occupied cells this long, at least half of it either side (:func:`edge_through`):
        a line across an opening, crossed within it; not a leg of furniture (3-5 cm), a
        row of legs (the gaps between them are free) nor the corner of a box.
    edge_band_m: [m] half-width of that run: a marking the camera mapped from several
        poses is a band a cell or two wide.
    edge_gap_m: [m] a run may have holes this long (rays that passed it)...
    edge_fill: ...if this share of its cells within ``edge_min_m / 2`` of where it is met
        are occupied: the apartment's doorway line (3 cm cells) has holes of 12 cm, a row
        of 4 cm legs 20 cm apart, rasterized, as big; the line is mostly filled, the row
        not (at most 3 cells in 7).
    edge_min_angle_rad: [rad] the drive crosses the run at this angle or more (along a
        line is not across it).
    """

    min_cells: int = 6
    max_cross_m: float = 0.9
    max_line_m: float = 0.2
    tried_radius_m: float = 0.4
    edge_min_m: float = 0.4
    edge_band_m: float = 0.045
    edge_gap_m: float = 0.1
    edge_fill: float = 0.6
    edge_min_angle_rad: float = math.radians(45.0)


@dataclass(frozen=True)
class Crossing:
    """Where to cross: the path of coverage cells from the robot's entry cell to the
    approach cell (flat indices; empty when the robot enters the grid there), then the
    straight drive ``start_xy`` → ``end_xy`` (map frame [m]) across the line, heading
    ``heading_rad``; ``beyond`` target cells lie in the part reached. ``driven``: the
    drive is a way the body has driven before, not across a line."""

    entry_cell: int
    path: tuple[int, ...]
    start_xy: tuple[float, float]
    end_xy: tuple[float, float]
    heading_rad: float
    beyond: int
    driven: bool = False

    @property
    def middle_xy(self) -> tuple[float, float]:
        """The middle of the drive across [m] (what a failed crossing is remembered by)."""
        return (
            0.5 * (self.start_xy[0] + self.end_xy[0]),
            0.5 * (self.start_xy[1] + self.end_xy[1]),
        )


def find_crossing(
    grid: CoverageGrid,
    occupied: NDArray[np.bool_],
    pose: Pose2D,
    tried: Sequence[tuple[float, float]] = (),
    params: CrossingParams | None = None,
    driven: NDArray[np.bool_] | None = None,
) -> Crossing | None:
    """The nearest crossing (module docstring) from ``pose`` (map frame), avoiding the
    middles in ``tried`` (map frame [m]); None when there is none. ``occupied``: the fine
    cells ``[row, col]`` of ``grid``'s map marked occupied (not merely unknown);
    ``driven``: those the body has driven over (the cleaning strip), or None."""
    p = params or CrossingParams()
    entry = enter_grid(grid, pose)
    if entry is None:
        return None
    component = grid.component
    here = component[entry.cell]
    target = grid.target.reshape(-1) & (component >= 0) & (component != here)
    if not target.any():
        return None
    labels, counts = np.unique(component[target], return_counts=True)
    big = labels[counts >= p.min_cells]
    beyond = target & np.isin(component, big)
    if not beyond.any():
        return None
    usable = grid.turn_cell.reshape(-1) & grid.traversable.reshape(-1) & (component == here)
    anchors = grid.anchors_flat()
    a_idx = np.nonzero(usable)[0]
    b_idx = np.nonzero(beyond)[0]
    if len(a_idx) == 0:
        return None
    # the pairs within reach, (near, beyond) in row-major order, by a k-d tree: every pair
    # of a real floor plan cut by a line was up to 7.8 GB and 30 s (bench/crossing_speed.py)
    within = cKDTree(anchors[b_idx]).query_ball_point(anchors[a_idx], p.max_cross_m + 1e-9)
    ia = np.repeat(np.arange(len(a_idx)), [len(w) for w in within])
    ib = np.array([j for w in within for j in sorted(w)], dtype=np.intp)
    gap = np.hypot(*(anchors[a_idx[ia]] - anchors[b_idx[ib]]).T)
    keep = gap <= p.max_cross_m
    ia, ib, gap = ia[keep], ib[keep], gap[keep]
    if len(gap) == 0:
        return None
    tried_uv = grid.frame.to_grid(np.array(tried, dtype=np.float64).reshape(-1, 2))
    best_b: dict[int, tuple[float, int, bool]] = {}  # approach -> (gap, far cell, driven)
    lines: dict[tuple[int, int], _CellLines] = {}  # edge_through's, by cell
    for k in np.argsort(gap):
        a, b = int(a_idx[ia[k]]), int(b_idx[ib[k]])
        if a in best_b:
            continue
        if len(tried_uv):
            middle = 0.5 * (anchors[a] + anchors[b])
            if (np.hypot(*(tried_uv - middle).T) < p.tried_radius_m).any():
                continue
        if _line_run_m(grid, anchors[a], anchors[b]) > p.max_line_m:
            continue
        ends = (anchors[a], anchors[b])
        on_driven = driven is not None and _all_on(driven, grid.frame, *ends)
        if not on_driven and not edge_through(occupied, grid.frame, *ends, p, lines):
            continue
        best_b[a] = (float(gap[k]), b, on_driven)
    if not best_b:
        return None
    goal = np.zeros(len(usable), dtype=np.bool_)
    goal[list(best_b)] = True
    if goal[entry.cell]:
        path: list[int] = []
        approach = entry.cell
    else:
        graph = GraphLists.of(grid)
        found = nearest_by_path(graph, entry.cell, goal, usable)
        if found is None:
            return None
        path, approach = found, found[-1]
    _, far, on_driven = best_b[approach]
    start_xy = grid.frame.to_map(anchors[approach])
    end_xy = grid.frame.to_map(anchors[far])
    heading = math.atan2(end_xy[1] - start_xy[1], end_xy[0] - start_xy[0])
    reached = int((beyond & (component == component[far])).sum())
    return Crossing(
        entry.cell,
        tuple(path),
        (float(start_xy[0]), float(start_xy[1])),
        (float(end_xy[0]), float(end_xy[1])),
        heading,
        reached,
        on_driven,
    )


def _all_on(
    mask: NDArray[np.bool_], frame: GridFrame, a_uv: NDArray[np.float64], b_uv: NDArray[np.float64]
) -> bool:
    """Does the segment a → b (grid frame [m]) lie wholly on ``mask``'s fine cells?"""
    return bool(_lookup(mask, *_segment_cells(frame, a_uv, b_uv), outside=False).all())


def _segment_cells(
    frame: GridFrame, a_uv: NDArray[np.float64], b_uv: NDArray[np.float64]
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """(rows, cols) of the fine cells under the segment a → b (grid frame [m]), sampled
    every half cell from a to b inclusive; may lie off the grid."""
    length = float(np.hypot(*(b_uv - a_uv)))
    n = max(math.ceil(length / (0.5 * frame.resolution_m)), 1)
    t = np.linspace(0.0, 1.0, n + 1)
    return frame.fine_cell(a_uv[None, :] + t[:, None] * (b_uv - a_uv)[None, :])


def _lookup(
    mask: NDArray[np.bool_], rows: NDArray[np.int64], cols: NDArray[np.int64], outside: bool
) -> NDArray[np.bool_]:
    """``mask[rows, cols]``, ``outside`` where a cell lies off the grid."""
    h, w = mask.shape
    inside = (rows >= 0) & (cols >= 0) & (rows < h) & (cols < w)
    values = np.full(len(rows), outside, dtype=np.bool_)
    values[inside] = mask[rows[inside], cols[inside]]
    return values


def _line_run_m(grid: CoverageGrid, a_uv: NDArray[np.float64], b_uv: NDArray[np.float64]) -> float:
    """[m] the longest run of blocked fine cells on the segment a → b (grid frame)."""
    blocked = _lookup(grid.blocked, *_segment_cells(grid.frame, a_uv, b_uv), outside=True)
    longest = run = 0
    for b in blocked.tolist():
        run = run + 1 if b else 0
        longest = max(longest, run)
    return longest * float(np.hypot(*(b_uv - a_uv))) / (len(blocked) - 1)


ANGLES_RAD = np.radians(np.arange(0.0, 180.0, 5.0))  # the lines tried through a cell


@dataclass
class _CellLines:
    """What :func:`edge_through` knows of the lines through one occupied cell: the
    offsets [m] (grid frame) of the occupied cells near it, and the verdicts so far, by
    index into ``ANGLES_RAD``."""

    offset: NDArray[np.float64]
    verdict: dict[int, bool]


def edge_through(
    occupied: NDArray[np.bool_],
    frame: GridFrame,
    a_uv: NDArray[np.float64],
    b_uv: NDArray[np.float64],
    params: CrossingParams,
    cache: dict[tuple[int, int], _CellLines] | None = None,
) -> bool:
    """Does the segment a → b (grid frame [m]) cross a straight run of ``occupied`` fine
    cells (``params.edge_*``)? Through each occupied cell the segment meets, lines every 5°
    at ``edge_min_angle_rad`` or more to the segment are tried, the one across it first
    (a Hough transform about that one point, :func:`_is_edge`); one that holds is a yes.
    ``cache``: what is known of the cells seen so far, by ``(row, col)`` (one search tries
    many segments, most across the same line)."""
    p = params
    res = frame.resolution_m
    if float(np.hypot(*(b_uv - a_uv))) < 1e-9:
        return False
    rows, cols = _segment_cells(frame, a_uv, b_uv)
    hit = _lookup(occupied, rows, cols, outside=False)
    if not hit.any():
        return False  # a gap: nothing lies across the way
    drive = math.atan2(b_uv[1] - a_uv[1], b_uv[0] - a_uv[0])
    off = np.abs(np.remainder(ANGLES_RAD - drive + 0.5 * math.pi, math.pi) - 0.5 * math.pi)
    wide = off >= p.edge_min_angle_rad - 1e-9
    order = [int(k) for k in np.argsort(-off, kind="stable") if wide[k]]  # across it first
    cache = {} if cache is None else cache
    reach = math.ceil((p.edge_min_m + p.edge_band_m) / res) + 1
    for r, c in dict.fromkeys(zip(rows[hit].tolist(), cols[hit].tolist(), strict=True)):
        lines = cache.get((r, c))
        if lines is None:
            r0, c0 = max(r - reach, 0), max(c - reach, 0)
            near_r, near_c = np.nonzero(occupied[r0 : r + reach + 1, c0 : c + reach + 1])
            offset = frame.fine_centre(near_r + r0, near_c + c0) - frame.fine_centre(r, c)
            lines = cache[(r, c)] = _CellLines(offset, {})
        for k in order:
            if k not in lines.verdict:
                lines.verdict[k] = _is_edge(lines.offset, float(ANGLES_RAD[k]), res, p)
            if lines.verdict[k]:
                return True
    return False


def _is_edge(offset: NDArray[np.float64], angle: float, res: float, p: CrossingParams) -> bool:
    """Along the line at ``angle`` [rad] through a cell, do the occupied cells at
    ``offset`` [m] from it within ``edge_band_m`` of the line hold a run through the cell
    (holes of up to ``edge_gap_m`` bridged, ``edge_fill`` of it there) that reaches
    ``edge_min_m / 2`` on either side of it? Either side: a line crossed within, not at
    its end (the corner of a box's face is not a marking)."""
    along = offset @ np.array([math.cos(angle), math.sin(angle)])
    across = offset @ np.array([-math.sin(angle), math.cos(angle)])
    on = (np.abs(across) <= p.edge_band_m) & (np.abs(along) <= p.edge_min_m)
    bins = math.ceil(p.edge_gap_m / res - 1e-9)
    reach_m, fill = _run_through(along[on], res, bins, round(0.5 * p.edge_min_m / res))
    return reach_m >= 0.5 * p.edge_min_m - 1e-9 and fill >= p.edge_fill


def _run_through(
    along: NDArray[np.float64], res: float, gap_bins: int, half_bins: int
) -> tuple[float, float]:
    """The run of cells at positions ``along`` [m] (0 is the cell met) that holds 0, holes
    of up to ``gap_bins`` cells bridged: how far [m] it reaches on its shorter side (the
    cell met's half included), and the share of the cells within ``half_bins`` of 0 on
    it that are there."""
    k = np.unique(np.round(along / res).astype(np.int64))
    lo = hi = 0
    steps = np.diff(k)
    centre = int(np.searchsorted(k, 0))
    for i in range(centre, len(k) - 1):  # up
        if steps[i] > gap_bins + 1:
            break
        hi = int(k[i + 1])
    for i in range(centre, 0, -1):  # down
        if steps[i - 1] > gap_bins + 1:
            break
        lo = int(k[i - 1])
    a, b = max(lo, -half_bins), min(hi, half_bins)
    fill = int(((k >= a) & (k <= b)).sum()) / (b - a + 1)
    return (min(-lo, hi) + 0.5) * res, fill


def corridor_mask(
    shape: tuple[int, int],
    cells_of: Callable[
        [NDArray[np.float64], NDArray[np.float64]], tuple[NDArray[np.int64], NDArray[np.int64]]
    ],
    start_xy: tuple[float, float],
    end_xy: tuple[float, float],
    half_width_m: float,
    resolution_m: float,
) -> NDArray[np.bool_]:
    """Fine cells ``[row, col]`` of a map (``shape``, its ``cells_of(xs, ys)`` giving rows
    and columns) within ``half_width_m`` [m] of the segment ``start_xy`` → ``end_xy`` (map
    frame [m]): the strip a body that drove the segment covered."""
    mask = np.zeros(shape, dtype=np.bool_)
    a, b = np.array(start_xy), np.array(end_xy)
    length = float(np.hypot(*(b - a)))
    direction = (b - a) / length if length > 1e-9 else np.array([1.0, 0.0])
    normal = np.array([-direction[1], direction[0]])
    step = 0.5 * resolution_m
    along = np.arange(0.0, length + step, step)
    across = np.arange(-half_width_m, half_width_m + step, step)
    points = (
        a[None, None, :]
        + along[:, None, None] * direction[None, None, :]
        + across[None, :, None] * normal[None, None, :]
    ).reshape(-1, 2)
    rows, cols = cells_of(points[:, 0], points[:, 1])
    inside = (rows >= 0) & (cols >= 0) & (rows < shape[0]) & (cols < shape[1])
    mask[rows[inside], cols[inside]] = True
    return mask
