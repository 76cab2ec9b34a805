"""Obstacle ranges from a floor mask: seed 002's ``processCameraImage`` as a virtual scan.

Per image column, scanning from the bottom row upward, the first pixel that is not floor
is the foot of the nearest obstacle in that column; the calibration maps it to the floor
(:meth:`CameraProfile.pixels_to_floor`, distortion included) and so to a range and a
bearing from the camera's optical centre. Seed 002 returns "a large distance (e.g. 250)"
when nothing is seen: here ``max_range_m`` (2.5 m).

Decisions the seeds leave open:

* "Above the robot" is every pixel of a column from the bottom row up to the row whose
  floor point lies beyond ``max_range_m`` or on/above the horizon (the column's *reach*).
  The profile holds no model of the robot's own body in the image, so a bottom row that
  is not floor (a bumper in view, or an obstacle right in front) is an obstacle at the
  bottom row's floor point: the robot stops rather than guess. With the default mount
  the bottom row sees the floor 6-15 cm ahead of the camera, in front of the chassis.
* A column whose floor reaches the end of its reach is clear: ``max_range_m``, known.
  A column that ends in the image before reaching ``max_range_m`` (a camera tilted so far
  down that the top row is nearer) is known free only up to its top row: ``known`` False.
* Unknown pixels are never free: where the first non-floor pixel is unknown, the ray is
  not ``known`` and its range is the floor point of the last floor pixel below it (where
  knowledge ends), 0 if it is the bottom row. Unknown pixels beyond the reach do not
  matter (nothing past ``max_range_m`` is reported anyway).
* An obstacle is at least ``ObstacleRules.min_rows`` rows tall in its column (default: one
  row per 60 of the image, 4 at 240 rows, 8 at 480): a tall thing rises from its foot
  into the image, while specks the segmenter leaves inside the floor (a dark knot in a
  wood plank, a grout crossing; 1-3 px after its median) are not obstacles. Seen by the
  default camera (fy = 160 px at 240 rows), n rows are about n·d / fy of height at
  distance d: 4 rows are ~1.3 cm at 0.5 m and ~6 cm at 2.5 m, so anything
  a vacuum cannot drive over is still an obstacle once it is near. A run that reaches
  the top of the image counts whatever its length. Unknown pixels need no run: one
  unknown pixel ends the known floor (unknown is never free).
* An obstacle is also at least ``ObstacleRules.min_width_m`` (1 cm) wide on the floor, where
  its foot is: in each image row, runs of obstacle pixels narrower than 1 cm at that
  row's floor scale are not obstacles (a horizontal opening by the row's width in
  pixels; rows far enough for 1 cm to be under a pixel keep everything). Grout lines and
  plank seams seen up close are a few pixels wide, which near the robot is a few
  millimetres: in the apartment this halved the phantom stops on tiles
  (``bench/perception_path.py``). A chair leg (2 cm) stays an obstacle at any range, a
  cable of 5 mm does not stop the robot. The floor scale is the coarsest of the row
  (the image's sides, with barrel distortion): the width is never over-estimated. Runs
  cut by the image's side edges count as wide (the obstacle may go on outside).
* Column step: rays are per ``column_step_px`` columns, but every column is scanned and
  each ray reports the nearest of its columns (an unknown one wins a tie), so an obstacle
  narrower than the step (a chair leg) is never lost between rays.
* Bearing: an image column is not a line of constant bearing on the floor (the camera is
  tilted); each ray reports the bearing of the point it reports (the obstacle's foot, the
  end of the known floor, or the far end of its reach when clear). Rays are ordered from
  the right of the image to the left: increasing bearing, like the oracle's.

The pixel -> floor table depends only on the profile, the image size, the pan and the
range limit; it is computed once per combination (a small cache), so a scan costs a few
array passes over the mask.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile
from floorbot.geometry import wrap_angles
from floorbot.perception import VirtualScan
from floorbot.vision.feet import refine_feet
from floorbot.vision.frame import FloorMask

#: [m] seed 002's "large distance (e.g. 250)" [cm] when no obstacle is seen.
MAX_RANGE_M = 2.5
#: Rows of the image per row of the minimum obstacle height (module docstring).
OBSTACLE_ROWS_PER_IMAGE = 60
#: [m] the narrowest obstacle on the floor (module docstring).
MIN_OBSTACLE_WIDTH_M = 0.01
#: [px] columns per ray: 160 rays at 640 px, 80 at 320 px (about 0.6°/1.1° apart at the
#: default 90° field of view); every column is still scanned (module docstring).
COLUMN_STEP_PX = 4


@dataclass(frozen=True)
class ObstacleRules:
    """What counts as an obstacle in a mask (module docstring).

    Attributes:
        min_rows: [px] rows an obstacle spans in its column at least (≥ 1); None:
            max(2, H / :data:`OBSTACLE_ROWS_PER_IMAGE`).
        min_width_m: [m] the narrowest obstacle on the floor (≥ 0; 0: any width).
    """

    min_rows: int | None = None
    min_width_m: float = MIN_OBSTACLE_WIDTH_M

    def __post_init__(self) -> None:
        if self.min_rows is not None and self.min_rows < 1:
            raise ValueError(f"min_rows must be ≥ 1 or None, found {self.min_rows}")
        if not self.min_width_m >= 0.0:
            raise ValueError(f"min_width_m must be ≥ 0, found {self.min_width_m}")

    def rows_for(self, height_px: int) -> int:
        """min_rows for an image ``height_px`` rows high."""
        if self.min_rows is not None:
            return self.min_rows
        return max(2, round(height_px / OBSTACLE_ROWS_PER_IMAGE))


#: The rules for region masks (the moments segmenter): specks and streaks inside the
#: floor are not obstacles.
REGION_RULES = ObstacleRules()
#: The rules for boundary masks (the edges segmenter, seed 000): an obstacle is marked by
#: its outline, 2-4 px thick with floor on both sides, so any non-floor pixel counts.
OUTLINE_RULES = ObstacleRules(min_rows=1, min_width_m=0.0)


@dataclass(frozen=True)
class ScanGeometry:
    """Per-pixel geometry of one (profile, image size, pan, range limit), rows flipped:
    index ``[k, col]`` with k = 0 the bottom image row.

    Attributes:
        range_m: horizontal distance from the optical centre to the pixel's floor point
            [m]; NaN above the horizon.
        bearing_rad: bearing of that floor point from the optical centre, robot frame.
        reach: (W,) rows from the bottom whose floor point is within the range limit
            (the rows scanned).
        in_reach: ``k < reach[col]``.
        sees_limit: (W,) the column's floor continues beyond the limit (or to the
            horizon) inside the image, so a column free up to its reach is clear.
        clear_bearing_rad: (W,) bearing reported for a clear column.
        origin_xy_m: the optical centre in the robot frame [m].
        row_scale_m_per_px: (H,) the coarsest floor distance between neighbouring pixels
            of each row [m/px]; inf for rows with no floor point (above the horizon).
    """

    range_m: NDArray[np.float64]
    bearing_rad: NDArray[np.float64]
    reach: NDArray[np.intp]
    in_reach: NDArray[np.bool_]
    sees_limit: NDArray[np.bool_]
    clear_bearing_rad: NDArray[np.float64]
    origin_xy_m: tuple[float, float]
    row_scale_m_per_px: NDArray[np.float64]

    def range_at(self, rows: NDArray[np.float64]) -> NDArray[np.float64]:
        """(W,) range [m] of each column at a fractional row ``rows[col]`` counted from the
        bottom (0 = the bottom row's centre), linear between pixel centres."""
        return _at(self.range_m, rows)

    def bearing_at(self, rows: NDArray[np.float64]) -> NDArray[np.float64]:
        """(W,) bearing [rad] of each column at a fractional row (as :meth:`range_at`)."""
        return _at(self.bearing_rad, rows)


def _at(table: NDArray[np.float64], rows: NDArray[np.float64]) -> NDArray[np.float64]:
    """``table[rows[col], col]`` linear between whole rows (clamped to the table)."""
    h, w = table.shape
    r = np.clip(rows, 0.0, h - 1.0)
    lo = np.minimum(np.floor(r).astype(np.intp), h - 2) if h > 1 else np.zeros(w, np.intp)
    f = r - lo
    cols = np.arange(w)
    below = table[lo, cols]
    if h == 1:
        return np.asarray(below, dtype=np.float64)
    return np.asarray(below + f * (table[lo + 1, cols] - below), dtype=np.float64)


def scan_geometry(camera: CameraProfile, pan_rad: float, max_range_m: float) -> ScanGeometry:
    """The pixel geometry of ``camera`` at its own image size, pan ``pan_rad`` [rad] and
    range limit ``max_range_m`` [m] (see :class:`ScanGeometry`; cached).

    The servo turns the whole camera about the vertical pan axis, so every pixel's ray
    and its floor point turn with it: ranges from the optical centre, the reach and the
    floor scale do not depend on the pan, bearings grow by it. The lens is undistorted
    once per profile (at pan 0), any pan then costs an addition.
    """
    return _geometry(camera, float(pan_rad), float(max_range_m))


@lru_cache(maxsize=16)
def _geometry(camera: CameraProfile, pan_rad: float, max_range_m: float) -> ScanGeometry:
    base = _geometry_at_zero_pan(camera, max_range_m)
    if pan_rad == 0.0:
        return base
    _, centre = camera.pose_in_robot(pan_rad)
    bearing = wrap_angles(base.bearing_rad + pan_rad)
    clear = wrap_angles(base.clear_bearing_rad + pan_rad)
    for array in (bearing, clear):
        array.setflags(write=False)
    return dataclasses.replace(
        base,
        bearing_rad=bearing,
        clear_bearing_rad=clear,
        origin_xy_m=(float(centre[0]), float(centre[1])),
    )


@lru_cache(maxsize=8)
def _geometry_at_zero_pan(camera: CameraProfile, max_range_m: float) -> ScanGeometry:
    w, h = camera.intrinsics.width_px, camera.intrinsics.height_px
    cols, rows = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h - 1, -1, -1.0))
    pixels = np.column_stack([cols.ravel(), rows.ravel()])  # (u, v), bottom row first
    floor = camera.pixels_to_floor(pixels, 0.0)
    rotation, centre = camera.pose_in_robot(0.0)
    ox, oy = float(centre[0]), float(centre[1])
    dx = (floor[:, 0] - ox).reshape(h, w)
    dy = (floor[:, 1] - oy).reshape(h, w)
    range_m = np.hypot(dx, dy)  # NaN propagates above the horizon
    # Bearing of each pixel's ray, defined above the horizon too: the floor point lies
    # along the ray's horizontal direction, so this is also the floor point's bearing.
    rays = rotation @ np.linalg.solve(
        camera.intrinsics.K,
        np.column_stack([camera.undistort(pixels), np.ones(len(pixels))]).T,
    )
    bearing_rad = np.arctan2(rays[1], rays[0]).reshape(h, w)
    beyond = ~(range_m <= max_range_m)  # NaN (horizon) counts as beyond
    beyond_any = beyond.any(axis=0)
    reach = np.where(beyond_any, beyond.argmax(axis=0), h).astype(np.intp)
    in_reach = np.arange(h)[:, np.newaxis] < reach[np.newaxis, :]
    last = np.maximum(reach - 1, 0)
    clear_bearing = bearing_rad[last, np.arange(w)]
    sees_limit = beyond_any & (reach > 0)
    # floor distance between a pixel's left and right neighbours, halved
    fx, fy = floor[:, 0].reshape(h, w), floor[:, 1].reshape(h, w)
    across = np.hypot(fx[:, 2:] - fx[:, :-2], fy[:, 2:] - fy[:, :-2]) / 2.0
    with np.errstate(invalid="ignore"):
        row_scale = np.where(np.isfinite(across).all(axis=1), across.max(axis=1), np.inf)
    for array in (range_m, bearing_rad, reach, in_reach, sees_limit, clear_bearing, row_scale):
        array.setflags(write=False)  # shared by every scan through the cache
    return ScanGeometry(
        range_m=range_m,
        bearing_rad=bearing_rad,
        reach=reach,
        in_reach=in_reach,
        sees_limit=sees_limit,
        clear_bearing_rad=clear_bearing,
        origin_xy_m=(ox, oy),
        row_scale_m_per_px=row_scale,
    )


