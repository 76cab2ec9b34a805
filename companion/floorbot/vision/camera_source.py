"""Where camera frames come from: a USB camera or a video file through OpenCV, or a script
(tests). Recorded footage played in real time, and every source by its ``--camera`` name,
are :mod:`floorbot.vision.footage`'s.

A :class:`FrameSource` delivers BGR frames as OpenCV does (``frame[row, col, channel]``,
H×W×3 uint8) or raises :class:`~floorbot.errors.HardwareFaultError` when the camera has
stopped delivering: ``max_failures`` consecutive reads failed or timed out. A single
failed read is retried inside :meth:`FrameSource.grab`, so a caller sees a frame or the
fault, never a gap. What a frame shows (or whether it is well formed at all) is the
perception's business (:class:`floorbot.vision.camera_perception.CameraPerception`).
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from types import TracebackType
from typing import Any, Protocol

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.errors import HardwareFaultError

#: Consecutive failed reads after which a camera counts as gone (at a 1 s read timeout,
#: 5 s without a frame).
MAX_FAILURES = 5
#: [ms] how long one read may block, where the capture backend supports a timeout.
READ_TIMEOUT_MS = 1000


class FrameSource(Protocol):
    """A camera: frames in OpenCV's layout, or a HardwareFaultError once it is gone.

    A source that may hand out the same frame again (a camera slower than its caller's
    loop, such as the simulator's) also has an int attribute ``frame_count`` that counts
    its new frames, so a consumer can skip processing a frame twice.
    """

    def grab(self) -> NDArray[np.uint8]:
        """The next frame, H×W×3 uint8 BGR.

        Raises:
            HardwareFaultError: "camera N stopped delivering frames".
        """
        ...

    def close(self) -> None:
        """Release the camera (idempotent)."""
        ...


def stopped_delivering(camera: int | str, failures: int) -> HardwareFaultError:
    """The fault a source raises after ``failures`` consecutive failed reads."""
    return HardwareFaultError(
        f"camera {camera} stopped delivering frames ({failures} consecutive reads failed "
        "or timed out)"
    )


def _check_max_failures(max_failures: int) -> int:
    if max_failures < 1:
        raise ValueError(f"max_failures must be ≥ 1, found {max_failures}")
    return max_failures


class Capture(Protocol):
    """The part of ``cv2.VideoCapture`` that :class:`OpenCVCamera` uses."""

    def isOpened(self) -> bool: ...  # noqa: N802 (OpenCV's name)

    def read(self) -> tuple[bool, Any]: ...

    def set(self, prop_id: int, value: float, /) -> bool: ...

    def release(self) -> None: ...


class VideoCapture(Capture, Protocol):
    """:class:`Capture` and the properties a video file tells (its frame rate)."""

    def get(self, prop_id: int, /) -> float: ...


def video_capture(index: int | str) -> VideoCapture:
    """``cv2.VideoCapture(index)``, typed."""
    capture: VideoCapture = cv2.VideoCapture(index)
    return capture


@contextlib.contextmanager
def quiet_opencv() -> Iterator[None]:
    """Inside, OpenCV's log and what its backends (V4L2, FFmpeg) print to the process's
    standard error are dropped: opening a missing camera or a file that is not a video
    would print lines of their own before floorbot's one clear message."""
    level = cv2.utils.logging.getLogLevel()
    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):  # no file descriptor 2 (an embedded interpreter)
        saved = None
    try:
        if saved is not None:
            with open(os.devnull, "wb") as null:
                os.dup2(null.fileno(), 2)
        yield
    finally:
        if saved is not None:
            os.dup2(saved, 2)
            os.close(saved)
        cv2.utils.logging.setLogLevel(level)


def as_bgr(frame: NDArray[Any], size: tuple[int, int] | None) -> NDArray[np.uint8]:
    """``frame`` as 3-channel BGR (from grey or BGRA), resized to ``size`` (width, height)
    [px] unless None or already so."""
    if frame.ndim == 2:
        frame = cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR)
    elif frame.ndim == 3 and frame.shape[2] == 4:
        frame = cv2.cvtColor(frame, cv2.COLOR_BGRA2BGR)
    if size is not None and (frame.shape[1], frame.shape[0]) != size:
        frame = cv2.resize(frame, size, interpolation=cv2.INTER_AREA)
    return np.asarray(frame)


