"""Floor masks rendered exactly from the camera model, for the scan tests.

A floor line (a wall's foot, a box's edge) is projected with
:meth:`CameraProfile.floor_to_pixels` (the forward model: exact, no iteration), and its
image row is interpolated at every pixel column's centre (u = column index). Obstacles are
tall: they hide everything behind them, so a column is obstacle from the foot's row up.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile
from floorbot.vision import FloorMask

F64 = NDArray[np.float64]

#: [m] spacing of the points sampled along a floor line (≪ one pixel's footprint).
SAMPLE_M = 0.0005


def segment_points(a: tuple[float, float], b: tuple[float, float]) -> F64:
    """Points every SAMPLE_M along the floor segment a -> b (robot frame) [m]."""
    n = max(2, int(np.hypot(b[0] - a[0], b[1] - a[1]) / SAMPLE_M) + 1)
    t = np.linspace(0.0, 1.0, n)[:, np.newaxis]
    return np.asarray((1 - t) * np.asarray(a) + t * np.asarray(b), dtype=np.float64)


def image_rows(camera: CameraProfile, pan_rad: float, points_xy: F64, width: int) -> F64:
    """(W,) image row [px] of the floor polyline at each column centre; NaN where the
    polyline's image does not cover the column."""
    px = camera.floor_to_pixels(points_xy, pan_rad)
    px = px[np.isfinite(px[:, 0])]
    if len(px) < 2:
        return np.full(width, np.nan)
    order = np.argsort(px[:, 0])
    cols = np.arange(width, dtype=np.float64)
    rows = np.interp(cols, px[order, 0], px[order, 1], left=np.nan, right=np.nan)
    return np.asarray(rows, dtype=np.float64)


def lowest_rows(camera: CameraProfile, pan_rad: float, lines: list[F64], width: int) -> F64:
    """(W,) the lowest image row (largest v) of any of ``lines`` per column, NaN if none."""
    rows = np.full(width, np.nan)
    for line in lines:
        rows = np.fmax(rows, image_rows(camera, pan_rad, line, width))
    return rows


def box_outline(centre: tuple[float, float], size_m: float) -> list[F64]:
    """The four edges of a square footprint (robot frame) [m]."""
    cx, cy, s = centre[0], centre[1], 0.5 * size_m
    corners = [(cx - s, cy - s), (cx + s, cy - s), (cx + s, cy + s), (cx - s, cy + s)]
    return [segment_points(corners[i], corners[(i + 1) % 4]) for i in range(4)]


def render_mask(
    camera: CameraProfile,
    shape: tuple[int, int],
    pan_rad: float = 0.0,
    obstacles: list[F64] | None = None,
    unknown_from: list[F64] | None = None,
) -> FloorMask:
    """A mask of ``shape`` (H, W): floor, with tall obstacles whose feet are the floor
    polylines ``obstacles``, and unknown from the polylines ``unknown_from`` up (where not
    obstacle). A pixel is at or above a line when its row ≤ the line's row in its column.
    ``camera`` must already be at the mask's size."""
    h, w = shape
    rows = np.arange(h, dtype=np.float64)[:, np.newaxis]
    with np.errstate(invalid="ignore"):
        obstacle = rows <= lowest_rows(camera, pan_rad, obstacles or [], w)[np.newaxis, :]
        unknown = rows <= lowest_rows(camera, pan_rad, unknown_from or [], w)[np.newaxis, :]
    unknown &= ~obstacle
    return FloorMask(floor=~(obstacle | unknown), unknown=unknown, status="ok")


def foot_xy(origin: tuple[float, float], ranges: F64, bearings: F64) -> F64:
    """(N, 2) the floor points a scan reports (robot frame) [m]."""
    return np.column_stack(
        [origin[0] + ranges * np.cos(bearings), origin[1] + ranges * np.sin(bearings)]
    )


def row_footprint_m(camera: CameraProfile, pan_rad: float, cols: F64, rows: F64) -> F64:
    """[m] distance on the floor between pixel (col, row) and the pixel below it: the
    quantisation of a foot found at that pixel."""
    here = camera.pixels_to_floor(np.column_stack([cols, rows]), pan_rad)
    below = camera.pixels_to_floor(np.column_stack([cols, rows + 1.0]), pan_rad)
    return np.asarray(np.linalg.norm(here - below, axis=1), dtype=np.float64)


def paint_frame(
    mask: FloorMask,
    rng: np.random.Generator,
    floor_bgr: tuple[float, float, float] = (150.0, 165.0, 185.0),
    obstacle_bgr: tuple[float, float, float] = (60.0, 95.0, 140.0),
    noise: float = 3.0,
) -> NDArray[np.uint8]:
    """A camera frame of the mask's scene: plain floor colour, plain obstacle colour,
    Gaussian sensor noise of σ = ``noise`` levels (unknown pixels are painted as floor)."""
    h, w = mask.floor.shape
    image = np.empty((h, w, 3), dtype=np.float64)
    image[:] = np.asarray(floor_bgr)
    image[mask.obstacle] = np.asarray(obstacle_bgr)
    image += rng.normal(0.0, noise, image.shape)
    return np.clip(np.rint(image), 0, 255).astype(np.uint8)
