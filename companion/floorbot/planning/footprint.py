"""Does the robot's body touch an obstacle? The exact footprint check.

Poses are grid-frame (u, v [m], θ [rad]) of the axle centre. The body is the footprint
rectangle (robot frame: x forward, y left; ``length_m`` along x centred at
``centre_offset_x_m``, ``width_m`` along y) grown by a margin on every side, or a disc for
a round body. It touches a blocked fine cell when it overlaps the cell's square: the exact
test of two convex shapes by their separating axes (the rectangle's two, the grid's two),
so touching is not overlapping and a body parallel to a wall may stand at exactly its
half width (+ margin) from it.

Speed: a pose whose fine cell has more clearance than the body's reach cannot touch
anything, one with less than its inscribed radius always does (the clearance field of the
map decides both); only the rest look at the blocked cells next to free ones in a window
round them. A body whose centre is in a free cell cannot overlap a blocked cell without
overlapping one of those.

A straight drive along the body's own axis sweeps exactly the rectangle from the rear of
its start to the front of its end, so a drive is one rectangle check. A turn in place is
checked at headings close enough that no point of the body moves more than
:data:`TURN_SLACK_CELLS` of a cell between them, the body grown by that much.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from floorbot.planning.body import BodyModel
from floorbot.planning.grid_frame import GridFrame

BUCKET_CELLS = 4
"""The boundary cells are looked up in square buckets of this many fine cells."""
TURN_SLACK_CELLS = 0.2
"""Between the headings a turn is checked at, no point of the body moves more than this
[fine cells]; the body is grown by as much."""


def square_overlap(
    du: NDArray[np.float64],
    dv: NDArray[np.float64],
    theta: NDArray[np.float64] | float,
    half_length: NDArray[np.float64] | float,
    half_width: NDArray[np.float64] | float,
    half_cell: float,
    round_body: bool,
) -> NDArray[np.bool_]:
    """Does the rectangle (heading θ [rad], half extents along and across it [m]) centred at
    the origin overlap the axis-aligned square of half side ``half_cell`` [m] centred at
    (du, dv) [m]? Separating axes: the rectangle's two and the square's two; touching is not
    overlapping. A disc of radius ``half_width`` when ``round_body``."""
    if round_body:
        dx = np.maximum(np.abs(du) - half_cell, 0.0)
        dy = np.maximum(np.abs(dv) - half_cell, 0.0)
        r = np.asarray(half_width, dtype=np.float64)
        touch: NDArray[np.bool_] = dx * dx + dy * dy < r * r - 1e-12
        return touch
    c, s = np.cos(theta), np.sin(theta)
    ac, as_ = np.abs(c), np.abs(s)
    a, b = half_length, half_width
    grow = half_cell * (ac + as_)
    overlap: NDArray[np.bool_] = (
        (np.abs(du * c + dv * s) < a + grow - 1e-12)
        & (np.abs(-du * s + dv * c) < b + grow - 1e-12)
        & (np.abs(du) < a * ac + b * as_ + half_cell - 1e-12)
        & (np.abs(dv) < a * as_ + b * ac + half_cell - 1e-12)
    )
    return overlap


class FootprintChecker:
    """Body-against-map checks on the fine cells ``blocked`` ``[row, col]`` (see the module
    doc); ``margin_m`` [m] is kept round the body. ``clearance_m`` is the map's clearance
    field (:func:`floorbot.planning.coverage_grid.clearance_field`), computed when None."""

    def __init__(
        self,
        blocked: NDArray[np.bool_],
        frame: GridFrame,
        body: BodyModel,
        margin_m: float,
        clearance_m: NDArray[np.float32] | None = None,
    ) -> None:
        res = frame.resolution_m
        self.resolution_m = res
        self.round_body = body.round_body
        self.offset_m = body.centre_offset_x_m
        self.half_length_m = 0.5 * body.length_m + margin_m
        self.half_width_m = 0.5 * body.width_m + margin_m
        self.radius_m = 0.5 * body.width_m + margin_m
        self.reach_m = body.reach_radius_m + margin_m
        if clearance_m is None:
            from floorbot.planning.coverage_grid import clearance_field

            clearance_m = clearance_field(blocked, res)
        self.clearance_m = clearance_m
        self.blocked = blocked
        self._build_buckets(BUCKET_CELLS)

    def _build_buckets(self, bucket: int) -> None:
        """The blocked cells next to free ones (and the ring just off the map: off the grid
        blocks), sorted into square buckets of ``bucket`` cells for the window look-ups."""
        blocked = self.blocked
        rows, cols = blocked.shape
        padded = np.pad(blocked, 1, constant_values=True)
        edge = padded & ndimage.binary_dilation(~padded, ndimage.generate_binary_structure(2, 1))
        r, c = np.nonzero(edge)
        r, c = r - 1, c - 1  # map coordinates; -1 and rows/cols are the ring off the map
        self._bucket = bucket
        self._bucket_cols = (cols + 2) // bucket + 2
        self._bucket_rows = (rows + 2) // bucket + 2
        key = ((r + 1) // bucket) * self._bucket_cols + (c + 1) // bucket
        order = np.argsort(key, kind="stable")
        self._cells_r = r[order]
        self._cells_c = c[order]
        n_buckets = self._bucket_rows * self._bucket_cols
        self._starts = np.searchsorted(key[order], np.arange(n_buckets + 1))

    # -- the core test -----------------------------------------------------------------
    def rectangles_clear(
        self,
        centre_uv: ArrayLike,
        theta_rad: ArrayLike,
        half_length_m: ArrayLike,
        half_width_m: ArrayLike,
    ) -> NDArray[np.bool_]:
        """Per rectangle (centre (m, 2) [m], heading (m,) [rad], half extents (m,) [m] along
        and across it; grid frame): it overlaps no blocked cell. With a round body the
        rectangles are discs of radius ``half_width_m`` (``half_length_m`` is ignored)."""
        centre = np.asarray(centre_uv, dtype=np.float64).reshape(-1, 2)
        m = len(centre)
        theta = np.broadcast_to(np.asarray(theta_rad, dtype=np.float64), (m,))
        hl = np.broadcast_to(np.asarray(half_length_m, dtype=np.float64), (m,)).copy()
        hw = np.broadcast_to(np.asarray(half_width_m, dtype=np.float64), (m,)).copy()
        if self.round_body:
            hl = hw
        result = np.ones(m, dtype=np.bool_)
        if m == 0:
            return result
        res = self.resolution_m
        rows, cols = self.blocked.shape
        row = np.floor(centre[:, 1] / res).astype(np.int64)
        col = np.floor(centre[:, 0] / res).astype(np.int64)
        inside = (row >= 0) & (row < rows) & (col >= 0) & (col < cols)
        result[~inside] = False
        ri, ci = row[inside], col[inside]
        here = np.full(m, -np.inf)
        here[inside] = self.clearance_m[ri, ci]
        result[inside] &= ~self.blocked[ri, ci]
        reach = np.hypot(hl, hw) if not self.round_body else hw
        surely_clear = here >= reach + res
        surely_hit = here + res < np.minimum(hl, hw)
        result[surely_hit] = False
        todo = np.nonzero(result & ~surely_clear)[0]
        if len(todo) == 0:
            return result
        result[todo] = self._boxes_clear(centre[todo], theta[todo], hl[todo], hw[todo])
        return result

    def cells_in_boxes(
        self, lo_uv: NDArray[np.float64], hi_uv: NDArray[np.float64]
    ) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """The blocked cells next to free ones (and the ring just off the map) in each
        axis-aligned box ``lo_uv``..``hi_uv`` ((m, 2) grid frame [m], give or take a
        bucket): (index of the box, centre (k, 2) [m]) per cell found."""
        res, bucket = self.resolution_m, self._bucket
        lo_j = np.clip(np.floor(lo_uv[:, 0] / res + 1).astype(np.int64) // bucket, 0, None)
        hi_j = np.minimum(
            np.floor(hi_uv[:, 0] / res + 1).astype(np.int64) // bucket, self._bucket_cols - 1
        )
        lo_i = np.clip(np.floor(lo_uv[:, 1] / res + 1).astype(np.int64) // bucket, 0, None)
        hi_i = np.minimum(
            np.floor(hi_uv[:, 1] / res + 1).astype(np.int64) // bucket, self._bucket_rows - 1
        )
        n_i = np.maximum(hi_i - lo_i + 1, 0)
        n_j = np.maximum(hi_j - lo_j + 1, 0)
        per_box = n_i * n_j
        box = np.repeat(np.arange(len(lo_uv)), per_box)
        k = np.arange(len(box)) - np.repeat(np.cumsum(per_box) - per_box, per_box)
        bi = lo_i[box] + k // np.maximum(n_j[box], 1)
        bj = lo_j[box] + k % np.maximum(n_j[box], 1)
        key = bi * self._bucket_cols + bj
        lo = self._starts[key]
        counts = self._starts[key + 1] - lo
        owner = np.repeat(box, counts)
        within = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
        index = np.repeat(lo, counts) + within
        centres = np.column_stack(
            [(self._cells_c[index] + 0.5) * res, (self._cells_r[index] + 0.5) * res]
        )
        return owner, centres

    def _boxes_clear(
        self,
        centre: NDArray[np.float64],
        theta: NDArray[np.float64],
        hl: NDArray[np.float64],
        hw: NDArray[np.float64],
    ) -> NDArray[np.bool_]:
        """The separating-axis test against the boundary cells in each body's bounding box
        (grown by a cell)."""
        res = self.resolution_m
        if self.round_body:
            ex = ey = hw + res
        else:
            ac, as_ = np.abs(np.cos(theta)), np.abs(np.sin(theta))
            ex = hl * ac + hw * as_ + res
            ey = hl * as_ + hw * ac + res
        extent = np.column_stack([ex, ey])
        owner, cells = self.cells_in_boxes(centre - extent, centre + extent)
        result = np.ones(len(centre), dtype=np.bool_)
        if len(owner) == 0:
            return result
        d = cells - centre[owner]
        touch = square_overlap(
            d[:, 0], d[:, 1], theta[owner], hl[owner], hw[owner], 0.5 * res, self.round_body
        )
        result[owner[touch]] = False
        return result

    # -- poses, drives, turns ------------------------------------------------------------
    def _centres(self, uv: NDArray[np.float64], theta: NDArray[np.float64]) -> NDArray[np.float64]:
        return uv + self.offset_m * np.stack([np.cos(theta), np.sin(theta)], axis=-1)

    def poses_clear(self, poses: ArrayLike) -> NDArray[np.bool_]:
        """Per pose (N, 3) grid frame [m, m, rad]: the body touches no blocked cell."""
        p = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
        return self.rectangles_clear(
            self._centres(p[:, :2], p[:, 2]), p[:, 2], self.half_length_m, self.half_width_m
        )

    def drives_clear(
        self, a: ArrayLike, b: ArrayLike, *, reverse: bool = False
    ) -> NDArray[np.bool_]:
        """Per straight drive a→b ((m, 2) each, grid frame [m]) with the body along it
        (facing b, or a when ``reverse``: driven backwards): touches nothing. A drive of
        length zero is the body at heading 0 there."""
        pa = np.asarray(a, dtype=np.float64).reshape(-1, 2)
        pb = np.asarray(b, dtype=np.float64).reshape(-1, 2)
        if len(pa) == 0:
            return np.zeros(0, dtype=np.bool_)
        d = pb - pa
        length = np.hypot(d[:, 0], d[:, 1])
        theta = np.arctan2(d[:, 1], d[:, 0]) + (math.pi if reverse else 0.0)
        # rectangles of the body's length plus the drive's, in pieces of at most a body
        # length (keeps the windows small)
        piece = max(2.0 * self.half_length_m, self.resolution_m)
        pieces = np.maximum(1, np.ceil(length / piece)).astype(np.int64)
        owner = np.repeat(np.arange(len(pa)), pieces)
        k = np.arange(len(owner)) - np.repeat(np.cumsum(pieces) - pieces, pieces)
        mid = pa[owner] + ((k + 0.5) / pieces[owner])[:, None] * d[owner]
        half_len = self.half_length_m + 0.5 * length[owner] / pieces[owner]
        th = theta[owner]
        ok = self.rectangles_clear(self._centres(mid, th), th, half_len, self.half_width_m)
        result = np.ones(len(pa), dtype=np.bool_)
        np.logical_and.at(result, owner, ok)
        return result

    def turns_clear(
        self,
        at: ArrayLike,
        theta_from: ArrayLike,
        theta_to: ArrayLike,
        *,
        slack_m: float | None = None,
    ) -> NDArray[np.bool_]:
        """Per turn in place (at (m, 2) [m], from/to (m,) [rad], the short way): touches
        nothing. ``slack_m`` [m] (default :data:`TURN_SLACK_CELLS` of a cell): the body is
        grown by it and checked at headings close enough that no point moves further."""
        points = np.asarray(at, dtype=np.float64).reshape(-1, 2)
        t_from = np.asarray(theta_from, dtype=np.float64).reshape(-1)
        t_to = np.asarray(theta_to, dtype=np.float64).reshape(-1)
        if len(points) == 0:
            return np.zeros(0, dtype=np.bool_)
        if self.round_body:
            return self.rectangles_clear(
                self._centres(points, t_from), t_from, self.radius_m, self.radius_m
            )
        slack = TURN_SLACK_CELLS * self.resolution_m if slack_m is None else slack_m
        delta = np.remainder(t_to - t_from + math.pi, math.tau) - math.pi
        step = 2.0 * slack / max(self.reach_m, 1e-6)
        counts = np.maximum(2, np.ceil(np.abs(delta) / step).astype(np.int64) + 1)
        owner = np.repeat(np.arange(len(points)), counts)
        k = np.arange(len(owner)) - np.repeat(np.cumsum(counts) - counts, counts)
        theta = t_from[owner] + delta[owner] * k / (counts[owner] - 1)
        grow_l = self.half_length_m + slack
        grow_w = self.half_width_m + slack
        ok = self.rectangles_clear(self._centres(points[owner], theta), theta, grow_l, grow_w)
        result = np.ones(len(points), dtype=np.bool_)
        np.logical_and.at(result, owner, ok)
        # no turn at all: the pose itself, exactly
        still = np.abs(delta) < 1e-12
        if still.any():
            result[still] = self.poses_clear(np.column_stack([points[still], t_from[still]]))
        return result

    def drive_clear(self, a: ArrayLike, b: ArrayLike, *, reverse: bool = False) -> bool:
        """The straight drive a→b (grid frame [m]) touches nothing."""
        return bool(self.drives_clear(a, b, reverse=reverse)[0])

    def turn_clear(self, at: ArrayLike, theta_from: float, theta_to: float) -> bool:
        """The turn in place at ``at`` from ``theta_from`` to ``theta_to`` [rad] touches nothing."""
        return bool(self.turns_clear(at, [theta_from], [theta_to])[0])


class HeadingMasks:
    """The body at the grid headings h·45° (h = 0..7) with its axle at fine cell centres:
    ``pose_free[h, row, col]`` it touches nothing there, ``sweep_free[h, row, col]`` the turn
    in place from h to h + 1 touches nothing (the body grown by :data:`TURN_SLACK_CELLS`
    between the headings checked). Exact for poses at cell centres: per heading, ``blocked``
    dilated by the cell offsets the body overlaps (:func:`square_overlap`); off the grid is
    blocked."""

    def __init__(
        self, blocked: NDArray[np.bool_], resolution_m: float, body: BodyModel, margin_m: float
    ) -> None:
        res = resolution_m
        self.resolution_m = res
        half_l = 0.5 * body.length_m + margin_m
        half_w = 0.5 * body.width_m + margin_m
        reach = body.reach_radius_m + margin_m
        slack = TURN_SLACK_CELLS * res
        n = math.ceil((reach + slack) / res) + 1
        dr, dc = np.mgrid[-n : n + 1, -n : n + 1]
        du, dv = dc * res, dr * res
        offset = body.centre_offset_x_m

        def kernel(theta: float, grow: float) -> NDArray[np.bool_]:
            c, s = math.cos(theta), math.sin(theta)
            return square_overlap(
                du - offset * c, dv - offset * s, theta, half_l + grow, half_w + grow,
                0.5 * res, body.round_body,
            )  # fmt: skip

        padded = np.pad(blocked.astype(np.uint8), n, constant_values=1)
        rows, cols = blocked.shape

        def free_of(k: NDArray[np.bool_]) -> NDArray[np.bool_]:
            grown = cv2.dilate(padded, k.astype(np.uint8), anchor=(n, n))
            out: NDArray[np.bool_] = grown[n : n + rows, n : n + cols] == 0
            return out

        step = 2.0 * slack / max(reach, 1e-6)
        count = max(2, math.ceil((math.pi / 4) / step) + 1)
        pose = np.empty((8, rows, cols), dtype=np.bool_)
        sweep = np.empty((8, rows, cols), dtype=np.bool_)
        for h in range(8):
            theta = h * math.pi / 4
            pose[h] = free_of(kernel(theta, 0.0))
            if body.round_body:  # a disc turning about its centre
                sweep[h] = pose[h]
                continue
            swept = np.zeros(dr.shape, dtype=np.bool_)
            for t in np.linspace(theta, theta + math.pi / 4, count):
                swept |= kernel(float(t), slack)
            sweep[h] = free_of(swept)
        self.pose_free = pose
        self.sweep_free = sweep
