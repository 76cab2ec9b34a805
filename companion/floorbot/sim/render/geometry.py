"""What each pixel of the synthetic camera sees: the march through the world raster and
each pixel's first surface.

Frames and pixel order as in render_rays.py. Method (2.5-D, exact for the pinhole and its
distortion up to the azimuth bins): along each azimuth bin's direction the raster is
sampled once per cell out to the maximum range, all bins in one ``cv2.remap``, giving runs
of consecutive cells that hold one object. Each run's entry and exit distances are refined
to the exact cell edges the bin's ray crosses, so in the bin's vertical plane a run is the
rectangle ``[d_in, d_out] x [z_min, z_max]`` (horizontal distance, height). A pixel's ray
``z = h + s d`` from the camera at height ``h`` passes through that rectangle iff ``s``
lies between the smallest and largest slopes of its corners seen from the camera, so a
pixel's first hit is the first run of its bin whose slope interval holds its slope. A ray
that meets no run and points down meets the floor at ``d = h / -s``.

Pixels are processed in chunks of :data:`CHUNK_PIXELS` so that numpy's temporaries stay in
the processor's cache (a 640x480 frame at once is twice as slow per pixel).

Limits: the one-object-per-cell raster (raster.py) hides a table top over its legs'
cells; the azimuth bins shift vertical edges by at most a quarter pixel; a sample per
cell can cut a cell's corner without landing in it (raycast.py), so a 1-2 cell thin leg
may lose a cell of width at some bins.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.sim.render.rays import ViewGeometry
from floorbot.sim.world.raster import OUTSIDE_ID, WorldRaster

CHUNK_PIXELS = 19200
"""Pixels per chunk (60 rows of a 320 px wide image)."""
_MAP_BIAS_CELLS = 2e-3
"""remap's nearest neighbour rounds halves to even; this bias [cells] makes a sample on a
cell edge fall in the cell above the edge, as ``floor`` does."""
_MIN_DISTANCE_M = 1e-6

# what a pixel sees (SurfaceHits.surface)
NOTHING, FLOOR, SIDE, TOP, BOTTOM = 0, 1, 2, 3, 4


@dataclass(frozen=True)
class Runs:
    """Runs of cells holding one object along the bins, those some pixel can see, sorted
    by bin then distance. Distances are horizontal from the camera [m]; the normal is
    the world-frame horizontal normal of the cell face the bin's ray enters through."""

    bin: NDArray[np.int64]
    object_id: NDArray[np.int64]
    d_in_m: NDArray[np.float64]
    d_out_m: NDArray[np.float64]
    normal_x: NDArray[np.float64]
    normal_y: NDArray[np.float64]
    slope_lo: NDArray[np.float64]
    slope_hi: NDArray[np.float64]


@dataclass(frozen=True)
class ObjectHits:
    """The pixels whose rays meet an object first, per such pixel (all (n,)).

    The other pixels see the floor, when their ray points down and meets it within range,
    or nothing: :class:`floorbot.sim.render.floorview.FloorView` holds what they see.

    Attributes:
        pixels: their indices in the row-major image, ascending.
        surface: SIDE (a vertical face), TOP or BOTTOM (of an object).
        object_id: raster id.
        distance_m: horizontal distance from the optical centre [m].
        x_m, y_m, z_m: the world point seen [m].
        normal_x, normal_y: the horizontal normal of the raster cell face entered (SIDE;
            0 on tops and bottoms).
        blocked: indices of the pixels whose ray meets a run but sees nothing there (off
            the map, or beyond the range): they see neither the floor nor an object.
    """

    pixels: NDArray[np.int64]
    surface: NDArray[np.uint8]
    object_id: NDArray[np.uint16]
    distance_m: NDArray[np.float32]
    x_m: NDArray[np.float32]
    y_m: NDArray[np.float32]
    z_m: NDArray[np.float32]
    normal_x: NDArray[np.float32]
    normal_y: NDArray[np.float32]
    blocked: NDArray[np.int64]


