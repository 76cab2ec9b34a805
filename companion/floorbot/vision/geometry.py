"""What the calibration says about where the floor can be in the image.

The profile knows the floor plane: every pixel either sees the floor at a point
(:meth:`CameraProfile.pixels_to_floor`) or looks at or above the horizon. Seed 002's
segmenter does not know this; the fused segmenter (:mod:`floorbot.vision.fused`) uses it:

* no floor above the horizon (nor beyond ``far_m``, where one image row spans metres of
  floor and the "floor" is a wall's reflection or the ceiling's light more often than not);
* (without a calibration this step is skipped).

Image ``[row, col]``, row 0 at the top; computed once per (profile, image size, pan).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile

#: [m] floor farther than this is not trusted as floor (module docstring).
FAR_FLOOR_M = 8.0


@dataclass(frozen=True)
class FloorGeometry:
    """Where the floor can be, per image column.

    Attributes:
        top_row: (W,) the first image row (from the top) whose pixel sees the floor within
            ``far_m`` of the camera; rows above it cannot be floor. H where no pixel of the
            column sees the floor.
        far_m: [m] the range limit used.
    """

    top_row: NDArray[np.intp]
    far_m: float

    def below_horizon(self, shape: tuple[int, int]) -> NDArray[np.bool_]:
        """H×W bool: True where the pixel can be floor."""
        h, w = shape
        if self.top_row.shape != (w,):
            raise ValueError(f"FloorGeometry for {self.top_row.size} columns, image {shape}")
        return np.arange(h)[:, np.newaxis] >= self.top_row[np.newaxis, :]


def floor_geometry(
    camera: CameraProfile, width_px: int, height_px: int, pan_rad: float, far_m: float = FAR_FLOOR_M
) -> FloorGeometry:
    """The :class:`FloorGeometry` of ``camera`` scaled to ``width_px`` × ``height_px`` at
    pan ``pan_rad`` [rad, + = left] (cached). The servo turns the whole camera about the
    vertical pan axis, so the distance of each pixel's floor point from the optical
    centre, and with it the horizon, does not depend on the pan: it is computed once, at
    pan 0 (``pan_rad`` is accepted for the callers' clarity)."""
    del pan_rad
    return _floor_geometry(camera, width_px, height_px, far_m)


@lru_cache(maxsize=16)
def _floor_geometry(
    camera: CameraProfile, width_px: int, height_px: int, far_m: float
) -> FloorGeometry:
    pan_rad = 0.0
    if (camera.intrinsics.width_px, camera.intrinsics.height_px) != (width_px, height_px):
        camera = camera.scaled(width_px, height_px)
    cols, rows = np.meshgrid(
        np.arange(width_px, dtype=np.float64), np.arange(height_px, dtype=np.float64)
    )
    floor = camera.pixels_to_floor(np.column_stack([cols.ravel(), rows.ravel()]), pan_rad)
    _, centre = camera.pose_in_robot(pan_rad)
    distance = np.hypot(floor[:, 0] - centre[0], floor[:, 1] - centre[1]).reshape(
        height_px, width_px
    )
    seen = distance <= far_m  # NaN (at or above the horizon) is False
    # the floor's image is below the horizon: the first row that sees it, per column
    top = np.where(seen.any(axis=0), seen.argmax(axis=0), height_px).astype(np.intp)
    top.setflags(write=False)
    return FloorGeometry(top_row=top, far_m=far_m)
