"""``--perception camera``: obstacle scans from camera frames (a Perception).

One step: grab a frame, segment the floor (the fused segmenter by default: seed 002's
moments with the calibration's horizon, seed 000's boundary edges and the learnt floor;
or either seed's method alone), and turn the floor mask into a virtual scan through the
calibration profile (:func:`floorbot.vision.scan.virtual_scan`). The perception reads only
the profile, the servo position and the believed pose it is given, never the simulator's
truth.

With a ``pose_source`` (the believed pose of the axle centre in a fixed frame), the floor
under the robot's footprint is floor for sure: the pixels that showed it in an earlier
frame, traced through the calibration and the pose change
(:func:`floorbot.vision.floor_memory.footprint_pixels`), teach the learnt floor model
(:class:`~floorbot.vision.floor_memory.FloorMemory`). Without one, every frame is
segmented on its own.
"""

from __future__ import annotations

import dataclasses
import math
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
from floorbot.geometry import Pose2D
from floorbot.perception import VirtualScan
from floorbot.robot_profile import Footprint
from floorbot.vision.camera_source import FrameSource
from floorbot.vision.floor_memory import FloorMemory, MemoryParams, footprint_pixels, grid_colours
from floorbot.vision.floor_motion import FloorMotion, FloorMotionParams
from floorbot.vision.frame import FloorMask, FrameError, ParamsError
from floorbot.vision.fused import (
    FusedParams,
    connected_from_bottom,
    fused_min_rows,
    segment_fused,
)
from floorbot.vision.geometry import (
    FloorGeometry,
    bottom_columns,
    floor_geometry,
    unknown_where_floor_rises,
)
from floorbot.vision.parallax import ParallaxParams, View, baseline_m, clear_markings, view_of
from floorbot.vision.persistence import PersistenceParams, Seen, hold_new_feet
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
from floorbot.vision.visual_yaw import VisualYaw, VisualYawParams

#: (width, height) [px] of the grey thumbnail the view change is measured on.
THUMBNAIL_SIZE = (40, 30)

Segmenter = Literal["fused", "moments", "edges"]
SEGMENTERS: tuple[Segmenter, ...] = ("fused", "moments", "edges")


def segment(
    segmenter: Segmenter,
    frame: NDArray[np.uint8],
    params: CameraPerceptionParams | None = None,
    geometry: FloorGeometry | None = None,
    memory: FloorMemory | None = None,
    connected: bool = True,
) -> FloorMask:
    """One frame through the named segmenter, with the parameters ``params`` holds (the
    defaults when None); ``geometry`` (the calibration's horizon), ``memory`` (the
    learnt floor) and ``connected`` (its last step, :func:`~floorbot.vision.fused.
    connected_from_bottom`) are for the fused segmenter, which skips those steps without
    them.

    Raises:
        FrameError: the frame is not an H×W×3 uint8 array.
    """
    p = params or CameraPerceptionParams()
    if segmenter == "edges":
        return segment_edges(frame, p.edge_params)
    if segmenter == "moments":
        return segment_moments(frame, p.moment_params)
    return segment_fused(frame, p.fused_params, geometry, memory, connected)


def obstacle_rules_for(segmenter: Segmenter) -> ObstacleRules:
    """What counts as an obstacle in a segmenter's masks: the moments segmenter gives
    regions (:data:`REGION_RULES`), the edges segmenter outlines (:data:`OUTLINE_RULES`)."""
    return OUTLINE_RULES if segmenter == "edges" else REGION_RULES


