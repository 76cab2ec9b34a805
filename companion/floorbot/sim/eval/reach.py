"""Where the robot can physically be, and what its cleaning strip can sweep from there.

Evaluator-style ground truth on a grid ``blocked[row, col]`` (row = y; off the grid
blocks), independent of any planner:

1. **Configuration space, exact per heading.** Poses are the axle at a cell centre and a
   heading θ_k = k·360°/K (K = :data:`HEADINGS`, 5° apart). A pose is free when the
   footprint rectangle (or disc) overlaps no blocked cell's square: an exact
   rectangle-square test (separating axes: the rectangle's two and the grid's two), so
   touching is allowed and a rectangle parallel to a wall may stand with its side on it.
   Per heading this is one dilation of ``blocked`` by the set of cell offsets the body
   overlaps (cv2.dilate).
2. **Reachable poses**: the connected component of the start in the free poses, joined
   by a move to a 4-neighbour cell at the same heading and by a 5° turn in place. A
   differential drive that can turn in place is locally controllable wherever it is free
   (it moves sideways by driving forward and back at small angles), so this is the set it
   can reach, up to the grid's discretisation. Cells free at every heading ("open") are
   one node each; only the band near obstacles carries headings.
3. **Cleanable**: free cells whose centre the strip (``cleaning_width_m`` wide, centred on
   the axle, perpendicular to the heading) passes from a reachable pose: per heading, the
   reachable poses dilated by the strip (half a cell deep along the heading, the motion
   to the next pose); from open cells every heading, a disc of half the width.

So a rectangular robot does not reach into an inside corner (its length keeps the strip
0.13 m from the wall ahead of it while its side may touch the wall beside it), and
passes a gap only in the headings that fit; an inscribed-disc model counts both.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from floorbot.robot_profile import Footprint

HEADINGS = 72
"""Headings the configuration space is sampled at (5° apart)."""
_EPS = 1e-9


def body_kernel(
    theta_rad: float, resolution_m: float, footprint: Footprint, round_body: bool = False
) -> NDArray[np.uint8]:
    """``kernel[n + dr, n + dc]``: the body at heading θ [rad] with its axle at a cell centre
    overlaps the cell (dr, dc) away (rows along y). A disc of diameter ``width_m`` when
    ``round_body``. Touching is not overlapping."""
    half_l, half_w = 0.5 * footprint.length_m, 0.5 * footprint.width_m
    offset = footprint.centre_offset_x_m
    reach = (half_w + abs(offset)) if round_body else footprint.reach_radius_m
    n = math.ceil(reach / resolution_m) + 1
    dr, dc = np.mgrid[-n : n + 1, -n : n + 1]
    c, s = math.cos(theta_rad), math.sin(theta_rad)
    h = 0.5 * resolution_m
    ru = dc * resolution_m - offset * c
    rv = dr * resolution_m - offset * s
    if round_body:
        dx = np.maximum(np.abs(ru) - h, 0.0)
        dy = np.maximum(np.abs(rv) - h, 0.0)
        overlap = np.hypot(dx, dy) < half_w - _EPS
    else:
        grow = h * (abs(c) + abs(s))
        x, y = ru * c + rv * s, -ru * s + rv * c
        overlap = (
            (np.abs(x) < half_l + grow - _EPS)
            & (np.abs(y) < half_w + grow - _EPS)
            & (np.abs(ru) < half_l * abs(c) + half_w * abs(s) + h - _EPS)
            & (np.abs(rv) < half_l * abs(s) + half_w * abs(c) + h - _EPS)
        )
    kernel: NDArray[np.uint8] = overlap.astype(np.uint8)
    return kernel


def strip_kernel(
    theta_rad: float, resolution_m: float, cleaning_width_m: float
) -> NDArray[np.uint8]:
    """Cells whose centre the strip at heading θ [rad] passes, its axle at a cell centre
    moving half a cell either way along the heading (same layout as :func:`body_kernel`)."""
    half = 0.5 * cleaning_width_m
    n = math.ceil(half / resolution_m) + 1
    dr, dc = np.mgrid[-n : n + 1, -n : n + 1]
    du, dv = dc * resolution_m, dr * resolution_m
    c, s = math.cos(theta_rad), math.sin(theta_rad)
    along = np.abs(du * c + dv * s)
    across = np.abs(-du * s + dv * c)
    kernel: NDArray[np.uint8] = (
        (along <= 0.5 * resolution_m + _EPS) & (across <= half + _EPS)
    ).astype(np.uint8)
    return kernel


def disc_kernel(radius_m: float, resolution_m: float) -> NDArray[np.uint8]:
    """Cells whose centre is within ``radius_m`` [m] of the centre cell's centre."""
    n = math.ceil(radius_m / resolution_m)
    dr, dc = np.mgrid[-n : n + 1, -n : n + 1]
    kernel: NDArray[np.uint8] = (np.hypot(dr, dc) * resolution_m <= radius_m + _EPS).astype(
        np.uint8
    )
    return kernel


