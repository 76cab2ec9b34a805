"""Obstacle feet to a fraction of a pixel: through the floor's contact shadow to the step.

Why: the floor is darker near everything that stands on it (ambient occlusion: the
renderer darkens the last ~5 cm of floor before a wall by up to 30 %, real rooms do the
same, less). Seed 002's moment segmenter calls floor more than ~15 % darker than the
reference an obstacle, so its feet lie in front of the wall: in the simulated empty room
the scan's ranges to the walls were 3.9 cm short (median, 0.25-1.2 m; 0.4 cm with the
shadows switched off), a systematic under-estimate that the localization's scan matching
reads as the robot standing nearer the wall than it does.

The step between the floor and an obstacle is where the image changes most along the
column: the contact shadow is a gentle ramp (a few grey levels per row), the wall's or
the furniture's foot a step of tens of levels. Per column with a known obstacle foot at
bottom-first row k ≥ 1 (the scan's :class:`floorbot.vision.scan.ScanGeometry` rows):

1. the colour profile: B, G, R averaged over the column and its two neighbours (the
   sensor noise drops by √3);
2. the steps: the L1 colour difference between vertically neighbouring rows, from two
   rows below the mask's foot up to the row whose floor point lies ``search_m`` (6 cm)
   beyond it (the reach of a contact shadow), and at least ``min_search_rows`` rows;
3. the strongest step, if it is at least 8 % of the floor's brightness (B + G + R; at
   least ``min_step_levels``), is the foot — provided the
   pixels between the mask's foot and it are the floor in shadow: of the floor's
   chromaticity (the floor just below the foot; shares of B, G, R within
   ``chroma_tolerance``) and 40-110 % of its brightness. Otherwise only the boundary
   itself is refined (the strongest step within a row of it);
4. to a fraction of a row: the parabola through the step and its two neighbours.

The foot is returned as a fractional bottom-first row: the boundary between rows j and
j + 1 is j + 0.5. Without a strong step the foot is the mask's boundary, k − 0.5.

A run of obstacle pixels that is floor in shadow all along and ends within the search
(floor above it) is no obstacle at all: the contact shadow round a chair leg's foot,
seen in the columns beside the leg (the scan goes on up the column).

Raised furniture (a sofa on feet) darkens the floor under it over a few centimetres (the
penumbra): the mask's foot lies where that shade begins, the steepest part of it is the
furniture's front edge, and the step search moves the foot there, no farther (the
furniture's lower edge projects onto the floor 2-3× farther away, well beyond
``search_m``).

Pure compute; arrays ``[k, col]`` with k = 0 the bottom image row unless said otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.vision.frame import ParamsError

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class FootParams:
    """Attributes (module docstring for the reasons):
    search_m: [m] how far beyond the mask's foot (on the floor) the step is looked for.
    min_search_rows: ... and at least this many rows at 240 image rows (scaled): a mask
        whose boundary is an outline a few pixels thick (seed 000's edges) ends 1-3 rows
        early, which far away is more than ``search_m``.
    min_step_levels: [grey levels, summed over B, G, R] the weakest step that is a foot...
    min_step_share: ... or this share of the floor's own B + G + R, if more (a step of 8 %:
        a dim room's steps are as weak as its light).
    chroma_tolerance: the largest difference (L1 over the shares of B, G, R) between a
        shadowed floor pixel's colour and the floor's, for a floor of B + G + R ≥ 400
        (dimmer: proportionally more).
    min_shade, max_shade: the brightness of shadowed floor relative to the floor's.
    floor_rows: rows below the mask's foot whose mean colour is the floor's.
    """

    search_m: float = 0.06
    min_search_rows: int = 3
    min_step_levels: float = 12.0
    min_step_share: float = 0.08
    chroma_tolerance: float = 0.04
    min_shade: float = 0.6
    max_shade: float = 1.1
    floor_rows: int = 3

    def __post_init__(self) -> None:
        if not self.search_m >= 0.0:
            raise ParamsError(f"search_m: expected ≥ 0, found {self.search_m}")
        if self.floor_rows < 1:
            raise ParamsError(f"floor_rows: expected ≥ 1, found {self.floor_rows}")


def refine_feet(
    frame_bgr: NDArray[np.uint8],
    first: NDArray[np.intp],
    hit: NDArray[np.bool_],
    range_m: F64,
    run_top: NDArray[np.intp],
    params: FootParams | None = None,
) -> tuple[F64, NDArray[np.bool_]]:
    """The obstacle feet (module docstring): (W,) fractional bottom-first rows, and (W,)
    whether the column's obstacle is only a shadow on the floor (a halo).

    Args:
        frame_bgr: H×W×3 uint8, row 0 at the top (as the camera delivers it).
        first: (W,) bottom-first row of each column's first obstacle pixel.
        hit: (W,) the columns that have a known obstacle at ``first``; the others are
            returned as ``first - 0.5`` unrefined.
        range_m: (H, W) bottom-first floor range of every pixel [m] (NaN above the
            horizon), e.g. ``ScanGeometry.range_m``.
        run_top: (W,) bottom-first row of the first pixel above ``first`` that is not an
            obstacle (H if none): a run that ends within the search and is floor in
            shadow all along is a halo — the contact shadow round a chair leg's foot
            seen beside the leg, in columns the leg itself is not in.
    """
    p = params or FootParams()
    h, w = range_m.shape
    foot = np.maximum(first - 0.5, 0.0)
    halo = np.zeros(w, dtype=np.bool_)
    columns = np.flatnonzero(hit & (first >= 1))
    if columns.size == 0 or h < 4:
        return foot, halo
    profile = np.asarray(cv2.blur(frame_bgr, (3, 1)), dtype=np.float32)[::-1]  # bottom-first
    k = first[columns]
    # rows of the window: steps between rows j and j + 1 for j = k - 2 .. k + n - 1
    reach_m = range_m[k, columns] + p.search_m
    with np.errstate(invalid="ignore"):
        beyond = ~(range_m[:, columns] <= reach_m)  # NaN (horizon) is beyond
    last = np.where(beyond.any(axis=0), beyond.argmax(axis=0), h) - 1  # last row in reach
    least = max(1, round(p.min_search_rows * h / 240.0))
    last = np.clip(np.maximum(last, k + least), 0, h - 1)
    span = int((last - k).max()) + 3  # steps per window
    offsets = np.arange(span)[:, np.newaxis] - 2  # j - k
    j = k[np.newaxis, :] + offsets  # (span, n) lower row of each step
    valid = (j >= 0) & (j + 1 <= last[np.newaxis, :])
    jc = np.clip(j, 0, h - 2)
    below = profile[jc, columns[np.newaxis, :]]  # (span, n, 3)
    above = profile[jc + 1, columns[np.newaxis, :]]
    steps = np.where(valid, np.abs(above - below).sum(axis=2), -1.0)
    # the floor's colour: the rows just below the mask's foot
    f0 = np.maximum(k - p.floor_rows, 0)
    floor_colour = np.stack([profile[f0 + i, columns] for i in range(p.floor_rows)], axis=0).mean(
        axis=0
    )  # (n, 3); rows below k - 1 clipped to the bottom row
    floor_colour = np.where((k - p.floor_rows >= 0)[:, np.newaxis], floor_colour,
                            profile[np.maximum(k - 1, 0), columns])  # fmt: skip
    # ``above`` at offset o is row k + o - 1: the first obstacle pixel (row k) at o = -1
    shaded = _shadowed_floor(above, floor_colour, p) | (offsets < -1)
    # a step beyond the foot counts only if every pixel below it, from row k on, is floor
    # in shadow
    clear = np.logical_and.accumulate(shaded | ~valid, axis=0)
    # a halo: the run of obstacle pixels (rows k .. run_top - 1) ends within the window
    # and is floor in shadow all along
    # and no step in it, nor where it ends, is as strong as a foot's (a white wall over a
    # light floor shows only its foot's shadow line, then the wall: a step)
    end = run_top[columns] - k  # index of the offset whose ``above`` is row run_top - 1
    inside = (end + 1 < span) & (run_top[columns] <= last)
    within = (np.arange(span)[:, np.newaxis] <= (end + 1)[np.newaxis, :]) & valid
    weakest = np.maximum(p.min_step_levels, p.min_step_share * floor_colour.sum(axis=1))
    gentle = np.where(within, steps, 0.0).max(axis=0) < weakest
    halo[columns] = inside & gentle & clear[np.clip(end, 0, span - 1), np.arange(columns.size)]
    clear_below = np.vstack([np.ones((1, columns.size), np.bool_), clear[:-1]])
    near = np.abs(offsets + 1) <= 1  # the boundary (j = k - 1) and a row either side
    allowed = valid & (clear_below | near)
    steps = np.where(allowed, steps, -1.0)
    best = steps.argmax(axis=0)
    cols_n = np.arange(columns.size)
    g0 = steps[best, cols_n]
    strong = g0 >= np.maximum(p.min_step_levels, p.min_step_share * floor_colour.sum(axis=1))
    g_minus = np.where(best > 0, steps[np.maximum(best - 1, 0), cols_n], -1.0)
    g_plus = np.where(best < span - 1, steps[np.minimum(best + 1, span - 1), cols_n], -1.0)
    g_minus = np.maximum(g_minus, 0.0)
    g_plus = np.maximum(g_plus, 0.0)
    curvature = g_minus - 2.0 * g0 + g_plus
    with np.errstate(divide="ignore", invalid="ignore"):
        delta = np.where(curvature < 0.0, 0.5 * (g_minus - g_plus) / curvature, 0.0)
    delta = np.clip(delta, -0.5, 0.5)
    refined = j[best, cols_n] + 0.5 + delta
    foot[columns] = np.where(strong, refined, foot[columns])
    return np.asarray(np.maximum(foot, 0.0), dtype=np.float64), halo


def _shadowed_floor(
    colour: NDArray[np.float32], floor_colour: NDArray[np.float32], p: FootParams
) -> NDArray[np.bool_]:
    """(span, n): the pixels ``colour`` (span, n, 3) are the floor ``floor_colour`` (n, 3)
    in shadow: its chromaticity (the tolerance grows as the light dims: the sensor's
    noise is a larger share of a dim pixel), 60-110 % of its brightness."""
    total = colour.sum(axis=2)
    floor_total = np.maximum(floor_colour.sum(axis=1), 1.0)[np.newaxis, :]
    shares = colour / np.maximum(total, 1.0)[..., np.newaxis]
    floor_shares = floor_colour / floor_total[0][:, np.newaxis]
    chroma = np.abs(shares - floor_shares[np.newaxis]).sum(axis=2)
    tolerance = p.chroma_tolerance * np.maximum(1.0, _LIT_FLOOR_LEVELS / floor_total)
    shade = total / floor_total
    return np.asarray(
        (chroma <= tolerance) & (shade >= p.min_shade) & (shade <= p.max_shade),
        dtype=np.bool_,
    )


#: [grey levels, B + G + R] a floor this bright or brighter gets the chromaticity
#: tolerance as it is; a dimmer one proportionally more.
_LIT_FLOOR_LEVELS = 400.0
