"""The floor grid drawn through a camera profile: 10 cm lines on the floor (robot frame),
projected into the frame as the profile believes the camera sees them. If the profile is
right, the lines lie on the floor's own straight lines and a tape measure reads them."""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile

F64 = NDArray[np.float64]

GRID_M = 0.10
"""[m] between grid lines."""


def grid_lines(spacing_m: float = GRID_M, reach_m: float = 2.0) -> list[NDArray[np.float64]]:
    """Floor polylines (N, 2) [m], robot frame: lines of constant x (0..reach ahead) and of
    constant y (±reach), each sampled every centimetre."""
    steps = np.arange(-reach_m, reach_m + 1e-9, 0.01)
    ahead = np.arange(0.0, reach_m + 1e-9, 0.01)
    lines = []
    for x in np.arange(spacing_m, reach_m + 1e-9, spacing_m):
        lines.append(np.column_stack([np.full(len(steps), x), steps]))
    for y in np.arange(-reach_m, reach_m + 1e-9, spacing_m):
        lines.append(np.column_stack([ahead, np.full(len(ahead), y)]))
    return lines


def draw_floor_grid(
    frame_bgr: NDArray[np.uint8], profile: CameraProfile, pan_rad: float, spacing_m: float = GRID_M
) -> NDArray[np.uint8]:
    """A copy of the frame with the floor grid drawn through ``profile`` at ``pan_rad``;
    every fifth line (50 cm) brighter."""
    out = frame_bgr.copy()
    height, width = out.shape[:2]
    camera = profile.scaled(width, height)
    for line in grid_lines(spacing_m):
        pixels = camera.floor_to_pixels(line, pan_rad)
        # only what the lens really shows (the distortion polynomial folds far rays back)
        back = camera.pixels_to_floor(np.nan_to_num(pixels, nan=-1.0), pan_rad)
        good = np.isfinite(pixels).all(axis=1) & (np.linalg.norm(back - line, axis=1) < 0.005)
        good &= (pixels[:, 0] >= 0) & (pixels[:, 0] < width) & (pixels[:, 1] >= 0)
        good &= pixels[:, 1] < height
        value = line[0, 0] if line[0, 0] == line[-1, 0] else line[0, 1]  # the line's x, or y
        major = round(float(value) / spacing_m) % 5 == 0
        colour = (0, 255, 255) if major else (0, 170, 255)
        for run in _runs(good):
            points = np.round(pixels[run] * 16).astype(np.int32)
            cv2.polylines(out, [points], False, colour, 1, cv2.LINE_AA, shift=4)
    return out


def _runs(mask: NDArray[np.bool_]) -> list[slice]:
    """Slices of the consecutive True stretches of ``mask`` (two points at least)."""
    out, start = [], None
    for i, value in enumerate(mask):
        if value and start is None:
            start = i
        elif not value and start is not None:
            if i - start >= 2:
                out.append(slice(start, i))
            start = None
    if start is not None and len(mask) - start >= 2:
        out.append(slice(start, len(mask)))
    return out


def draw_squares(frame_bgr: NDArray[np.uint8], profile: CameraProfile, squares_f: list[F64],
                 floor_to_image: NDArray[np.float64]) -> NDArray[np.uint8]:  # fmt: skip
    """A copy of the frame with squares' floor corners (each (4, 2) [m] in the camera's
    floor frame) drawn through ``floor_to_image`` (F -> undistorted pixels) and the lens."""
    out = frame_bgr.copy()
    height, width = out.shape[:2]
    camera = profile.scaled(width, height)
    sx, sy = width / profile.intrinsics.width_px, height / profile.intrinsics.height_px
    for corners in squares_f:
        # each side sampled, so the lens's curve shows
        t = np.linspace(0.0, 1.0, 12)[:, None]
        ring = np.concatenate(
            [corners[i] + t * (corners[(i + 1) % 4] - corners[i]) for i in range(4)]
        )
        points = np.column_stack([ring, np.ones(len(ring))]) @ floor_to_image.T
        undistorted = points[:, :2] / points[:, 2:3] * [sx, sy]
        pixels = camera.distort(undistorted)
        cv2.polylines(out, [np.round(pixels * 16).astype(np.int32)], True, (0, 255, 0), 2,
                      cv2.LINE_AA, shift=4)  # fmt: skip
    return out
