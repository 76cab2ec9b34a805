"""Floor segmentation by local moments (seed 002, IMAGE ANALYSIS), fast implementation.

Pipeline, each step naming the seed equation it implements (see
:mod:`floorbot.vision.moments` for (M1), (M2)):

1. Exposure: pixels with a clipped channel or no light are "unknown"; a frame that is
   mostly so is "unknown" as a whole.
2. (M1), (M2) on the grid: local mean μ_c and 4th central moment m_c per channel c ∈ B, G, R.
3. Normalisation: m_norm,c = min(m_c / moment_max, 1) ∈ [0, 1] (a fixed scale, see
   :class:`MomentParams` for why not a per-frame maximum).
4. (M4) uniformity: fx = (3 − Σ_{r,g,b} m_c / moment_max) / 3, each ratio clipped to 1 as
   in step 3, so fx ∈ [0, 1]; 1 is a perfectly uniform neighbourhood. A frame whose median
   fx is low is "unknown".
5. Linear interpolation of μ, m_norm and fx from the grid to every pixel.
6. (M3) processed image: new_c = μ_c + (c − μ_c)·m_norm,c. Uniform floor is replaced by
   its local mean (sensor noise and fine texture vanish); where the moment is high (edges,
   texture) the pixel keeps its own colour, so boundaries stay sharp.
7. HSL: the processed image through OpenCV's HLS, then bicone coordinates (a, b, L)
   (:mod:`floorbot.vision.color`).
8. Floor model: the median colour of the reference region (the bottom-centre strip, the
   floor in front of the robot) and its spread (:mod:`floorbot.vision.floor_model`). A
   reference that is badly exposed, not uniform or too spread makes the frame "unknown".
   (The fast path runs steps 5-9 in strips from the bottom up; the first strip holds the
   reference region, so the model exists before any pixel is thresholded.)
9. Dynamic threshold. The seed does not say what fx is compared with; here fx sets each
   pixel's colour tolerance: the pixel is floor when
   dist(pixel, model) < tol₁·(tol_at_fx0 + (1 − tol_at_fx0)·fx) and fx ≥ fx_min, with
   tol₁ = max(colour_tol, ref_spread_gain·spread). A uniform pixel is judged leniently, a
   pixel in a non-uniform neighbourhood must match closely, and a wildly non-uniform one
   is never floor ("higher moment values indicate obstacles").
10. A small median filter removes isolated pixels; unknown pixels are never floor.

The result is seed 002's binary image (``FloorMask.to_image()``: floor white) plus the
"unknown" mask. :func:`floorbot.vision.segment_moments_direct` transcribes the same steps
literally; both agree to float rounding (tested).

Speed: only steps 2 (raw powers + block means), 5-7, 9 and 10 touch every pixel, and they
run in strips of about ``strip_px`` pixels through reused scratch arrays (see
:class:`MomentParams`); everything else works on the grid or the reference strip.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, cast

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.vision.color import hls_from_bgr01
from floorbot.vision.floor_model import (
    FloorModel,
    exposure_verdict,
    floor_model,
    reference_slices,
    uniformity_verdict,
)
from floorbot.vision.frame import FloorMask, check_frame
from floorbot.vision.interpolation import UpsamplePlan
from floorbot.vision.moment_params import MomentParams
from floorbot.vision.moments import check_window, grid_moments, strip_rows_for

F32 = NDArray[np.float32]
_DEFAULT = MomentParams()


def _f32(array: object) -> F32:
    """OpenCV's stubs type results as ``Mat | ndarray``; ours are float32 ndarrays."""
    return cast(F32, array)


@dataclass(frozen=True)
class _GridFields:
    """The grid values the fast path interpolates: μ [levels], m_norm/255, fx."""

    mu: F32  # Hg×Wg×3
    weight: F32  # Hg×Wg×3, m_norm / 255 (folds the [0, 1] scaling of step 6 in)
    fx: F32  # Hg×Wg


class _Bicone(NamedTuple):
    """Steps 5-7 for one rectangle: bicone coordinates of the processed pixels and fx."""

    a: F32
    b: F32
    lightness: F32
    fx: F32


class _Scratch:
    """Scratch arrays for steps 5-9 on rectangles of up to rows×cols pixels whose grid
    interpolation spans up to up_rows×up_cols. Reused from strip to strip: letting every
    OpenCV call allocate a fresh full-size output costs more than its arithmetic."""

    def __init__(self, up_rows: int, up_cols: int, rows: int, cols: int) -> None:
        f32 = np.float32
        self.mu = np.empty((up_rows, up_cols, 3), dtype=f32)
        self.weight = np.empty((up_rows, up_cols, 3), dtype=f32)
        self.fx = np.empty((up_rows, up_cols), dtype=f32)
        self.processed = np.empty((rows, cols, 3), dtype=f32)
        self.planes = np.empty((6, rows, cols), dtype=f32)
        self.fx_ok = np.empty((rows, cols), dtype=np.bool_)

    @staticmethod
    def for_rect(
        grid_hw: tuple[int, int], step_px: int, rows: tuple[int, int], cols: tuple[int, int]
    ) -> _Scratch:
        """Scratch sized for strips like rows × cols. The bottom strip has interpolation
        margin above only; the others have it on both sides and may start mid-block, so
        they need up to two grid rows more."""
        n_rows, n_cols = rows[1] - rows[0], cols[1] - cols[0]
        if step_px == 1:
            return _Scratch(1, 1, n_rows, n_cols)
        width, height = UpsamplePlan.for_rect(grid_hw, step_px, rows, cols).dsize
        return _Scratch(height + 2 * step_px, width, n_rows, n_cols)


