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

**Key frames.** Frame to frame, a turn too fast, a view wobbling against a face or a weak
peak gives no angle, and a robot pinned at a corner while its wheels turn in place lets the
wheels' turn through in exactly those frames (the apartment's sessions: 30-110° of heading
that never happened, in 2-4 s, each time the map drawn rotated from then on). So each
frame is also compared with a *key frame*, an earlier view of the same scene
(:class:`floorbot.perception.KeyView`): the body's turn since then, measured at once
rather than summed. The key is the first textured frame; it moves on to the frame being
compared when the turn since it reaches ``rekey_rad`` (the views still overlap well),
when ``rekey_after_misses`` textured frames in a row could not be compared with it (the
scene changed: driven past, turned away), or when the pan moved. A blank frame never
becomes the key, and does not move it on: a robot pinned with its lens against a plain
face is compared, once it sees again, with what it saw before.

Pure compute; frames BGR uint8 H×W×3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile
from floorbot.perception import KeyView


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
    rekey_rad: [rad] the key frame moves on to the frame compared when the turn since
        it reaches this (module docstring).
    rekey_after_misses: textured frames in a row that could not be compared with the key
        after which the next textured one becomes the key.
    """

    width_px: int = 160
    top_fraction: float = 0.6
    min_response: float = 0.5
    max_shift_fraction: float = 0.25
    min_contrast_levels: float = 1.5
    rekey_rad: float = math.radians(10.0)
    rekey_after_misses: int = 3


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
        self._frames = 0  # frames stepped
        self._key: tuple[NDArray[np.float32], float, int] | None = None  # thumb, pan, frame
        self._key_misses = 0
        self.last_key: KeyView | None = None  # the latest frame's turn since the key

    def reset(self) -> None:
        """The next frame starts afresh (the one before was not a usable view); the key
        frame stays (module docstring)."""
        self._last = None

    def step(self, frame: NDArray[np.uint8], pan_rad: float) -> float | None:
        """[rad] the robot's yaw (+ = left) since the previous frame, None when it cannot
        be told (the first frame, no clear correlation peak, too large a shift). The turn
        since the key frame is left in ``last_key``."""
        p = self.params
        h, w = frame.shape[:2]
        if self._scale is None or self._scale[0] != (w, h):
            th = max(8, round(p.width_px * h / w * p.top_fraction))
            window = cv2.createHanningWindow((p.width_px, th), cv2.CV_32F)
            # the flow of the band's middle row stands for the band's
            per_rad = pixels_per_rad(self.profile, w, h, 0.5 * p.top_fraction) * p.width_px / w
            self._scale = ((w, h), per_rad, np.asarray(window, dtype=np.float32))
        window = self._scale[2]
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
        self._frames += 1
        textured = float(np.std(thumb)) >= p.min_contrast_levels
        self.last_key = self._against_key(thumb, pan_rad, textured)
        last, self._last = self._last, (thumb, pan_rad)
        if last is None:
            return None
        if abs(pan_rad - last[1]) > 1e-3:
            return None  # the servo moved: its reported angle may lag the camera's
        if not textured:
            return None
        return self._yaw_between(last[0], thumb)

    def _yaw_between(self, old: NDArray[np.float32], new: NDArray[np.float32]) -> float | None:
        """[rad] the yaw from thumbnail ``old`` to ``new``, None without a clear peak."""
        assert self._scale is not None
        _, per_rad, window = self._scale
        (dx, _), response = cv2.phaseCorrelate(old, new, window)
        if response < self.params.min_response:
            return None
        if abs(dx) > self.params.max_shift_fraction * window.shape[1]:
            return None
        # phase correlation's dx is the shift that takes the new view back onto the old:
        # a turn to the left moves the scene right in the image, and gives dx > 0
        return dx / per_rad

    def _against_key(
        self, thumb: NDArray[np.float32], pan_rad: float, textured: bool
    ) -> KeyView | None:
        """This frame against the key frame, the key moved on as the module docstring
        says."""
        p, frame, key = self.params, self._frames, self._key
        if key is None or abs(pan_rad - key[1]) > 1e-3:
            if not textured:  # (a key at another pan cannot be compared with any more)
                self._key = None
                return None
            self._key, self._key_misses = (thumb, pan_rad, frame), 0
            return KeyView(frame, frame, 0.0)
        if not textured:
            return KeyView(frame, key[2], None)
        yaw = self._yaw_between(key[0], thumb)
        if yaw is None:
            self._key_misses += 1
            if self._key_misses < p.rekey_after_misses:
                return KeyView(frame, key[2], None)
            self._key, self._key_misses = (thumb, pan_rad, frame), 0
            return KeyView(frame, frame, 0.0)
        self._key_misses = 0
        if abs(yaw) >= p.rekey_rad:
            self._key = (thumb, pan_rad, frame)
        return KeyView(frame, key[2], yaw)
