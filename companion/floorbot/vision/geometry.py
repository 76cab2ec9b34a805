"""What the calibration says about where the floor can be in the image.

The profile knows the floor plane: every pixel either sees the floor at a point
(:meth:`CameraProfile.pixels_to_floor`) or looks at or above the horizon. Seed 002's
segmenter does not know this; the fused segmenter (:mod:`floorbot.vision.fused`) uses it:

* no floor above the horizon (nor beyond ``far_m``, where one image row spans metres of
  floor and the "floor" is a wall's reflection or the ceiling's light more often than not);
* a column whose "floor" goes on, unbroken from the image's bottom, well above the
  horizon (:func:`unknown_where_floor_rises`) shows something standing that has the
  floor's colour, not floor: a wall or a cupboard's door the robot's nose is against
  fills the whole view with one colour, which every colour model takes for the floor
  the reference strip shows (apartment, fused segmenter, 600 s: the robot pressed its
  nose to a wall 160 times, its camera seeing "clear floor"). Those columns are unknown:
  the robot does not drive into them, and the map takes nothing from them;
* (without a calibration these steps are skipped).

Image ``[row, col]``, row 0 at the top; computed once per (profile, image size, pan).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import maximum_filter1d

from floorbot.calibration.camera import CameraProfile
from floorbot.vision.frame import FloorMask

#: [share of the image height] a column's floor reaching this far above the horizon rises.
RISE_SHARE = 0.1
#: [share] of a column's pixels, from the bottom to that height, that must be floor.
RISE_FLOOR_SHARE = 0.9
#: [share] of the columns that must rise for a view judged without a learnt floor.
WHOLE_VIEW_SHARE = 0.8

#: [m] floor farther than this is not trusted as floor (module docstring).
FAR_FLOOR_M = 8.0

#: [grey levels / px] a column whose strongest gradient (the image blurred by
#: :data:`PLAIN_BLUR_PX`, Sobel over 8) stays below this, within :data:`PLAIN_SPREAD_PX`
#: columns either side, shows nothing but one plain surface (:func:`plain_columns`).
#: Apartment frames rendered again at the true poses of two recorded 900 s cleans (seeds
#: 0 and 1, before this rule; ``bench/false_floor.py``): with the lens against a face,
#: 45.8 % of the columns (over half of them in 35 % of those frames); looking into the
#: room, 0.3 % (in no frame over half).
PLAIN_GRADIENT_LEVELS = 1.0
#: [px] the blur's sigma (the sensor's noise is not structure).
PLAIN_BLUR_PX = 1.5
#: [px] columns either side an edge counts for (an edge is a line a few pixels wide).
PLAIN_SPREAD_PX = 4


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


def rising_columns(floor: NDArray[np.bool_], geometry: FloorGeometry) -> NDArray[np.bool_]:
    """(W,) bool: the columns of the H×W ``floor`` whose floor goes on above the horizon
    (the module docstring): at least :data:`RISE_FLOOR_SHARE` of the pixels are floor
    both from the bottom row to the horizon and in the band from the horizon up to
    :data:`RISE_SHARE` of the image height above it. Columns whose horizon lies that
    near the image's top (or with no floor in view) never rise."""
    h, w = floor.shape
    if geometry.top_row.shape != (w,):
        raise ValueError(f"FloorGeometry for {geometry.top_row.size} columns, image {floor.shape}")
    band = max(1, round(RISE_SHARE * h))
    top = geometry.top_row
    target = top - band
    valid = (target >= 0) & (top < h)
    # floor pixels from each row down to the bottom, per column (a row h of zeros)
    below = np.zeros((h + 1, w), dtype=np.int32)
    below[:h] = np.cumsum(floor[::-1].astype(np.int32), axis=0)[::-1]
    cols = np.arange(w)
    at_top = below[np.clip(top, 0, h), cols]
    at_target = below[np.clip(target, 0, h), cols]
    lower = at_top >= RISE_FLOOR_SHARE * (h - top)
    upper = at_target - at_top >= RISE_FLOOR_SHARE * band
    rises: NDArray[np.bool_] = valid & lower & upper
    return rises