@dataclass(frozen=True)
class FrameRuns:
    """One frame's runs, packed per bin for the pixel search, and the frame's pose.

    Row j (width × bins) of bin b's j-th run: ``lo``/``hi`` its slope interval (inf /
    -inf when empty), ``which`` its index in ``runs``, ``reach`` ((width + 1) × bins)
    ``-h / d_in``: a ray of lower slope meets the floor before the run (inf when empty).
    ``run_*``: per run, in the types the pixels need, its id, distances [m], height range
    [m] and the normal of the face entered.
    """

    runs: Runs
    width: int
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]
    which: NDArray[np.int64]
    reach: NDArray[np.float64]
    height_m: float
    yaw_rad: float
    position_m: NDArray[np.float64]
    max_range_m: float
    run_id: NDArray[np.uint16]
    run_d_in: NDArray[np.float32]
    run_d_out: NDArray[np.float32]
    run_z_min: NDArray[np.float32]
    run_z_max: NDArray[np.float32]
    run_normal_x: NDArray[np.float32]
    run_normal_y: NDArray[np.float32]


def prepare(
    raster: WorldRaster,
    z_min: NDArray[np.float64],
    z_max: NDArray[np.float64],
    view: ViewGeometry,
    yaw_rad: float,
    position_m: NDArray[np.float64],
    max_range_m: float,
) -> FrameRuns:
    """March the frame seen from ``position_m`` (world x, y, z [m]) turned by ``yaw_rad``
    and pack its runs; ``z_min``/``z_max`` are the raster's per-id height tables [m]."""
    height = float(position_m[2])
    runs = march(raster, z_min, z_max, view, yaw_rad, position_m, max_range_m)
    if runs.bin.size == 0:
        runs = _NO_RUN
    bins = view.bin_cos.size
    new_bin = np.ones(runs.bin.size, dtype=np.bool_)
    new_bin[1:] = runs.bin[1:] != runs.bin[:-1]
    starts = np.flatnonzero(new_bin)
    rank = np.arange(runs.bin.size) - starts[np.cumsum(new_bin) - 1]
    width = int(rank.max()) + 1
    lo = np.full((width, bins), np.inf)
    hi = np.full((width, bins), -np.inf)
    which = np.zeros((width, bins), dtype=np.int64)
    reach = np.full((width + 1, bins), np.inf)
    lo[rank, runs.bin] = runs.slope_lo
    hi[rank, runs.bin] = runs.slope_hi
    which[rank, runs.bin] = np.arange(runs.bin.size)
    with np.errstate(divide="ignore"):
        reach[rank, runs.bin] = -height / runs.d_in_m
    return FrameRuns(
        runs,
        width,
        lo,
        hi,
        which,
        reach,
        height,
        yaw_rad,
        np.asarray(position_m, dtype=np.float64),
        max_range_m,
        runs.object_id.astype(np.uint16),
        runs.d_in_m.astype(np.float32),
        runs.d_out_m.astype(np.float32),
        z_min[runs.object_id].astype(np.float32),
        z_max[runs.object_id].astype(np.float32),
        runs.normal_x.astype(np.float32),
        runs.normal_y.astype(np.float32),
    )


def trace(view: ViewGeometry, frame: FrameRuns) -> ObjectHits:
    """What the pixels whose rays meet a run see (the others: floor or nothing)."""
    pixel_parts, run_parts = [], []
    for pixels in chunks(view.slope.size):
        hit = first_hits(view, frame, pixels)
        found = np.flatnonzero(hit >= 0)
        pixel_parts.append(found + pixels.start)
        run_parts.append(hit[found])
    return surfaces(view, frame, np.concatenate(pixel_parts), np.concatenate(run_parts))


