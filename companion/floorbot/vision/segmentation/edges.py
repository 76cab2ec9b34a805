"""Floor segmentation by edges: seed 000's image pipeline (section 4.1), for comparison.

Seed 000 (a road-following robot, in MATLAB) processes each frame with::

    IS  = rgb2gray(GH)
    I   = imfilter(IS, PSF, 'symmetric', 'conv')          % 2-D Gaussian
    BW  = edge(I, 'prewitt', graythresh(I) * .1)
    BW1 = imdilate(BW, [strel('line',3,90) strel('line',3,0)])
    f2  = ordfilt2(x, 15, true(5))                         % "x" left unnamed in the seed
    BW2 = bwareaopen(BW1, 1200)
    P   = imfill(BW2, 'holes')

Reproduced here with OpenCV, step by step:

* ``edge(I, 'prewitt', t)``: MATLAB converts I to [0, 1], takes the Prewitt gradients with
  the kernels ``fspecial('prewitt')/6`` (so a unit step gives 0.5 per pixel) and
  replicated borders, and marks pixels whose gradient magnitude √(gx² + gy²) exceeds t,
  thinned (MATLAB's default) to pixels that are a maximum of the magnitude across the
  edge: along the row where |gx| ≥ |gy|, along the column where |gy| ≥ |gx|. Same here.
* ``graythresh(I)``: Otsu's level of the (filtered) grey image, in [0, 1]; t is 0.1 of it.
* ``imdilate`` with a 3-px vertical then a 3-px horizontal line: a 3×3 dilation, done as
  the seed writes it, two line passes.
* ``ordfilt2(x, 15, true(5))``: the 15th smallest of the 25 values in each 5×5
  neighbourhood, zero-padded. On a binary image that is "on when at least 11 of the 25
  are on", a rank filter between a median (13th) and a dilation. The seed leaves its
  input unnamed; we apply it to the dilated edges, between imdilate and bwareaopen.
* ``bwareaopen(BW1, 1200)``: drop 8-connected components under 1200 px. 1200 px was for
  the seed's 760×320 frames; the area is scaled by frame area (1200/243200 ≈ 0.5 %).
* ``imfill(BW2, 'holes')``: fill background regions (4-connected) not reachable from the
  border, so a closed obstacle outline becomes a solid obstacle.

The seed maps edges; it does not say which side is road. Floor here is the edge-free
region (the complement of P) that is 4-connected to the bottom-centre strip of the frame,
the ground in front of the robot: the largest such component in that strip.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.vision.frame import FloorMask, ParamsError, check_frame
from floorbot.vision.segmentation.reference import reference_slices
from floorbot.vision.segmentation.trust import exposure

Bool = NDArray[np.bool_]
U8 = NDArray[np.uint8]

#: Seed 000's bwareaopen area [px] and the frame size it was written for (760×320).
SEED_MIN_AREA_PX = 1200
SEED_FRAME_AREA_PX = 760 * 320


@dataclass(frozen=True)
class EdgeParams:
    """Every tunable of :func:`segment_edges`, with its default."""

    # Gaussian pre-filter σ [px] and kernel side [px]. The seed's PSF is not given; these
    # are MATLAB's fspecial('gaussian') defaults (3×3, σ = 0.5), the likeliest reading.
    # A wider blur lowers the Prewitt response of moderate edges below the seed's low
    # threshold (a 65-level step falls from 0.107 to 0.08 against t ≈ 0.07 at σ = 1).
    gaussian_sigma_px: float = 0.5
    gaussian_ksize_px: int = 3
    # Edge threshold as a fraction of Otsu's level (seed: graythresh(I) * .1).
    otsu_fraction: float = 0.1
    # Thin edges to the maximum across the edge, as MATLAB's edge() does by default.
    thinning: bool = True
    # Length [px] of the line structuring elements at 90° and 0° (seed: strel('line',3,·)).
    line_length_px: int = 3
    # ordfilt2 window side [px] and order (1-based, seed: ordfilt2(x, 15, true(5))).
    rank_window_px: int = 5
    rank_order: int = 15
    # bwareaopen minimum area as a fraction of the frame area (seed: 1200 px at 760×320).
    min_area_frac: float = SEED_MIN_AREA_PX / SEED_FRAME_AREA_PX
    # Reference strip (bottom-centre), as in MomentParams: fractions of height and width.
    ref_height_frac: float = 0.15
    ref_width_frac: float = 0.40
    # The frame is "unknown" if less than this fraction of the reference strip is free of
    # edges: then there is no floor in front of the robot to grow from.
    ref_free_frac: float = 0.5
    # Exposure (as in MomentParams): a pixel with a channel ≥ saturated_level, or every
    # channel ≤ dark_level, is unknown; more than max_clipped_frac of them → frame unknown.
    saturated_level: int = 250
    dark_level: int = 12
    max_clipped_frac: float = 0.5

    def __post_init__(self) -> None:
        if self.gaussian_ksize_px < 1 or self.gaussian_ksize_px % 2 == 0:
            raise ParamsError(
                f"gaussian_ksize_px: expected an odd size ≥ 1, found {self.gaussian_ksize_px}"
            )
        if self.line_length_px < 1:
            raise ParamsError(f"line_length_px: expected ≥ 1, found {self.line_length_px}")
        if self.rank_window_px < 1 or self.rank_window_px % 2 == 0:
            raise ParamsError(
                f"rank_window_px: expected an odd size ≥ 1, found {self.rank_window_px}"
            )
        if not 1 <= self.rank_order <= self.rank_window_px**2:
            raise ParamsError(
                f"rank_order: expected 1..{self.rank_window_px**2}, found {self.rank_order}"
            )
        for name in (
            "otsu_fraction",
            "min_area_frac",
            "ref_height_frac",
            "ref_width_frac",
            "ref_free_frac",
            "max_clipped_frac",
        ):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ParamsError(f"{name}: expected a fraction in [0, 1], found {value}")
        if not 0 <= self.dark_level < self.saturated_level <= 255:
            raise ParamsError("dark_level, saturated_level: expected 0 ≤ dark < saturated ≤ 255")


def prewitt_edges(gray: U8, threshold: float, thinning: bool = True) -> Bool:
    """MATLAB ``edge(gray, 'prewitt', threshold)`` (see module docstring).

    Args:
        gray: H×W uint8 image.
        threshold: gradient magnitude threshold, in intensity units of [0, 1] per pixel.
        thinning: keep only maxima of the magnitude across the edge (MATLAB's default).
    """
    image = gray.astype(np.float32) * np.float32(1.0 / 255.0)
    prewitt = np.array([[1, 1, 1], [0, 0, 0], [-1, -1, -1]], dtype=np.float32) / 6.0
    # filter2D correlates; the sign of a gradient does not matter for its magnitude.
    gy = np.asarray(
        cv2.filter2D(image, cv2.CV_32F, prewitt, borderType=cv2.BORDER_REPLICATE), np.float32
    )
    gx = np.asarray(
        cv2.filter2D(image, cv2.CV_32F, prewitt.T, borderType=cv2.BORDER_REPLICATE), np.float32
    )
    b = gx * gx + gy * gy  # squared magnitude, as MATLAB compares it with t²
    edges: Bool = b > np.float32(threshold * threshold)
    if not thinning:
        return edges
    # MATLAB's thinning: b must beat its left/up neighbour (<) and match its right/down
    # one (≤), neighbours replicated at the border (so column 0 / row 0 never qualify).
    ax, ay = np.abs(gx), np.abs(gy)
    row_max = np.zeros_like(edges)
    row_max[:, 1:] = b[:, :-1] < b[:, 1:]
    row_max[:, :-1] &= b[:, 1:] <= b[:, :-1]
    row_max &= ax >= ay
    col_max = np.zeros_like(edges)
    col_max[1:] = b[:-1] < b[1:]
    col_max[:-1] &= b[1:] <= b[:-1]
    col_max &= ay >= ax
    row_max |= col_max
    edges &= row_max
    return edges


def otsu_level(gray: U8) -> float:
    """MATLAB ``graythresh``: Otsu's threshold of a uint8 image, as a level in [0, 1]."""
    level, _ = cv2.threshold(gray, 0, 255, cv2.THRESH_BINARY | cv2.THRESH_OTSU)
    return float(level) / 255.0


def rank_filter(mask: U8, window_px: int, order: int) -> U8:
    """MATLAB ``ordfilt2(mask, order, true(window))`` for a 0/1 image, zero-padded.

    The order-th smallest of n = window² values is 1 exactly when fewer than ``order`` of
    them are 0, i.e. when at least n − order + 1 are 1.
    """
    counts = cv2.boxFilter(
        mask,
        cv2.CV_16U,
        (window_px, window_px),
        normalize=False,
        borderType=cv2.BORDER_CONSTANT,
    )
    needed = window_px * window_px - order + 1
    return (counts >= needed).astype(np.uint8)


def remove_small_objects(mask: U8, min_area_px: int) -> U8:
    """MATLAB ``bwareaopen(mask, min_area_px)``: drop 8-connected components smaller than
    ``min_area_px`` pixels from a 0/1 image."""
    _, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    keep = np.asarray(stats[:, cv2.CC_STAT_AREA] >= min_area_px, dtype=np.uint8)
    keep[0] = 0  # label 0 is the background
    return np.asarray(keep[labels], dtype=np.uint8)


def fill_holes(mask: U8) -> U8:
    """MATLAB ``imfill(mask, 'holes')``: set every background pixel that is not
    4-connected to the image border."""
    h, w = mask.shape
    canvas = np.zeros((h + 2, w + 2), dtype=np.uint8)
    canvas[1:-1, 1:-1] = mask
    flood_mask = np.zeros((h + 4, w + 4), dtype=np.uint8)
    cv2.floodFill(canvas, flood_mask, (0, 0), 2, flags=4)
    return np.asarray(canvas[1:-1, 1:-1] != 2, dtype=np.uint8)


_DEFAULT = EdgeParams()


def segment_edges(frame_bgr: NDArray[np.uint8], params: EdgeParams = _DEFAULT) -> FloorMask:
    """Segment the floor of one camera frame with seed 000's edge pipeline.

    Args:
        frame_bgr: H×W×3 uint8 BGR frame, ``frame_bgr[row, col]``.
        params: see :class:`EdgeParams`.

    Returns:
        FloorMask: floor is the edge-free region connected to the bottom-centre strip;
        status "unknown" for badly exposed frames or when that strip is mostly edges.

    Raises:
        FrameError: the frame is not an H×W×3 uint8 array.
    """
    p = params
    frame = check_frame(frame_bgr, "segment_edges")
    h, w = frame.shape[:2]

    well_exposed, reason = exposure(frame, p)
    if reason:
        return FloorMask.all_unknown((h, w), reason, image_unusable=True)
    unknown = well_exposed == 0

    gray = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)  # rgb2gray (same luma weights)
    smooth: U8 = np.asarray(
        cv2.GaussianBlur(
            gray,
            (p.gaussian_ksize_px, p.gaussian_ksize_px),
            p.gaussian_sigma_px,
            borderType=cv2.BORDER_REFLECT,  # MATLAB 'symmetric'
        ),
        dtype=np.uint8,
    )
    edges = prewitt_edges(smooth, otsu_level(smooth) * p.otsu_fraction, p.thinning)
    edges_u8 = edges.astype(np.uint8)
    vertical = np.ones((p.line_length_px, 1), dtype=np.uint8)  # strel('line', 3, 90)
    horizontal = np.ones((1, p.line_length_px), dtype=np.uint8)  # strel('line', 3, 0)
    dilated: U8 = np.asarray(cv2.dilate(cv2.dilate(edges_u8, vertical), horizontal), np.uint8)
    ranked = rank_filter(dilated, p.rank_window_px, p.rank_order)
    min_area = max(1, round(p.min_area_frac * h * w))
    obstacles = fill_holes(remove_small_objects(ranked, min_area))

    free = (obstacles == 0).astype(np.uint8)
    n_labels, labels = cv2.connectedComponents(free, connectivity=4)
    rows, cols = reference_slices((h, w), p.ref_height_frac, p.ref_width_frac)
    ref_labels = labels[rows, cols]
    ref_free = ref_labels[ref_labels > 0]
    free_frac = ref_free.size / ref_labels.size
    if free_frac < p.ref_free_frac:
        return FloorMask.all_unknown(
            (h, w),
            f"reference region not free of edges: {free_frac:.0%} free "
            f"(need {p.ref_free_frac:.0%})",
        )
    floor_label = int(np.bincount(ref_free, minlength=n_labels).argmax())
    floor = (labels == floor_label) & ~unknown
    return FloorMask(floor=floor, unknown=unknown, status="ok")
