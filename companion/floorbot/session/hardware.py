"""The session on the robot: pyserial on the Uno's port, the camera (or recorded
footage standing in for it), the wall clock; wired like every session
(:mod:`floorbot.session.wiring`).

With ``floorbot sim-uno`` (the real Uno firmware in simavr on a pseudo-terminal) and a
video file as the camera, this is a complete dry run of the hardware path.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from floorbot.calibration.camera import CameraProfile
from floorbot.clock import WallClock
from floorbot.control.navigation import ORIGIN
from floorbot.link.transport import SerialTransport
from floorbot.mapping.map_file import OccupancyPlan
from floorbot.planning.zones import ZoneSet
from floorbot.robot_profile import RobotProfile
from floorbot.session.loop import SessionControl
from floorbot.session.state import SavedState
from floorbot.session.wiring import (
    RecordSpec,
    SessionConfig,
    SessionMonitor,
    SessionParts,
    SessionResult,
    StrategyName,
    run_wired_session,
)
from floorbot.vision.camera_perception import Segmenter
from floorbot.vision.footage import open_camera


@dataclass(frozen=True)
class RobotRun:
    """A session on the robot.

    Attributes:
        port: the Uno's serial port.
        camera: the camera: a device number, a device path, a video file or a folder of
            images (:func:`~floorbot.vision.camera_source.open_camera`).
        fps: frames per second of an image folder or a video file (None: their default).
        profile, calibration: the robot and its camera.
        duration_s: [s] the longest the session may last.
        strategy: "dijkstra" or "reactive".
        prior_map: a map of the home, or None to explore (the map frame is then the
            robot's start pose).
        start_known: with a map: the robot starts where the map was made (its origin).
        zones: no-go zones and zones to clean, or None.
        segmenter: how the floor is found in the frames.
    """

    port: str
    camera: str
    fps: float | None
    profile: RobotProfile
    calibration: CameraProfile
    duration_s: float
    strategy: StrategyName = "dijkstra"
    prior_map: OccupancyPlan | None = None
    start_known: bool = True
    zones: ZoneSet | None = None
    segmenter: Segmenter = "moments"


def clean_on_robot(
    run: RobotRun,
    record: RecordSpec | None,
    resume: SavedState | None = None,
    monitors: Sequence[SessionMonitor] = (),
    control: SessionControl | None = None,
) -> SessionResult:
    """Open the camera, wire the session on the serial port and run it.

    Raises:
        HardwareFaultError: the camera cannot be opened.
        LinkError: the robot cannot be reached (nothing was recorded).
    """
    size = (run.calibration.intrinsics.width_px, run.calibration.intrinsics.height_px)
    clock = WallClock()
    camera = open_camera(run.camera, size=size, fps=run.fps, clock=clock)
    config = SessionConfig(
        profile=run.profile,
        duration_s=run.duration_s,
        strategy=run.strategy,
        prior_map=run.prior_map,
        start=ORIGIN if (run.prior_map is None or run.start_known) else None,
        zones=run.zones,
        calibration=run.calibration,
        segmenter=run.segmenter,
        camera_label=str(run.camera),
    )
    parts = SessionParts(lambda: SerialTransport(run.port), clock, run.port, camera=camera)
    try:
        return run_wired_session(config, parts, record=record, resume=resume,
                                 monitors=monitors, control=control)  # fmt: skip
    finally:
        camera.close()