def _gradients(frame: NDArray[np.uint8]) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """(gx, gy): the 3×3 Sobel gradients of the BGR ``frame``'s grey image blurred by
    :data:`PLAIN_BLUR_PX` (the sensor's noise is not structure); over 8, grey levels per
    pixel."""
    grey = np.asarray(
        cv2.GaussianBlur(cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY).astype(np.float32), (0, 0),
                         PLAIN_BLUR_PX),
        np.float32,
    )  # fmt: skip
    gx = cv2.Sobel(grey, cv2.CV_32F, 1, 0, ksize=3)
    gy = cv2.Sobel(grey, cv2.CV_32F, 0, 1, ksize=3)
    return np.asarray(gx, np.float32), np.asarray(gy, np.float32)


def plain_columns(
    frame: NDArray[np.uint8],
    gradients: tuple[NDArray[np.float32], NDArray[np.float32]] | None = None,
) -> NDArray[np.bool_]:
    """(W,) bool: the columns of the BGR ``frame`` with no edge from top to bottom
    (:data:`PLAIN_GRADIENT_LEVELS`): one plain surface, a floor with no texture, grain,
    joint or foot of a wall in view, or a face at the lens. ``gradients``: the frame's
    :func:`_gradients`, when the caller has them."""
    gx, gy = gradients if gradients is not None else _gradients(frame)
    strongest = cv2.reduce(cv2.magnitude(gx, gy), 0, cv2.REDUCE_MAX).ravel() / 8.0
    spread = maximum_filter1d(strongest, 2 * PLAIN_SPREAD_PX + 1, mode="nearest")
    plain: NDArray[np.bool_] = spread < PLAIN_GRADIENT_LEVELS
    return plain


def foot_rows(gy: NDArray[np.float32], geometry: FloorGeometry) -> NDArray[np.intp]:
    """(W,) per column, the row of the highest edge across it at or below the horizon
    (``geometry.top_row``): where the floor, seen up to a standing face, meets it. An edge
    is where the vertical gradient ``gy`` of :func:`_gradients`, over 8, is at least
    :data:`PLAIN_GRADIENT_LEVELS`; the row is the edge's strongest (the blur spreads an
    edge over a few rows). H where the column has no such edge."""
    h, w = gy.shape
    level = np.abs(gy) / 8.0
    edge = (level >= PLAIN_GRADIENT_LEVELS) & geometry.below_horizon((h, w))
    has = edge.any(axis=0)
    first = np.where(has, edge.argmax(axis=0), h)
    # the strongest row of the edge's profile: the contiguous edge rows from ``first`` on
    after = np.arange(h)[:, np.newaxis] >= first[np.newaxis, :]
    run = np.cumprod(np.where(after, edge, True), axis=0).astype(np.bool_) & after
    strength = np.where(run, level, -1.0)
    peak = strength.argmax(axis=0)
    rows: NDArray[np.intp] = np.where(has, peak, h).astype(np.intp)
    return rows