@dataclass(frozen=True)
class CameraPerceptionParams:
    """Attributes:
    segmenter: "moments" (the default: seed 002's method), "fused"
        (:mod:`floorbot.vision.fused`: better on real photos, but with a pose its learnt
        floor also fits a white wall over light tiles and the shaded floor under raised
        furniture: missed stops on the approaches of bench/perception_path.py, and per
        frame twice the moments' phantom stops) or "edges" (seed 000 alone). With a pose
        source the moments with the parallax and persistence checks stop for nothing in
        5 % of the apartment path's frames, missing nothing (docs/vision.md).
    moment_params, edge_params, fused_params: the segmenters' parameters.
    memory_params: the learnt floor's (:class:`FloorMemory`).
    trace_min_m, trace_max_m: [m] the learnt floor takes the footprint's pixels from the
        latest earlier frame taken this far (0.25-1.2 m) from where the robot stands now:
        nearer, the footprint is still under or beside the camera; farther, it is a few
        rows at the horizon.
    history_frames: earlier frames (their block colours and poses) kept for the tracing
        and the parallax check.
    visual_yaw: the visual gyro's parameters (:mod:`floorbot.vision.visual_yaw`: the
        body's yaw between frames, ``VirtualScan.view_yaw_rad``); None: off.
    floor_motion: the visual speedometer's parameters (:mod:`floorbot.vision.
        floor_motion`: the body's forward motion between frames from the floor's
        texture, ``VirtualScan.view_advance_m``); None: off.
    parallax: the parallax check's parameters (:mod:`floorbot.vision.parallax`: floor
        markings — a rug's border, a change of floor material, a shaded patch — told from
        standing obstacles by how they move against an earlier view); None: off. Only
        with a pose source.
    persistence: the persistence check's parameters (:mod:`floorbot.vision.persistence`:
        a foot where the previous frame saw only floor waits a frame); None: off. Only
        with a pose source.
    foot_cut: the moments' floor climbing a face of its colour ends at the face's foot
        (:func:`floorbot.vision.geometry.unknown_where_floor_rises`, ``cut_at_foot``, where
        it is measured). Off by default: fewer missed stops on the approaches to walls,
        but five apartment cleans with it cleaned less (31.6 % against 37.8 %).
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
    fused_params: FusedParams = field(default_factory=FusedParams)
    memory_params: MemoryParams = field(default_factory=MemoryParams)
    trace_min_m: float = 0.25
    trace_max_m: float = 1.2
    history_frames: int = 40
    parallax: ParallaxParams | None = field(default_factory=ParallaxParams)
    visual_yaw: VisualYawParams | None = field(default_factory=VisualYawParams)
    floor_motion: FloorMotionParams | None = field(default_factory=FloorMotionParams)
    persistence: PersistenceParams | None = field(default_factory=PersistenceParams)
    foot_cut: bool = False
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
        if not 0.0 <= self.trace_min_m < self.trace_max_m:
            raise ParamsError(
                "trace_min_m, trace_max_m: expected 0 ≤ min < max, found "
                f"{self.trace_min_m}, {self.trace_max_m}"
            )
        if self.history_frames < 1:
            raise ParamsError(f"history_frames: expected ≥ 1, found {self.history_frames}")


@dataclass(frozen=True)
class StepTiming:
    """Wall time of the last step's stages [ms] (for evaluation and benchmarks)."""

    grab_ms: float
    segment_ms: float
    scan_ms: float
    parallax_ms: float = 0.0

    @property
    def total_ms(self) -> float:
        """[ms] segment + parallax check + scan: the perception's own compute."""
        return self.segment_ms + self.parallax_ms + self.scan_ms


@dataclass(frozen=True)
class _Seen:
    """An earlier frame, for the footprint tracing: where it was taken from, its size
    (width, height) [px], the (a, b, L) of its blocks and which blocks were well exposed."""

    pose: Pose2D
    pan_rad: float
    size_px: tuple[int, int]
    colours: tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.float32]]
    usable: NDArray[np.bool_]


