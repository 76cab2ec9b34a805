"""The floor–wall boundary: seed 000's edge evidence, for the fused segmenter.

Seed 000 finds road borders as strong edges (Gaussian, Prewitt, dilation, small objects
removed). Indoors the corresponding line is where the floor meets a wall or a piece of
furniture: a strong, long, nearly straight edge in the image. Seed 002's colour model
alone misses it when the wall has the floor's colour (a white wall next to a light
floor): then the floor "climbs the wall" (issue 11).

Which edges count as a boundary (decisions the seeds leave open):

* The gradient is seed 000's: ``rgb2gray``, a 3×3 Gaussian (σ 0.5), the Prewitt
  magnitude (kernels / 6, [0, 1] intensity per pixel, so a unit step gives 0.5).
* An edge is a boundary only if it is stronger than anything on the floor in front of the
  robot: ``gain`` × the 95th percentile of the magnitude in the reference region (the
  floor's own grain, plank steps and grout set the bar), and at least ``min_step`` (a
  step of that contrast; below it a wall and a floor of one colour are not told apart).
* Optionally (``min_side_levels`` > 0) it must be a step between two surfaces, not a thin
  line on one (a pencil, a cable): the grey levels ``side_px`` above and below it differ
  by at least that much. Off by default: a white wall over a light floor differs from it
  mostly by the thin dark line of its skirting board or contact shadow, which is the very
  boundary wanted (on the photos of ``bench/real_photos.py`` the test took the basketball
  scenes' IoU from 0.52 to 0.40 and the tabletop's from 0.53 to 0.74).
* It must be long across the image: a connected (8-neighbour) edge component spanning at
  least ``min_span_frac`` of the image width (a wall's foot, a skirting board, the base
  of a sofa), not a plank's end, a speck or a chair leg's vertical side.

Pure compute; image ``[row, col]``, row 0 at the top.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.vision.frame import ParamsError
from floorbot.vision.segmentation.reference import reference_slices

U8 = NDArray[np.uint8]
Bool = NDArray[np.bool_]

_PREWITT = np.array([[1, 1, 1], [0, 0, 0], [-1, -1, -1]], dtype=np.float32) / 6.0


@dataclass(frozen=True)
class BoundaryParams:
    """Attributes (module docstring for the reasons):
    gain: a boundary is this many times stronger than the reference's p95 gradient.
    min_step: the weakest boundary, in Prewitt magnitude ([0, 1] intensity per pixel;
        0.5 is a black/white step): 0.04 is a step of ~20 grey levels.
    min_span_frac: the narrowest boundary, as a fraction of the image width.
    side_px: [px] how far above and below an edge pixel its two sides are sampled.
    min_side_levels: [grey levels] how much the two sides differ at least.
    ref_height_frac, ref_width_frac: the reference region (as the segmenters').
    """

    gain: float = 2.5
    min_step: float = 0.04
    min_span_frac: float = 0.08
    side_px: int = 6
    min_side_levels: float = 0.0
    ref_height_frac: float = 0.15
    ref_width_frac: float = 0.40

    def __post_init__(self) -> None:
        for name in ("gain", "min_step"):
            if not getattr(self, name) > 0.0:
                raise ParamsError(f"{name}: expected a value > 0, found {getattr(self, name)}")
        if not 0.0 <= self.min_span_frac <= 1.0:
            raise ParamsError(
                f"min_span_frac: expected a fraction in [0, 1], found {self.min_span_frac}"
            )


def gradient_magnitude(grey: U8) -> NDArray[np.float32]:
    """Seed 000's Prewitt magnitude of the smoothed grey image, [0, 1] units per pixel."""
    smooth = cv2.GaussianBlur(grey, (3, 3), 0.5, borderType=cv2.BORDER_REFLECT)
    image = np.asarray(smooth, dtype=np.float32) * np.float32(1.0 / 255.0)
    gy = cv2.filter2D(image, cv2.CV_32F, _PREWITT, borderType=cv2.BORDER_REPLICATE)
    gx = cv2.filter2D(image, cv2.CV_32F, _PREWITT.T, borderType=cv2.BORDER_REPLICATE)
    return np.asarray(cv2.magnitude(gx, gy), dtype=np.float32)


def boundary_edges(frame_bgr: U8, params: BoundaryParams | None = None) -> Bool:
    """H×W bool: the pixels of floor–wall boundary edges (module docstring)."""
    p = params or BoundaryParams()
    h, w = frame_bgr.shape[:2]
    grey = np.asarray(cv2.cvtColor(frame_bgr, cv2.COLOR_BGR2GRAY), dtype=np.uint8)
    magnitude = gradient_magnitude(grey)
    rows, cols = reference_slices((h, w), p.ref_height_frac, p.ref_width_frac)
    ref = magnitude[rows, cols].ravel()
    rank = (95 * (ref.size - 1)) // 100
    floor_p95 = float(np.partition(ref, rank)[rank])
    threshold = max(p.min_step, p.gain * floor_p95)
    strong = magnitude > np.float32(threshold)
    # a step: the two sides differ (grey side_px above vs below, edges replicated)
    d = max(1, p.side_px)
    padded = cv2.copyMakeBorder(grey, d, d, 0, 0, cv2.BORDER_REPLICATE).astype(np.int16)
    sides = np.abs(padded[:h] - padded[2 * d :])
    if p.min_side_levels > 0.0:
        strong &= sides >= p.min_side_levels
    _, labels, stats, _ = cv2.connectedComponentsWithStats(strong.view(np.uint8), connectivity=8)
    long = stats[:, cv2.CC_STAT_WIDTH] >= max(2, round(p.min_span_frac * w))
    long[0] = False
    return np.asarray(long[labels], dtype=np.bool_)
