"""The floor model shared by both moment segmenters: reference region, exposure and
uniformity verdicts (steps 1, 4 and 8 of :mod:`floorbot.vision.moment_segment`).

Everything here decides whether a frame can be segmented at all; a non-empty reason string
makes the whole frame "unknown".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from floorbot.vision.moment_params import MomentParams

Bool = NDArray[np.bool_]
Float = NDArray[np.floating]


@dataclass(frozen=True)
class FloorModel:
    """Colour of the floor in bicone coordinates (see :mod:`floorbot.vision.color`) and
    the tolerance derived from its spread."""

    a: float  # chroma-plane x, C·cos H
    b: float  # chroma-plane y, C·sin H
    lightness: float  # L ∈ [0, 1]
    spread: float  # p90 distance of reference pixels to (a, b, lightness) [bicone units]
    tol_uniform: float  # tol₁, the colour tolerance at fx = 1 [bicone units]


def reference_slices(shape: tuple[int, int], params: MomentParams) -> tuple[slice, slice]:
    """Rows and cols of the reference region: the bottom-centre strip of the frame,
    ``ref_height_frac`` of the rows and ``ref_width_frac`` of the cols (at least 1 px)."""
    h, w = shape
    rows = max(1, round(h * params.ref_height_frac))
    cols = max(1, round(w * params.ref_width_frac))
    c0 = (w - cols) // 2
    return slice(h - rows, h), slice(c0, c0 + cols)


def exposure_verdict(n_bright: int, n_dark: int, n_total: int, params: MomentParams) -> str:
    """Reason why the frame is badly exposed, or "" if it is fine.

    Args:
        n_bright: pixels with a channel ≥ saturated_level.
        n_dark: pixels with every channel ≤ dark_level.
        n_total: pixels in the frame.
    """
    bright_frac, dark_frac = n_bright / n_total, n_dark / n_total
    if bright_frac > params.max_clipped_frac:
        return (
            f"overexposed: {bright_frac:.0%} of pixels have a channel ≥ "
            f"{params.saturated_level} (limit {params.max_clipped_frac:.0%})"
        )
    if dark_frac > params.max_clipped_frac:
        return (
            f"underexposed: {dark_frac:.0%} of pixels have every channel ≤ "
            f"{params.dark_level} (limit {params.max_clipped_frac:.0%})"
        )
    return ""


def uniformity_verdict(fx_grid: Float, params: MomentParams) -> str:
    """Reason why seed 002's uniform-floor assumption cannot hold in this frame (median
    fx of the grid below frame_fx_min), or ""."""
    values = fx_grid.ravel()
    half = values.size // 2
    median_fx = float(np.partition(values, half)[half])  # nearest-rank median
    if median_fx < params.frame_fx_min:
        return (
            f"frame too non-uniform: median fx {median_fx:.2f} < {params.frame_fx_min} "
            "(heavy noise or clutter)"
        )
    return ""


def floor_model(
    a: Float, b: Float, lightness: Float, fx: Float, valid: Bool, params: MomentParams
) -> tuple[FloorModel | None, str]:
    """Floor model from the reference region, or None and the reason it cannot be one.

    The model is the per-coordinate median (robust to a few odd pixels) of the processed
    reference pixels; its spread, the 90th percentile of their distances to it, widens the
    tolerance of textured floors (tol₁ = max(colour_tol, ref_spread_gain·spread)).

    Args:
        a, b, lightness: bicone coordinates of the processed reference pixels.
        fx: their uniformity (seed M4).
        valid: their exposure mask (True = well exposed).
    """
    # Every ref_sample_px-th pixel in both directions: medians and a p90 do not need all
    # of them, and the partial sorts are the costliest part of the model.
    k = params.ref_sample_px
    valid = valid[::k, ::k]
    n_valid = int(np.count_nonzero(valid))
    valid_frac = n_valid / valid.size
    if valid_frac < params.ref_valid_frac:
        return None, (
            f"reference region badly exposed: {valid_frac:.0%} usable "
            f"(need {params.ref_valid_frac:.0%})"
        )
    samples = np.stack([v[::k, ::k] for v in (a, b, lightness, fx)]).astype(np.float64)
    samples = samples.reshape(4, -1) if n_valid == valid.size else samples[:, valid]
    # Order statistics by partial sort (nearest rank): the median (rank n//2) of each
    # coordinate and of fx, then the p90 of the distances.
    n = samples.shape[1]
    a0, b0, l0, median_fx = (float(m) for m in np.partition(samples, n // 2, axis=1)[:, n // 2])
    if median_fx < params.ref_fx_min:
        return None, (
            f"reference region not uniform: median fx {median_fx:.2f} < {params.ref_fx_min}"
        )
    weight = params.lightness_weight
    dist = np.sqrt(
        (samples[0] - a0) ** 2 + (samples[1] - b0) ** 2 + (weight * (samples[2] - l0)) ** 2
    )
    p90 = (9 * (n - 1)) // 10
    spread = float(np.partition(dist, p90)[p90])
    if spread > params.ref_spread_max:
        return None, (
            f"reference region not uniform: colour spread {spread:.3f} > {params.ref_spread_max}"
        )
    tol_uniform = max(params.colour_tol, params.ref_spread_gain * spread)
    return FloorModel(a0, b0, l0, spread, tol_uniform), ""
