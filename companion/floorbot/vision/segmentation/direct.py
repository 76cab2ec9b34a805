"""Seed 002's floor segmentation transcribed literally: the reference for tests and for
the benchmark of :func:`floorbot.vision.segment_moments`.

Same steps as :mod:`floorbot.vision.segmentation.fast` (which documents them), written to be
obviously equal to the formulas: explicit loops over windows, float64 numpy on the whole
frame, the HLS formula of the OpenCV documentation, scipy's median filter and labelling.
The grid-level decisions (moment scale, step likeness, lightness trend) and the floor
model are the shared functions of :mod:`floorbot.vision.segmentation.normalise` and
:mod:`floorbot.vision.segmentation.floor_model`. Slow on purpose.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from floorbot.vision.frame import FloorMask, check_frame
from floorbot.vision.segmentation.floor_model import colour_distance, floor_model
from floorbot.vision.segmentation.hsl import chromaticity_from_hls_direct, hls_from_bgr01_direct
from floorbot.vision.segmentation.interpolation import upsample_linear_direct
from floorbot.vision.segmentation.moments import window_moments_direct
from floorbot.vision.segmentation.normalise import moment_scale, reference_cells, step_likeness
from floorbot.vision.segmentation.params import MomentParams
from floorbot.vision.segmentation.trend import lightness_trend, trend_stride
from floorbot.vision.segmentation.trust import (
    exposure_verdict,
    guard_rows,
    reference_region,
    uniformity_verdict,
)

_DEFAULT = MomentParams()


def segment_moments_direct(
    frame_bgr: NDArray[np.uint8], params: MomentParams = _DEFAULT
) -> FloorMask:
    """:func:`floorbot.vision.segment_moments`, transcribed literally.

    Same arguments, result (up to float rounding) and errors.
    """
    frame = check_frame(frame_bgr, "segment_moments_direct")
    h, w = frame.shape[:2]
    p = params

    # 1. Exposure.
    bright = np.any(frame >= p.saturated_level, axis=2)
    dark = np.all(frame <= p.dark_level, axis=2)
    reason = exposure_verdict(int(np.count_nonzero(bright)), int(np.count_nonzero(dark)), h * w, p)
    if reason:
        return FloorMask.all_unknown((h, w), reason, image_unusable=True)
    valid = ~bright & ~dark

    # 2. (M1) μ, the variance v and (M2) m per channel, window by window, on the grid.
    mu, var, m4 = window_moments_direct(frame, p.window_px, p.step_px)
    grid_hw = (mu.shape[0], mu.shape[1])
    rows, cols = reference_region((h, w), p)
    ref_cells = reference_cells((h, w), grid_hw, p.step_px, rows, cols)

    # 3. Trust, on the absolute scale: fx_abs = (3 − Σ min(m / moment_max, 1)) / 3.
    fx_abs = (3.0 - np.clip(m4 / p.moment_max, 0.0, 1.0).sum(axis=2)) / 3.0
    reason = uniformity_verdict(fx_abs, ref_cells, p)
    if reason:
        return FloorMask.all_unknown((h, w), reason)

    # 4. m_norm = min(m / moment_max_frame, 1), the scale relative to the floor's own
    #    moment; (M4) fx = (3 − Σ_{r,g,b} m_norm) / 3.
    scale = moment_scale(m4[ref_cells], p)
    m_norm = np.clip(m4 / scale, 0.0, 1.0)
    fx_grid = (3.0 - m_norm.sum(axis=2)) / 3.0

    # 5. The (M3) weight: m_norm as far as the window is a step, not texture. Blocks of
    #    areas (3×3 opening) whose windows are wildly non-uniform texture are never floor.
    likeness = step_likeness(var, m4, p)
    weight = m_norm * likeness
    texture = (fx_abs < p.fx_min) & (likeness.mean(axis=2) < 0.5)
    # 3×3 opening; outside the grid neither erodes nor dilates (as OpenCV's borders)
    square = np.ones((3, 3))
    texture_block = ndimage.binary_dilation(
        ndimage.binary_erosion(texture, square, border_value=1), square, border_value=0
    )

    # 6. Lightness trend of the floor, from the colours of μ (every k-th grid row, col).
    k = trend_stride(grid_hw)
    a_mu, b_mu, l_mu = chromaticity_from_hls_direct(
        hls_from_bgr01_direct(mu[::k, ::k] / 255.0), p.chroma_lightness_min
    )
    gain = lightness_trend(a_mu, b_mu, l_mu, fx_grid[::k, ::k], grid_hw, ref_cells, p)

    # 7. Linear interpolation, and (M3) new_c = μ_c + (c − μ_c)·weight_c, divided by the
    #    trend: new / g = μ(1 − weight)/g + c·weight/g, both grid fields interpolated.
    g = gain[:, :, np.newaxis]
    keep_full = upsample_linear_direct(mu * (1.0 - weight) / (255.0 * g), (h, w), p.step_px)
    own_full = upsample_linear_direct(weight / (255.0 * g), (h, w), p.step_px)
    fx = upsample_linear_direct(fx_grid, (h, w), p.step_px)
    processed = keep_full + frame.astype(np.float64) * own_full

    # 8. HSL, chromaticity plane (C / L)(cos H, sin H) and lightness.
    a, b, lightness = chromaticity_from_hls_direct(
        hls_from_bgr01_direct(processed), p.chroma_lightness_min
    )

    # 9. Floor model from the reference strip (and the guard zone above it).
    guard = slice(rows.start - guard_rows((h, w), p), rows.start)
    model, reason = floor_model(
        a[rows, cols],
        b[rows, cols],
        lightness[rows, cols],
        fx[rows, cols],
        valid[rows, cols],
        p,
        (lambda: (a[guard, cols], b[guard, cols], lightness[guard, cols], valid[guard, cols]))
        if guard.stop > guard.start
        else None,
    )
    if model is None:
        return FloorMask.all_unknown((h, w), reason)

    # 10. Dynamic threshold: floor when the distance to a floor colour is below
    #     tol_texture + (tol_uniform − tol_texture)·fx. A further colour of a patterned
    #     floor counts only in regions of it that touch neither the top row nor a pixel
    #     matching no floor colour (enclosed by the floor, as a rug's diamond).
    tol = model.tol_texture + (model.tol_uniform - model.tol_texture) * fx
    dists = [colour_distance(a, b, lightness, c, p) for c in model.colours]
    floor = (dists[0] < tol) & valid
    if len(dists) > 1:
        further = (np.min(dists[1:], axis=0) < tol) & valid & ~floor
        square = np.ones((3, 3))
        touching = ndimage.binary_dilation(~(floor | further), square)
        labels, _ = ndimage.label(further, structure=square)
        rejected = np.unique(np.concatenate([labels[touching & further], labels[0]]))
        floor |= further & ~np.isin(labels, rejected[rejected > 0])
    texture_px = np.repeat(np.repeat(texture_block, p.step_px, axis=0), p.step_px, axis=1)
    floor &= ~texture_px[:h, :w]

    # 11. Median clean-up (edges replicated, as cv2.medianBlur does); unknown is never floor.
    if p.median_px > 1:
        floor = ndimage.median_filter(floor, size=p.median_px, mode="nearest") & valid

    # 12. Floor is what is 8-connected to the floor of the reference region.
    if p.connect_to_reference:
        labels, _ = ndimage.label(floor, structure=np.ones((3, 3)))
        seeds = np.unique(labels[rows, cols])
        floor = np.isin(labels, seeds[seeds > 0])
    return FloorMask(floor=floor, unknown=~valid, status="ok")
