"""The reference region — the floor just in front of the robot — and the robust
statistics every stage computes on it.

Both segmenters (seed 002's moments, seed 000's edges) take the floor model from, or grow
the floor out of, the same bottom-centre strip of the frame: the robot stands on it, and
seed 002's reactive loop stops before anything gets this close.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Float = NDArray[np.floating]


def reference_slices(
    shape: tuple[int, int], height_frac: float, width_frac: float
) -> tuple[slice, slice]:
    """Rows and cols of the reference region of an image of ``shape`` (H, W) [px]: the
    bottom ``height_frac`` of the rows and the middle ``width_frac`` of the cols (at least
    1 px each)."""
    h, w = shape
    rows = max(1, round(h * height_frac))
    cols = max(1, round(w * width_frac))
    c0 = (w - cols) // 2
    return slice(h - rows, h), slice(c0, c0 + cols)


def median(values: Float) -> float:
    """Nearest-rank median (the upper one of an even count): a value of the data, and a
    partial sort instead of a full one."""
    flat = np.asarray(values, dtype=np.float64).ravel()
    half = flat.size // 2
    return float(np.partition(flat, half)[half])


def p90(values: Float) -> float:
    """Nearest-rank 90th percentile."""
    flat = np.asarray(values, dtype=np.float64).ravel()
    rank = (9 * (flat.size - 1)) // 10
    return float(np.partition(flat, rank)[rank])