def surfaces(
    view: ViewGeometry, frame: FrameRuns, pixels: NDArray[np.int64], hit: NDArray[np.int64]
) -> ObjectHits:
    """The surfaces seen by ``pixels`` (indices, ascending) whose first runs are ``hit``."""
    h = np.float32(frame.height_m)
    slope = view.slope32[pixels]
    ids = np.take(frame.run_id, hit)
    d_in = np.take(frame.run_d_in, hit)
    d_out = np.take(frame.run_d_out, hit)
    lo = np.take(frame.run_z_min, hit)
    hi = np.take(frame.run_z_max, hit)
    z_in = slope * d_in + h
    side = (z_in >= lo - np.float32(1e-6)) & (z_in <= hi + np.float32(1e-6))
    top = (z_in > hi) & ~side
    face_z = np.where(top, hi, lo)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        d_face = (face_z - h) / slope
    d = np.minimum(np.maximum(np.where(side, d_in, d_face), d_in), d_out)
    seen = (ids != OUTSIDE_ID) & (d <= np.float32(frame.max_range_m))
    blocked = pixels[~seen]
    pixels, hit, slope, ids, d = pixels[seen], hit[seen], slope[seen], ids[seen], d[seen]
    side, top, face_z = side[seen], top[seen], face_z[seen]
    # byte arithmetic on the masks, cheaper than nested np.where: side 2, top 3, bottom 4
    surface = np.uint8(BOTTOM) - np.uint8(BOTTOM - SIDE) * side.view(np.uint8)
    surface -= top.view(np.uint8)
    c, s = np.float32(math.cos(frame.yaw_rad)), np.float32(math.sin(frame.yaw_rad))
    cos_az, sin_az = view.cos_az[pixels], view.sin_az[pixels]
    x = (c * cos_az - s * sin_az) * d + np.float32(frame.position_m[0])
    y = (s * cos_az + c * sin_az) * d + np.float32(frame.position_m[1])
    z = np.where(side, slope * d + h, face_z)
    zero = np.float32(0.0)
    normal_x = np.where(side, np.take(frame.run_normal_x, hit), zero)
    normal_y = np.where(side, np.take(frame.run_normal_y, hit), zero)
    return ObjectHits(pixels, surface, ids, d, x, y, z, normal_x, normal_y, blocked)


def chunks(n: int, size: int = CHUNK_PIXELS) -> list[slice]:
    """Slices of ``range(n)`` of at most ``size``."""
    return [slice(start, min(n, start + size)) for start in range(0, n, size)]


_NO_RUN = Runs(
    bin=np.zeros(1, dtype=np.int64),
    object_id=np.zeros(1, dtype=np.int64),
    d_in_m=np.full(1, np.inf),  # beyond any floor point
    d_out_m=np.full(1, np.inf),
    normal_x=np.zeros(1),
    normal_y=np.zeros(1),
    slope_lo=np.full(1, np.inf),  # an empty slope interval
    slope_hi=np.full(1, -np.inf),
)
"""A frame without runs packs this one, which no pixel hits."""


def march(
    raster: WorldRaster,
    z_min: NDArray[np.float64],
    z_max: NDArray[np.float64],
    view: ViewGeometry,
    yaw_rad: float,
    position_m: NDArray[np.float64],
    max_range_m: float,
) -> Runs:
    """Sample the raster along every bin and return the runs some pixel can see."""
    res = raster.resolution_m
    steps = max(1, math.ceil(max_range_m / res - 1e-9))
    ox = (float(position_m[0]) - raster.origin_x_m) / res
    oy = (float(position_m[1]) - raster.origin_y_m) / res
    ray = _Ray(ox, oy, float(position_m[2]), math.cos(yaw_rad), math.sin(yaw_rad), res,
               raster)  # fmt: skip
    segments = _segments(raster, ray, view.sample_offsets(steps))
    return _faces(view, z_min, z_max, ray, steps, segments)