def _bicone_rect(
    frame: NDArray[np.uint8],
    grid: _GridFields,
    step_px: int,
    rows: tuple[int, int],
    cols: tuple[int, int],
    scratch: _Scratch,
) -> _Bicone:
    """Steps 5-7 on image rows [r0, r1) and cols [c0, c1), as views into ``scratch``
    (valid until its next use). OpenCV results are always re-bound: OpenCV writes into
    dst when it fits and silently allocates otherwise."""
    (r0, r1), (c0, c1) = rows, cols
    n_rows, n_cols = r1 - r0, c1 - c0
    if step_px == 1:
        mu, weight, fx = grid.mu[r0:r1, c0:c1], grid.weight[r0:r1, c0:c1], grid.fx[r0:r1, c0:c1]
    else:
        # 5. Interpolate only the grid points around this rectangle.
        plan = UpsamplePlan.for_rect(grid.fx.shape, step_px, rows, cols)
        width, height = plan.dsize
        fields = (grid.mu, grid.weight, grid.fx)
        buffers = (scratch.mu, scratch.weight, scratch.fx)
        mu, weight, fx = (
            _f32(
                cv2.resize(
                    field[plan.grid_rows, plan.grid_cols],
                    plan.dsize,
                    dst=buffer[:height] if width == buffer.shape[1] else None,
                    interpolation=cv2.INTER_LINEAR,
                )
            )[plan.crop_rows, plan.crop_cols]
            for field, buffer in zip(fields, buffers, strict=True)
        )
    # 6. (M3) new = μ + (c − μ)·m_norm, scaled to [0, 1] (weight holds m_norm/255).
    processed = scratch.processed[:n_rows, :n_cols]
    processed = _f32(cv2.subtract(frame[r0:r1, c0:c1], mu, dst=processed, dtype=cv2.CV_32F))
    processed = _f32(cv2.multiply(processed, weight, dst=processed))
    processed = _f32(cv2.addWeighted(mu, 1.0 / 255.0, processed, 1.0, 0.0, dst=processed))
    # 7. HSL, then bicone (a, b, L) with chroma = S·(1 − |2L − 1|) = 2·S·min(L, 1 − L).
    # The μ buffer is free once (M3) is done: the HLS image goes there (a smaller working
    # set stays in cache).
    hls_dst = scratch.mu[:n_rows] if scratch.mu.shape[1] == n_cols else None
    hls = hls_from_bgr01(processed, dst=hls_dst)
    hue, lightness, sat, chroma, a, b = (plane[:n_rows, :n_cols] for plane in scratch.planes)
    hue, lightness, sat = (
        _f32(plane) for plane in cv2.mixChannels([hls], [hue, lightness, sat], [0, 0, 1, 1, 2, 2])
    )
    # Scalar operands go through numpy: OpenCV's bindings read a 1×1 or 4×1 array as a
    # scalar.
    np.subtract(np.float32(1.0), lightness, out=chroma)
    np.minimum(chroma, lightness, out=chroma)
    np.multiply(chroma, sat, out=chroma)
    np.multiply(chroma, np.float32(2.0), out=chroma)
    a, b = (_f32(xy) for xy in cv2.polarToCart(chroma, hue, x=a, y=b, angleInDegrees=True))
    return _Bicone(a, b, lightness, fx)


def _threshold_into(
    bicone: _Bicone,
    model: FloorModel,
    p: MomentParams,
    scratch: _Scratch,
    out: NDArray[np.bool_],
) -> None:
    """Step 9 into ``out``: dist < tol₁·(t0 + (1 − t0)·fx) and fx ≥ fx_min, evaluated as
    dist − tol₁·(1 − t0)·fx < tol₁·t0. Overwrites the bicone arrays."""
    a, b, lightness, fx = bicone
    rows, cols = a.shape
    np.subtract(a, np.float32(model.a), out=a)
    np.subtract(b, np.float32(model.b), out=b)
    np.subtract(lightness, np.float32(model.lightness), out=lightness)
    np.multiply(lightness, np.float32(p.lightness_weight), out=lightness)
    dist = scratch.planes[0][:rows, :cols]  # the hue plane, no longer needed
    dist = _f32(cv2.magnitude(a, b, magnitude=dist))
    dist = _f32(cv2.magnitude(dist, lightness, magnitude=dist))
    dist = _f32(cv2.scaleAdd(fx, -model.tol_uniform * (1.0 - p.tol_at_fx0), dist, dst=dist))
    fx_ok = scratch.fx_ok[:rows, :cols]
    np.greater_equal(fx, np.float32(p.fx_min), out=fx_ok)
    np.less(dist, np.float32(model.tol_uniform * p.tol_at_fx0), out=out)
    np.logical_and(out, fx_ok, out=out)


