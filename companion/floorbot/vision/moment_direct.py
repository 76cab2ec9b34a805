"""Seed 002's floor segmentation transcribed literally: the reference for tests and for
the benchmark of :func:`floorbot.vision.segment_moments`.

Same steps as :mod:`floorbot.vision.moment_segment` (which documents them), written to be
obviously equal to the formulas: explicit loops over windows, float64 numpy, the HLS
formula of the OpenCV documentation, scipy's median filter. Slow on purpose.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from floorbot.vision.color import bicone_from_hls_direct, hls_from_bgr01_direct
from floorbot.vision.floor_model import (
    exposure_verdict,
    floor_model,
    reference_slices,
    uniformity_verdict,
)
from floorbot.vision.frame import FloorMask, check_frame
from floorbot.vision.interpolation import upsample_linear_direct
from floorbot.vision.moment_params import MomentParams
from floorbot.vision.moments import local_moments_direct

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
        return FloorMask.all_unknown((h, w), reason)
    valid = ~bright & ~dark

    # 2. (M1) μ and (M2) m per channel, window by window, on the grid.
    mu, m4 = local_moments_direct(frame, p.window_px, p.step_px)
    # 3. m_norm = min(m / moment_max, 1).
    m_norm = np.clip(m4 / p.moment_max, 0.0, 1.0)
    # 4. (M4) fx = (3 − Σ_{r,g,b} moment / moment_max) / 3.
    fx_grid = (3.0 - m_norm.sum(axis=2)) / 3.0
    reason = uniformity_verdict(fx_grid, p)
    if reason:
        return FloorMask.all_unknown((h, w), reason)

    # 5. Linear interpolation of μ, m_norm and fx to every pixel.
    mu_full = upsample_linear_direct(mu, (h, w), p.step_px)
    m_full = upsample_linear_direct(m_norm, (h, w), p.step_px)
    fx = upsample_linear_direct(fx_grid, (h, w), p.step_px)

    # 6. (M3) new_c = μ_c + (c − μ_c)·m_norm,c.
    c = frame.astype(np.float64)
    processed = mu_full + (c - mu_full) * m_full

    # 7. HSL and bicone coordinates.
    a, b, lightness = bicone_from_hls_direct(hls_from_bgr01_direct(processed / 255.0))

    # 8. Floor model from the reference strip.
    rows, cols = reference_slices((h, w), p)
    model, reason = floor_model(
        a[rows, cols],
        b[rows, cols],
        lightness[rows, cols],
        fx[rows, cols],
        valid[rows, cols],
        p,
    )
    if model is None:
        return FloorMask.all_unknown((h, w), reason)

    # 9. Dynamic threshold: floor when dist < tol₁·(t0 + (1 − t0)·fx) and fx ≥ fx_min.
    dist = np.sqrt(
        (a - model.a) ** 2
        + (b - model.b) ** 2
        + (p.lightness_weight * (lightness - model.lightness)) ** 2
    )
    tol = model.tol_uniform * (p.tol_at_fx0 + (1.0 - p.tol_at_fx0) * fx)
    floor = (dist < tol) & (fx >= p.fx_min) & valid

    # 10. Median clean-up (edges replicated, as cv2.medianBlur does); unknown is never floor.
    if p.median_px > 1:
        floor = ndimage.median_filter(floor, size=p.median_px, mode="nearest") & valid
    return FloorMask(floor=floor, unknown=~valid, status="ok")
