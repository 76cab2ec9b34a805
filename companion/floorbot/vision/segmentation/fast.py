"""Floor segmentation by local moments (seed 002, IMAGE ANALYSIS), fast implementation.

Pipeline, each step naming the seed equation it implements (see
:mod:`floorbot.vision.segmentation.moments` for (M1), (M2)):

1. Exposure: pixels with a clipped channel or no light are "unknown"; a frame that is
   mostly so is "unknown" as a whole.
2. (M1), (M2) on the grid: local mean μ_c, variance v_c and 4th central moment m_c per
   channel c ∈ B, G, R.
3. Trust, on the seed's absolute scale moment_max: a frame, or a reference region, whose
   median fx is low is "unknown".
4. Normalisation relative to the floor: m_norm,c = min(m_c / M, 1) with the frame's
   moment scale M = noise_gain × the reference windows' median 4th moment (the floor's
   noise and fine texture), and (M4) fx = (3 − Σ_{r,g,b} m_norm,c)/3 ∈ [0, 1]: 1 is a
   neighbourhood as uniform as the floor. Edges stand out of the noise in any light.
5. (M3) weight: m_norm,c × the window's step likeness (from its kurtosis m_c / v_c²):
   the seed keeps a pixel's own colour where the moment is high; we keep it where the
   neighbourhood is an *edge*, and smooth thin lines and texture like noise. Areas of
   windows that are wildly non-uniform texture on the absolute scale are never floor.
6. Lightness trend: a smooth model of how the floor's lightness changes across the image
   (vignetting, a lamp's falloff), fitted on the grid windows that are surely floor
   (:func:`floorbot.vision.segmentation.trend.lightness_trend`).
7. Linear interpolation from the grid to every pixel, and (M3) processed image
   new_c = μ_c + (c − μ_c)·weight_c, divided by the trend: uniform floor is replaced by
   its local mean (noise and fine texture vanish), edges keep their own colours, and the
   floor looks the same in a dark corner as in the middle.
8. HSL: the processed image through OpenCV's HLS, then the chromaticity plane
   (C / L)(cos H, sin H) and the lightness L (:mod:`floorbot.vision.segmentation.hsl`).
9. Floor model: the median colour of the reference region (the bottom-centre strip, the
   floor in front of the robot), further colours of a patterned floor, and the spreads
   of the uniform and textured reference pixels (:mod:`floorbot.vision.segmentation.floor_model`). A
   reference that is badly exposed or too spread makes the frame "unknown". (The fast
   path runs steps 7-10 in strips from the bottom up; the first strip holds the
   reference region, so the model exists before any pixel is thresholded; the zone
   above it that the palette's guard looks at is computed only when asked for.)
10. Dynamic threshold. The seed does not say what fx is compared with; here fx sets each
   pixel's colour tolerance between the floor's textured (fx = 0) and uniform (fx = 1)
   tolerance: floor when the distance to a floor colour k,
   √(s_k²·|ab − ab_k|² + (w·(L / L_k − 1))²), is below
   tol_texture + (tol_uniform − tol_texture)·fx. A further colour of a patterned floor
   counts only where it is enclosed by the floor (:mod:`floorbot.vision.segmentation.regions`).
11. A small median filter removes isolated pixels; unknown pixels are never floor.
12. Floor is what is 8-connected to the floor of the reference region.

The result is seed 002's binary image (``FloorMask.to_image()``: floor white) plus the
"unknown" mask. :func:`floorbot.vision.segment_moments_direct` transcribes the same steps
literally; both agree to float rounding (tested).

Speed: only steps 1, 2 (raw powers + block means), 7, 8, 10, 11 and 12 touch every
pixel, and steps 7-10 run in strips of about ``strip_px`` pixels through reused scratch
arrays (see :class:`MomentParams`); everything else works on the grid (steps 3-6, in
float32 with OpenCV's per-channel arithmetic) or the reference strip. Step 10 compares
squared distances and uses the chromaticity in polar form (no sin/cos per pixel, one
cosine per floor colour).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, cast

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.vision.frame import FloorMask, check_frame
from floorbot.vision.segmentation.floor_model import FloorModel, chroma_scale, floor_model
from floorbot.vision.segmentation.hsl import (
    chromaticity_from_hls,
    chromaticity_polar_from_hls,
    hls_from_bgr01,
)
from floorbot.vision.segmentation.interpolation import UpsamplePlan
from floorbot.vision.segmentation.moments import (
    check_window,
    grid_central_moments,
    strip_rows_for,
)
from floorbot.vision.segmentation.normalise import moment_scale, reference_cells
from floorbot.vision.segmentation.params import MomentParams
from floorbot.vision.segmentation.regions import (
    BLOCK_3X3,
    connected_to_reference,
    enclosed_palette_floor,
    reject_texture_blocks,
)
from floorbot.vision.segmentation.trend import lightness_trend, trend_stride
from floorbot.vision.segmentation.trust import (
    exposure,
    guard_rows,
    reference_region,
    uniformity_verdict,
)

F32 = NDArray[np.float32]
F64 = NDArray[np.float64]
Bool = NDArray[np.bool_]
_DEFAULT = MomentParams()


def _f32(array: object) -> F32:
    """OpenCV's stubs type results as ``Mat | ndarray``; ours are float32 ndarrays."""
    return cast(F32, array)


