"""Frame validation and the result type shared by every floor segmenter.

A frame is what OpenCV delivers from a camera: ``frame_bgr[row, col, channel]``, shape
H×W×3, dtype uint8, channels in B, G, R order, row 0 at the top of the image.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from floorbot.errors import FloorbotError

FrameStatus = Literal["ok", "unknown"]

#: Smallest frame side [px] any segmenter accepts: below this no window statistic means much.
MIN_FRAME_SIDE_PX = 8


class VisionError(FloorbotError):
    """Base class of the vision package's user-facing errors."""


class FrameError(VisionError):
    """A frame handed to a segmenter is not an H×W×3 uint8 BGR image."""


class ParamsError(VisionError):
    """A segmenter's parameters are inconsistent (e.g. a window that is not a whole
    number of grid steps)."""


def check_frame(frame_bgr: object, who: str = "frame") -> NDArray[np.uint8]:
    """Return ``frame_bgr`` as a C-contiguous uint8 array, or raise :class:`FrameError`.

    Args:
        frame_bgr: the candidate frame.
        who: name used in the error message (the calling function).

    Raises:
        FrameError: naming the expected shape H×W×3 and dtype uint8 and what was found.
    """
    expected = "an H×W×3 uint8 BGR image (as cv2.VideoCapture.read delivers)"
    if not isinstance(frame_bgr, np.ndarray):
        raise FrameError(f"{who}: expected {expected}, found {type(frame_bgr).__name__}")
    if frame_bgr.dtype != np.uint8:
        raise FrameError(
            f"{who}: expected {expected}, found dtype {frame_bgr.dtype} "
            f"with shape {frame_bgr.shape}"
        )
    if frame_bgr.ndim != 3 or frame_bgr.shape[2] != 3:
        raise FrameError(f"{who}: expected {expected}, found shape {frame_bgr.shape}")
    h, w = frame_bgr.shape[:2]
    if h == 0 or w == 0:
        raise FrameError(f"{who}: expected {expected}, found an empty frame {frame_bgr.shape}")
    if min(h, w) < MIN_FRAME_SIDE_PX:
        raise FrameError(
            f"{who}: expected {expected} with H, W ≥ {MIN_FRAME_SIDE_PX} px, "
            f"found shape {frame_bgr.shape}"
        )
    return np.ascontiguousarray(frame_bgr)


@dataclass(frozen=True)
class FloorMask:
    """Result of a floor segmenter, in image coordinates ``[row, col]`` (row 0 at the top).

    Three classes, each pixel in exactly one of them:

    * floor: ``floor`` is True — free floor the robot may drive on (seed 002's "white").
    * unknown: ``unknown`` is True — the pixel's class cannot be trusted (clipped exposure,
      or the whole frame when ``status == "unknown"``). Never to be treated as free.
    * obstacle: both False — seed 002's "black".

    Attributes:
        floor: H×W bool, True where the pixel is trusted free floor.
        unknown: H×W bool, True where the class cannot be trusted; disjoint from ``floor``.
        status: "ok" when the floor model was trusted; "unknown" when the frame as a whole
            cannot be segmented (then ``floor`` is all False and ``unknown`` all True).
        reason: why the status is "unknown" (human text), "" when "ok".
        image_unusable: the frame is "unknown" because the *image* is unusable (malformed,
            over- or underexposed: a covered, dead or blinded camera), not because the
            scene does not fit the floor model (a patterned floor ahead, clutter). Only
            the first kind counts towards a camera fault.
    """

    floor: NDArray[np.bool_]
    unknown: NDArray[np.bool_]
    status: FrameStatus
    reason: str = ""
    image_unusable: bool = False

    def __post_init__(self) -> None:
        if self.floor.shape != self.unknown.shape or self.floor.ndim != 2:
            raise ValueError(
                f"floor {self.floor.shape} and unknown {self.unknown.shape} must be the same H×W"
            )
        if self.floor.dtype != np.bool_ or self.unknown.dtype != np.bool_:
            raise ValueError("floor and unknown must be bool arrays")
        if bool(np.any(self.floor & self.unknown)):
            raise ValueError("a pixel cannot be both floor and unknown")
        if (self.status == "ok") == bool(self.reason):
            raise ValueError("reason must be given exactly when status is 'unknown'")
        if self.image_unusable and self.status == "ok":
            raise ValueError("image_unusable is for 'unknown' frames only")
        # Frozen all the way down: the result holds read-only views (the caller's arrays
        # keep their own flags).
        for name in ("floor", "unknown"):
            view = getattr(self, name).view()
            view.setflags(write=False)
            object.__setattr__(self, name, view)

    @property
    def obstacle(self) -> NDArray[np.bool_]:
        """H×W bool, True where the pixel is trusted not to be floor."""
        return ~(self.floor | self.unknown)

    def to_image(self) -> NDArray[np.uint8]:
        """Seed 002's binary output image: floor 255 (white), everything else 0 (black)."""
        return self.floor.astype(np.uint8) * np.uint8(255)

    @staticmethod
    def all_unknown(shape: tuple[int, int], reason: str, image_unusable: bool = False) -> FloorMask:
        """A frame-level "unknown" result of the given H×W shape (``image_unusable``: see
        the class)."""
        return FloorMask(
            floor=np.zeros(shape, dtype=np.bool_),
            unknown=np.ones(shape, dtype=np.bool_),
            status="unknown",
            reason=reason,
            image_unusable=image_unusable,
        )