def virtual_scan(
    mask: FloorMask,
    camera: CameraProfile,
    pan_rad: float,
    max_range_m: float = MAX_RANGE_M,
    column_step_px: int = COLUMN_STEP_PX,
    rules: ObstacleRules = REGION_RULES,
    frame_bgr: NDArray[np.uint8] | None = None,
) -> VirtualScan:
    """The virtual scan of one floor mask (module docstring for the rules).

    Args:
        mask: the segmenter's result, ``[row, col]`` with row 0 at the top.
        camera: the calibration profile; scaled to the mask's size when it differs.
        pan_rad: the camera's pan when the frame was taken [rad, + = left], e.g.
            ``camera.servo.pan_rad(robot.servo_deg)``.
        max_range_m: [m] the range reported when a ray sees no obstacle.
        column_step_px: [px] image columns per ray (≥ 1).
        rules: what counts as an obstacle (:class:`ObstacleRules`).
        frame_bgr: the frame the mask was segmented from (H×W×3 uint8), or None: with it,
            each obstacle's foot is refined to the image's step between the floor and the
            obstacle (:func:`floorbot.vision.feet.refine_feet`: through the floor's contact
            shadow, to a fraction of a pixel); without it the foot is the boundary between
            the last floor pixel and the first obstacle pixel.

    Returns:
        VirtualScan from the camera's optical centre (robot frame), one ray per
        ``column_step_px`` columns (the last ray may cover fewer), bearings increasing
        (image right to left).
    """
    if column_step_px < 1:
        raise ValueError(f"column_step_px must be ≥ 1, found {column_step_px}")
    if not max_range_m > 0:
        raise ValueError(f"max_range_m must be > 0, found {max_range_m}")
    h, w = mask.floor.shape
    if (camera.intrinsics.width_px, camera.intrinsics.height_px) != (w, h):
        camera = camera.scaled(w, h)
    t = scan_geometry(camera, pan_rad, max_range_m)
    cols = np.arange(w)

    if mask.status == "unknown":
        ranges = np.zeros(w)
        known = np.zeros(w, dtype=np.bool_)
        bearings = t.clear_bearing_rad
    else:
        blocked, unknown = blocked_pixels(mask, t, rules)
        first = blocked.argmax(axis=0)  # 0 where a column is not blocked at all
        hit = blocked[first, cols]
        unknown_hit = hit & unknown[first, cols]
        # an obstacle at its foot: the boundary below its first pixel, or the image's step
        # there; unknown where the floor below it ends (the bottom row: that row's floor
        # point, nearer than which no ray ever sees)
        foot = np.where(unknown_hit, np.maximum(first - 1, 0), np.maximum(first - 0.5, 0.0))
        if frame_bgr is not None:
            first, hit, unknown_hit, foot = _refined(frame_bgr, mask, t, blocked, unknown,
                                                     first, hit, unknown_hit, foot)  # fmt: skip
        hit_range = t.range_at(foot)
        # free up to the reach: clear if the floor goes on beyond it, else known free only
        # up to the top of the image (0 when no row is within range)
        top = np.maximum(t.reach - 1, 0)
        free_range = np.where(t.reach > 0, t.range_m[top, cols], 0.0)
        free_range = np.where(t.sees_limit, max_range_m, free_range)
        ranges = np.where(hit, hit_range, free_range)
        known = np.where(hit, ~unknown_hit, t.sees_limit)
        bearings = np.where(hit, t.bearing_at(foot), t.clear_bearing_rad)

    ranges = np.minimum(ranges, max_range_m)
    return _binned(ranges, known, bearings, column_step_px, t.origin_xy_m, max_range_m)


