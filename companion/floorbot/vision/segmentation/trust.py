"""Whether a frame can be segmented at all (steps 1 and 3 of
:mod:`floorbot.vision.segmentation.fast`): its exposure, seed 002's uniform-floor
assumption, and where the reference region and the palette's guard zone lie.

A non-empty reason string makes the whole frame "unknown".
"""

from __future__ import annotations

from typing import Protocol

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.vision.segmentation.params import MomentParams
from floorbot.vision.segmentation.reference import median, reference_slices

Float = NDArray[np.floating]
U8 = NDArray[np.uint8]


class ExposureLimits(Protocol):
    """The exposure limits both segmenters' parameters hold."""

    @property
    def saturated_level(self) -> int: ...

    @property
    def dark_level(self) -> int: ...

    @property
    def max_clipped_frac(self) -> float: ...


def reference_region(shape: tuple[int, int], params: MomentParams) -> tuple[slice, slice]:
    """Rows and cols of the moment segmenter's reference region (``ref_height_frac``,
    ``ref_width_frac`` of the frame; :func:`reference.reference_slices`)."""
    return reference_slices(shape, params.ref_height_frac, params.ref_width_frac)


def guard_rows(shape: tuple[int, int], params: MomentParams) -> int:
    """Rows [px] above the reference region that the palette's guard looks at: about
    ``palette_guard`` × the region's height, a multiple of ``ref_sample_px`` (so the
    subsampled guard zone and the region below it keep one sampling grid), within the
    image."""
    rows, _ = reference_region(shape, params)
    k = params.ref_sample_px
    height, top = int(rows.stop - rows.start), int(rows.start)
    wanted = round(params.palette_guard * height)
    return min(wanted, top) // k * k


def exposure_verdict(n_bright: int, n_dark: int, n_total: int, limits: ExposureLimits) -> str:
    """Reason why the frame is badly exposed, or "" if it is fine.

    Args:
        n_bright: pixels with a channel ≥ saturated_level.
        n_dark: pixels with every channel ≤ dark_level.
        n_total: pixels in the frame.
        limits: the segmenter's parameters.
    """
    bright_frac, dark_frac = n_bright / n_total, n_dark / n_total
    if bright_frac > limits.max_clipped_frac:
        return (
            f"overexposed: {bright_frac:.0%} of pixels have a channel ≥ "
            f"{limits.saturated_level} (limit {limits.max_clipped_frac:.0%})"
        )
    if dark_frac > limits.max_clipped_frac:
        return (
            f"underexposed: {dark_frac:.0%} of pixels have every channel ≤ "
            f"{limits.dark_level} (limit {limits.max_clipped_frac:.0%})"
        )
    return ""


def exposure(frame_bgr: U8, limits: ExposureLimits) -> tuple[U8, str]:
    """Step 1: the well-exposed pixels of an H×W×3 uint8 frame as a 0/255 mask (no channel
    ≥ saturated_level and not every channel ≤ dark_level), and :func:`exposure_verdict`'s
    reason ("" when the frame as a whole is usable)."""
    h, w = frame_bgr.shape[:2]
    # cv2.inRange: every channel within the bounds, 0/255
    not_bright = cv2.inRange(frame_bgr, (0, 0, 0), (limits.saturated_level - 1,) * 3)
    dark = cv2.inRange(frame_bgr, (0, 0, 0), (limits.dark_level,) * 3)
    n_bright = h * w - int(cv2.countNonZero(not_bright))
    reason = exposure_verdict(n_bright, int(cv2.countNonZero(dark)), h * w, limits)
    well_exposed = np.asarray(cv2.subtract(not_bright, dark), dtype=np.uint8)  # dark ⊂ not_bright
    return well_exposed, reason


def uniformity_verdict(
    fx_abs_grid: Float, ref_cells: tuple[slice, slice], params: MomentParams
) -> str:
    """Reason why seed 002's uniform-floor assumption cannot hold in this frame, or "".

    On the absolute scale (fx of moment_max): the grid's median fx below frame_fx_min
    (heavy noise, clutter), or the reference windows' median fx below ref_fx_min (a
    strongly textured rug or an edge across the floor in front of the robot). Never a
    reason when ``params.strict_reference`` is False.
    """
    if not params.strict_reference:
        return ""
    median_fx = median(fx_abs_grid)
    if median_fx < params.frame_fx_min:
        return (
            f"frame too non-uniform: median fx {median_fx:.2f} < {params.frame_fx_min} "
            "(heavy noise or clutter)"
        )
    ref_fx = median(fx_abs_grid[ref_cells])
    if ref_fx < params.ref_fx_min:
        return f"reference region not uniform: median fx {ref_fx:.2f} < {params.ref_fx_min}"
    return ""
