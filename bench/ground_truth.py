"""What the perception should see in a rendered frame, for the benchmarks.

The renderer's ``floor`` mask says which pixels show the floor, including the floor seen
*under* raised furniture (a sofa on 8 cm feet, a bed on 5 cm ones, an armchair): that
floor is visible through the gap but the robot (``RobotProfile.height_m``, 12 cm) cannot
drive there. Scanned as it is, the first non-floor pixel of such a column is the
furniture's lower edge, at height z_min, whose floor projection lies h / (h − z_min) times
farther than the furniture really is (2.3× for the sofa at the camera's 14 cm): a scan of
the renderer's mask says "clear" where the robot is about to hit the sofa. The truth the
stop decisions are judged against is the *drivable* floor: floor pixels whose floor point
lies under something the robot would hit are not floor.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile
from floorbot.geometry import Pose2D
from floorbot.sim.world.raster import WorldRaster


@lru_cache(maxsize=64)
def _floor_points(camera: CameraProfile, pan_rad: float) -> NDArray[np.float64]:
    """(H, W, 2) floor point of every pixel in the robot frame [m] (NaN above the horizon)."""
    w, h = camera.intrinsics.width_px, camera.intrinsics.height_px
    cols, rows = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    points = camera.pixels_to_floor(np.column_stack([cols.ravel(), rows.ravel()]), pan_rad)
    return points.reshape(h, w, 2)


def drivable_floor(
    floor: NDArray[np.bool_],
    raster: WorldRaster,
    camera: CameraProfile,
    pose: Pose2D,
    pan_rad: float,
    robot_height_m: float,
) -> NDArray[np.bool_]:
    """The renderer's floor mask without the floor under anything a robot
    ``robot_height_m`` tall would hit (module docstring). ``camera`` is the profile the
    frame was rendered with, at the frame's size; ``pose`` the robot's (axle centre)."""
    local = _floor_points(camera, round(pan_rad, 9))
    c, s = math.cos(pose.theta_rad), math.sin(pose.theta_rad)
    x = pose.x_m + c * local[..., 0] - s * local[..., 1]
    y = pose.y_m + s * local[..., 0] + c * local[..., 1]
    seen = floor & np.isfinite(x)
    row, col = raster.world_to_cell(np.where(seen, x, 0.0), np.where(seen, y, 0.0))
    rows, cols = raster.shape
    inside = seen & (row >= 0) & (row < rows) & (col >= 0) & (col < cols)
    blocking = raster.blocking_ids(robot_height_m)
    under = np.zeros_like(floor)
    under[inside] = blocking[raster.grid[row[inside], col[inside]]]
    return floor & ~under