def _refined(
    frame_bgr: NDArray[np.uint8],
    mask: FloorMask,
    t: ScanGeometry,
    blocked: NDArray[np.bool_],
    unknown: NDArray[np.bool_],
    first: NDArray[np.intp],
    hit: NDArray[np.bool_],
    unknown_hit: NDArray[np.bool_],
    foot: NDArray[np.float64],
) -> tuple[NDArray[np.intp], NDArray[np.bool_], NDArray[np.bool_], NDArray[np.float64]]:
    """(first, hit, unknown_hit, foot) with the feet refined (:func:`refine_feet`); a
    column whose first obstacle is a shadow's halo goes on to its next obstacle (twice at
    most)."""
    h, w = blocked.shape
    cols = np.arange(w)
    obstacle = ~mask.floor[::-1] & ~unknown
    rows = np.arange(h)[:, np.newaxis]
    for _ in range(3):
        ends = (rows > first[np.newaxis, :]) & ~obstacle
        run_top = np.where(ends.any(axis=0), ends.argmax(axis=0), h)
        known_hit = hit & ~unknown_hit
        refined, halo = refine_feet(frame_bgr, first, known_hit, t.range_m, run_top)
        foot = np.where(known_hit, refined, foot)
        if not halo.any():
            break
        blocked = blocked & ~(halo[np.newaxis, :] & (rows < run_top[np.newaxis, :]))
        first = np.where(halo, blocked.argmax(axis=0), first)
        hit = np.where(halo, blocked[first, cols], hit)
        unknown_hit = hit & unknown[first, cols]
        again = np.where(unknown_hit, np.maximum(first - 1, 0), np.maximum(first - 0.5, 0.0))
        foot = np.where(halo, again, foot)
    return first, hit, unknown_hit, foot


