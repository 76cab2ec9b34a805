"""``--perception camera``: obstacle scans from camera frames (a Perception).

One step: grab a frame, segment the floor (seed 002's moments, or seed 000's edges), and
turn the floor mask into a virtual scan through the calibration profile
(:func:`floorbot.vision.scan.virtual_scan`). The perception reads only the profile and
the servo position it is given, never the simulator's truth.
"""

from __future__ import annotations

import dataclasses
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile
from floorbot.errors import HardwareFaultError
from floorbot.perception import VirtualScan
from floorbot.vision.camera_source import FrameSource
from floorbot.vision.frame import FloorMask, FrameError, ParamsError
from floorbot.vision.scan import (
    COLUMN_STEP_PX,
    MAX_RANGE_M,
    OUTLINE_RULES,
    REGION_RULES,
    ObstacleRules,
    virtual_scan,
)
from floorbot.vision.segmentation.edges import EdgeParams, segment_edges
from floorbot.vision.segmentation.fast import segment_moments
from floorbot.vision.segmentation.params import MomentParams

#: (width, height) [px] of the grey thumbnail the view change is measured on.
THUMBNAIL_SIZE = (40, 30)

Segmenter = Literal["moments", "edges"]
SEGMENTERS: tuple[Segmenter, ...] = ("moments", "edges")


def segment(
    segmenter: Segmenter, frame: NDArray[np.uint8], params: CameraPerceptionParams | None = None
) -> FloorMask:
    """One frame through the named segmenter, with the parameters ``params`` holds (the
    defaults when None).

    Raises:
        FrameError: the frame is not an H×W×3 uint8 array.
    """
    p = params or CameraPerceptionParams()
    if segmenter == "edges":
        return segment_edges(frame, p.edge_params)
    return segment_moments(frame, p.moment_params)


def obstacle_rules_for(segmenter: Segmenter) -> ObstacleRules:
    """What counts as an obstacle in a segmenter's masks: the moments segmenter gives
    regions (:data:`REGION_RULES`), the edges segmenter outlines (:data:`OUTLINE_RULES`)."""
    return OUTLINE_RULES if segmenter == "edges" else REGION_RULES


@dataclass(frozen=True)
class CameraPerceptionParams:
    """Attributes:
    segmenter: "moments" (seed 002, the default) or "edges" (seed 000, for comparison).
    moment_params, edge_params: the segmenters' parameters.
    max_range_m: [m] seed 002's "large distance (e.g. 250)" [cm] when nothing is seen.
    column_step_px: [px] image columns per ray of the scan.
    obstacle_rules: what counts as an obstacle in the masks
        (:class:`floorbot.vision.scan.ObstacleRules`); None: the segmenter's
        (:func:`obstacle_rules_for`).
    change_frames: the view change (``VirtualScan.view_change_levels``) compares each new
        frame with the one this many frames before: 5, a third of a second at 15 frames/s,
        in which a robot driving at 0.2 m/s moves 7 cm and its view changes by about a
        grey level or more, while a still robot's view changes only by the sensor noise
        (``bench/view_change.py``).
    max_bad_frames: unusable images in a row (malformed, over- or underexposed:
        ``FloorMask.image_unusable``) after which the camera counts as failed: 25, 1.7 s
        at 15 frames/s — long enough to pan away from a glare, short enough that a robot
        whose camera is covered or dead does not sit there for long. Frames "unknown"
        because the scene does not fit the floor model (a patterned floor ahead) are not
        camera faults: they neither count nor reset the count.
    """

    segmenter: Segmenter = "moments"
    moment_params: MomentParams = field(default_factory=MomentParams)
    edge_params: EdgeParams = field(default_factory=EdgeParams)
    max_range_m: float = MAX_RANGE_M
    column_step_px: int = COLUMN_STEP_PX
    obstacle_rules: ObstacleRules | None = None
    change_frames: int = 5
    max_bad_frames: int = 25

    def __post_init__(self) -> None:
        if self.segmenter not in SEGMENTERS:
            raise ParamsError(f"segmenter: expected one of {SEGMENTERS}, found {self.segmenter!r}")
        if self.change_frames < 1:
            raise ParamsError(f"change_frames: expected ≥ 1, found {self.change_frames}")
        if self.max_bad_frames < 1:
            raise ParamsError(f"max_bad_frames: expected ≥ 1, found {self.max_bad_frames}")


@dataclass(frozen=True)
class StepTiming:
    """Wall time of the last step's stages [ms] (for evaluation and benchmarks)."""

    grab_ms: float
    segment_ms: float
    scan_ms: float

    @property
    def total_ms(self) -> float:
        """[ms] segment + scan: the perception's own compute."""
        return self.segment_ms + self.scan_ms


