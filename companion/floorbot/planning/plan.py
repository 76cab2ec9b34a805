"""Coverage plans: ordered straight legs in the map frame, and the cells each leg cleans.

A plan is driven leg by leg: at the start of a leg the robot turns in place to the leg's
heading, then drives straight to its end. Waypoints and headings are in the map frame
(x, y [m], θ [rad] CCW); cells are coverage cells ``(i, j)`` of the
:class:`~floorbot.planning.coverage_grid.CoverageGrid` the plan was made on.

Leg kinds: ``lane`` cleans cells not cleaned before; ``transit`` crosses cleaned floor;
``edge`` runs along a wall or furniture at the edge clearance; ``approach`` leaves or joins
an edge run (the ramps between the turn clearance and the edge clearance).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from floorbot.geometry import Pose2D, wrap_angle
from floorbot.planning.coverage_grid import CoverageGrid

LegKind = Literal["lane", "transit", "edge", "approach"]
Purpose = Literal["clean", "explore", "done", "stuck"]
Cell = tuple[int, int]

# CoveragePlan.notes of a "stuck" plan whose start is on the grid but reaches none of the
# floor left to clean: the cells are connected to it, the turns on the way are not (the
# body boxed in at its heading, or the floor beyond a gap the body fits through only
# straight); moving the robot may free it, or the floor is out of reach
BOXED_IN = "boxed in: floor is left to clean, no path from here reaches it"


@dataclass(frozen=True)
class PlanLeg:
    """One straight leg, map frame [m]; ``cells`` are the coverage cells it cleans, in order.

    ``reverse`` legs are driven backwards (the robot faces away from the leg's direction):
    only the ramps that back away from a wall after an edge run into a corner, over floor
    the robot has just driven along.
    """

    start_xy: tuple[float, float]
    end_xy: tuple[float, float]
    kind: LegKind
    cells: tuple[Cell, ...] = ()
    reverse: bool = False

    @property
    def length_m(self) -> float:
        """Length of the leg [m]."""
        return math.dist(self.start_xy, self.end_xy)

    @property
    def heading_rad(self) -> float:
        """Map-frame heading of the leg [rad] (atan2 of its direction)."""
        return math.atan2(self.end_xy[1] - self.start_xy[1], self.end_xy[0] - self.start_xy[0])

    @property
    def body_heading_rad(self) -> float:
        """Map-frame heading of the robot while it drives the leg [rad]."""
        return wrap_angle(self.heading_rad + (math.pi if self.reverse else 0.0))


@dataclass(frozen=True)
class CoveragePlan:
    """A coverage plan (see the module doc).

    Attributes:
        start: the pose it was planned from (map frame).
        legs: the legs in driving order; each starts where the previous one ended.
        purpose: ``clean`` (cells to clean), ``explore`` (to a frontier of the known map),
            ``done`` (nothing left that can be reached), ``stuck`` (the start pose has no
            safe way onto the grid, or, noted :data:`BOXED_IN`, floor is left to clean in
            the start's part of the grid but no path from the start pose reaches it).
        unreached: target cells the plan does not reach (not connected to the start).
        final_heading_rad: heading [rad] to take at the end (explore plans face the
            frontier), or None.
    """

    start: Pose2D
    legs: tuple[PlanLeg, ...] = ()
    purpose: Purpose = "clean"
    unreached: int = 0
    final_heading_rad: float | None = None
    notes: tuple[str, ...] = field(default=())

    def waypoints(self) -> NDArray[np.float64]:
        """(n + 1, 2) map-frame points [m]: the first leg's start, then every leg's end."""
        if not self.legs:
            return np.array([[self.start.x_m, self.start.y_m]])
        points = [self.legs[0].start_xy] + [leg.end_xy for leg in self.legs]
        return np.array(points, dtype=np.float64)

    def cells(self) -> list[Cell]:
        """Every cell the plan cleans, in driving order (a cell may appear twice)."""
        return [cell for leg in self.legs for cell in leg.cells]

    @property
    def cleans(self) -> bool:
        """Some leg cleans something (a lane's cells or an edge run), not only transits."""
        return any(leg.cells or leg.kind == "edge" for leg in self.legs)

    @property
    def length_m(self) -> float:
        """Total length of the legs [m]."""
        return sum(leg.length_m for leg in self.legs)


class PathBuilder:
    """Collects the robot's moves on a grid and merges them into straight legs.

    Points are grid-frame [m]; each move drives straight from the previous point. Moves of
    the same kind and direction in a row become one leg.
    """

    def __init__(self, grid: CoverageGrid, start_uv: NDArray[np.float64]) -> None:
        self.grid = grid
        self.points: list[tuple[float, float]] = [(float(start_uv[0]), float(start_uv[1]))]
        self.kinds: list[LegKind] = []
        self.reverse: list[bool] = []
        self.cells: list[list[int]] = []
        self._at_start: list[int] = []  # cells cleaned where the robot stands, before moving

    @property
    def position(self) -> tuple[float, float]:
        """The last point [m], grid frame."""
        return self.points[-1]

    def move(
        self,
        uv: Sequence[float],
        kind: LegKind,
        cell: int | Sequence[int] = -1,
        *,
        reverse: bool = False,
    ) -> None:
        """Drive straight to ``uv`` [m] (backwards when ``reverse``); ``cell`` (flat index, or
        several) is cleaned on the way (-1: none)."""
        point = (float(uv[0]), float(uv[1]))
        flat = [cell] if isinstance(cell, int) else list(cell)
        cleaned = [c for c in flat if c >= 0]
        if point == self.points[-1]:
            (self.cells[-1] if self.cells else self._at_start).extend(cleaned)
            return
        self.points.append(point)
        self.kinds.append(kind)
        self.reverse.append(reverse)
        self.cells.append(self._at_start + cleaned if not self.cells else cleaned)
        self._at_start = []

    def legs(self) -> tuple[PlanLeg, ...]:
        """The merged legs, in the map frame (a robot that cleans only where it stands gets
        one leg of length zero)."""
        if not self.kinds:
            if not self._at_start:
                return ()
            (x, y), cols = self.grid.frame.to_map(np.array(self.points[0])), self.grid.shape[1]
            cells = tuple((c // cols, c % cols) for c in self._at_start)
            return (PlanLeg((float(x), float(y)), (float(x), float(y)), "lane", cells),)
        pts = np.array(self.points, dtype=np.float64)
        d = np.diff(pts, axis=0)
        length = np.hypot(d[:, 0], d[:, 1])
        cross = d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]
        dot = (d[:-1] * d[1:]).sum(axis=1)
        straight = (dot > 0.0) & (
            np.abs(cross) <= 1e-9 * np.maximum(length[:-1] * length[1:], 1e-12)
        )
        kinds = self.kinds
        same = np.array(
            [
                kinds[k] == kinds[k + 1] and self.reverse[k] == self.reverse[k + 1]
                for k in range(len(kinds) - 1)
            ],
            dtype=np.bool_,
        )
        # break before move k + 1 unless it continues move k
        breaks = np.concatenate([[0], np.nonzero(~(straight & same))[0] + 1, [len(kinds)]])
        xy = self.grid.frame.to_map(pts)
        cols = self.grid.shape[1]
        legs = []
        for a, b in itertools.pairwise(breaks):
            cells = tuple((c // cols, c % cols) for k in range(a, b) for c in self.cells[k])
            legs.append(
                PlanLeg(
                    (float(xy[a, 0]), float(xy[a, 1])),
                    (float(xy[b, 0]), float(xy[b, 1])),
                    kinds[a],
                    cells,
                    self.reverse[a],
                )
            )
        return tuple(legs)


def transit_legs(
    grid: CoverageGrid, start_uv: NDArray[np.float64], cells: Sequence[int]
) -> tuple[PlanLeg, ...]:
    """The legs of driving from ``start_uv`` (grid frame [m]) through the anchors of the
    coverage ``cells`` (flat indices) in turn, cleaning nothing (a way to somewhere)."""
    builder = PathBuilder(grid, start_uv)
    anchors = grid.anchors_flat()
    for v in cells:
        builder.move(anchors[v], "transit")
    return builder.legs()


def straighten_transits(grid: CoverageGrid, legs: Sequence[PlanLeg]) -> tuple[PlanLeg, ...]:
    """``legs`` with each run of consecutive transit legs (forwards, cleaning nothing)
    drawn as few straight legs as the map allows: from each corner, straight on to the
    farthest later corner of the run whose segment is turn-safe all along
    (:meth:`CoverageGrid.segments_turn_safe`: the body may stand, and so turn, at any
    heading anywhere on it), the "string pulling" of grid paths.

    Why: Dijkstra's paths over the grid's eight headings reach a place at any other angle
    by a staircase of 45° steps, and the robot turns in place at every corner of it. With
    the true pose, a 30-minute apartment clean (seed 0) turned in place 484 times,
    between straight runs of 0.24 m in the median, and drove within a second of a turn
    (slowing down, speeding up) for 369 of its 539 s of slow driving
    (``bench/session_time.py``). Lanes,
    which clean, stay as planned (axis-aligned: a diagonal sweeps too little); a leg from
    a place that is not turn-safe (the robot's own start, by a wall) stays too. The
    session does not use it by default (``CoverageParams.straight_transits``, where it is
    measured)."""
    out: list[PlanLeg] = []
    k = 0
    while k < len(legs):
        leg = legs[k]
        if leg.kind != "transit" or leg.reverse or leg.cells:
            out.append(leg)
            k += 1
            continue
        end = k
        while end < len(legs) and legs[end].kind == "transit" and not legs[end].reverse \
                and not legs[end].cells:  # fmt: skip
            end += 1
        run = legs[k:end]
        xy = np.array([run[0].start_xy] + [r.end_xy for r in run], dtype=np.float64)
        uv = grid.frame.to_grid(xy)
        i = 0
        while i < len(run):
            later = np.arange(i + 2, len(run) + 1)
            j = i + 1
            if later.size:
                ok = grid.segments_turn_safe(np.repeat(uv[i : i + 1], later.size, axis=0),
                                             uv[later])  # fmt: skip
                if ok.any():
                    j = int(later[np.flatnonzero(ok)[-1]])
            if j == i + 1:
                out.append(run[i])
            else:
                a, b = xy[i], xy[j]
                out.append(PlanLeg((float(a[0]), float(a[1])), (float(b[0]), float(b[1])),
                                   "transit"))  # fmt: skip
            i = j
        k = end
    return tuple(out)


def cells_from_swept(
    grid: CoverageGrid, swept: NDArray[np.bool_], fraction: float = 0.9
) -> NDArray[np.bool_]:
    """Coverage cells ``[i, j]`` at least ``fraction`` of whose free fine cells are in
    ``swept`` (the area cleaned so far, fine ``[row, col]`` like the occupancy grid)."""
    rows, cols = grid.shape
    r, c = np.nonzero(~grid.blocked)
    ci, cj = grid.cell_of_uv(grid.frame.fine_centre(r, c))
    ci, cj = np.clip(ci, 0, rows - 1), np.clip(cj, 0, cols - 1)
    flat = ci * cols + cj
    free_count = np.bincount(flat, minlength=rows * cols)
    swept_count = np.bincount(flat, weights=swept[r, c].astype(np.float64), minlength=rows * cols)
    with np.errstate(invalid="ignore", divide="ignore"):
        share = swept_count / free_count
    return ((free_count > 0) & (share >= fraction)).reshape(rows, cols)


def transfer_cells(
    cells: NDArray[np.bool_], old: CoverageGrid, new: CoverageGrid
) -> NDArray[np.bool_]:
    """A cell mask ``[i, j]`` of ``old`` (say, the cells covered) as a mask of ``new``, the
    grid of the same home after its map grew or changed: each marked cell's centre, in the
    map frame, marks the cell of ``new`` holding it."""
    i, j = np.nonzero(cells)
    xy = old.frame.to_map(old.cell_centre_uv(i, j))
    ni, nj = new.cell_of_uv(new.frame.to_grid(xy))
    rows, cols = new.shape
    keep = (ni >= 0) & (ni < rows) & (nj >= 0) & (nj < cols)
    out = np.zeros(new.shape, dtype=np.bool_)
    out[ni[keep], nj[keep]] = True
    return out
