"""Vectorised 2-D ray casting in a :class:`~floorbot.sim.world.raster.WorldRaster`.

Rays start at world points (x, y) [m] and head along world angles [rad] (CCW from +x).
Each ray is sampled every ``resolution_m`` (never more than one cell per step) out to the
maximum range; the first sample in a cell holding a visible object ends it, and the range
is refined to where the ray enters that cell, so a ray along +x from x = 0 to a wall face
at x = 1.00 m returns 1.00 m (exact when the face lies on a cell edge, otherwise within one
cell). A ray can cut across the corner of a cell without a sample landing in it, so a
diagonal object one cell thick may be missed; obstacles in the raster are never thinner
than a cell and real ones are thicker.

Height filter: with ``height_m`` the ray is at that height above the floor [m] and only
hits objects whose vertical extent contains it (a ray at 0.75 m passes chair legs and
stops at a table top); ``elevation_rad`` tilts the ray up (+) or down (-), so its height at
horizontal distance d is ``height_m + d * tan(elevation_rad)``, and a downward ray that
meets nothing first hits the floor (``hit`` True, ``object_id`` 0). Because a raster cell
stores one object (the lowest, see raster.py), a ray above a table leg and under the top
sees the top only where no leg hides it, an error of at most a leg's width.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from floorbot.sim.world.raster import FREE_ID, OUTSIDE_ID, WorldRaster

CHUNK_SAMPLES = 256
"""Samples marched per batch (2.56 m at 1 cm cells: the oracle's whole range in one);
rays that hit leave the batch, so long ranges cost little more."""


@dataclass(frozen=True)
class RayHits:
    """Results per ray.

    Attributes:
        range_m: horizontal distance from the origin to the hit, or the maximum range [m].
        object_id: raster id of what was hit; 0 for nothing (or for the floor when ``hit``).
        hit: True when the ray met an object (or the floor) within the maximum range.
    """

    range_m: NDArray[np.float64]
    object_id: NDArray[np.int64]
    hit: NDArray[np.bool_]


def cast_rays(
    raster: WorldRaster,
    origins_xy: ArrayLike,
    angles_rad: ArrayLike,
    max_range_m: float,
    *,
    height_m: float | None = None,
    elevation_rad: float = 0.0,
    stops: NDArray[np.bool_] | None = None,
) -> RayHits:
    """Cast rays from ``origins_xy`` ((2,) for all rays or (N, 2)) along ``angles_rad`` (N,).

    Without ``height_m`` every object stops a ray (a plain 2-D cast), or, with ``stops``
    (a per-id table, e.g. ``raster.blocking_ids(robot_height_m)``), only the objects it
    marks. See the module doc for the height filter. The outside ring always stops a ray.
    """
    if max_range_m < 0.0:
        raise ValueError("max_range_m must be >= 0")
    angles = np.atleast_1d(np.asarray(angles_rad, dtype=np.float64))
    origins = np.broadcast_to(np.asarray(origins_xy, dtype=np.float64), (angles.size, 2))
    n = angles.size
    ranges = np.full(n, max_range_m, dtype=np.float64)
    ids = np.zeros(n, dtype=np.int64)
    hits = np.zeros(n, dtype=np.bool_)
    if n == 0:
        return RayHits(ranges, ids, hits)

    slope = math.tan(elevation_rad)
    floor_range = math.inf
    if height_m is not None and slope < 0.0:
        floor_range = height_m / -slope
    march_range = min(max_range_m, floor_range)

    z_min = raster.z_min_table()
    z_max = raster.z_max_table()
    if stops is None:
        visible_any = np.ones(len(raster.objects), dtype=np.bool_)
    else:
        visible_any = np.array(stops, dtype=np.bool_, copy=True)
    visible_any[FREE_ID] = False
    visible_any[OUTSIDE_ID] = True
    grid = raster.grid
    rows, cols = grid.shape
    res = raster.resolution_m
    dx, dy = np.cos(angles), np.sin(angles)
    # positions in cell units relative to the grid origin
    ox = (origins[:, 0] - raster.origin_x_m) / res
    oy = (origins[:, 1] - raster.origin_y_m) / res

    def visible(cell_ids: NDArray[np.int64], dist_m: NDArray[np.float64]) -> NDArray[np.bool_]:
        if height_m is None:
            return visible_any[cell_ids]
        z = height_m + dist_m * slope
        inside: NDArray[np.bool_] = (z_min[cell_ids] <= z) & (z <= z_max[cell_ids])
        return (inside & np.not_equal(cell_ids, FREE_ID)) | np.equal(cell_ids, OUTSIDE_ID)

    flat_grid = grid.ravel()

    def lookup(sel: NDArray[np.int64], t_cells: NDArray[np.float64]) -> NDArray[np.int64]:
        c = np.floor(ox[sel, None] + dx[sel, None] * t_cells).astype(np.int64)
        r = np.floor(oy[sel, None] + dy[sel, None] * t_cells).astype(np.int64)
        # off the grid (a negative index wraps to a huge unsigned one)
        off = (c.view(np.uint64) >= cols) | (r.view(np.uint64) >= rows)
        cell_ids = flat_grid[np.where(off, 0, r * cols + c)].astype(np.int64)
        cell_ids[off] = OUTSIDE_ID
        return cell_ids

    # the origin cell itself
    active = np.arange(n)
    first = lookup(active, np.zeros((1,), dtype=np.float64))[:, 0]
    blocked = visible(first, np.zeros(n, dtype=np.float64))
    ranges[blocked] = 0.0
    ids[blocked] = first[blocked]
    hits[blocked] = True
    active = active[~blocked]

    total = math.ceil(march_range / res - 1e-9)
    start = 1
    while active.size and start <= total:
        steps = np.arange(start, min(start + CHUNK_SAMPLES, total + 1), dtype=np.float64)
        t_cells = np.minimum(steps, march_range / res)
        cell_ids = lookup(active, t_cells)
        seen = visible(cell_ids, np.broadcast_to(t_cells * res, cell_ids.shape))
        any_seen = seen.any(axis=1)
        if any_seen.any():
            rays = active[any_seen]
            k = seen[any_seen].argmax(axis=1)
            t_hit = t_cells[k]
            t_prev = np.where(k > 0, t_cells[np.maximum(k - 1, 0)], float(start - 1))
            t_entry = _cell_entry(ox[rays], oy[rays], dx[rays], dy[rays], t_hit)
            ranges[rays] = np.clip(t_entry, t_prev, t_hit) * res
            ids[rays] = cell_ids[any_seen, k]
            hits[rays] = True
            active = active[~any_seen]
        start += CHUNK_SAMPLES

    if floor_range <= max_range_m and active.size:
        ranges[active] = floor_range
        hits[active] = True
    return RayHits(ranges, ids, hits)


def _cell_entry(
    ox: NDArray[np.float64],
    oy: NDArray[np.float64],
    dx: NDArray[np.float64],
    dy: NDArray[np.float64],
    t_hit: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Distance [cells] at which each ray enters the cell holding its point at ``t_hit``.

    Slab method on the unit square of that cell: entry = the larger of the x and y entries.
    """
    cx = np.floor(ox + dx * t_hit)
    cy = np.floor(oy + dy * t_hit)
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.where(dx > 0, (cx - ox) / dx, np.where(dx < 0, (cx + 1.0 - ox) / dx, -np.inf))
        ty = np.where(dy > 0, (cy - oy) / dy, np.where(dy < 0, (cy + 1.0 - oy) / dy, -np.inf))
    return np.maximum(tx, ty)


def scan_angles(
    count: int, start_rad: float = 0.0, span_rad: float = math.tau
) -> NDArray[np.float64]:
    """``count`` evenly spaced angles [rad] from ``start_rad`` over ``span_rad`` (end excluded)."""
    return start_rad + np.arange(count, dtype=np.float64) * (span_rad / count)
