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


@dataclass(frozen=True)
class CrossingParams:
    """Attributes:
    min_cells: the part beyond must hold this many target cells (16 cm cells: 6 ≈ 0.15 m²).
    max_cross_m: [m] the longest straight drive across (anchor to anchor).
    max_line_m: [m] the longest run of not-free cells on the way: a marking the camera
        mapped is a line of a cell or three; furniture is deeper.
    tried_radius_m: [m] a crossing whose middle lies this close to one that stopped the
        body is not tried again.
    """

    min_cells: int = 6
    max_cross_m: float = 0.9
    max_line_m: float = 0.2
    tried_radius_m: float = 0.4


@dataclass(frozen=True)
class Crossing:
    """Where to cross: the path of coverage cells from the robot's entry cell to the
    approach cell (flat indices; empty when the robot enters the grid there), then the
    straight drive ``start_xy`` → ``end_xy`` (map frame [m]) across the line, heading
    ``heading_rad``; ``beyond`` target cells lie in the part reached."""

    entry_cell: int
    path: tuple[int, ...]
    start_xy: tuple[float, float]
    end_xy: tuple[float, float]
    heading_rad: float
    beyond: int

    @property
    def middle_xy(self) -> tuple[float, float]:
        """The middle of the drive across [m] (what a failed crossing is remembered by)."""
        return (
            0.5 * (self.start_xy[0] + self.end_xy[0]),
            0.5 * (self.start_xy[1] + self.end_xy[1]),
        )


def find_crossing(
    grid: CoverageGrid,
    pose: Pose2D,
    tried: Sequence[tuple[float, float]] = (),
    params: CrossingParams | None = None,
) -> Crossing | None:
    """The nearest crossing (module docstring) from ``pose`` (map frame), avoiding the
    middles in ``tried`` (map frame [m]); None when there is none."""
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
    best_b: dict[int, tuple[float, int]] = {}  # approach cell -> (gap, far cell)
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
        best_b[a] = (float(gap[k]), b)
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
    far = best_b[approach][1]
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
    )


def _line_run_m(grid: CoverageGrid, a_uv: NDArray[np.float64], b_uv: NDArray[np.float64]) -> float:
    """[m] the longest run of blocked fine cells on the segment a → b (grid frame)."""
    res = grid.frame.resolution_m
    length = float(np.hypot(*(b_uv - a_uv)))
    n = max(math.ceil(length / (0.5 * res)), 1)
    t = np.linspace(0.0, 1.0, n + 1)
    points = a_uv[None, :] + t[:, None] * (b_uv - a_uv)[None, :]
    rows, cols = grid.frame.fine_cell(points)
    h, w = grid.blocked.shape
    inside = (rows >= 0) & (cols >= 0) & (rows < h) & (cols < w)
    blocked = np.ones(len(points), dtype=np.bool_)
    blocked[inside] = grid.blocked[rows[inside], cols[inside]]
    longest = run = 0
    for b in blocked.tolist():
        run = run + 1 if b else 0
        longest = max(longest, run)
    return longest * length / n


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
