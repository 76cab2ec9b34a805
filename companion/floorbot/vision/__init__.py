"""Floor segmentation of camera frames: pure compute, no I/O.

Two segmenters with the same result type :class:`FloorMask`:

* :func:`segment_moments` — seed 002's local-moment method (fast), with
  :func:`segment_moments_direct`, its literal transcription, for tests and benchmarks;
* :func:`segment_edges` — seed 000's edge pipeline, for comparison.
"""

from floorbot.vision.edges import EdgeParams, segment_edges
from floorbot.vision.frame import FloorMask, FrameError, ParamsError, VisionError, check_frame
from floorbot.vision.moment_direct import segment_moments_direct
from floorbot.vision.moment_params import MomentParams
from floorbot.vision.moment_segment import segment_moments
from floorbot.vision.moments import central_m4_from_raw, local_moments, local_moments_direct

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