def _faces(
    view: ViewGeometry,
    z_min: NDArray[np.float64],
    z_max: NDArray[np.float64],
    ray: _Ray,
    steps: int,
    segments: Segments,
) -> Runs:
    """The runs of the segments (sorted by bin, then distance) some pixel can see, with
    their exact faces."""
    b, k0, k_last, obj = segments
    # drop what is surely hidden before working out the exact faces
    keep = _coarse_visible(view, z_min, z_max, ray, segments)
    b, k0, k_last, obj = b[keep], k0[keep], k_last[keep], obj[keep]
    ox, oy, res = ray.ox, ray.oy, ray.res
    ux = ray.c * view.bin_cos[b] - ray.s * view.bin_sin[b]
    uy = ray.s * view.bin_cos[b] + ray.c * view.bin_sin[b]

    # exact faces: where the ray crosses from the last sample before the run into it, and
    # from its last sample out of it (one sample per cell length crosses at most one
    # column edge and one row edge; the cell between them decides which one it is)
    def cell(k: NDArray[np.int64]) -> NDArray[np.int64]:  # (n, 2) col, row of samples
        col = np.floor(ox + k * ux + _MAP_BIAS_CELLS)
        row = np.floor(oy + k * uy + _MAP_BIAS_CELLS)
        return np.stack([col, row], axis=1).astype(np.int64)

    raster = ray.raster
    ahead = cell(k0)
    t_in, in_x = _crossing(raster, ox, oy, ux, uy, cell(np.maximum(k0 - 1, 0)), ahead, obj, True)
    t_out, _ = _crossing(raster, ox, oy, ux, uy, cell(k_last), cell(k_last + 1), obj, False)
    t_in = np.clip(t_in, k0 - 1.0, k0)
    t_out = np.clip(t_out, k_last, k_last + 1.0)
    normal_x = np.where(in_x, -np.sign(ux), 0.0)
    normal_y = np.where(in_x, 0.0, -np.sign(uy))
    inner = k0 == 0  # the camera is in the object's cell: face the camera
    t_in[inner] = 0.0
    normal_x[inner], normal_y[inner] = -ux[inner], -uy[inner]
    t_out[k_last == steps] = steps  # runs on past the march

    d_in = np.maximum(t_in * res, _MIN_DISTANCE_M)
    d_out = np.maximum(t_out * res, d_in)
    slope_lo, slope_hi = _slopes(z_min[obj], z_max[obj], ray.height_m, d_in, d_out)
    under = _under(ray.height_m, d_in)  # a ray of lower slope meets the floor before the run
    visible, _ = _prune(view, b, slope_lo, slope_hi, slope_lo, slope_hi, under)
    return Runs(
        b[visible],
        obj[visible],
        d_in[visible],
        d_out[visible],
        normal_x[visible],
        normal_y[visible],
        slope_lo[visible],
        slope_hi[visible],
    )


@dataclass(frozen=True)
class _Ray:
    """The camera for the march: position (ox, oy) [cells from the grid origin], height
    [m], the yaw's cosine and sine, the raster's cell size [m]; the raster."""

    ox: float
    oy: float
    height_m: float
    c: float
    s: float
    res: float
    raster: WorldRaster


Segments = tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]