class OpenCVCamera:
    """A camera opened with ``cv2.VideoCapture(index)`` (a FrameSource): a device index,
    a device path (``/dev/video2``) or a video file, whose frames then play in order (the
    end of the file is the end of the camera).

    Frames are converted to 3-channel BGR when the device delivers grey or BGRA, and
    resized to ``size`` when it ignores the requested size (the calibration profile is
    scaled to the frame size, so a resize keeps the calibration valid; a device that crops
    instead does not, and needs its own calibration).

    Args:
        index: the camera's device index (``/dev/videoN`` on Linux), a device path, or the
            path of a video file.
        size: (width, height) [px] requested from the device and delivered; None: the
            frames as they come (a video file's own size).
        max_failures: consecutive failed reads that make the camera gone.
        read_timeout_ms: [ms] the longest one read may block (backends that support
            ``CAP_PROP_READ_TIMEOUT_MSEC``; others keep their own timeout).
        open_capture: opens the device; ``cv2.VideoCapture`` (tests pass a fake).

    Raises:
        HardwareFaultError: "cannot open camera N: ..." when the device does not open.
    """

    def __init__(
        self,
        index: int | str = 0,
        size: tuple[int, int] | None = (640, 480),
        max_failures: int = MAX_FAILURES,
        read_timeout_ms: int = READ_TIMEOUT_MS,
        open_capture: Callable[[int | str], Capture] = video_capture,
    ) -> None:
        self.index = index
        self.size = size
        self.max_failures = _check_max_failures(max_failures)
        try:
            with quiet_opencv():
                capture = open_capture(index)
                opened = capture.isOpened()
        except cv2.error as exc:
            raise HardwareFaultError(f"cannot open camera {index}: {exc}") from exc
        if not opened:
            capture.release()
            device = index if isinstance(index, str) else f"/dev/video{index}"
            raise HardwareFaultError(
                f"cannot open camera {index}: no such device or video file, or another "
                f"program holds it (on Linux: is {device} there and readable?)"
            )
        if size is not None:
            capture.set(cv2.CAP_PROP_FRAME_WIDTH, float(size[0]))
            capture.set(cv2.CAP_PROP_FRAME_HEIGHT, float(size[1]))
        capture.set(cv2.CAP_PROP_READ_TIMEOUT_MSEC, float(read_timeout_ms))
        self._capture: Capture | None = capture

    def grab(self) -> NDArray[np.uint8]:
        """The next frame, ``size`` BGR (see :class:`FrameSource`)."""
        if self._capture is None:
            raise HardwareFaultError(f"camera {self.index} is closed")
        for _ in range(self.max_failures):
            ok, frame = self._capture.read()
            if ok and isinstance(frame, np.ndarray) and frame.size > 0:
                return as_bgr(frame, self.size)
        raise stopped_delivering(self.index, self.max_failures)

    def close(self) -> None:
        """Release the device (idempotent)."""
        if self._capture is not None:
            self._capture.release()
            self._capture = None

    def __enter__(self) -> OpenCVCamera:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


class ScriptedFrames:
    """A FrameSource that plays a script (a test double; also replays recorded frames).

    Each script item is a frame, returned as it is (malformed ones too: the tests of the
    perception feed them), or None, a failed read. Once the script is played out every
    read fails, as with an unplugged camera.

    Attributes:
        reads: reads attempted so far (failed ones included).
        closed: True after :meth:`close`.
    """

    def __init__(
        self,
        script: Iterable[NDArray[Any] | None],
        max_failures: int = MAX_FAILURES,
        camera: int | str = 0,
    ) -> None:
        self._script: deque[NDArray[Any] | None] = deque(script)
        self.max_failures = _check_max_failures(max_failures)
        self.camera = camera
        self.reads = 0
        self.closed = False

    def grab(self) -> NDArray[np.uint8]:
        """The next scripted frame, or the fault after ``max_failures`` failed reads."""
        for _ in range(self.max_failures):
            self.reads += 1
            frame = self._script.popleft() if self._script else None
            if frame is not None:
                return frame
        raise stopped_delivering(self.camera, self.max_failures)

    def close(self) -> None:
        """Mark the source closed (reads still play the script)."""
        self.closed = True
