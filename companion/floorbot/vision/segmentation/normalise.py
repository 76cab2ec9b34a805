"""Normalisation of the moments relative to the floor, and the (M3) weights (steps 4 and 5
of :mod:`floorbot.vision.segmentation.fast`): which grid windows are the reference
region's, the frame's moment scale, and how step-like each window is.

Everything here works on the moment grid (one value per step×step block, ~1/16 of the
pixels) or on a handful of scalars, so it costs little next to the per-pixel passes.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from floorbot.vision.segmentation.params import MomentParams

Float = NDArray[np.floating]


def reference_cells(
    shape: tuple[int, int], grid_hw: tuple[int, int], step_px: int, rows: slice, cols: slice
) -> tuple[slice, slice]:
    """Grid rows and cols whose block centres (row k·s + (s−1)/2 [px]) lie inside the
    reference region ``rows`` × ``cols`` of an image of ``shape`` (H, W) [px].

    At least one grid row and col: a reference region narrower than a block still has the
    grid point of the block it lies in.
    """
    centre = (step_px - 1) / 2.0

    def span(region: slice, n_grid: int) -> slice:
        first = int(np.ceil((region.start - centre) / step_px))
        last = int(np.floor((region.stop - 1 - centre) / step_px))
        first, last = max(0, first), min(n_grid - 1, last)
        if last < first:  # region inside one block: that block
            first = last = min(n_grid - 1, max(0, (region.start + region.stop - 1) // 2 // step_px))
        return slice(first, last + 1)

    return span(rows, grid_hw[0]), span(cols, grid_hw[1])


def moment_scale(m4_ref: Float, params: MomentParams) -> float:
    """The frame's moment scale [levels⁴]: the seed's moment_max for (M3) and (M4),
    relative to the floor's own 4th moment.

    ``noise_gain`` × the median over the reference windows of the channel-mean 4th
    moment (the floor's noise and fine texture; 3σ⁴ for Gaussian noise of σ), at least
    ``noise_gain`` × 3·``noise_floor_levels``⁴ and at most ``moment_max``.

    Args:
        m4_ref: (n, C) 4th central moments of the reference windows [levels⁴].
    """
    per_window = np.asarray(m4_ref, dtype=np.float64).reshape(-1, m4_ref.shape[-1]).mean(axis=1)
    half = per_window.size // 2
    floor_m4 = float(np.partition(per_window, half)[half])  # nearest-rank median
    noise_m4 = 3.0 * params.noise_floor_levels**4
    return min(params.moment_max, params.noise_gain * max(floor_m4, noise_m4))


def step_likeness(m2: Float, m4: Float, params: MomentParams) -> Float:
    """How much a window looks like a step between two surfaces, per channel, in [0, 1].

    The 4th standardised moment (kurtosis) k = m4 / m2² of a window is 1 for a window
    split half and half between two levels, ~1.5 for a third/two thirds, 3 for Gaussian
    noise or texture and more for a thin line or speckle (a few pixels far from the
    rest). The likeness falls linearly from 1 at ``kurtosis_step`` to 0 at
    ``kurtosis_texture``. (A window without variance has no 4th moment either, m_norm 0:
    its likeness does not matter; the division is guarded, not special-cased.)
    """
    k_step, k_texture = params.kurtosis_step, params.kurtosis_texture
    kurtosis = m2 * m2
    np.maximum(kurtosis, kurtosis.dtype.type(1e-12), out=kurtosis)
    np.divide(m4, kurtosis, out=kurtosis)
    # (k_texture − k) / (k_texture − k_step), clipped to [0, 1]
    likeness = np.subtract(kurtosis.dtype.type(k_texture), kurtosis, out=kurtosis)
    likeness *= kurtosis.dtype.type(1.0 / (k_texture - k_step))
    return np.clip(likeness, 0.0, 1.0, out=likeness)
