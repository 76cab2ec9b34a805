"""The coverage grid: cleaning-width cells over the free space, obstacles inflated by the body.

Input: an occupancy grid ``occupancy[row, col]`` (row 0 = lowest y; 0 free, 100 occupied,
-1 unknown, 1..99 occupancy probability [%], the convention of
:class:`floorbot.mapping.map_file.OccupancyPlan`) and its :class:`GridFrame`.

Fine level (the occupancy grid's own cells):

- ``blocked``: not known to be free (occupied, unknown, or more than ``free_max_pct``
  likely occupied), inside a no-go zone, or off the map. Unknown is never free: a cell
  whose clearance is unknown has the clearance of a cell next to an obstacle.
- ``clearance_m``: distance from the cell centre to the nearest blocked cell's edge [m]
  (Euclidean distance transform between centres, minus half a cell: exact for walls along
  cell edges).
- ``turn_safe``: clearance ≥ the body's turn clearance (reach radius + margin, see
  :mod:`floorbot.planning.body`). The cells that are not are the **inflated obstacles**.

Coverage level (squares of ``cell_m`` = the lane spacing: the cleaning width less the lanes'
overlap, :attr:`BodyModel.lane_spacing_m`; ``[i, j]`` with i along v): cell
(i, j) covers u ∈ [u0 + j·cell, u0 + (j+1)·cell) and likewise v, with (u0, v0) =
``cell_origin_uv`` chosen so that cell edges fall on multiples of the cell size in the map
frame (for an unrotated map): a map that grows at its edges keeps its cells where they
were. Each cell has an **anchor**, the point the robot centre visits to clean it:

- a **turn cell**'s anchor is turn-safe: the cell centre when that is, else the turn-safe
  fine cell inside the cell nearest its centre, moved back onto the centre's row or column
  where that is turn-safe too (so a lane along a wall runs straight and as close to it as
  the turn clearance allows, whatever the grid's alignment). The robot may spin there.
- a **lane cell** has no turn-safe point, but its centre (else its point of largest
  clearance) has at least the lane clearance (half the width + the turn margin): the
  robot may drive through it where its exact footprint fits (between chair legs, under a
  table), never turn there. Its anchor is the centre of the fine cell holding that point.
- other cells are not traversable.

The planner's nodes are states (cell, heading h): h = 0..7, h·45° CCW from +u
(:data:`STEPS`). A state is valid at a turn cell always, at a lane cell when the footprint
at that heading touches nothing (:mod:`floorbot.planning.footprint`, turn margin kept).
Two neighbouring cells are joined in heading h when the drive between their anchors is
clear: every fine cell on the segment turn-safe between two turn cells, else the exact
footprint (and, at a lane cell, the small turn between h and the segment's own heading).
Turning in place by 45° is allowed at turn cells, and at lane cells where the sweep is
clear. States from which no turn cell can be reached (dead ends) are dropped, so the robot
never drives where it could not get out driving forward. So every point of every lane and
transit leg is outside the inflated obstacles or, in lane cells, has the footprint clear.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from floorbot.mapping.map_file import OccupancyPlan
from floorbot.planning.body import BodyModel
from floorbot.planning.grid_frame import GridFrame
from floorbot.planning.zones import ZoneSet

if TYPE_CHECKING:
    from floorbot.planning.grid_graph import GridGraph

STEPS: tuple[tuple[int, int], ...] = (
    (0, 1),
    (1, 1),
    (1, 0),
    (1, -1),
    (0, -1),
    (-1, -1),
    (-1, 0),
    (-1, 1),
)
"""(di, dj) of heading h = 0..7 on the coverage grid (i along v, j along u)."""
HEADINGS = 8
FREE_MAX_PCT = 19
"""Occupancy values 0..19 [%] are free (map_server's free_thresh 0.196); the rest is not."""
_SAMPLE_STEP = 1.0 / 3.0
"""Segment samples are this many fine cells apart."""


@dataclass(frozen=True, eq=False)
class CoverageGrid:
    """Cleaning-width cells over a map's free space (see the module doc).

    Fine arrays are ``[row, col]`` like the occupancy grid; coverage arrays ``[i, j]``, and
    flat ones are indexed by ``i * cols + j``. All arrays are read-only.

    Attributes:
        frame: placement of the grid in the map frame; its resolution is the fine cell size.
        body: the body planned for.
        cell_m: coverage cell size [m] (the lane spacing).
        cell_origin_uv: grid-frame corner (u0, v0) [m] of coverage cell [0, 0].
        blocked: fine cells that are not free (or are in a no-go zone).
        clearance_m: fine cells' clearance [m] (float32).
        turn_safe: fine cells outside the inflated obstacles.
        anchor_uv: grid-frame anchor of each coverage cell [m], (rows, cols, 2), NaN if none.
        traversable: the cell has a valid state (and was not declared unreachable).
        turn_cell: the cell's anchor is turn-safe.
        target: cells to clean: traversable along an axis (a diagonal sweeps too little),
            and in the clean zones when there are any.
        state_ok: flat (n, 8): the state (cell, heading h) is valid.
        rotate_ok: flat (n, 8): turning in place from h to h + 1 (45° CCW) is clear.
        neighbours: flat (n, 8): index of the cell reached by heading h, -1 where not joined.
        step_m: flat (n, 8): length [m] between the two anchors, inf where not joined.
        hug: flat (n,): 0 (open floor) .. 1 (anchor at the turn clearance) obstacle nearness.
        component: flat (n,): connected-component label of the cell, -1 if not traversable.
        zones: the zones applied, or None.
        cache: results computed once per grid (the edge runs), not part of its value.
    """

    frame: GridFrame
    body: BodyModel
    cell_m: float
    cell_origin_uv: tuple[float, float]
    blocked: NDArray[np.bool_]
    clearance_m: NDArray[np.float32]
    turn_safe: NDArray[np.bool_]
    anchor_uv: NDArray[np.float64]
    traversable: NDArray[np.bool_]
    turn_cell: NDArray[np.bool_]
    target: NDArray[np.bool_]
    state_ok: NDArray[np.bool_]
    rotate_ok: NDArray[np.bool_]
    neighbours: NDArray[np.int32]
    step_m: NDArray[np.float64]
    hug: NDArray[np.float64]
    component: NDArray[np.int32]
    zones: ZoneSet | None = None
    cache: dict[object, object] = dataclasses.field(default_factory=dict, compare=False, repr=False)

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols) of coverage cells."""
        rows, cols = self.traversable.shape
        return rows, cols

    @property
    def fine_shape(self) -> tuple[int, int]:
        """(rows, cols) of fine cells."""
        rows, cols = self.blocked.shape
        return rows, cols

    @property
    def turn_clearance_m(self) -> float:
        """Clearance [m] of every point where the robot may turn in place."""
        return self.body.turn_clearance_m(self.frame.resolution_m)

    @property
    def lane_clearance_m(self) -> float:
        """Least clearance [m] of a lane cell's anchor."""
        res = self.frame.resolution_m
        return self.body.inscribed_radius_m + self.body.margin_for(self.body.turn_margin_m, res)

    def cell_centre_uv(self, i: ArrayLike, j: ArrayLike) -> NDArray[np.float64]:
        """Grid-frame centres [m] (..., 2) of coverage cells."""
        u0, v0 = self.cell_origin_uv
        u = u0 + (np.asarray(j, dtype=np.float64) + 0.5) * self.cell_m
        v = v0 + (np.asarray(i, dtype=np.float64) + 0.5) * self.cell_m
        return np.stack([u, v], axis=-1)

    def cell_of_uv(self, uv: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """(i, j) of the coverage cells holding grid-frame points [m]; may be off the grid."""
        p = np.asarray(uv, dtype=np.float64)
        u0, v0 = self.cell_origin_uv
        return (
            np.floor((p[..., 1] - v0) / self.cell_m).astype(np.int64),
            np.floor((p[..., 0] - u0) / self.cell_m).astype(np.int64),
        )

    def anchors_flat(self) -> NDArray[np.float64]:
        """Grid-frame anchors [m] as a flat (n, 2) array (NaN where none)."""
        return self.anchor_uv.reshape(-1, 2)

    def fine_lookup(self, mask: NDArray[np.bool_], uv: ArrayLike) -> NDArray[np.bool_]:
        """``mask`` at the fine cells holding grid-frame points [m]; False off the grid."""
        row, col = self.frame.fine_cell(uv)
        rows, cols = mask.shape
        inside = (row >= 0) & (row < rows) & (col >= 0) & (col < cols)
        out = np.zeros(row.shape, dtype=np.bool_)
        out[inside] = mask[row[inside], col[inside]]
        return out

    def clearance_at(self, uv: ArrayLike) -> NDArray[np.float64]:
        """Clearance [m] of the fine cells holding grid-frame points; -inf off the grid."""
        row, col = self.frame.fine_cell(uv)
        rows, cols = self.blocked.shape
        inside = (row >= 0) & (row < rows) & (col >= 0) & (col < cols)
        out = np.full(row.shape, -np.inf)
        out[inside] = self.clearance_m[row[inside], col[inside]]
        return out

    def segments_turn_safe(self, a_uv: ArrayLike, b_uv: ArrayLike) -> NDArray[np.bool_]:
        """Per segment a→b (grid frame [m], (m, 2) each): every fine cell on it is turn-safe."""
        return segments_clear(self.turn_safe, self.frame.resolution_m, a_uv, b_uv)

    def without_cells(self, cells: NDArray[np.bool_]) -> CoverageGrid:
        """This grid with the coverage cells in ``cells`` ``[i, j]`` made untraversable
        (cells the robot proved it cannot reach)."""
        from floorbot.planning.grid_graph import cut_graph

        graph = cut_graph(self, np.asarray(cells, dtype=np.bool_).reshape(-1))
        return _with_graph(self, self.traversable & ~cells, graph)


def segments_clear(
    free: NDArray[np.bool_], resolution_m: float, a_uv: ArrayLike, b_uv: ArrayLike
) -> NDArray[np.bool_]:
    """Per segment a→b (grid-frame [m], (m, 2)): ``free`` holds at every fine cell on it.

    The segment is sampled every third of a fine cell (and at both ends); off the grid is
    not free.
    """
    a = np.asarray(a_uv, dtype=np.float64).reshape(-1, 2)
    b = np.asarray(b_uv, dtype=np.float64).reshape(-1, 2)
    result = np.zeros(len(a), dtype=np.bool_)
    if len(a) == 0:
        return result
    length = np.hypot(*(b - a).T)
    samples = math.ceil(float(np.max(length)) / (resolution_m * _SAMPLE_STEP)) + 1
    rows, cols = free.shape
    chunk = max(1, 2_000_000 // max(samples, 1))
    t = np.linspace(0.0, 1.0, max(samples, 2))
    for start in range(0, len(a), chunk):
        sa, sb = a[start : start + chunk], b[start : start + chunk]
        pts = sa[:, None, :] + t[None, :, None] * (sb - sa)[:, None, :]
        col = np.floor(pts[..., 0] / resolution_m).astype(np.int64)
        row = np.floor(pts[..., 1] / resolution_m).astype(np.int64)
        inside = (row >= 0) & (row < rows) & (col >= 0) & (col < cols)
        ok = np.zeros(row.shape, dtype=np.bool_)
        ok[inside] = free[row[inside], col[inside]]
        result[start : start + chunk] = ok.all(axis=1)
    return result


def blocked_cells(
    occupancy: NDArray[np.int8],
    frame: GridFrame,
    zones: ZoneSet | None = None,
    free_max_pct: int = FREE_MAX_PCT,
) -> NDArray[np.bool_]:
    """Fine cells that are not free: occupied, unknown, likely occupied, or no-go."""
    occ = np.asarray(occupancy)
    blocked = ~((occ >= 0) & (occ <= free_max_pct))
    if zones is not None:
        blocked |= zones.no_go_mask(frame, occ.shape)
    return blocked


def clearance_field(blocked: NDArray[np.bool_], resolution_m: float) -> NDArray[np.float32]:
    """Distance [m] from each fine cell centre to the nearest blocked cell's edge.

    Off the grid counts as blocked. Blocked cells get -res/2.
    """
    padded = np.pad(~blocked, 1, constant_values=False)
    distance: NDArray[np.float64] = ndimage.distance_transform_edt(padded)[1:-1, 1:-1]
    return ((distance - 0.5) * resolution_m).astype(np.float32)


def build_coverage_grid(
    occupancy: NDArray[np.int8],
    frame: GridFrame,
    body: BodyModel,
    *,
    zones: ZoneSet | None = None,
    free_max_pct: int = FREE_MAX_PCT,
) -> CoverageGrid:
    """The coverage grid of an occupancy grid (see the module doc)."""
    blocked = blocked_cells(occupancy, frame, zones, free_max_pct)
    blocked.setflags(write=False)
    clearance = clearance_field(blocked, frame.resolution_m)
    clearance.setflags(write=False)
    turn_safe = clearance >= body.turn_clearance_m(frame.resolution_m)
    turn_safe.setflags(write=False)
    cell_m = body.lane_spacing_m
    lane_m = body.inscribed_radius_m + body.margin_for(body.turn_margin_m, frame.resolution_m)
    origin = cell_origin(frame, cell_m)
    anchors, turn_cell = _anchors(turn_safe, clearance, lane_m, frame.resolution_m, cell_m, origin)
    traversable = np.isfinite(anchors[..., 0])
    empty = np.zeros((0, HEADINGS), dtype=np.bool_)
    grid = CoverageGrid(
        frame=frame,
        body=body,
        cell_m=cell_m,
        cell_origin_uv=origin,
        blocked=blocked,
        clearance_m=clearance,
        turn_safe=turn_safe,
        anchor_uv=anchors,
        traversable=traversable,
        turn_cell=turn_cell,
        target=traversable,
        state_ok=empty,
        rotate_ok=empty,
        neighbours=np.zeros((0, HEADINGS), dtype=np.int32),
        step_m=np.zeros((0, HEADINGS)),
        hug=np.zeros(0),
        component=np.zeros(0, dtype=np.int32),
        zones=zones,
    )
    return _with_graph(grid, traversable)


def coverage_grid_from_plan(
    plan: OccupancyPlan,
    body: BodyModel,
    *,
    zones: ZoneSet | None = None,
    free_max_pct: int = FREE_MAX_PCT,
) -> CoverageGrid:
    """The coverage grid of an occupancy plan (a map file, or the robot's own map)."""
    return build_coverage_grid(
        plan.occupancy, GridFrame.of_plan(plan), body, zones=zones, free_max_pct=free_max_pct
    )


def cell_origin(frame: GridFrame, cell_m: float) -> tuple[float, float]:
    """Grid-frame corner (u0, v0) [m] of coverage cell [0, 0]: in (-cell, 0] and such that
    cell edges fall on multiples of ``cell_m`` in the map frame (unrotated maps; a rotated
    one starts at its own corner)."""
    if frame.origin_yaw_rad != 0.0:
        return 0.0, 0.0
    u0 = -math.fmod(frame.origin_x_m, cell_m)
    v0 = -math.fmod(frame.origin_y_m, cell_m)
    u0 = u0 - cell_m if u0 > 1e-9 else u0
    v0 = v0 - cell_m if v0 > 1e-9 else v0
    return (0.0 if abs(u0) < 1e-9 else u0), (0.0 if abs(v0) < 1e-9 else v0)


def _anchors(
    turn_safe: NDArray[np.bool_],
    clearance: NDArray[np.float32],
    lane_m: float,
    resolution_m: float,
    cell_m: float,
    origin: tuple[float, float],
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Anchor of every coverage cell [m] (rows, cols, 2), NaN where none, and which are
    turn cells (see the module doc)."""
    fine_rows, fine_cols = turn_safe.shape
    u0, v0 = origin
    rows = math.ceil((fine_rows * resolution_m - v0) / cell_m - 1e-9)
    cols = math.ceil((fine_cols * resolution_m - u0) / cell_m - 1e-9)
    anchors = np.full((rows, cols, 2), np.nan)
    ii, jj = np.mgrid[0:rows, 0:cols]
    centre_u, centre_v = u0 + (jj + 0.5) * cell_m, v0 + (ii + 0.5) * cell_m
    fr = np.floor(centre_v / resolution_m).astype(np.int64)
    fc = np.floor(centre_u / resolution_m).astype(np.int64)
    inside = (fr >= 0) & (fc >= 0) & (fr < fine_rows) & (fc < fine_cols)
    at_centre = np.zeros((rows, cols), dtype=np.bool_)
    at_centre[inside] = turn_safe[fr[inside], fc[inside]]
    anchors[at_centre, 0] = centre_u[at_centre]
    anchors[at_centre, 1] = centre_v[at_centre]
    # the other turn cells: the turn-safe fine cell nearest the cell centre
    _pick(anchors, turn_safe, None, resolution_m, cell_m, origin)
    turn_cell = np.isfinite(anchors[..., 0])
    # lane cells: the centre when it has the lane clearance (straight lanes), else the fine
    # cell of largest clearance when that has
    lane_centre = np.zeros((rows, cols), dtype=np.bool_)
    lane_centre[inside] = clearance[fr[inside], fc[inside]] >= lane_m
    lane_centre &= ~turn_cell
    anchors[lane_centre, 0] = centre_u[lane_centre]
    anchors[lane_centre, 1] = centre_v[lane_centre]
    _pick(anchors, clearance >= lane_m, clearance, resolution_m, cell_m, origin)
    # a lane cell's anchor is the centre of its fine cell (the graph looks its body up in
    # per-heading masks of fine-cell centres)
    lane = np.isfinite(anchors[..., 0]) & ~turn_cell
    anchors[lane] = (np.floor(anchors[lane] / resolution_m) + 0.5) * resolution_m
    _align_with_lanes(anchors, turn_cell, turn_safe, resolution_m)
    anchors.setflags(write=False)
    turn_cell.setflags(write=False)
    return anchors, turn_cell


def _align_with_lanes(
    anchors: NDArray[np.float64],
    turn_cell: NDArray[np.bool_],
    turn_safe: NDArray[np.bool_],
    resolution_m: float,
) -> None:
    """Move a turn cell's anchor onto the line of a lane cell next to it (its v for a
    neighbour along u, its u along v) where that point is turn-safe too, so the robot
    drives into a narrow gap straight instead of at an angle."""
    rows, cols = turn_cell.shape
    lane = np.isfinite(anchors[..., 0]) & ~turn_cell
    fine_rows, fine_cols = turn_safe.shape
    for di, dj in ((0, 1), (0, -1), (1, 0), (-1, 0)):
        li, lj = np.nonzero(lane)
        ti, tj = li + di, lj + dj
        inside = (ti >= 0) & (ti < rows) & (tj >= 0) & (tj < cols)
        li, lj, ti, tj = li[inside], lj[inside], ti[inside], tj[inside]
        keep = turn_cell[ti, tj]
        li, lj, ti, tj = li[keep], lj[keep], ti[keep], tj[keep]
        axis = 1 if dj else 0  # the coordinate taken from the lane cell: v along u
        point = anchors[ti, tj].copy()
        point[:, axis] = anchors[li, lj, axis]
        fr = np.clip(np.floor(point[:, 1] / resolution_m).astype(np.int64), 0, fine_rows - 1)
        fc = np.clip(np.floor(point[:, 0] / resolution_m).astype(np.int64), 0, fine_cols - 1)
        ok = turn_safe[fr, fc]
        anchors[ti[ok], tj[ok]] = point[ok]


def _pick(
    anchors: NDArray[np.float64],
    allowed: NDArray[np.bool_],
    clearance: NDArray[np.float32] | None,
    resolution_m: float,
    cell_m: float,
    origin: tuple[float, float],
) -> None:
    """Give every cell still without an anchor the allowed fine cell nearest its centre
    (``clearance`` None) or of largest clearance."""
    rows, cols = anchors.shape[:2]
    u0, v0 = origin
    fr, fc = np.nonzero(allowed)
    u = (fc + 0.5) * resolution_m
    v = (fr + 0.5) * resolution_m
    ci = np.clip(np.floor((v - v0) / cell_m).astype(np.int64), 0, rows - 1)
    cj = np.clip(np.floor((u - u0) / cell_m).astype(np.int64), 0, cols - 1)
    keep = ~np.isfinite(anchors[ci, cj, 0])
    fr, fc, u, v, ci, cj = fr[keep], fc[keep], u[keep], v[keep], ci[keep], cj[keep]
    if len(u) == 0:
        return
    if clearance is None:
        key = (u - u0 - (cj + 0.5) * cell_m) ** 2 + (v - v0 - (ci + 0.5) * cell_m) ** 2
    else:
        key = -clearance[fr, fc].astype(np.float64)
    flat = ci * cols + cj
    order = np.lexsort((key, flat))
    flat_sorted = flat[order]
    first = np.ones(len(order), dtype=np.bool_)
    first[1:] = flat_sorted[1:] != flat_sorted[:-1]
    pick = order[first]
    pu, pv, pi, pj = u[pick], v[pick], ci[pick], cj[pick]
    if clearance is None:
        # keep the centre's coordinate on the axis the point did not have to move along,
        # when that point is allowed too: a lane along a wall stays straight
        cu, cv = u0 + (pj + 0.5) * cell_m, v0 + (pi + 0.5) * cell_m
        for qu, qv in ((pu, cv), (cu, pv)):
            fr_q = np.minimum(np.floor(qv / resolution_m).astype(np.int64), allowed.shape[0] - 1)
            fc_q = np.minimum(np.floor(qu / resolution_m).astype(np.int64), allowed.shape[1] - 1)
            ok = allowed[fr_q, fc_q]
            pu, pv = np.where(ok, qu, pu), np.where(ok, qv, pv)
    anchors[pi, pj, 0] = pu
    anchors[pi, pj, 1] = pv


def _with_graph(
    grid: CoverageGrid, usable: NDArray[np.bool_], graph: GridGraph | None = None
) -> CoverageGrid:
    """``grid`` with its states, joins, hug, components and targets built for the cells
    ``usable`` (those with an anchor, less any declared unreachable), or taken from
    ``graph``."""
    from floorbot.planning.grid_graph import build_graph

    if graph is None:
        graph = build_graph(grid, usable)
    rows, cols = usable.shape
    flat_anchor = grid.anchor_uv.reshape(-1, 2)
    traversable = graph.state_ok.any(axis=1).reshape(rows, cols)
    ok = traversable.reshape(-1)
    clearance = np.full(rows * cols, -np.inf)
    clearance[ok] = grid.clearance_at(flat_anchor[ok])
    hug = np.clip((grid.turn_clearance_m + grid.cell_m - clearance) / grid.cell_m, 0.0, 1.0)
    hug[~ok] = 1.0
    # a cell is cleaned by driving through it along an axis: one reachable only across a
    # diagonal is passable, not a target
    target = graph.state_ok[:, 0::2].any(axis=1).reshape(rows, cols) & traversable
    if grid.zones is not None and grid.zones.clean:
        centres = grid.cell_centre_uv(*np.mgrid[0:rows, 0:cols])
        target &= grid.zones.clean_contains(grid.frame.to_map(centres))
    for array in (traversable, target, hug):
        array.setflags(write=False)
    return dataclasses.replace(
        grid,
        traversable=traversable,
        target=target,
        state_ok=graph.state_ok,
        rotate_ok=graph.rotate_ok,
        neighbours=graph.neighbours,
        step_m=graph.step_m,
        hug=hug,
        component=graph.component,
        cache={},
    )
