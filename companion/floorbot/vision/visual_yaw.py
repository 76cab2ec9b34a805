"""How far the camera turned between two frames, from the image alone: a visual gyro.

Why: the seed robot has no encoders and no gyro. Dead reckoning counts the turn the wheels
were driven to make (telemetry through the motion constants), so a robot whose corner is
pinned against a chair leg while its wheels skid, or one that slides along a sofa, turns in
its own belief and not in the room: in the simulated apartment one such wedge added 65° in
10 s, another a thousand degrees of spinning on the spot, and the believed heading never came
back (the walls' heading fix only accepts walls within a few degrees of the axes). Nothing
in seed 002 covers it; the camera, which is there anyway, sees whether the room turned.

Method: a turn of the robot (or of the pan servo) about the vertical axis slides the image
sideways; driving straight makes it expand about the centre, which shifts it little. The
horizontal shift between two frames is found by phase correlation (``cv2.phaseCorrelate``,
Kuglin & Hines 1975: the peak of the inverse FFT of the normalised cross-power spectrum,
sub-pixel) on small grey thumbnails of the image's upper part, where the walls and
furniture are farther than the floor (less parallax when driving past them), band-passed
(a difference of Gaussians: the vignetting and the pixel noise are the camera's, not the
scene's) and windowed (Hann) against the edges' wrap-around. The shift becomes an angle
through the camera profile: the pixels per radian of a pan on the band's middle row
(``pixels_per_rad``; for a camera tilted down it is about fx · cos(tilt) at the image
centre). Frames taken at different pans are not compared (the servo's reported angle may
lag the camera's), so what is measured is the body's yaw.

A frame pair is measured only when the view has contrast (``min_contrast_levels``) and the
correlation peak is clear (``min_response``): a blank wall or a covered lens gives no
angle (None) rather than a guess.

Accuracy (``bench/visual_yaw.py --step-m 1.0``: 112 poses over the simulated apartment,
320×240, the shipped profile): turns of 1°, 4° and 8° read with median errors 0.16°, 0.5° and
0.9°, reading 11–17 % too much — the camera sits 10 cm ahead of the axle, so a turn also
moves it sideways and the nearer things slide further (a parallax that depends on how far
they are, not corrected). Driving 2 cm and 5 cm straight on reads median 0.16° and 0.33°
(95 %: 0.8° and 1.3°), the parallax of things passed. 2–27 % of the pairs give no angle
(the most for 8° turns and 5 cm drives, whose views overlap least). So the angle is a check
on dead reckoning's turn for when the body does not turn as the wheels do, not a
replacement for it (``TrackingParams.visual_yaw_gate_rad``). In the empty room, whose plain
walls leave only the wall's foot (a horizontal line, along which a sideways shift cannot be
seen), a quarter of the headings gave a wrong angle with peaks of 0.2–0.4: hence
``min_response`` 0.5.

Pure compute; frames BGR uint8 H×W×3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile


@dataclass(frozen=True)
class VisualYawParams:
    """Attributes:
    width_px: the thumbnails' width [px] (height in proportion).
    top_fraction: the share of the image, from its top, correlated (walls, furniture).
    min_response: phase correlation's peak response below which a pair is not measured
        (good pairs 0.6–1.0; wrong ones in the empty room 0.2–0.4).
    max_shift_fraction: shifts beyond this share of the thumbnail's width are not trusted
        (a turn too fast for the frame rate: the views hardly overlap).
    min_contrast_levels: [grey levels] a band-passed thumbnail whose standard deviation is
        below this is a blank view (a plain wall filling the frame: 0.2 levels, a room
        7-8): the sensor's own fixed pattern would then correlate best at no shift at all,
        a confident wrong "not turned".
    """

    width_px: int = 160
    top_fraction: float = 0.6
    min_response: float = 0.5
    max_shift_fraction: float = 0.25
    min_contrast_levels: float = 1.5


def pixels_per_rad(
    profile: CameraProfile, width_px: int, height_px: int, row_fraction: float = 0.5
) -> float:
    """[px/rad] the image moves sideways per radian the camera pans (a turn of the robot
    about the vertical axis does the same to the view), at a frame size, on the centre
    column at ``row_fraction`` of the height from the top."""
    camera = profile.scaled(width_px, height_px)
    rotation, _ = camera.pose_in_robot(0.0)
    k = camera.intrinsics.K
    ray = np.linalg.solve(k, np.array([k[0, 2], row_fraction * height_px, 1.0]))
    delta = 1e-3
    c, s = math.cos(delta), math.sin(delta)
    rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    turned = rotation.T @ rz.T @ rotation @ ray  # the same world ray, the camera turned left
    u = k @ turned
    return abs(float(u[0] / u[2]) - float(k[0, 2])) / delta


class VisualYaw:
    """Yaw between consecutive frames (module docstring).

    Args:
        profile: the camera profile (scaled to the frame size).
        params: see :class:`VisualYawParams`.
    """

    def __init__(self, profile: CameraProfile, params: VisualYawParams | None = None) -> None:
        self.profile = profile
        self.params = params or VisualYawParams()
        self._last: tuple[NDArray[np.float32], float] | None = None
        self._scale: tuple[tuple[int, int], float, NDArray[np.float32]] | None = None

    def reset(self) -> None:
        """The next frame starts afresh (the one before was not a usable view)."""
        self._last = None

    def step(self, frame: NDArray[np.uint8], pan_rad: float) -> float | None:
        """[rad] the robot's yaw (+ = left) since the previous frame, None when it cannot
        be told (the first frame, no clear correlation peak, too large a shift)."""
        p = self.params
        h, w = frame.shape[:2]
        if self._scale is None or self._scale[0] != (w, h):
            th = max(8, round(p.width_px * h / w * p.top_fraction))
            window = cv2.createHanningWindow((p.width_px, th), cv2.CV_32F)
            # the flow of the band's middle row stands for the band's
            per_rad = pixels_per_rad(self.profile, w, h, 0.5 * p.top_fraction) * p.width_px / w
            self._scale = ((w, h), per_rad, np.asarray(window, dtype=np.float32))
        _, per_rad, window = self._scale
        top = frame[: max(1, round(h * p.top_fraction))]
        grey = cv2.cvtColor(top, cv2.COLOR_BGR2GRAY)
        size = (window.shape[1], window.shape[0])
        small = np.asarray(cv2.resize(grey, size, interpolation=cv2.INTER_AREA), np.float32)
        # band-passed: the vignetting (slow) and the sensor's pixel noise (fast) are the
        # camera's own, not the scene's, and would pull the peak towards no shift
        thumb = np.asarray(
            cv2.GaussianBlur(small, (0, 0), 1.0) - cv2.GaussianBlur(small, (0, 0), 3.0),
            np.float32,
        )
        last, self._last = self._last, (thumb, pan_rad)
        if last is None:
            return None
        if abs(pan_rad - last[1]) > 1e-3:
            return None  # the servo moved: its reported angle may lag the camera's
        if float(np.std(thumb)) < p.min_contrast_levels:
            return None
        (dx, _), response = cv2.phaseCorrelate(last[0], thumb, window)
        if response < p.min_response or abs(dx) > p.max_shift_fraction * size[0]:
            return None
        # phase correlation's dx is the shift that takes the new view back onto the old:
        # a turn to the left moves the scene right in the image, and gives dx > 0
        return dx / per_rad