@dataclass(frozen=True)
class _GridFields:
    """The grid values the fast path interpolates (step 7): μ(1 − weight)/(255·g),
    weight/(255·g) and fx."""

    keep: F32  # Hg×Wg×3
    own: F32  # Hg×Wg×3
    fx: F32  # Hg×Wg


class _Features(NamedTuple):
    """Steps 7-8 for one rectangle, per pixel: the chromaticity in polar form (C / L and
    the hue H [deg]) and the lightness L."""

    ratio: F32
    hue: F32
    lightness: F32

    def plane(self, rows: slice, cols: slice) -> tuple[F32, F32, F32]:
        """(a, b, L) of a sub-rectangle, the chromaticity plane in Cartesian form (new
        arrays), for the floor model."""
        ratio, hue = (np.ascontiguousarray(x[rows, cols]) for x in (self.ratio, self.hue))
        a, b = cv2.polarToCart(ratio, hue, angleInDegrees=True)
        return _f32(a), _f32(b), np.ascontiguousarray(self.lightness[rows, cols])


class _Scratch:
    """Scratch arrays for steps 7-10 on rectangles of up to rows×cols pixels whose grid
    interpolation spans up to up_rows×up_cols. Reused from strip to strip: letting every
    OpenCV call allocate a fresh full-size output costs more than its arithmetic."""

    def __init__(self, up_rows: int, up_cols: int, rows: int, cols: int) -> None:
        f32 = np.float32
        self.keep = np.empty((up_rows, up_cols, 3), dtype=f32)
        self.own = np.empty((up_rows, up_cols, 3), dtype=f32)
        self.fx = np.empty((up_rows, up_cols), dtype=f32)
        self.processed = np.empty((rows, cols, 3), dtype=f32)
        self.planes = np.empty((7, rows, cols), dtype=f32)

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


def _upsample_rect(
    field: F32, buffer: F32 | None, step_px: int, rows: tuple[int, int], cols: tuple[int, int]
) -> F32:
    """Step 7's interpolation of one grid field to image rows [r0, r1) and cols [c0, c1),
    into ``buffer`` when given and it fits (a view; valid until the buffer's next use)."""
    (r0, r1), (c0, c1) = rows, cols
    if step_px == 1:
        return field[r0:r1, c0:c1]
    # Interpolate only the grid points around this rectangle.
    plan = UpsamplePlan.for_rect((field.shape[0], field.shape[1]), step_px, rows, cols)
    width, height = plan.dsize
    up = cv2.resize(
        field[plan.grid_rows, plan.grid_cols],
        plan.dsize,
        dst=buffer[:height]
        if buffer is not None and width == buffer.shape[1] and height <= buffer.shape[0]
        else None,
        interpolation=cv2.INTER_LINEAR,
    )
    return _f32(up)[plan.crop_rows, plan.crop_cols]


