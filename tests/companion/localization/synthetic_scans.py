"""Synthetic range scans for the localization tests: rays marched through a hand-drawn
occupancy grid from a camera on a known pose, as a perfect camera would see them.

Grids are ``[row, col]``, row 0 = lowest y, cells of ``resolution_m`` from ``origin``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from floorbot.geometry import Pose2D
from floorbot.mapping.map_file import OccupancyPlan
from floorbot.perception import VirtualScan

CAMERA_XY_M = (0.1, 0.0)  # the camera 10 cm ahead of the axle, as on the seed robot
FOV_RAD = math.radians(90.0)
MAX_RANGE_M = 2.5


def room_grid(
    walls: list[tuple[float, float, float, float]], size_m: tuple[float, float], res_m: float = 0.03
) -> NDArray[np.bool_]:
    """An occupied mask of ``size_m`` (x, y) [m] with filled rectangles (x0, y0, x1, y1)."""
    rows, cols = round(size_m[1] / res_m), round(size_m[0] / res_m)
    grid = np.zeros((rows, cols), dtype=np.bool_)
    for x0, y0, x1, y1 in walls:
        r0, r1 = math.floor(y0 / res_m), math.ceil(y1 / res_m)
        c0, c1 = math.floor(x0 / res_m), math.ceil(x1 / res_m)
        grid[max(r0, 0) : r1, max(c0, 0) : c1] = True
    return grid


def as_plan(occupied: NDArray[np.bool_], res_m: float = 0.03) -> OccupancyPlan:
    """The mask as a trinary occupancy plan at the origin."""
    from pathlib import Path

    return OccupancyPlan(
        np.where(occupied, 100, 0).astype(np.int8), res_m, 0.0, 0.0, 0.0, Path("<test>")
    )


def scan_from(
    occupied: NDArray[np.bool_],
    pose: Pose2D,
    res_m: float = 0.03,
    rays: int = 81,
    noise_m: float = 0.0,
    rng: np.random.Generator | None = None,
) -> VirtualScan:
    """What a perfect 90° camera at ``pose`` sees of the grid (ranges to the first
    occupied cell, ``MAX_RANGE_M`` where none), with optional Gaussian range noise."""
    c, s = math.cos(pose.theta_rad), math.sin(pose.theta_rad)
    ox = pose.x_m + c * CAMERA_XY_M[0] - s * CAMERA_XY_M[1]
    oy = pose.y_m + s * CAMERA_XY_M[0] + c * CAMERA_XY_M[1]
    bearings = np.linspace(-0.5 * FOV_RAD, 0.5 * FOV_RAD, rays)
    steps = np.arange(0.0, MAX_RANGE_M, 0.005)
    angles = pose.theta_rad + bearings
    xs = ox + np.cos(angles)[:, None] * steps[None, :]
    ys = oy + np.sin(angles)[:, None] * steps[None, :]
    rows = np.floor(ys / res_m).astype(np.int64)
    cols = np.floor(xs / res_m).astype(np.int64)
    inside = (rows >= 0) & (cols >= 0) & (rows < occupied.shape[0]) & (cols < occupied.shape[1])
    hit = np.ones(xs.shape, dtype=np.bool_)
    hit[inside] = occupied[rows[inside], cols[inside]]
    first = np.where(hit.any(axis=1), hit.argmax(axis=1), len(steps))
    ranges = np.where(first < len(steps), steps[np.minimum(first, len(steps) - 1)], MAX_RANGE_M)
    if noise_m > 0:
        assert rng is not None
        seen = ranges < MAX_RANGE_M
        ranges = np.where(seen, ranges + rng.normal(0.0, noise_m, ranges.shape), ranges)
    return VirtualScan(
        CAMERA_XY_M, bearings, ranges.astype(np.float64), np.ones(rays, dtype=np.bool_), MAX_RANGE_M
    )


def polygon_room(
    corners_m: list[tuple[float, float]],
    size_m: tuple[float, float],
    res_m: float = 0.03,
    wall_m: float = 0.06,
) -> NDArray[np.bool_]:
    """A closed room whose walls (``wall_m`` thick) run through ``corners_m`` [m]."""
    import cv2

    rows, cols = round(size_m[1] / res_m), round(size_m[0] / res_m)
    image = np.zeros((rows, cols), dtype=np.uint8)
    pts = np.round(np.array(corners_m) / res_m * 16).astype(np.int32)
    cv2.polylines(image, [pts], True, 1, max(1, round(wall_m / res_m)), cv2.LINE_8, shift=4)
    return image > 0


def rotate_about(
    points: list[tuple[float, float]], centre: tuple[float, float], angle_rad: float
) -> list[tuple[float, float]]:
    """Points rotated by ``angle_rad`` about ``centre`` [m]."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    cx, cy = centre
    return [(cx + c * (x - cx) - s * (y - cy), cy + s * (x - cx) + c * (y - cy)) for x, y in points]


def spin_submap(
    occupied: NDArray[np.bool_],
    pose: Pose2D,
    turn_rad: float = 2.0 * math.pi,
    odometry_spin: float = 1.0,
    res_m: float = 0.03,
) -> object:
    """A Submap of a robot turning in place at ``pose`` by ``turn_rad`` [rad] in 5° steps,
    its dead reckoning turning ``odometry_spin`` times as far."""
    from floorbot.localization.filter import MotionNoise
    from floorbot.localization.submap import Submap

    submap = Submap(MotionNoise())
    steps = max(1, round(turn_rad / math.radians(5.0)))
    for k in range(steps + 1):
        turned = turn_rad * k / steps
        seen = Pose2D(pose.x_m, pose.y_m, pose.theta_rad + turned)
        scan = scan_from(occupied, seen, res_m)
        submap.add(scan, Pose2D(0.0, 0.0, odometry_spin * turned), 0.07 * k)
    return submap