def blocked_pixels(
    mask: FloorMask, geometry: ScanGeometry, rules: ObstacleRules = REGION_RULES
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """(blocked, unknown), both bottom row first (``[k, col]``, k = 0 the bottom row):
    ``blocked`` where an obstacle's foot is by ``rules`` (module docstring) or a pixel is
    unknown, within the column's reach; ``unknown`` the mask's unknown pixels. For an
    "ok" mask."""
    h = mask.floor.shape[0]
    unknown = mask.unknown[::-1]
    obstacle = ~mask.floor[::-1] & ~unknown
    _drop_narrow_runs(obstacle, geometry.row_scale_m_per_px, rules.min_width_m)
    blocked = _obstacle_feet(obstacle, rules.rows_for(h))
    blocked |= unknown
    blocked &= geometry.in_reach
    return blocked, unknown


def _drop_narrow_runs(
    obstacle: NDArray[np.bool_], row_scale_m_per_px: NDArray[np.float64], width_m: float
) -> None:
    """Clear, in place, the runs of ``obstacle`` (bottom row first) narrower than
    ``width_m`` at their row's floor scale: a horizontal opening per band of rows that
    need the same width in pixels (the width shrinks going up, so bands are few),
    rounded up to an odd number of pixels."""
    if width_m <= 0.0:
        return
    with np.errstate(divide="ignore"):
        needed = np.ceil(width_m / row_scale_m_per_px)  # inf scale -> 0
    n_px = np.where(np.isfinite(needed), needed, 1).astype(np.intp)
    view = obstacle.view(np.uint8)
    edges = np.flatnonzero(np.diff(n_px)) + 1
    for start, stop in zip(np.r_[0, edges], np.r_[edges, len(n_px)], strict=True):
        size = int(n_px[start]) | 1  # odd: OpenCV's opening shifts even kernels by a pixel
        if size > 1 and view[start:stop].any():
            kernel = np.ones((1, size), dtype=np.uint8)
            view[start:stop] = cv2.morphologyEx(view[start:stop], cv2.MORPH_OPEN, kernel)


def _obstacle_feet(obstacle: NDArray[np.bool_], rows: int) -> NDArray[np.bool_]:
    """The pixels of ``obstacle`` (bottom row first) where a run of at least ``rows``
    obstacle pixels starts going up its column, or one that reaches the image's top."""
    feet = obstacle.copy()
    for k in range(1, min(rows, feet.shape[0])):
        feet[:-k] &= obstacle[k:]
    return feet


def _binned(
    ranges: NDArray[np.float64],
    known: NDArray[np.bool_],
    bearings: NDArray[np.float64],
    step: int,
    origin_xy_m: tuple[float, float],
    max_range_m: float,
) -> VirtualScan:
    """One ray per ``step`` columns: the nearest column of each bin, unknown on a tie;
    bins in reverse column order (increasing bearing)."""
    w = len(ranges)
    n = math.ceil(w / step)
    pad = n * step - w
    # padding columns never win: infinitely far and known
    r = np.concatenate([ranges, np.full(pad, np.inf)]).reshape(n, step)
    k = np.concatenate([known, np.ones(pad, dtype=np.bool_)]).reshape(n, step)
    nearest = r.min(axis=1, keepdims=True)
    candidate = r == nearest
    unknown_candidate = candidate & ~k
    pick = np.where(
        unknown_candidate.any(axis=1), unknown_candidate.argmax(axis=1), candidate.argmax(axis=1)
    )
    rows = np.arange(n)
    index = (rows * step + pick)[::-1]
    return VirtualScan(
        origin_xy_m=origin_xy_m,
        bearings_rad=np.array(bearings[index], dtype=np.float64),
        ranges_m=np.array(ranges[index], dtype=np.float64),
        known=np.array(known[index], dtype=np.bool_),
        max_range_m=max_range_m,
    )