def _segments(raster: WorldRaster, ray: _Ray, table: NDArray[np.float32]) -> Segments:
    """Runs of one object id along each row of ``table`` (sample offsets [cells]): (row,
    first sample, last sample, id)."""
    shift = -0.5 + _MAP_BIAS_CELLS
    affine = np.array([[ray.c, -ray.s, ray.ox + shift], [ray.s, ray.c, ray.oy + shift]])
    sample_map = cv2.transform(np.ascontiguousarray(table), affine)
    ids = cv2.remap(
        raster.grid,
        sample_map,
        None,
        cv2.INTER_NEAREST,
        borderMode=cv2.BORDER_CONSTANT,
        borderValue=OUTSIDE_ID,
    )
    if ids.ndim == 1:  # a single row comes back flat
        ids = ids.reshape(1, -1)
    rows, count = ids.shape
    change = np.empty((rows, count + 1), dtype=np.bool_)
    change[:, 0] = ids[:, 0] != 0
    np.not_equal(ids[:, 1:], ids[:, :-1], out=change[:, 1:count])
    change[:, count] = ids[:, -1] != 0
    edges = np.flatnonzero(change)
    row, col = np.divmod(edges, count + 1)
    # every edge starts a segment that ends at the next edge (an object's run always ends
    # at an edge in its own row: the padding after the last sample is floor)
    start, end, seg_row = col[:-1], col[1:], row[:-1]
    inside = start < count
    seg_id = np.zeros(start.size, dtype=np.int64)
    seg_id[inside] = ids[seg_row[inside], start[inside]]
    keep = seg_id != 0
    return seg_row[keep], start[keep], end[keep] - 1, seg_id[keep]


