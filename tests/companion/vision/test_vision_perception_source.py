"""Frame sources: OpenCVCamera over a fake capture, and the ScriptedFrames double."""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np
import pytest

from floorbot.errors import HardwareFaultError
from floorbot.vision.camera_source import FrameSource, OpenCVCamera, ScriptedFrames


class FakeCapture:
    """cv2.VideoCapture's surface: plays ``reads`` ((ok, frame) pairs), then fails."""

    def __init__(self, opened: bool = True, reads: list[tuple[bool, Any]] | None = None) -> None:
        self.opened = opened
        self.reads = list(reads or [])
        self.props: dict[int, float] = {}
        self.released = 0

    def isOpened(self) -> bool:  # noqa: N802 (OpenCV's name)
        return self.opened

    def read(self) -> tuple[bool, Any]:
        return self.reads.pop(0) if self.reads else (False, None)

    def set(self, prop_id: int, value: float, /) -> bool:
        self.props[prop_id] = value
        return True

    def release(self) -> None:
        self.released += 1


def frame(h: int = 480, w: int = 640, value: int = 100) -> np.ndarray:
    return np.full((h, w, 3), value, dtype=np.uint8)


def camera(capture: FakeCapture, **kwargs: Any) -> OpenCVCamera:
    return OpenCVCamera(3, open_capture=lambda index: capture, **kwargs)


def test_a_camera_that_does_not_open_says_so() -> None:
    capture = FakeCapture(opened=False)
    with pytest.raises(HardwareFaultError, match=r"^cannot open camera 3: no such device"):
        camera(capture)
    assert capture.released == 1


def test_an_opencv_error_on_open_is_a_clear_error() -> None:
    def broken(index: int | str) -> FakeCapture:
        raise cv2.error("backend exploded")

    with pytest.raises(HardwareFaultError, match=r"cannot open camera 0: .*backend exploded"):
        OpenCVCamera(0, open_capture=broken)


def test_the_size_and_read_timeout_are_requested() -> None:
    capture = FakeCapture()
    camera(capture, size=(320, 240), read_timeout_ms=250)
    assert capture.props[cv2.CAP_PROP_FRAME_WIDTH] == 320
    assert capture.props[cv2.CAP_PROP_FRAME_HEIGHT] == 240
    assert capture.props[cv2.CAP_PROP_READ_TIMEOUT_MSEC] == 250


def test_frames_come_as_delivered_when_they_fit() -> None:
    good = frame()
    out = camera(FakeCapture(reads=[(True, good)])).grab()
    assert out.shape == (480, 640, 3)
    assert out.dtype == np.uint8
    assert (out == good).all()


@pytest.mark.parametrize(
    "delivered",
    [
        np.full((480, 640), 100, dtype=np.uint8),
        np.full((480, 640, 4), 100, dtype=np.uint8),
        frame(720, 1280),
    ],
    ids=["grey", "bgra", "1280x720"],
)
def test_frames_are_made_bgr_of_the_requested_size(delivered: np.ndarray) -> None:
    out = camera(FakeCapture(reads=[(True, delivered)])).grab()
    assert out.shape == (480, 640, 3)
    assert (out == 100).all()


def test_failed_reads_are_retried_then_a_fault() -> None:
    capture = FakeCapture(reads=[(False, None), (True, frame(value=7)), (False, None),
                                 (True, None), (False, None)])  # fmt: skip
    cam = camera(capture, max_failures=3)
    assert (cam.grab() == 7).all()  # one failure, then a frame
    with pytest.raises(HardwareFaultError, match=r"camera 3 stopped delivering frames \(3 "):
        cam.grab()


def test_close_is_idempotent_and_a_closed_camera_is_a_fault() -> None:
    capture = FakeCapture(reads=[(True, frame())])
    with camera(capture) as cam:
        pass
    cam.close()
    assert capture.released == 1
    with pytest.raises(HardwareFaultError, match="camera 3 is closed"):
        cam.grab()


def test_max_failures_must_be_positive() -> None:
    with pytest.raises(ValueError, match="max_failures"):
        camera(FakeCapture(), max_failures=0)
    with pytest.raises(ValueError, match="max_failures"):
        ScriptedFrames([], max_failures=0)


def test_scripted_frames_play_frames_and_failures_then_stop() -> None:
    a, b = frame(value=1), np.zeros((2, 2), dtype=np.float64)  # malformed frames pass as is
    source: FrameSource = ScriptedFrames([a, None, b], max_failures=2, camera="sim")
    assert source.grab() is a
    assert source.grab() is b  # one failed read, retried
    with pytest.raises(HardwareFaultError, match="camera sim stopped delivering frames"):
        source.grab()  # the script is played out: every read fails
    assert isinstance(source, ScriptedFrames)
    assert source.reads == 5


def test_scripted_frames_fail_after_n_consecutive_failures() -> None:
    source = ScriptedFrames([None, None, None, frame()], max_failures=3)
    with pytest.raises(HardwareFaultError, match="camera 0 stopped delivering frames"):
        source.grab()
    assert source.grab().shape == (480, 640, 3)  # the fourth read delivers again