def _usable_blocks(frame: NDArray[np.uint8], step_px: int) -> NDArray[np.bool_]:
    """Blocks whose mean has no channel clipped (≥ 250) or dark (≤ 12): their colour is
    the surface's."""
    h, w = frame.shape[:2]
    size = (math.ceil(w / step_px), math.ceil(h / step_px))
    small = cv2.resize(frame, size, interpolation=cv2.INTER_AREA)
    exposed = np.asarray(cv2.inRange(small, (13, 13, 13), (249, 249, 249)), np.uint8)
    return exposed > 0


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
        pose_source: the believed pose of the robot's axle centre in a fixed frame (the
            odometry or map frame) now, None when it is not known; asked after each
            grab. None (no source): the learnt floor is off, frames stand alone.
        footprint: the robot's outline (the floor under it is floor for sure).

    Attributes:
        last_mask: the floor mask of the last step (an all-unknown one after a bad frame),
            None before the first.
        last_timing: the stage timings of the last step, None before the first.
        bad_frames: unusable frames in a row so far.
        memory: the learnt floor colours (fed only with a pose source).
    """

    name = "camera"

    def __init__(
        self,
        source: FrameSource,
        profile: CameraProfile,
        pan_rad: Callable[[], float],
        params: CameraPerceptionParams | None = None,
        timer: Callable[[], float] = time.perf_counter,
        pose_source: Callable[[], Pose2D | None] | None = None,
        footprint: Footprint | None = None,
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
        self._pose_source = pose_source
        outline = footprint or Footprint()
        hx, hy, cx = 0.5 * outline.length_m, 0.5 * outline.width_m, outline.centre_offset_x_m
        self._footprint_xy_m = ((cx - hx, -hy), (cx + hx, -hy), (cx + hx, hy), (cx - hx, hy))
        self.memory = FloorMemory(self.params.memory_params)
        self._history: deque[_Seen] = deque(maxlen=self.params.history_frames)
        self._views: deque[View] = deque(maxlen=self.params.history_frames)
        self._seen: Seen | None = None
        self._yaw = (
            None if self.params.visual_yaw is None else VisualYaw(profile, self.params.visual_yaw)
        )
        motion = self.params.floor_motion
        self._meter = None if motion is None else FloorMotion(profile, motion)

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
        pose = self._pose_source() if self._pose_source is not None else None
        t1 = self._timer()
        try:
            geometry = None
            if frame.ndim == 3 and min(frame.shape[:2]) > 0:
                geometry = floor_geometry(self.profile, frame.shape[1], frame.shape[0], pan)
            memory = self.memory if self._pose_source is not None else None
            # the fused segmenter's column rule comes after the parallax check
            mask = segment(p.segmenter, frame, p, geometry, memory, connected=False)
            if p.segmenter == "moments":  # (fused: its own step 3; edges: outlines)
                # a face of the floor's colour filling the view is not floor
                mask = unknown_where_floor_rises(mask, geometry, self._bottom_learnt(frame), frame,
                                                 p.foot_cut)  # fmt: skip
        except FrameError as exc:
            mask = FloorMask.all_unknown(
                self._expected_shape(), f"unusable frame: {exc}", image_unusable=True
            )
        t2 = self._timer()
        rules = p.obstacle_rules or obstacle_rules_for(p.segmenter)
        if mask.status == "ok" and pose is not None and p.parallax is not None:
            checked = self._parallax(mask, frame, pose, pan, rules, p.parallax)
            if p.segmenter == "fused":  # the floor the check found is floor for sure
                self._learn_blocks(frame, checked.floor & ~mask.floor)
            mask = checked
        if pose is not None and p.persistence is not None:
            previous, self._seen = self._seen, Seen(mask, pose, pan)
            if previous is not None:
                mask = hold_new_feet(mask, pose, pan, previous, self.profile, rules,
                                     p.persistence, p.max_range_m)  # fmt: skip
        if p.segmenter == "fused":
            mask = connected_from_bottom(mask, fused_min_rows(p.fused_params, mask.floor.shape[0]))
        t2b = self._timer()
        image = frame if mask.status == "ok" else None  # "ok": a well-formed frame
        result = virtual_scan(mask, self.profile, pan, p.max_range_m, p.column_step_px, rules,
                              image)  # fmt: skip
        t3 = self._timer()
        if not mask.image_unusable:
            # a well-formed image: its view can be compared, whatever the segmentation
            # made of it (a face filling the view leaves the frame "unknown" as a whole,
            # and exactly then the robot pinned against it must know it does not turn:
            # in an apartment session, 1.5 s of such frames let the wheels' turn in place
            # through, 110° of heading that was never turned)
            yaw = None if self._yaw is None else self._yaw.step(frame, pan)
            advance = None if self._meter is None else self._meter.step(frame, pan, yaw)
            result = dataclasses.replace(
                result,
                view_change_levels=self._view_change(frame),
                view_yaw_rad=yaw,
                view_advance_m=advance,
                view_key=None if self._yaw is None else self._yaw.last_key,
            )
            if pose is not None and mask.status == "ok":
                self._learn(frame, pose, pan)
        else:  # no view to compare: the next frames start afresh
            self._thumbnails.clear()
            if self._yaw is not None:
                self._yaw.reset()
            if self._meter is not None:
                self._meter.reset()
        self.last_mask = mask
        self.last_timing = StepTiming(
            grab_ms=1e3 * (t1 - t0),
            segment_ms=1e3 * (t2 - t1),
            scan_ms=1e3 * (t3 - t2b),
            parallax_ms=1e3 * (t2b - t2),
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

    def _bottom_learnt(self, frame: NDArray[np.uint8]) -> NDArray[np.bool_] | None:
        """(W,) bool: the image's bottom has a colour the learnt floor has had, per column;
        None before the learnt floor is ready (or without a pose source)."""
        if self._pose_source is None or not self.memory.ready:
            return None
        step = self.params.moment_params.step_px
        blocks = self.memory.floor_like(*grid_colours(frame[-step:], step))  # the bottom only
        return bottom_columns(blocks, step, frame.shape[1])

    def _parallax(
        self,
        mask: FloorMask,
        frame: NDArray[np.uint8],
        pose: Pose2D,
        pan: float,
        rules: ObstacleRules,
        params: ParallaxParams,
    ) -> FloorMask:
        """``mask`` with the floor markings the parallax check finds against the latest
        earlier view taken ``params.min_baseline_m``-``max_baseline_m`` away made floor;
        this frame's view joins the history."""
        now = view_of(frame, pose, pan, params)
        h, w = mask.floor.shape
        camera = self.profile.scaled(w, h)
        for past in reversed(self._views):
            if past.grey.shape != now.grey.shape:
                continue
            moved = baseline_m(camera, now, past)
            if params.min_baseline_m <= moved <= params.max_baseline_m:
                mask = clear_markings(mask, now, past, camera, rules, params,
                                      self.params.max_range_m)  # fmt: skip
                break
        self._views.append(now)
        return mask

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

    def _learn(self, frame: NDArray[np.uint8], pose: Pose2D, pan: float) -> None:
        """The floor under the footprint now, as the latest frame taken trace_min_m to
        trace_max_m from here saw it, teaches the learnt floor; this frame joins the
        history."""
        p = self.params
        step = p.fused_params.moment_params.step_px
        for seen in reversed(self._history):
            moved = math.hypot(pose.x_m - seen.pose.x_m, pose.y_m - seen.pose.y_m)
            if p.trace_min_m <= moved <= p.trace_max_m:
                camera = self.profile.scaled(seen.size_px[0], seen.size_px[1])
                under = footprint_pixels(camera, seen.colours[0].shape, step, seen.pan_rad,
                                         seen.pose, pose, self._footprint_xy_m)  # fmt: skip
                under &= seen.usable
                self.memory.update(*(c[under] for c in seen.colours))
                break
        h, w = frame.shape[:2]
        colours = grid_colours(frame, step)
        self._history.append(_Seen(pose, pan, (w, h), colours, _usable_blocks(frame, step)))

    def _learn_blocks(self, frame: NDArray[np.uint8], floor: NDArray[np.bool_]) -> None:
        """The blocks of the moment grid whose centre pixel is in ``floor`` (H×W) teach
        the learnt floor."""
        if not floor.any():
            return
        step = self.params.fused_params.moment_params.step_px
        centre = floor[step // 2 :: step, step // 2 :: step]
        colours = grid_colours(frame, step)
        rows, cols = centre.shape
        picked = np.zeros(colours[0].shape, dtype=np.bool_)
        picked[:rows, :cols] = centre
        picked &= _usable_blocks(frame, step)
        self.memory.update(*(c[picked] for c in colours))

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