class CameraPerception:
    """Virtual scans from a camera (a :class:`floorbot.perception.Perception`).

    Bad input and faults — the robot stops rather than drive blind:

    * A single unusable frame — not H×W×3 uint8 (the segmenter's FrameError), or one the
      segmenter calls "unknown" as a whole (black, saturated, wildly non-uniform) — gives
      an all-unknown scan: ``known`` False and range 0 on every ray, which every strategy
      reads as an obstacle at the camera, so it stops.
    * ``max_bad_frames`` unusable *images* in a row (malformed, badly exposed) raise
      HardwareFaultError (the session then stops the robot and ends); one segmented
      frame resets the count. Unknown pixels inside a usable frame are not "bad": the
      scan marks their rays not known.
    * A camera that stops delivering: the source's HardwareFaultError passes through.

    Args:
        source: the camera (``grab()`` -> H×W×3 uint8 BGR).
        profile: the calibration profile (scaled to the frame size as needed).
        pan_rad: the camera's pan now [rad, + = left], asked after each grab, e.g.
            ``lambda: profile.servo.pan_rad(robot.servo_deg)``.
        params: see :class:`CameraPerceptionParams`.
        timer: seconds from an arbitrary origin, for the step timings only.

    Attributes:
        last_mask: the floor mask of the last step (an all-unknown one after a bad frame),
            None before the first.
        last_timing: the stage timings of the last step, None before the first.
        bad_frames: unusable frames in a row so far.
    """

    name = "camera"

    def __init__(
        self,
        source: FrameSource,
        profile: CameraProfile,
        pan_rad: Callable[[], float],
        params: CameraPerceptionParams | None = None,
        timer: Callable[[], float] = time.perf_counter,
    ) -> None:
        self.source = source
        self.profile = profile
        self.params = params or CameraPerceptionParams()
        self._pan_rad = pan_rad
        self._timer = timer
        self.last_mask: FloorMask | None = None
        self.last_timing: StepTiming | None = None
        self.bad_frames = 0
        self._last_frame_count: int | None = None
        self._last_scan: VirtualScan | None = None
        self._thumbnails: deque[NDArray[np.float32]] = deque(maxlen=self.params.change_frames + 1)

    def scan(self) -> VirtualScan:
        """Obstacles as the camera sees them now (see the class docstring for faults)."""
        p = self.params
        t0 = self._timer()
        frame = self.source.grab()
        count = getattr(self.source, "frame_count", None)
        if count is not None and count == self._last_frame_count and self._last_scan is not None:
            # The source had no newer frame (it delivers at its frame rate, slower than
            # the loop): the same image, taken at the same pan, gives the same scan.
            return self._last_scan
        pan = self._pan_rad()
        t1 = self._timer()
        try:
            mask = segment(p.segmenter, frame, p)
        except FrameError as exc:
            mask = FloorMask.all_unknown(
                self._expected_shape(), f"unusable frame: {exc}", image_unusable=True
            )
        t2 = self._timer()
        rules = p.obstacle_rules or obstacle_rules_for(p.segmenter)
        result = virtual_scan(mask, self.profile, pan, p.max_range_m, p.column_step_px, rules)
        t3 = self._timer()
        if mask.status == "ok":  # a well-formed frame: its view can be compared
            result = dataclasses.replace(result, view_change_levels=self._view_change(frame))
        else:  # no view to compare: the next frames start afresh
            self._thumbnails.clear()
        self.last_mask = mask
        self.last_timing = StepTiming(
            grab_ms=1e3 * (t1 - t0), segment_ms=1e3 * (t2 - t1), scan_ms=1e3 * (t3 - t2)
        )
        if mask.image_unusable:
            self.bad_frames += 1
            if self.bad_frames >= p.max_bad_frames:
                raise HardwareFaultError(
                    f"camera: {self.bad_frames} unusable frames in a row "
                    f"(last: {mask.reason}); stopping rather than driving blind"
                )
        elif mask.status == "ok":
            self.bad_frames = 0
        self._last_frame_count, self._last_scan = count, result
        return result

    def _view_change(self, frame: NDArray[np.uint8]) -> float | None:
        """Mean absolute change [grey levels] of a 40×30 grey thumbnail (area averages:
        the sensor noise mostly averages out) since ``change_frames`` frames ago; None
        until there are that many."""
        grey = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
        thumbnail = np.asarray(
            cv2.resize(grey, THUMBNAIL_SIZE, interpolation=cv2.INTER_AREA), dtype=np.float32
        )
        self._thumbnails.append(thumbnail)
        if len(self._thumbnails) < (self._thumbnails.maxlen or 0):
            return None
        return float(cv2.norm(thumbnail, self._thumbnails[0], cv2.NORM_L1)) / thumbnail.size

    def close(self) -> None:
        """Release the camera."""
        self.source.close()

    def _expected_shape(self) -> tuple[int, int]:
        """(H, W) of the all-unknown mask for a malformed frame: the last good size."""
        if self.last_mask is not None:
            h, w = self.last_mask.floor.shape
            return int(h), int(w)
        i = self.profile.intrinsics
        return i.height_px, i.width_px