def _slopes(
    z_lo: NDArray[np.float64],
    z_hi: NDArray[np.float64],
    height_m: float,
    d_in: NDArray[np.float64],
    d_out: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Slopes of the rays from the camera through the rectangles' corners: min and max."""
    lo, hi = z_lo - height_m, z_hi - height_m
    corners = np.stack([lo / d_in, lo / d_out, hi / d_in, hi / d_out])
    return corners.min(axis=0), corners.max(axis=0)


def _coarse_visible(
    view: ViewGeometry,
    z_min: NDArray[np.float64],
    z_max: NDArray[np.float64],
    ray: _Ray,
    segments: Segments,
) -> NDArray[np.bool_]:
    """Before the exact faces: which segments some pixel may see, from the widest and the
    narrowest rectangle each can be (the narrowest, entered at its nearest, shuts)."""
    b, k0, k_last, obj = segments
    lo, hi = z_min[obj], z_max[obj]
    wide_in = np.maximum((k0 - 1) * ray.res, _MIN_DISTANCE_M)
    wide_out = (k_last + 1).astype(np.float64) * ray.res
    wide = _slopes(lo, hi, ray.height_m, wide_in, wide_out)
    narrow_in = np.maximum(k0 * ray.res, _MIN_DISTANCE_M)
    narrow = _slopes(lo, hi, ray.height_m, narrow_in, np.maximum(k_last * ray.res, narrow_in))
    # a ray of lower slope than this meets the floor before the segment, whatever its face
    under = _under(ray.height_m, wide_in)
    # an object standing on the floor is entered at its foot where a ray under it meets
    # the floor: whatever its exact face, it shuts the bin if it is tall enough
    standing = (lo <= 0.0) & (ray.height_m >= 0.0)
    narrow_lo = np.where(standing, -np.inf, narrow[0])
    visible, _ = _prune(view, b, *wide, narrow_lo, narrow[1], under)
    return visible


def _under(height_m: float, d_in: NDArray[np.float64]) -> NDArray[np.float64]:
    """The slope ``-h / d_in`` under which a pixel's ray meets the floor before a run it
    enters at ``d_in`` [m] (the pixel search, :func:`first_hits`, stops it there); it
    grows with the distance, so a pixel stopped at one run is stopped at every later one.
    Not so for the mirrored camera below the floor (h < 0): there -inf, nothing is pruned
    for it."""
    if height_m < 0.0:
        return np.full(d_in.shape, -np.inf)
    return -height_m / d_in


def _prune(
    view: ViewGeometry,
    b: NDArray[np.int64],
    reach_lo: NDArray[np.float64],
    reach_hi: NDArray[np.float64],
    block_lo: NDArray[np.float64],
    block_hi: NDArray[np.float64],
    under: NDArray[np.float64],
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Runs (sorted by bin, then distance) some pixel of their bin can hit and that no
    earlier run of the bin shuts; and the runs that shut their bin.

    A pixel's ray of slope s meets a run when s is within the run's slope interval, and
    gets there only if it does not meet the floor first: s ≥ ``under`` (``-h / d_in``). A
    run shuts its bin when every pixel of the bin meets it or meets the floor before it:
    ``block_lo ≤ max(bin's lowest slope, under)`` and ``block_hi ≥ bin's highest``."""
    bin_lo, bin_hi = view.bin_slope_min[b], view.bin_slope_max[b]
    reach = (reach_hi >= np.maximum(bin_lo, under)) & (reach_lo <= bin_hi)
    blocks = (block_lo <= np.maximum(bin_lo, under)) & (block_hi >= bin_hi)
    if b.size == 0:
        return reach, blocks
    new_bin = np.ones(b.size, dtype=np.bool_)
    new_bin[1:] = b[1:] != b[:-1]
    group = np.cumsum(new_bin) - 1
    earlier = np.cumsum(blocks, dtype=np.int64) - blocks
    behind = (earlier - earlier[np.flatnonzero(new_bin)][group]) > 0
    return reach & ~behind, blocks


def _crossing(
    raster: WorldRaster,
    ox: float,
    oy: float,
    ux: NDArray[np.float64],
    uy: NDArray[np.float64],
    cell_a: NDArray[np.int64],
    cell_b: NDArray[np.int64],
    object_id: NDArray[np.int64],
    entering: bool,
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Where rays from (ox, oy) along (ux, uy) [cells] pass from the cell ``a`` of one
    sample to the cell ``b`` of the next ((n, 2) col, row) into (``entering``) or out of
    the cells of ``object_id``: the distance [cells] and whether it is a column edge."""
    dc, dr = cell_b[:, 0] - cell_a[:, 0], cell_b[:, 1] - cell_a[:, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = (np.maximum(cell_a[:, 0], cell_b[:, 0]) - ox) / ux
        ty = (np.maximum(cell_a[:, 1], cell_b[:, 1]) - oy) / uy
    tx = np.where(dc != 0, tx, np.nan)
    ty = np.where(dr != 0, ty, np.nan)
    both = (dc != 0) & (dr != 0)
    x_first = tx <= ty  # (when both edges are crossed)
    # the cell between the two crossings: b's column and a's row if the column edge is first
    mid_col = np.where(x_first, cell_b[:, 0], cell_a[:, 0])
    mid_row = np.where(x_first, cell_a[:, 1], cell_b[:, 1])
    rows, cols = raster.shape
    mid = raster.grid[np.clip(mid_row, 0, rows - 1), np.clip(mid_col, 0, cols - 1)]
    mid_is_object = mid == object_id
    take_first = ~both | (mid_is_object if entering else ~mid_is_object)
    first = np.where(x_first, tx, ty)
    second = np.where(x_first, ty, tx)
    t = np.where(take_first, np.where(both, first, np.fmax(tx, ty)), second)
    through_x = np.where(both, x_first == take_first, dc != 0)
    t = np.where(np.isnan(t), np.inf if entering else -np.inf, t)  # no edge: clipped later
    return t, through_x


def first_hits(view: ViewGeometry, frame: FrameRuns, pixels: slice) -> NDArray[np.int64]:
    """Index into ``frame.runs`` of the first hit of each pixel of ``pixels``, -1 none."""
    slope, pixel_bin = view.slope[pixels], view.pixel_bin[pixels]
    hit = np.full(slope.size, -1, dtype=np.int64)
    active = np.flatnonzero(slope >= np.take(frame.reach[0], pixel_bin))
    for j in range(frame.width):
        if active.size == 0:
            break
        b = pixel_bin[active]
        s = slope[active]
        got = (np.take(frame.lo[j], b) <= s) & (s <= np.take(frame.hi[j], b))
        hit[active[got]] = np.take(frame.which[j], b[got])
        go_on = ~got & (s >= np.take(frame.reach[j + 1], b))
        active = active[go_on]
    return hit