def segment_moments(frame_bgr: NDArray[np.uint8], params: MomentParams = _DEFAULT) -> FloorMask:
    """Segment the floor of one camera frame by local moments (seed 002), fast version.

    Args:
        frame_bgr: H×W×3 uint8 BGR frame, ``frame_bgr[row, col]``, row 0 at the top.
        params: see :class:`MomentParams`.

    Returns:
        FloorMask with H×W ``floor`` and ``unknown``. Status "unknown" (with a reason, the
        floor all False) when the frame is badly exposed, wildly non-uniform, or its
        reference region is not a trustworthy floor sample.

    Raises:
        FrameError: the frame is not an H×W×3 uint8 array.
    """
    frame = check_frame(frame_bgr, "segment_moments")
    h, w = frame.shape[:2]
    p = params

    # 1. Exposure, as 0/255 masks (cv2.inRange: every channel within the bounds).
    not_bright = cv2.inRange(frame, (0, 0, 0), (p.saturated_level - 1,) * 3)
    dark = cv2.inRange(frame, (0, 0, 0), (p.dark_level,) * 3)
    n_bright = h * w - int(cv2.countNonZero(not_bright))
    reason = exposure_verdict(n_bright, int(cv2.countNonZero(dark)), h * w, p)
    if reason:
        return FloorMask.all_unknown((h, w), reason)
    well_exposed = cv2.subtract(not_bright, dark) > 0  # dark ⊂ not_bright

    # 2.-4. (M1), (M2), normalisation, (M4), on the grid.
    strip = strip_rows_for(w, p.step_px, p.strip_px)
    mu, m4 = grid_moments(frame, p.step_px, check_window(p.window_px, p.step_px), strip)
    m_norm = np.minimum(m4, p.moment_max)
    m_norm *= 1.0 / p.moment_max
    # fx = 1 − (m_b + m_g + m_r)/3 as one affine channel transform (row [−⅓ −⅓ −⅓ 1]).
    to_fx = np.array([[-1.0 / 3.0, -1.0 / 3.0, -1.0 / 3.0, 1.0]])
    fx_grid = np.asarray(cv2.transform(m_norm, to_fx), dtype=np.float64)
    reason = uniformity_verdict(fx_grid, p)
    if reason:
        return FloorMask.all_unknown((h, w), reason)
    grid_hw = (fx_grid.shape[0], fx_grid.shape[1])
    m_norm *= 1.0 / 255.0
    grid = _GridFields(
        mu=mu.astype(np.float32), weight=m_norm.astype(np.float32), fx=fx_grid.astype(np.float32)
    )

    # 5.-7., 8. and 9., strip by strip from the bottom up. The first strip is tall enough
    # to hold the reference region, so the floor model (step 8) comes from its pixels
    # before anything is thresholded (step 9).
    rows, cols = reference_slices((h, w), p)
    first = max(strip, -(-(rows.stop - rows.start) // p.step_px) * p.step_px)
    bounds = [(max(0, h - first), h)]
    while bounds[-1][0] > 0:
        top = bounds[-1][0]
        bounds.append((max(0, top - strip), top))
    scratch = _Scratch.for_rect(grid_hw, p.step_px, bounds[0], (0, w))
    bottom = _bicone_rect(frame, grid, p.step_px, bounds[0], (0, w), scratch)
    ref_rows = slice(rows.start - bounds[0][0], rows.stop - bounds[0][0])
    model, reason = floor_model(
        bottom.a[ref_rows, cols],
        bottom.b[ref_rows, cols],
        bottom.lightness[ref_rows, cols],
        bottom.fx[ref_rows, cols],
        well_exposed[rows, cols],
        p,
    )
    if model is None:
        return FloorMask.all_unknown((h, w), reason)
    floor = np.empty((h, w), dtype=np.bool_)
    _threshold_into(bottom, model, p, scratch, floor[bounds[0][0] : bounds[0][1]])
    for r0, r1 in bounds[1:]:
        bicone = _bicone_rect(frame, grid, p.step_px, (r0, r1), (0, w), scratch)
        _threshold_into(bicone, model, p, scratch, floor[r0:r1])
    floor &= well_exposed

    # 10. Median of the 0/1 bytes (stays 0/1); it may grow floor into an unknown pixel,
    # so mask again.
    if p.median_px > 1:
        floor = cv2.medianBlur(floor.view(np.uint8), p.median_px).view(np.bool_)
        floor &= well_exposed
    return FloorMask(floor=floor, unknown=~well_exposed, status="ok")
