"""Linear interpolation of grid values back to every pixel (seed 002: "linear
interpolation fills in missing data").

Grid point (k, l) of step s sits at pixel (k·s + (s−1)/2, l·s + (s−1)/2), the centre of its
block (see :mod:`floorbot.vision.segmentation.moments`); this is the convention of
``cv2.resize(..., INTER_LINEAR)`` from (Hg, Wg) to (Hg·s, Wg·s): half-pixel centres, edge
values replicated outside the outer grid points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]
F32 = NDArray[np.float32]


def upsample_linear(
    grid: NDArray[np.floating],
    shape: tuple[int, int],
    step_px: int,
    rows: slice | None = None,
    cols: slice | None = None,
) -> F32:
    """Bilinear interpolation of grid values to every pixel (seed 002's "linear
    interpolation fills in missing data"), as float32.

    Grid point (k, l) is at pixel (k·s + (s−1)/2, l·s + (s−1)/2); pixels outside the outer
    grid points take the nearest edge value. This is exactly ``cv2.resize(INTER_LINEAR)``
    to (rows·s, cols·s), cropped to ``shape``.

    Args:
        grid: Hg×Wg (×C) grid values.
        shape: (H, W) of the full image [px].
        step_px: grid step s [px].
        rows, cols: optional sub-rectangle of the image to produce (default: all of it).
            Only the grid points around it are interpolated (one extra grid point on each
            side, so the values equal the crop of the full result).
    """
    h, w = shape
    r0, r1, _ = (rows or slice(0, h)).indices(h)
    c0, c1, _ = (cols or slice(0, w)).indices(w)
    if step_px == 1:
        return np.asarray(grid[r0:r1, c0:c1], dtype=np.float32)
    plan = UpsamplePlan.for_rect(grid.shape[:2], step_px, (r0, r1), (c0, c1))
    up = cv2.resize(
        np.ascontiguousarray(grid[plan.grid_rows, plan.grid_cols], dtype=np.float32),
        plan.dsize,
        interpolation=cv2.INTER_LINEAR,
    )
    return np.asarray(up[plan.crop_rows, plan.crop_cols], dtype=np.float32)


@dataclass(frozen=True)
class UpsamplePlan:
    """How to interpolate one rectangle of the image from the grid (step > 1).

    Resize ``grid[grid_rows, grid_cols]`` to ``dsize`` (width, height) with INTER_LINEAR,
    then take ``[crop_rows, crop_cols]``: the result equals that rectangle of the full
    upsampled image, because one extra grid point on each inner side keeps the edge
    replication of ``cv2.resize`` out of the rectangle.
    """

    grid_rows: slice
    grid_cols: slice
    dsize: tuple[int, int]
    crop_rows: slice
    crop_cols: slice

    @staticmethod
    @lru_cache(maxsize=256)
    def for_rect(
        grid_hw: tuple[int, int], step_px: int, rows: tuple[int, int], cols: tuple[int, int]
    ) -> UpsamplePlan:
        """Plan for image rows [rows[0], rows[1]) and cols [cols[0], cols[1]) [px]
        (cached: the same strips recur frame after frame)."""
        hg, wg = grid_hw
        (r0, r1), (c0, c1) = rows, cols
        g_r0, g_r1 = max(0, r0 // step_px - 1), min(hg, math.ceil(r1 / step_px) + 1)
        g_c0, g_c1 = max(0, c0 // step_px - 1), min(wg, math.ceil(c1 / step_px) + 1)
        top, left = g_r0 * step_px, g_c0 * step_px
        return UpsamplePlan(
            grid_rows=slice(g_r0, g_r1),
            grid_cols=slice(g_c0, g_c1),
            dsize=((g_c1 - g_c0) * step_px, (g_r1 - g_r0) * step_px),
            crop_rows=slice(r0 - top, r1 - top),
            crop_cols=slice(c0 - left, c1 - left),
        )


def _linear_weights(
    n_out: int, n_grid: int, step_px: int
) -> tuple[NDArray[np.intp], NDArray[np.intp], F64]:
    """For each output index: the two grid indices around it and the weight of the second."""
    src = (np.arange(n_out) + 0.5) / step_px - 0.5  # output pixel in grid coordinates
    i0 = np.floor(src).astype(np.intp)
    t = src - i0
    low, high = i0 < 0, i0 >= n_grid - 1
    i0[low], t[low] = 0, 0.0
    i0[high], t[high] = n_grid - 1, 0.0
    i1 = np.minimum(i0 + 1, n_grid - 1)
    return i0, i1, t


def upsample_linear_direct(grid: NDArray[np.floating], shape: tuple[int, int], step_px: int) -> F64:
    """:func:`upsample_linear` written out in numpy (rows, then columns), in float64."""
    h, w = shape
    hg, wg = grid.shape[:2]
    g = np.asarray(grid, dtype=np.float64)
    r0, r1, tr = _linear_weights(hg * step_px, hg, step_px)
    c0, c1, tc = _linear_weights(wg * step_px, wg, step_px)
    trailing = (1,) * (g.ndim - 2)  # channel axes, if any
    tr_b = tr.reshape((-1, 1, *trailing))
    tc_b = tc.reshape((1, -1, *trailing))
    rows = (1.0 - tr_b) * g[r0] + tr_b * g[r1]
    out = (1.0 - tc_b) * rows[:, c0] + tc_b * rows[:, c1]
    return out[:h, :w]
