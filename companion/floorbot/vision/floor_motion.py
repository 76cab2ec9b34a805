"""How far the robot drove between two frames, from the floor in front of it: a visual
speedometer.

Why: the seed robot has no encoders. Dead reckoning counts the distance the wheels were
driven to roll (telemetry through the motion constants), so a robot pushing against a
chair leg its camera does not see as an obstacle, or whose wheels skid on a rug's edge,
drives on in its own belief and not in the room. The visual gyro
(:mod:`floorbot.vision.visual_yaw`) catches turns that did not happen and the view-change
rule catches a view that froze; a body that is pinned but jitters (a corner scraping a
leg: the view changes by a few grey levels, the body moves a millimetre a frame) is
caught by neither: in the simulated apartment such pushes added 1.2 cm of belief a frame
for seconds on end, and the position never came back (no map to match against while
the robot builds its own). Optical mouse sensors under commercial robot vacuums measure
the same thing from the floor's texture; the camera sees that floor anyway.

Method (ground-plane visual odometry): the floor is a plane whose image the calibration
knows (the image → floor homography, seed 002's phase 1, and the lens distortion). A
patch of floor in front of the robot (``near_m``..``far_m`` ahead of the axle,
``half_width_m`` either side, in the robot frame) is resampled from each frame to a
top-down grid of ``cell_m`` (``cv2.remap`` through the homography and the distortion),
band-passed (a difference of Gaussians) and windowed (Hann). Between two frames at the
same pan, driving forward by d moves the floor under the patch back by d: phase
correlation (``cv2.phaseCorrelate``) gives the shift in cells, sub-cell. A turn by θ
moves the patch's floor sideways by about θ times its distance, not along the robot's x:
the forward shift stands for the forward motion whatever the turn, to first order.

A frame pair is measured only when the patch has contrast (``min_contrast_levels``) and
the peak is clear (``min_response``): a plain floor, a patch covered by a face standing in
it, or a view blurred by a fast turn gives no distance (None) rather than a guess. Real
floors with little texture (plain vinyl, polished concrete) give None most of the time,
and dead reckoning stands there.

Accuracy on rendered apartment frames: ``bench/floor_motion.py``.

Pure compute; frames BGR uint8 H×W×3; robot frame x forward, y left [m].
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile

F32 = NDArray[np.float32]


@dataclass(frozen=True)
class FloorMotionParams:
    """Attributes:
    near_m, far_m: [m] the patch's extent ahead of the axle (the seed camera sees the
        floor from about 0.2 m ahead on).
    half_width_m: [m] the patch's extent either side of the robot's axis.
    cell_m: [m] the top-down grid's cell (about the image's footprint of a pixel there).
    min_response: phase correlation's peak below which a pair is not measured.
    min_contrast_levels: [grey levels] a band-passed patch whose standard deviation is
        below this is a plain floor: nothing to follow.
    max_shift_fraction: shifts beyond this share of the patch's length are not trusted.
    min_isotropy: below this ratio of the structure tensor's eigenvalues the patch is a
        grain (one gradient direction): only the shift across it is read.
    min_grain_normal: a grain is read only when its normal is at least this close to the
        robot's x (|cos| of the angle between them): a grain along x hides the forward
        motion.
    """

    near_m: float = 0.24
    far_m: float = 0.44
    half_width_m: float = 0.12
    cell_m: float = 0.003
    min_response: float = 0.3
    min_contrast_levels: float = 1.0
    max_shift_fraction: float = 0.3
    min_isotropy: float = 0.25
    min_grain_normal: float = 0.5

    def __post_init__(self) -> None:
        if not 0 < self.near_m < self.far_m or self.half_width_m <= 0 or self.cell_m <= 0:
            raise ValueError(
                "floor patch: need 0 < near_m < far_m and positive half_width_m, cell_m; got "
                f"{self.near_m}, {self.far_m}, {self.half_width_m}, {self.cell_m}"
            )


class FloorMotion:
    """Forward motion between consecutive frames (module docstring).

    Args:
        profile: the camera profile (scaled to the frame size by the caller or here).
        params: see :class:`FloorMotionParams`.
    """

    def __init__(self, profile: CameraProfile, params: FloorMotionParams | None = None) -> None:
        self.profile = profile
        self.params = params or FloorMotionParams()
        self._maps: dict[tuple[int, int, float], tuple[F32, F32, F32] | None] = {}
        self._last: tuple[F32, float] | None = None

    def reset(self) -> None:
        """The next frame starts afresh."""
        self._last = None

    def step(
        self, frame: NDArray[np.uint8], pan_rad: float, turn_rad: float | None = None
    ) -> float | None:
        """[m] how far the robot drove forward (+) since the previous frame, None when it
        cannot be told (the first frame, the pan moved, a plain or covered patch, no clear
        peak, too large a shift, a grain along the robot's axis). ``turn_rad``: the
        robot's turn since the previous frame (+ = left; the visual gyro's), used to
        read a grained floor; None: 0."""
        p = self.params
        h, w = frame.shape[:2]
        maps = self._patch_maps(w, h, pan_rad)
        if maps is None:
            self._last = None
            return None
        map_x, map_y, window = maps
        grey = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
        top = np.asarray(
            cv2.remap(grey, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE),
            np.float32,
        )
        patch = np.asarray(
            cv2.GaussianBlur(top, (0, 0), 1.0) - cv2.GaussianBlur(top, (0, 0), 4.0), np.float32
        )
        last, self._last = self._last, (patch, pan_rad)
        if last is None or abs(pan_rad - last[1]) > 1e-3:
            return None
        if float(np.std(patch)) < p.min_contrast_levels:
            return None
        (d_cols, d_rows), response = cv2.phaseCorrelate(last[0], patch, window)
        if response < p.min_response:
            return None
        # a grain (wood's, a striped rug's) only shows motion across it: the peak may lie
        # anywhere along the grain. The structure tensor of the patch tells: when one
        # gradient direction n dominates, only the shift's component along n is read, and
        # the sideways shift a turn gives (the floor at the patch's middle, x_c ahead,
        # moves by x_c·θ to the right: + columns) is taken as known
        g_rows = cv2.Sobel(patch, cv2.CV_32F, 0, 1, ksize=3) * window
        g_cols = cv2.Sobel(patch, cv2.CV_32F, 1, 0, ksize=3) * window
        tensor = np.array(
            [
                [float((g_rows * g_rows).sum()), float((g_rows * g_cols).sum())],
                [float((g_rows * g_cols).sum()), float((g_cols * g_cols).sum())],
            ]
        )
        values, vectors = np.linalg.eigh(tensor)
        if values[0] < p.min_isotropy * values[1]:
            n_rows, n_cols = float(vectors[0, 1]), float(vectors[1, 1])
            if abs(n_rows) < p.min_grain_normal:
                return None  # the grain runs along the robot's x: forward motion unseen
            sideways = 0.5 * (p.near_m + p.far_m) * (turn_rad or 0.0) / p.cell_m
            d_rows = (d_rows * n_rows + (d_cols - sideways) * n_cols) / n_rows
        if abs(d_rows) > p.max_shift_fraction * patch.shape[0]:
            return None
        # rows run along robot x, row 0 nearest: driving forward brings far floor nearer,
        # so the patch's content moves to lower rows (phase correlation's shift from the
        # old patch to the new one is negative)
        return -float(d_rows) * p.cell_m

    def _patch_maps(self, w: int, h: int, pan_rad: float) -> tuple[F32, F32, F32] | None:
        """(map_x, map_y) for ``cv2.remap`` from the frame to the top-down patch, and the
        Hann window; None when part of the patch falls outside the frame or above the
        horizon (the pan turned the camera away from it)."""
        key = (w, h, round(pan_rad, 3))
        if key in self._maps:
            return self._maps[key]
        p = self.params
        camera = self.profile.scaled(w, h)
        xs = np.arange(p.near_m, p.far_m, p.cell_m)
        ys = np.arange(p.half_width_m, -p.half_width_m, -p.cell_m)  # columns: left to right
        gx, gy = np.meshgrid(xs, ys, indexing="ij")  # rows along x, columns along y
        floor = np.stack([gx.ravel(), gy.ravel(), np.ones(gx.size)])
        uvw = camera.floor_to_image_homography(pan_rad) @ floor
        result: tuple[F32, F32, F32] | None = None
        if bool(np.all(uvw[2] > 1e-9)):
            uv = camera.distort((uvw[:2] / uvw[2]).T)
            inside = (uv[:, 0] >= 0) & (uv[:, 0] <= w - 1) & (uv[:, 1] >= 0) & (uv[:, 1] <= h - 1)
            if bool(inside.all()):
                map_x = np.asarray(uv[:, 0].reshape(gx.shape), np.float32)
                map_y = np.asarray(uv[:, 1].reshape(gx.shape), np.float32)
                window = np.asarray(
                    cv2.createHanningWindow((gx.shape[1], gx.shape[0]), cv2.CV_32F), np.float32
                )
                result = (map_x, map_y, window)
        self._maps[key] = result
        return result
