"""Obstacles that persist: a foot where the floor was seen free a moment ago waits a frame.

Issue 11: "an obstacle must persist at the same floor position over consecutive frames
before it stops the robot". What flickers in one frame — the segmenter's call on a
plank of another tone at the edge of the image, a shading edge that the pan moves, a
patch of tile at the vignetted corner — is gone in the next; a real obstacle is where it
was, and seen from afar long before it matters.

The rule, per image column, for the first obstacle foot nearer than ``max_range_m`` (the
scan's rules, :func:`floorbot.vision.scan.blocked_pixels`): its floor point is carried
into the previous frame (the believed pose change, the calibration's projection with its
lens distortion). When every pixel of the previous frame within ``tolerance_m`` (on the
floor) of it was *floor* there, nothing stood at that place a moment ago: the run of
obstacle pixels from the foot up is not an obstacle in this frame (the column's scan
goes on to what lies beyond). Anything else keeps it: the previous frame saw an
obstacle or unknown there, the place was out of its view, or hidden behind something
nearer (not floor), or the previous frame was unusable.

So a foot is held back for one frame at most — the next frame's previous frame saw it —
and only where the floor was seen free; in the session that is 67 ms at 15 frames/s, in
which a robot at 0.2 m/s moves 1.3 cm. Without a believed pose the check is skipped.

Pure compute; image ``[row, col]``, row 0 at the top unless said "bottom-first".
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile
from floorbot.geometry import Pose2D, relative
from floorbot.vision.frame import FloorMask, ParamsError
from floorbot.vision.scan import (
    MAX_RANGE_M,
    REGION_RULES,
    ObstacleRules,
    blocked_pixels,
    scan_geometry,
)


@dataclass(frozen=True)
class PersistenceParams:
    """Attributes (module docstring):
    max_range_m: [m] feet nearer than this are checked (where the stop decisions are
        made; farther ones have frames to spare).
    tolerance_m: [m] the neighbourhood on the floor (in the previous frame) that must have
        been floor all round for a foot to wait.
    """

    max_range_m: float = 0.6
    tolerance_m: float = 0.03

    def __post_init__(self) -> None:
        if not (self.max_range_m > 0.0 and self.tolerance_m > 0.0):
            raise ParamsError(
                "max_range_m, tolerance_m: expected values > 0, found "
                f"{self.max_range_m}, {self.tolerance_m}"
            )


@dataclass(frozen=True)
class Seen:
    """A frame's final floor mask with where it was taken: what the next frame checks its
    feet against."""

    mask: FloorMask
    pose: Pose2D
    pan_rad: float


def hold_new_feet(
    mask: FloorMask,
    pose: Pose2D,
    pan_rad: float,
    previous: Seen,
    camera: CameraProfile,
    rules: ObstacleRules = REGION_RULES,
    params: PersistenceParams | None = None,
    max_range_m: float = MAX_RANGE_M,
) -> FloorMask:
    """``mask`` without the obstacle runs whose foot lies where ``previous`` saw only floor
    (module docstring). ``camera`` is the calibration profile (scaled to the mask's size
    here); ``rules`` and ``max_range_m`` those of the scan that will read the mask."""
    p = params or PersistenceParams()
    if mask.status != "ok" or previous.mask.status != "ok":
        return mask
    h, w = mask.floor.shape
    if previous.mask.floor.shape != (h, w):
        return mask
    if (camera.intrinsics.width_px, camera.intrinsics.height_px) != (w, h):
        camera = camera.scaled(w, h)
    g = scan_geometry(camera, pan_rad, max_range_m)
    blocked, unknown = blocked_pixels(mask, g, rules)
    cols = np.arange(w)
    first = blocked.argmax(axis=0)
    foot_m = g.range_m[first, cols]
    with np.errstate(invalid="ignore"):
        near = foot_m <= p.max_range_m
    check = blocked[first, cols] & ~unknown[first, cols] & near
    if not check.any():
        return mask
    c = np.flatnonzero(check)
    ox, oy = g.origin_xy_m
    bearing = g.bearing_rad[first[c], c]
    foot_xy = np.column_stack([ox + foot_m[c] * np.cos(bearing), oy + foot_m[c] * np.sin(bearing)])
    motion = relative(previous.pose, pose)  # now's robot frame in the previous one's
    cm, sm = math.cos(motion.theta_rad), math.sin(motion.theta_rad)
    there = foot_xy @ np.array([[cm, sm], [-sm, cm]]) + np.array([motion.x_m, motion.y_m])
    free = _free_around(previous, camera, there, p.tolerance_m)
    if not free.any():
        return mask
    # the run of obstacle pixels from each held foot up (bottom-first)
    obstacle = (~mask.floor & ~mask.unknown)[::-1]
    rows = np.arange(h)[:, np.newaxis]
    held = c[free]
    k = first[held]
    above = rows >= k[np.newaxis, :]
    ends = above & ~obstacle[:, held]
    top = np.where(ends.any(axis=0), ends.argmax(axis=0), h)
    run = above & (rows < top[np.newaxis, :])
    cleared = np.zeros((h, w), dtype=np.bool_)
    cleared[:, held] = run
    return dataclasses.replace(mask, floor=mask.floor | cleared[::-1])


def _free_around(
    previous: Seen, camera: CameraProfile, points_xy_m: NDArray[np.float64], tolerance_m: float
) -> NDArray[np.bool_]:
    """(N,): the previous frame saw only floor within ``tolerance_m`` of each floor point
    (robot frame of the previous pose [m]); False where a point or its neighbourhood is
    out of that frame's view."""
    n = len(points_xy_m)
    angles = np.linspace(0.0, 2.0 * math.pi, 8, endpoint=False)
    ring = np.vstack([[0.0, 0.0], np.column_stack([np.cos(angles), np.sin(angles)])])
    around = points_xy_m[:, np.newaxis, :] + tolerance_m * ring[np.newaxis, :, :]
    pixels = camera.floor_to_pixels(around.reshape(-1, 2), previous.pan_rad).reshape(n, -1, 2)
    h, w = previous.mask.floor.shape
    with np.errstate(invalid="ignore"):
        inside = (pixels[..., 0] >= 0) & (pixels[..., 0] <= w - 1)
        inside &= (pixels[..., 1] >= 0) & (pixels[..., 1] <= h - 1)
    in_view = inside.all(axis=1)
    free = np.zeros(n, dtype=np.bool_)
    if not in_view.any():
        return free
    # every pixel of the neighbourhood's bounding box in the previous frame was floor
    floor = previous.mask.floor.view(np.uint8)
    integral = cv2.integral(floor)
    box = pixels[in_view]
    u0 = np.floor(box[..., 0].min(axis=1)).astype(np.intp)
    u1 = np.ceil(box[..., 0].max(axis=1)).astype(np.intp)
    v0 = np.floor(box[..., 1].min(axis=1)).astype(np.intp)
    v1 = np.ceil(box[..., 1].max(axis=1)).astype(np.intp)
    area = (u1 - u0 + 1) * (v1 - v0 + 1)
    total = (
        integral[v1 + 1, u1 + 1] - integral[v0, u1 + 1] - integral[v1 + 1, u0] + integral[v0, u0]
    )
    free[in_view] = total == area
    return free
