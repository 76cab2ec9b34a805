"""Floor perception from camera frames: pure compute, no I/O.

* :mod:`floorbot.vision.segmentation` — a frame in, a :class:`FloorMask` out: seed 002's
  local-moment method (:func:`segment_moments`, with :func:`segment_moments_direct`, its
  literal transcription, for tests and benchmarks) and seed 000's edge pipeline
  (:func:`segment_edges`, for comparison);
* :mod:`floorbot.vision.scan` — a floor mask to obstacle ranges through the calibration;
* :mod:`floorbot.vision.camera_perception` — the Perception the session uses.
"""

from floorbot.vision.frame import FloorMask, FrameError, ParamsError, VisionError, check_frame
from floorbot.vision.segmentation import (
    EdgeParams,
    MomentParams,
    segment_edges,
    segment_moments,
    segment_moments_direct,
)
from floorbot.vision.segmentation.moments import (
    central_m4_from_raw,
    local_moments,
    local_moments_direct,
)

__all__ = [
    "EdgeParams",
    "FloorMask",
    "FrameError",
    "MomentParams",
    "ParamsError",
    "VisionError",
    "central_m4_from_raw",
    "check_frame",
    "local_moments",
    "local_moments_direct",
    "segment_edges",
    "segment_moments",
    "segment_moments_direct",
]
