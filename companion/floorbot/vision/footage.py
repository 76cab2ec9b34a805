"""Recorded footage standing in for the camera, and every camera by its ``--camera`` name.

:func:`open_camera` turns what a user types after ``--camera`` into a
:class:`~floorbot.vision.camera_source.FrameSource`:

* a device number (``0``) or a device path (``/dev/video2``): a live camera
  (:class:`~floorbot.vision.camera_source.OpenCVCamera`);
* a video file (``footage.mp4``): :class:`VideoFile`, played at its own frame rate (or
  ``fps``);
* a folder of images: :class:`ImageFolder`, the images in name order at ``fps``
  (default 15 frames/s, the robot camera's rate).

Footage plays in real time like a live camera: the frame a grab returns is the one being
"shown" then (``realtime=False``: every frame in turn, for tools that want them all), and
a grab before the next frame is due returns the same frame again, counted by
``frame_count`` so perception skips it. Its end is the end of the camera
(HardwareFaultError: the session ends with the robot stopped, as when a camera is pulled).
Every way of failing to open says what was given and what was expected, in one line;
OpenCV's and FFmpeg's own log lines are kept out of the terminal.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.clock import Clock, WallClock
from floorbot.errors import HardwareFaultError
from floorbot.vision.camera_source import (
    FrameSource,
    OpenCVCamera,
    VideoCapture,
    as_bgr,
    quiet_opencv,
    video_capture,
)

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp", ".ppm", ".pgm")
DEFAULT_FOLDER_FPS = 15.0  # [1/s] an image folder's rate without --fps: the camera's


class _Footage:
    """What a video file and an image folder share: frames played by the clock."""

    def __init__(self, name: str, fps: float, clock: Clock | None, realtime: bool) -> None:
        if not (math.isfinite(fps) and fps > 0):
            raise HardwareFaultError(f"camera {name}: the frame rate must be positive, got {fps}")
        self.name = name
        self.fps = fps
        self.realtime = realtime
        self._clock: Clock = clock or WallClock()
        self._t0_s: float | None = None
        self._index = -1  # the frame last read
        self._frame: NDArray[np.uint8] | None = None
        self.frame_count = 0  # new frames delivered (FrameSource's optional attribute)

    def _read_next(self) -> NDArray[np.uint8] | None:
        raise NotImplementedError

    def _ended(self) -> HardwareFaultError:
        played = self._index + 1
        return HardwareFaultError(
            f"camera {self.name}: the footage ended after {played} frames "
            f"({played / self.fps:.1f} s at {self.fps:g} frames/s)"
        )

    def grab(self) -> NDArray[np.uint8]:
        """The frame shown now (see the module docstring)."""
        now = self._clock.now()
        if self._t0_s is None:
            self._t0_s = now
        target = math.floor((now - self._t0_s) * self.fps) if self.realtime else self._index + 1
        target = max(target, 0)
        while self._index < target:
            frame = self._read_next()
            if frame is None:
                raise self._ended()
            self._frame = frame
            self._index += 1
            if self._index == target:
                self.frame_count += 1
        assert self._frame is not None
        return self._frame


class VideoFile(_Footage):
    """A video file as the camera (a FrameSource).

    Args:
        path: the file.
        size: (width, height) [px] frames are resized to, None: the file's own.
        fps: [1/s] the rate to play at, None: the file's own.
        clock: times the playing (default the wall clock).
        realtime: False: every frame in turn, whatever the time.
        open_capture: opens the file (``cv2.VideoCapture``; tests pass a fake).

    Raises:
        HardwareFaultError: no such file, not a video OpenCV can play, or no frame in it.
    """

    def __init__(
        self,
        path: Path,
        size: tuple[int, int] | None = None,
        fps: float | None = None,
        clock: Clock | None = None,
        realtime: bool = True,
        open_capture: Callable[[int | str], VideoCapture] = video_capture,
    ) -> None:
        if not path.is_file():
            raise HardwareFaultError(f"camera {path}: no such video file")
        with quiet_opencv():
            capture = open_capture(str(path))
            opened = capture.isOpened()
            ok, first = capture.read() if opened else (False, None)
        if not opened or not ok or not isinstance(first, np.ndarray) or first.size == 0:
            capture.release()
            raise HardwareFaultError(
                f"camera {path}: not a video OpenCV can play (expected a video file such as "
                ".mp4 or .avi; a folder of images works too)"
            )
        file_fps = float(capture.get(cv2.CAP_PROP_FPS))
        rate = fps if fps is not None else file_fps
        if not rate > 0:
            capture.release()
            raise HardwareFaultError(
                f"camera {path}: the video does not say its frame rate; give --fps"
            )
        super().__init__(str(path), rate, clock, realtime)
        self.size = size
        self._capture: VideoCapture | None = capture
        self._first: NDArray[Any] | None = first

    def _read_next(self) -> NDArray[np.uint8] | None:
        if self._first is not None:
            frame, self._first = self._first, None
            return as_bgr(frame, self.size)
        if self._capture is None:
            return None
        with quiet_opencv():
            ok, frame = self._capture.read()
        if not ok or not isinstance(frame, np.ndarray) or frame.size == 0:
            return None
        return as_bgr(frame, self.size)

    def close(self) -> None:
        """Release the file (idempotent)."""
        if self._capture is not None:
            self._capture.release()
            self._capture = None


class ImageFolder(_Footage):
    """A folder of images as the camera (a FrameSource): its image files in name order.

    Args:
        folder: the folder.
        size: (width, height) [px] images are resized to, None: their own.
        fps: [1/s] the rate to play at (default ``DEFAULT_FOLDER_FPS``).
        clock: times the playing (default the wall clock).
        realtime: False: every image in turn, whatever the time.

    Raises:
        HardwareFaultError: no such folder, or no image in it; while playing, an image
            that OpenCV cannot read (naming it).
    """

    def __init__(
        self,
        folder: Path,
        size: tuple[int, int] | None = None,
        fps: float | None = None,
        clock: Clock | None = None,
        realtime: bool = True,
    ) -> None:
        if not folder.is_dir():
            raise HardwareFaultError(f"camera {folder}: no such folder of images")
        self.files = sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        if not self.files:
            raise HardwareFaultError(
                f"camera {folder}: no images in the folder (expected files ending in "
                f"{', '.join(IMAGE_SUFFIXES)})"
            )
        super().__init__(str(folder), DEFAULT_FOLDER_FPS if fps is None else fps, clock,
                         realtime)  # fmt: skip
        self.size = size

    def _read_next(self) -> NDArray[np.uint8] | None:
        position = self._index + 1
        if position >= len(self.files):
            return None
        path = self.files[position]
        with quiet_opencv():
            image = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if image is None:
            raise HardwareFaultError(
                f"camera {self.name}: {path.name} is not an image OpenCV can read"
            )
        return as_bgr(image, self.size)

    def close(self) -> None:
        """Nothing to release."""


def open_camera(
    spec: str,
    size: tuple[int, int] | None = None,
    fps: float | None = None,
    clock: Clock | None = None,
    realtime: bool = True,
) -> FrameSource:
    """The camera ``spec`` names (module docstring).

    Args:
        spec: a device number, a device path, a video file or a folder of images.
        size: (width, height) [px] a live camera is asked for and delivers (None: as it
            comes); footage plays at its own size (the calibration is scaled to the frames,
            so a resize would only cost time).
        fps: [1/s] the footage's rate (a live camera keeps its own).
        clock: times the footage (default the wall clock).
        realtime: footage plays by the clock (False: every frame in turn).

    Raises:
        HardwareFaultError: it cannot be opened (one line: what, and what was expected).
    """
    if spec.isdigit():
        return OpenCVCamera(int(spec), size=size)
    path = Path(spec)
    if spec.startswith("/dev/"):
        if not path.exists():
            devices = sorted(str(p) for p in Path("/dev").glob("video*"))
            present = ", ".join(devices) if devices else "none"
            raise HardwareFaultError(
                f"camera {spec}: no such device (video devices here: {present})"
            )
        if not os.access(path, os.R_OK):
            raise HardwareFaultError(
                f"camera {spec}: permission denied (add your user to the 'video' group and "
                "log in again)"
            )
        return OpenCVCamera(spec, size=size)
    if path.is_dir():
        return ImageFolder(path, None, fps, clock, realtime)
    if path.is_file():
        return VideoFile(path, None, fps, clock, realtime)
    raise HardwareFaultError(
        f"camera {spec}: no such camera, video file or folder (expected a device number "
        "such as 0, a device such as /dev/video2, a video file or a folder of images)"
    )
