"""The fused floor segmenter: seed 002's moments at the core, with the calibration's
geometry, seed 000's boundary edges and a learnt floor model around it (issue 11).

Steps, each around the moment method, never instead of it:

1. **Moments** (:func:`floorbot.vision.segmentation.segment_moments`), with
   ``strict_reference`` off: a reference strip that is patterned, grained or lit unevenly
   is the floor sample all the same (its palette and tolerances widen, capped); only a
   frame that cannot be read (badly exposed) is "unknown" as a whole.
2. **Learnt floor** (when a :class:`~floorbot.vision.floor_memory.FloorMemory` is given):
   blocks whose colour the floor has had (the colours under the robot's earlier
   footprints) are floor too, unless the moment step saw them as a textured area.
3. **Geometry** (when a :class:`~floorbot.vision.geometry.FloorGeometry` is given, i.e.
   a calibration): a column whose floor goes on well above the horizon is unknown (a
   face of the floor's colour up close: :func:`~floorbot.vision.geometry.
   unknown_where_floor_rises`); nothing above the horizon (or farther than its
   ``far_m``) is floor.
4. **Boundary** (:mod:`floorbot.vision.boundary`): seed 000's strong, long edges — the
   floor's meeting with a wall or furniture — are obstacles (each boundary pixel and the
   ``min_rows`` − 1 rows above it, so that the scan counts it as an obstacle's foot),
   unless the learnt floor lies just above them (two floors meeting: a rug's edge, a
   threshold).
5. **Connected from the bottom, per column** (:func:`connected_from_bottom`): going up
   each column from the bottom row, the floor ends at the first obstacle (a run of
   ``min_rows`` non-floor, known pixels, so that specks inside the floor do not count);
   above it, in that column, nothing is floor. Unknown pixels (a clipped highlight) are
   not floor but do not end it. This loses the floor seen behind low things (a sock, a
   chair's legs), which the robot's scan does not use (it stops at the first obstacle),
   and keeps a wall of the floor's colour from being floor above the foot it stands on
   (on the photos of ``bench/real_photos.py``, the basketball scenes' IoU 0.40 → 0.52).
   The camera perception applies it after its parallax check
   (:mod:`floorbot.vision.parallax`), which clears floor markings band by band up a
   column and needs the floor beyond them (``segment_fused(..., connected=False)``).

Pure compute; image ``[row, col]``, row 0 at the top.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.vision.boundary import BoundaryParams, boundary_edges
from floorbot.vision.floor_memory import FloorMemory, grid_colours
from floorbot.vision.frame import FloorMask, ParamsError, check_frame
from floorbot.vision.geometry import (
    FloorGeometry,
    bottom_columns,
    unknown_where_floor_rises,
)
from floorbot.vision.segmentation.fast import segment_moments
from floorbot.vision.segmentation.params import MomentParams

Bool = NDArray[np.bool_]

#: [px] how far above a boundary pixel the learnt floor is looked for (step 4).
BOUNDARY_SIDE_PX = 4


def _lenient() -> MomentParams:
    # a two-tone floor (a checked carpet, tiles and grout up close) may hold its second
    # colour on up to 60 % of the reference, not the seed-tuned 40 %
    return MomentParams(strict_reference=False, palette_max_share=0.6)


@dataclass(frozen=True)
class FusedParams:
    """Attributes:
    moment_params: the core segmenter's (``strict_reference`` False: step 1).
    boundary: the boundary edges' (:class:`BoundaryParams`); None: step 4 off.
    min_rows: [px] non-floor rows that end the floor in a column (step 5); None: one per
        60 rows of the image, at least 2 (the scan's minimum obstacle height).
    """

    moment_params: MomentParams = field(default_factory=_lenient)
    boundary: BoundaryParams | None = field(default_factory=BoundaryParams)
    min_rows: int | None = None

    def __post_init__(self) -> None:
        if self.min_rows is not None and self.min_rows < 1:
            raise ParamsError(f"min_rows: expected ≥ 1 or None, found {self.min_rows}")


def segment_fused(
    frame_bgr: NDArray[np.uint8],
    params: FusedParams | None = None,
    geometry: FloorGeometry | None = None,
    memory: FloorMemory | None = None,
    connected: bool = True,
) -> FloorMask:
    """Segment one frame with the fused segmenter (module docstring).

    Args:
        frame_bgr: H×W×3 uint8 BGR.
        params: see :class:`FusedParams`.
        geometry: the calibration's horizon for this frame's size and pan; None skips
            step 3 (no calibration).
        memory: the learnt floor colours; None skips step 2.
        connected: apply step 5 (False: the caller applies
            :func:`connected_from_bottom` later).

    Raises:
        FrameError: the frame is not an H×W×3 uint8 array.
    """
    p = params or FusedParams()
    frame = check_frame(frame_bgr, "segment_fused")
    h, w = frame.shape[:2]
    mask = segment_moments(frame, p.moment_params)
    if mask.status != "ok":
        return mask
    floor = mask.floor.copy()
    known = ~mask.unknown
    # 2. the learnt floor, on the moment grid's blocks
    learnt = np.zeros((h, w), dtype=np.bool_)
    bottom_learnt = None
    if memory is not None and memory.ready:
        step = p.moment_params.step_px
        blocks = memory.floor_like(*grid_colours(frame, step))
        bottom_learnt = bottom_columns(blocks, step, w)
        up = cv2.resize(blocks.view(np.uint8), (blocks.shape[1] * step, blocks.shape[0] * step),
                        interpolation=cv2.INTER_NEAREST)[:h, :w]  # fmt: skip
        learnt = (up > 0) & known
        floor |= learnt
    # 3. the horizon: a column whose floor rises above it is unknown, the rest ends there
    if geometry is not None:
        risen = unknown_where_floor_rises(
            dataclasses.replace(mask, floor=floor), geometry, bottom_learnt, frame
        )
        floor, mask = risen.floor & geometry.below_horizon((h, w)), risen
    rows = fused_min_rows(p, h)
    # 4. boundary edges are obstacles, a run of ``rows`` up from each boundary pixel
    if p.boundary is not None:
        # a boundary with learnt floor right above it is where two floors meet (a rug's
        # edge, a doorway's threshold), not the floor's end
        above = np.zeros_like(learnt)
        d = BOUNDARY_SIDE_PX
        above[d:] = learnt[:-d]
        edge = boundary_edges(frame, p.boundary) & ~above
        grown = edge.copy()
        for k in range(1, rows):
            grown[:-k] |= edge[k:]
        floor &= ~grown
    result = dataclasses.replace(mask, floor=floor)
    return connected_from_bottom(result, rows) if connected else result


def connected_from_bottom(mask: FloorMask, min_rows: int) -> FloorMask:
    """Step 5: ``mask`` with, in each column, nothing floor above its first obstacle (a
    run of ``min_rows`` known non-floor pixels going up from the bottom row)."""
    if mask.status != "ok":
        return mask
    stop = _runs_of(~mask.floor & ~mask.unknown, min_rows)
    return dataclasses.replace(mask, floor=mask.floor & _below_first(stop))


def fused_min_rows(params: FusedParams, height_px: int) -> int:
    """[px] the run of non-floor rows that ends the floor in a column (step 5) for an
    image ``height_px`` rows high."""
    return params.min_rows if params.min_rows is not None else max(2, round(height_px / 60))


def _runs_of(blocked: Bool, rows: int) -> Bool:
    """The pixels where a run of at least ``rows`` blocked pixels starts going up its
    column (row 0 at the top: the run covers rows r - rows + 1 .. r), or one that reaches
    the image's top."""
    starts = blocked.copy()
    for k in range(1, min(rows, blocked.shape[0])):
        starts[k:] &= blocked[:-k]
    return starts


def _below_first(stop: Bool) -> Bool:
    """H×W bool: True below the lowest ``stop`` pixel of each column (row 0 at the top),
    everything for a column without one."""
    h = stop.shape[0]
    flipped = stop[::-1]
    first = np.where(flipped.any(axis=0), flipped.argmax(axis=0), h)  # rows from the bottom
    below: Bool = np.arange(h)[::-1, np.newaxis] < first[np.newaxis, :]
    return below