def _features_rect(
    frame: NDArray[np.uint8],
    grid: _GridFields,
    step_px: int,
    rows: tuple[int, int],
    cols: tuple[int, int],
    lightness_min: float,
    scratch: _Scratch,
) -> _Features:
    """Steps 7-8 on image rows [r0, r1) and cols [c0, c1), as views into ``scratch``
    (valid until its next use). OpenCV results are always re-bound: OpenCV writes into
    dst when it fits and silently allocates otherwise."""
    (r0, r1), (c0, c1) = rows, cols
    n_rows, n_cols = r1 - r0, c1 - c0
    keep = _upsample_rect(grid.keep, scratch.keep, step_px, rows, cols)
    own = _upsample_rect(grid.own, scratch.own, step_px, rows, cols)
    # 7. (M3) over the trend: new / g = μ(1 − weight)/g + c·weight/g, scaled to [0, 1].
    processed = scratch.processed[:n_rows, :n_cols]
    processed = _f32(cv2.multiply(frame[r0:r1, c0:c1], own, dst=processed, dtype=cv2.CV_32F))
    processed = _f32(cv2.add(processed, keep, dst=processed))
    # 8. HSL, then the chromaticity plane and L. The keep buffer is free once (M3) is
    # done: the HLS image goes there (a smaller working set stays in cache).
    hls_dst = scratch.keep[:n_rows] if scratch.keep.shape[1] == n_cols else None
    hls = hls_from_bgr01(processed, dst=hls_dst)
    ratio, hue, lightness, tmp = (plane[:n_rows, :n_cols] for plane in scratch.planes[:4])
    ratio, hue, lightness = chromaticity_polar_from_hls(
        hls, lightness_min, (ratio, hue, lightness), tmp
    )
    return _Features(ratio, hue, lightness)


def _threshold_into(
    features: _Features,
    fx: F32 | None,
    model: FloorModel,
    p: MomentParams,
    scratch: _Scratch,
    out: NDArray[np.uint8],
) -> None:
    """Step 10 into ``out``: 1 where dist_0 < tol, 2 where only a further floor colour's
    dist_k < tol (0 elsewhere), tol = tol_t + (tol_u − tol_t)·fx (``fx`` None when
    tol_u = tol_t), on squared distances. With the chromaticity in polar form (ρ, H) and
    a floor colour's (ρ_k, H_k), the law of cosines gives the chromaticity part without
    converting every pixel to Cartesian form:
    |ab − ab_k|² = ρ(ρ − 2ρ_k·cos(H − H_k)) + ρ_k²."""
    ratio, hue, lightness = features
    rows, cols = ratio.shape
    chroma, dl, dist, other = (plane[:rows, :cols] for plane in scratch.planes[3:7])
    weight = p.lightness_weight
    to_rad = np.pi / 180.0
    for index, colour in enumerate(model.colours):
        target = dist if index == 0 else other
        rho_k = float(np.hypot(colour.a, colour.b))
        hue_k = float(np.degrees(np.arctan2(colour.b, colour.a)))
        chroma = _f32(cv2.addWeighted(hue, to_rad, hue, 0.0, -hue_k * to_rad, dst=chroma))
        np.cos(chroma, out=chroma)
        chroma = _f32(cv2.scaleAdd(chroma, -2.0 * rho_k, ratio, dst=chroma))
        chroma = _f32(cv2.multiply(chroma, ratio, dst=chroma))
        # w·(L / L_k − 1) = L·(w / L_k) − w, one affine pass
        l_floor = max(colour.lightness, p.chroma_lightness_min)
        dl = _f32(cv2.addWeighted(lightness, weight / l_floor, lightness, 0.0, -weight, dst=dl))
        dl = _f32(cv2.multiply(dl, dl, dst=dl))
        s2 = chroma_scale(colour, p) ** 2
        target = _f32(cv2.addWeighted(chroma, s2, dl, 1.0, s2 * rho_k * rho_k, dst=target))
        if index > 1:
            np.minimum(other, target, out=other)
    tol2: F32 | np.float32
    if fx is None:
        tol2 = np.float32(model.tol_texture**2)
    else:
        slope = model.tol_uniform - model.tol_texture
        tol2 = _f32(cv2.addWeighted(fx, slope, fx, 0.0, model.tol_texture, dst=chroma))
        tol2 = _f32(cv2.multiply(tol2, tol2, dst=tol2))
    np.less(dist, tol2, out=out.view(np.bool_))
    if len(model.colours) > 1:  # 2 where only a further colour matches
        secondary = np.less(other, tol2)
        secondary &= out == 0
        out[secondary] = 2