def _dilate(mask: NDArray[np.bool_], kernel: NDArray[np.uint8], outside: bool) -> NDArray[np.bool_]:
    """``mask`` dilated by ``kernel`` (offsets about its centre); off the grid = ``outside``."""
    n = kernel.shape[0] // 2
    padded = np.pad(mask.astype(np.uint8), n, constant_values=1 if outside else 0)
    out = cv2.dilate(padded, kernel, anchor=(n, n), borderType=cv2.BORDER_CONSTANT, borderValue=0)
    grown: NDArray[np.bool_] = out[n:-n, n:-n].astype(np.bool_)
    return grown


def reachable_and_cleanable(
    blocked: NDArray[np.bool_],
    resolution_m: float,
    origin_xy_m: tuple[float, float],
    start_xy_m: tuple[float, float],
    start_theta_rad: float,
    footprint: Footprint,
    cleaning_width_m: float,
    *,
    round_body: bool = False,
    headings: int = HEADINGS,
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """(reachable, cleanable) cells ``[row, col]`` (see the module doc): the axle can be at
    the cell centre at some heading reachable from the start; the strip can sweep the cell.

    ``origin_xy_m`` is the world position of the lower-left corner of cell [0, 0] [m]; the
    start is the axle's world position [m] and heading [rad]. Raises ValueError when no
    free pose lies within the footprint's reach of the start.
    """
    rows, cols = blocked.shape
    count = 1 if round_body else headings
    thetas = np.arange(count) * (math.tau / count)
    free = np.empty((count, rows, cols), dtype=np.bool_)
    for k, theta in enumerate(thetas):
        free[k] = ~_dilate(blocked, body_kernel(theta, resolution_m, footprint, round_body), True)
    open_cells = free.all(axis=0)
    band = free.any(axis=0) & ~open_cells

    n_open = int(open_cells.sum())
    open_id = np.full((rows, cols), -1, dtype=np.int64)
    open_id[open_cells] = np.arange(n_open)
    band_cell = np.full((rows, cols), -1, dtype=np.int64)
    band_r, band_c = np.nonzero(band)
    band_cell[band_r, band_c] = np.arange(len(band_r))
    band_free = free[:, band_r, band_c]  # (K, n_band)
    vox_id = np.full(band_free.shape, -1, dtype=np.int64)
    vox_id[band_free] = n_open + np.arange(int(band_free.sum()))
    n_nodes = n_open + int(band_free.sum())

    src: list[NDArray[np.int64]] = []
    dst: list[NDArray[np.int64]] = []
    for a_sl, b_sl in (
        ((slice(None), slice(0, -1)), (slice(None), slice(1, None))),
        ((slice(0, -1), slice(None)), (slice(1, None), slice(None))),
    ):
        oa, ob = open_id[a_sl], open_id[b_sl]
        ba, bb = band_cell[a_sl], band_cell[b_sl]
        both = (oa >= 0) & (ob >= 0)
        src.append(oa[both])
        dst.append(ob[both])
        for cell_a, cell_b, open_other in ((ba, bb, None), (ba, ob, True), (bb, oa, True)):
            if open_other is None:
                pick = (cell_a >= 0) & (cell_b >= 0)
                ja, jb = cell_a[pick], cell_b[pick]
                ok = band_free[:, ja] & band_free[:, jb]
                src.append(vox_id[:, ja][ok])
                dst.append(vox_id[:, jb][ok])
            else:
                pick = (cell_a >= 0) & (cell_b >= 0)
                ja, other = cell_a[pick], cell_b[pick]
                ok = band_free[:, ja]
                src.append(vox_id[:, ja][ok])
                dst.append(np.broadcast_to(other, ok.shape)[ok])
    turn_ok = band_free & np.roll(band_free, -1, axis=0)
    src.append(vox_id[turn_ok])
    dst.append(np.roll(vox_id, -1, axis=0)[turn_ok])
    s, d = np.concatenate(src), np.concatenate(dst)
    graph = coo_matrix((np.ones(len(s), dtype=np.int8), (s, d)), shape=(n_nodes, n_nodes))
    _, labels = connected_components(graph, directed=False)

    start_node = _start_node(
        open_id, band_cell, vox_id, resolution_m, origin_xy_m, start_xy_m, start_theta_rad,
        count, footprint.reach_radius_m,
    )  # fmt: skip
    label = labels[start_node]
    open_reach = np.zeros((rows, cols), dtype=np.bool_)
    open_reach[open_cells] = labels[:n_open] == label
    vox_reach = np.zeros(band_free.shape, dtype=np.bool_)
    vox_reach[band_free] = labels[n_open:] == label

    cleanable = _dilate(open_reach, disc_kernel(0.5 * cleaning_width_m, resolution_m), False)
    reachable = open_reach.copy()
    for k, theta in enumerate(thetas):
        at_k = vox_reach[k]
        if not at_k.any():
            continue
        mask = np.zeros((rows, cols), dtype=np.bool_)
        mask[band_r[at_k], band_c[at_k]] = True
        reachable |= mask
        cleanable |= _dilate(mask, strip_kernel(theta, resolution_m, cleaning_width_m), False)
    cleanable &= ~blocked
    return reachable, cleanable


def _start_node(
    open_id: NDArray[np.int64],
    band_cell: NDArray[np.int64],
    vox_id: NDArray[np.int64],
    resolution_m: float,
    origin_xy_m: tuple[float, float],
    start_xy_m: tuple[float, float],
    start_theta_rad: float,
    count: int,
    search_m: float,
) -> int:
    """The node of the start pose: its cell (open, or in the band at the free heading
    nearest the start's), else the nearest cell with a free pose within ``search_m`` [m]."""
    rows, cols = open_id.shape
    row = math.floor((start_xy_m[1] - origin_xy_m[1]) / resolution_m)
    col = math.floor((start_xy_m[0] - origin_xy_m[0]) / resolution_m)
    k0 = round(start_theta_rad / (math.tau / count)) % count
    order = sorted(range(count), key=lambda k: min((k - k0) % count, (k0 - k) % count))

    def node_at(r: int, c: int) -> int:
        if open_id[r, c] >= 0:
            return int(open_id[r, c])
        j = band_cell[r, c]
        if j >= 0:
            for k in order:
                if vox_id[k, j] >= 0:
                    return int(vox_id[k, j])
        return -1

    if 0 <= row < rows and 0 <= col < cols:
        found = node_at(row, col)
        if found >= 0:
            return found
    reach = math.ceil(search_m / resolution_m)
    r0, r1 = max(row - reach, 0), min(row + reach + 1, rows)
    c0, c1 = max(col - reach, 0), min(col + reach + 1, cols)
    if r0 < r1 and c0 < c1:
        window = (open_id[r0:r1, c0:c1] >= 0) | (band_cell[r0:r1, c0:c1] >= 0)
        candidates = np.argwhere(window)
        if candidates.size:
            offsets = candidates + np.array([r0 - row, c0 - col])
            distance_m = np.hypot(offsets[:, 0], offsets[:, 1]) * resolution_m
            best = int(np.argmin(distance_m))
            if distance_m[best] <= search_m:
                return node_at(int(candidates[best, 0]) + r0, int(candidates[best, 1]) + c0)
    x, y = start_xy_m
    raise ValueError(f"start ({x:.3f}, {y:.3f}) m is not in free space")