def unknown_where_floor_rises(
    mask: FloorMask,
    geometry: FloorGeometry | None,
    bottom_floor_like: NDArray[np.bool_] | None,
    frame: NDArray[np.uint8] | None = None,
    cut_at_foot: bool = False,
) -> FloorMask:
    """``mask`` with its :func:`rising_columns` unknown (not floor), or ``mask`` itself
    when none is (or without a geometry, or for an "unknown" frame).

    Floor the colour of the walls (light tiles in a hallway of light walls) rises too,
    and seen from afar it is floor up to the wall's foot: so a rising column is unknown
    only where its bottom does not have a colour the floor has had
    (``bottom_floor_like``, (W,) per column, from the learnt floor: the robot's nose at
    a grey wall, the floor wood), or, without a learnt floor, when
    :data:`WHOLE_VIEW_SHARE` of the columns rise (one face filling the view).

    ``frame`` (the BGR image ``mask`` segments): a rising column with nothing in it but
    one plain surface (:func:`plain_columns`, looked for only when a learnt floor exempts
    a rising column) is unknown whatever its bottom's colour. Tiles seen up to a wall of
    their colour show their joints, or the wall's foot; a wall of the floor's colour
    against the lens shows nothing at all. Without this the robot pinned against the
    apartment's light kitchen wall (its tiles nearly that grey) saw clear floor to 2.5 m
    through it in every stuck episode there: 344 frames of two recorded 900 s cleans
    (``bench/false_floor.py``), none with the rule; with no pinned check firing (the
    frame not blank, the view changing), the belief drove on through the wall on its
    wheels' word (the main job, seed 0: localization RMS 1.13 m before, 0.60 m after).

    ``cut_at_foot``: an exempted rising column is floor only up to its foot
    (:func:`foot_rows`: the highest edge across the column at or below the horizon) and
    unknown above it, or unknown altogether when it has no edge below the horizon. A
    wall of the floor's colour seen from afar stands on the tiles' last joint or on its
    own foot, both below the horizon; the lens a hand's width from such a wall sees the
    wall's foot a few rows above the image's bottom and plain wall from there up, but a
    corner or the tiles at one side keep the column from being plain: the seam where
    the floor ends is issue 11's "floor-wall boundary that stops the floor region".
    Without it the robot driving along the apartment's hallway by the bedroom wall, its
    nose turned to the wall, saw floor up the wall's face and drove on into it (a
    30-minute clean, seed 3: heading breakdowns at 692-698 and 698-703 s at (3.40,
    1.33)-(3.39, 1.63) m, by the wall, ``bench/heading_events.py``; the pose was not
    recovered). Off by
    default: five 30-minute apartment cleans with it (the camera perception's
    ``foot_cut``) cleaned 25.2 / 40.1 / 33.5 / 25.6 / 33.8 % (seeds 0-4, mean 31.6 %)
    against 41.3 / 40.5 / 33.7 / 35.5 / 38.0 % (mean 37.8 %) without, with 69 collisions
    in the mean against 50 (seed 3: 156, in escapes late in the session) and the
    localization's aligned RMS at 148 cm against 151 cm (``bench/run_table.py``), though
    on the approaches of ``bench/perception_path.py`` it took the missed stops nearer than
    10 cm from 2 to 0 with no more phantom stops. Why the sessions did worse is not
    known."""
    if geometry is None or mask.status != "ok":
        return mask
    rising = rising_columns(mask.floor, geometry)
    foot = None
    if bottom_floor_like is not None:
        exempt = bottom_floor_like
        if frame is not None and (rising & exempt).any():
            gradients = _gradients(frame)
            exempt = exempt & ~plain_columns(frame, gradients)
            if cut_at_foot:  # the floor ends at its foot: the highest edge below the horizon
                h = mask.floor.shape[0]
                foot = np.where(rising & exempt, foot_rows(gradients[1], geometry), 0)
                exempt = exempt & (foot < h)  # no edge below the horizon: a face
        rising &= ~exempt
    elif rising.mean() < WHOLE_VIEW_SHARE:
        return mask
    cut = foot is not None and bool(((foot > 0) & ~rising).any())
    if not rising.any() and not cut:
        return mask
    floor = mask.floor.copy()
    unknown = mask.unknown.copy()
    floor[:, rising] = False
    unknown[:, rising] = True
    if cut and foot is not None:
        above = np.arange(floor.shape[0])[:, np.newaxis] < foot[np.newaxis, :]
        above[:, rising] = False
        floor &= ~above
        unknown |= above & mask.floor
    return dataclasses.replace(mask, floor=floor, unknown=unknown)


def bottom_columns(blocks: NDArray[np.bool_], step_px: int, width_px: int) -> NDArray[np.bool_]:
    """(W,) bool: the bottom row of a block grid (``step_px`` [px] blocks) per image column."""
    return np.repeat(blocks[-1], step_px)[:width_px]