#: cv2.transform row for the mean of three channels: a 3-channel image → its mean.
_MEAN3 = np.array([[1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0]])
#: cv2.transform row for 1 − the mean of three channels: (M4)'s (3 − Σ m_norm)/3.
_ONE_MINUS_MEAN3 = np.array([[-1.0 / 3.0, -1.0 / 3.0, -1.0 / 3.0, 1.0]])


def _all(value: float) -> tuple[float, float, float, float]:
    """A scalar operand for OpenCV arithmetic on 3-channel arrays: a bare float would be
    read as the scalar (value, 0, 0, 0), applied to the first channel only."""
    return (value, value, value, value)


def _uniformity(m4: F32, scale: float) -> F32:
    """(3 − Σ_c min(m_c / scale, 1))/3 of an Hg×Wg×3 grid: seed (M4) at ``scale``."""
    m_norm = _f32(cv2.min(m4, _all(scale)))
    m_norm = _f32(cv2.multiply(m_norm, _all(1.0 / scale), dst=m_norm))
    return _f32(cv2.transform(m_norm, _ONE_MINUS_MEAN3))


def _grid_fields(
    p: MomentParams, mu: F64, var: F64, m4: F32, fx_abs: F32, ref_cells: tuple[slice, slice]
) -> tuple[_GridFields, Bool]:
    """Steps 4-6 on the grid: the interpolated fields and the texture blocks, in float32
    with OpenCV's per-channel arithmetic (the direct path checks the rounding)."""
    scale = moment_scale(m4[ref_cells], p)
    m_norm = _f32(cv2.min(m4, _all(scale)))
    m_norm = _f32(cv2.multiply(m_norm, _all(1.0 / scale), dst=m_norm))
    fx = _f32(cv2.transform(m_norm, _ONE_MINUS_MEAN3))  # (M4): (3 − Σ m_norm)/3
    # Step likeness (normalise.step_likeness): clip((k_t − m4/v²)/(k_t − k_s), 0, 1).
    var32 = var.astype(np.float32)
    likeness = _f32(cv2.multiply(var32, var32, dst=var32))
    likeness = _f32(cv2.max(likeness, _all(1e-12), dst=likeness))
    likeness = _f32(cv2.divide(m4, likeness, dst=likeness))
    k_step, k_texture = p.kurtosis_step, p.kurtosis_texture
    slope = 1.0 / (k_texture - k_step)
    likeness = _f32(
        cv2.addWeighted(likeness, -slope, likeness, 0.0, k_texture * slope, dst=likeness)
    )
    likeness = _f32(cv2.max(likeness, _all(0.0), dst=likeness))
    likeness = _f32(cv2.min(likeness, _all(1.0), dst=likeness))
    mean_likeness = _f32(cv2.transform(likeness, _MEAN3))
    texture = (fx_abs < p.fx_min) & (mean_likeness < 0.5)
    # only textured *areas* (a 3×3 opening): the neighbourhood of a thin dark leg is
    # wildly non-uniform and not step-like too, but only a block or two wide
    opened = cv2.morphologyEx(texture.view(np.uint8), cv2.MORPH_OPEN, BLOCK_3X3)
    texture_block: Bool = np.asarray(opened, dtype=np.uint8).view(np.bool_)
    weight = _f32(cv2.multiply(m_norm, likeness, dst=m_norm))
    # Step 6, from the colours of μ on the trend's sample of the grid.
    mu32 = mu.astype(np.float32)
    k = trend_stride(fx.shape)
    mu01 = np.ascontiguousarray(mu32[::k, ::k]) * np.float32(1.0 / 255.0)
    a_mu, b_mu, l_mu = chromaticity_from_hls(hls_from_bgr01(mu01), p.chroma_lightness_min)
    gain = lightness_trend(a_mu, b_mu, l_mu, fx[::k, ::k], fx.shape, ref_cells, p)
    inv = (1.0 / (255.0 * gain)).astype(np.float32)[:, :, np.newaxis]
    # keep = μ(1 − weight)/(255 g), own = weight/(255 g)
    keep = _f32(cv2.addWeighted(weight, -1.0, weight, 0.0, 1.0))
    keep = _f32(cv2.multiply(keep, mu32, dst=keep))
    keep *= inv
    weight *= inv
    return _GridFields(keep=keep, own=weight, fx=fx), texture_block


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

    # 1. Exposure: the well-exposed pixels as a 0/255 mask.
    well_exposed, reason = exposure(frame, p)
    if reason:
        return FloorMask.all_unknown((h, w), reason, image_unusable=True)

    # 2.-3. (M1), (M2) and the variance on the grid; trust on the absolute scale.
    strip = strip_rows_for(w, p.step_px, p.strip_px)
    mu, var, m4 = grid_central_moments(
        frame, p.step_px, check_window(p.window_px, p.step_px), strip
    )
    grid_hw = (mu.shape[0], mu.shape[1])
    rows, cols = reference_region((h, w), p)
    ref_cells = reference_cells((h, w), grid_hw, p.step_px, rows, cols)
    m4_32 = m4.astype(np.float32)
    fx_abs = _uniformity(m4_32, p.moment_max)
    reason = uniformity_verdict(fx_abs, ref_cells, p)
    if reason:
        return FloorMask.all_unknown((h, w), reason)

    # 4.-6. Normalisation, (M4), the (M3) weights and the lightness trend, on the grid.
    grid, texture_block = _grid_fields(p, mu, var, m4_32, fx_abs, ref_cells)

    # 7.-10., strip by strip from the bottom up. The first strip is tall enough to hold
    # the reference region, so the floor model (step 9) comes from its pixels before
    # anything is thresholded (step 10); the palette's guard zone above it is computed
    # apart, if the model asks for it.
    first = max(strip, -(-(rows.stop - rows.start) // p.step_px) * p.step_px)
    bounds = [(max(0, h - first), h)]
    while bounds[-1][0] > 0:
        top = bounds[-1][0]
        bounds.append((max(0, top - strip), top))
    scratch = _Scratch.for_rect(grid_hw, p.step_px, bounds[0], (0, w))
    l_min = p.chroma_lightness_min
    bottom = _features_rect(frame, grid, p.step_px, bounds[0], (0, w), l_min, scratch)
    ref_rows = slice(rows.start - bounds[0][0], rows.stop - bounds[0][0])
    ref_fx = _upsample_rect(grid.fx, None, p.step_px, (rows.start, h), (cols.start, cols.stop))

    def guard_zone() -> tuple[F32, F32, F32, Bool]:
        rect = ((rows.start - guard_rows((h, w), p), rows.start), (cols.start, cols.stop))
        zone = _features_rect(
            frame, grid, p.step_px, *rect, l_min, _Scratch.for_rect(grid_hw, p.step_px, *rect)
        )
        everything = slice(None)
        return (*zone.plane(everything, everything), well_exposed[slice(*rect[0]), cols] > 0)

    model, reason = floor_model(
        *bottom.plane(ref_rows, cols),
        ref_fx,
        well_exposed[rows, cols] > 0,
        p,
        guard_zone if guard_rows((h, w), p) > 0 else None,
    )
    if model is None:
        return FloorMask.all_unknown((h, w), reason)
    # fx only moves the tolerance when the textured and uniform tolerances differ.
    with_fx = model.tol_uniform != model.tol_texture
    floor = np.empty((h, w), dtype=np.uint8)  # 0/1
    for index, (r0, r1) in enumerate(bounds):
        if index > 0:
            features = _features_rect(frame, grid, p.step_px, (r0, r1), (0, w), l_min, scratch)
        else:
            features = bottom
        fx = _upsample_rect(grid.fx, scratch.fx, p.step_px, (r0, r1), (0, w)) if with_fx else None
        _threshold_into(features, fx, model, p, scratch, floor[r0:r1])
    np.bitwise_and(floor, well_exposed, out=floor)  # 1 & 255 = 1, 2 & 255 = 2
    if len(model.colours) > 1:
        floor = enclosed_palette_floor(floor)
    if texture_block.any():
        reject_texture_blocks(floor, texture_block, p.step_px)

    # 11. Median of the 0/1 bytes (stays 0/1); it may grow floor into an unknown pixel,
    # so mask again.
    if p.median_px > 1:
        floor = np.asarray(cv2.medianBlur(floor, p.median_px), dtype=np.uint8)
        np.bitwise_and(floor, well_exposed, out=floor)
    # 12. Connected to the reference region's floor.
    if p.connect_to_reference:
        floor_mask = connected_to_reference(floor, rows, cols)
    else:
        floor_mask = floor.view(np.bool_)
    return FloorMask(floor=floor_mask, unknown=well_exposed == 0, status="ok")
