"""One wiring for every cleaning session, on the robot and in simulation.

The caller hands in the robot's side (:class:`SessionParts`: how to open the link, the
clock, the camera's frames or a stand-in perception, and optionally a ground truth) and
what the session is (:class:`SessionConfig`); :func:`run_wired_session` builds the robot's
belief (:class:`~floorbot.control.navigation.Navigation`), the strategy, the perception
and the run record, runs the session loop, and returns the outcome with its typed report.
On hardware the parts are pyserial, the camera and the wall clock
(:mod:`floorbot.session.hardware`); in simulation :mod:`floorbot.sim.run` hands in the
simulated cable, its rendered camera (or oracle) and its virtual clock, and its ground
truth (:class:`GroundTruth`), which adds to the report, the record and the saved state
but is never read to decide anything.

Time: every part sees the session clock (:class:`SessionClock`), which a resumed session
continues where the saved state left it, so the times the parts keep stay meaningful.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import shutil
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, Protocol

from floorbot.calibration.camera import CameraProfile
from floorbot.clock import Clock
from floorbot.control.coverage import CoverageState, CoverageStrategy
from floorbot.control.navigation import ORIGIN, Navigation, NavigationState, PoseSource
from floorbot.control.reactive import ReactiveStrategy
from floorbot.geometry import Pose2D
from floorbot.link.codes import Capability, EventCode, LookPreset
from floorbot.link.protocol import HelloInfo
from floorbot.link.robot import Robot
from floorbot.link.status import RobotEvent
from floorbot.link.transport import Transport
from floorbot.mapping.grid import GridState
from floorbot.mapping.map_file import OccupancyPlan
from floorbot.perception import Perception
from floorbot.planning.zones import ZoneSet
from floorbot.robot_profile import RobotProfile
from floorbot.session.loop import (
    EventLog,
    SessionControl,
    SessionEvent,
    SessionHooks,
    SessionOutcome,
    Strategy,
    run_session,
    sigint_deferred,
)
from floorbot.session.plots import robot_map_job
from floorbot.session.recorder import (
    FrameTap,
    RunRecorder,
    ScanTap,
    new_run_folder,
    read_trajectory,
    report_bytes,
    write_report,
    write_session_file,
)
from floorbot.session.report import (
    CameraSummary,
    FirmwareCounters,
    LocalizationSummary,
    ReportSection,
    ResumeSummary,
    RobotSummary,
    RunReport,
    map_summary,
)
from floorbot.session.state import (
    MAPS_FILE,
    MAPS_PERIOD_S,
    STATE_FILE,
    STATE_PERIOD_S,
    SavedState,
    encode_maps,
    encode_state,
)
from floorbot.vision.camera_perception import CameraPerception, CameraPerceptionParams, Segmenter
from floorbot.vision.camera_source import FrameSource
from floorbot.vision.frame import FloorMask
from floorbot.vision.scan import virtual_scan

StrategyName = Literal["dijkstra", "reactive"]
#: [s] the firmware's link watchdog's worst case: how long a robot whose companion died
#: may go on with its last command.
WATCHDOG_S = 0.25


class SessionClock:
    """The session's clock: the base clock less an origin, so that a resumed session's
    clock reads on from where the saved state was taken (a :class:`~floorbot.clock.Clock`).

    Args:
        base: the wall clock, or the simulator's.
        now_s: [s] what the session clock reads now (0 for a new session).
    """

    def __init__(self, base: Clock, now_s: float = 0.0) -> None:
        self.base = base
        self._origin_s = base.now() - now_s

    def now(self) -> float:
        """[s] session clock time."""
        return self.base.now() - self._origin_s

    def sleep(self, seconds: float) -> None:
        """Let ``seconds`` [s] pass on the base clock."""
        self.base.sleep(seconds)


@dataclass(frozen=True)
class SessionConfig:
    """What a session is, the same on hardware and in simulation.

    Attributes:
        profile: the robot (body, motion constants, firmware settings).
        duration_s: [s] the longest the session may last (all continuations told).
        strategy: "dijkstra" (the coverage planner with the robot's map and localizer) or
            "reactive" (drive straight, turn away from obstacles: the baseline).
        prior_map: a map of the home (map frame), or None to explore and clean together.
        start: the start pose in the map frame; None: unknown (with a map only).
        zones: no-go zones and zones to clean, or None.
        calibration: the camera profile perception uses.
        segmenter: how the camera perception finds the floor.
        camera_label: where the frames come from, for the report ("camera 0",
            "footage.mp4", "simulated camera").
        localization: the name of what localizes ("localizer", or a test double's).
        explore_only: map the home and stop (``floorbot map``; dijkstra only).
    """

    profile: RobotProfile
    duration_s: float
    strategy: StrategyName = "dijkstra"
    prior_map: OccupancyPlan | None = None
    start: Pose2D | None = ORIGIN
    zones: ZoneSet | None = None
    calibration: CameraProfile = field(default_factory=CameraProfile)
    segmenter: Segmenter = "moments"
    camera_label: str = "camera"
    localization: str = "localizer"
    explore_only: bool = False


@dataclass(frozen=True)
class SessionParts:
    """The robot's side of a session.

    Attributes:
        transport_factory: opens the link (the serial port, the simulated cable).
        clock: the wall clock, or the simulator's virtual one.
        port: the link's name, for the report.
        camera: the camera's frames (then perception is the camera pipeline), or None.
        perception: a stand-in for perception given the Robot (the simulator's ground-
            truth ranges), used when ``camera`` is None.
        pose_source: a stand-in for the localizer (the simulator's true pose), or None.
        truth: what someone outside the robot knows of the session, or None.
    """

    transport_factory: Callable[[], Transport]
    clock: Clock
    port: str
    camera: FrameSource | None = None
    perception: Callable[[Robot], Perception] | None = None
    pose_source: PoseSource | None = None
    truth: GroundTruth | None = None


@dataclass(frozen=True)
class RecordSpec:
    """Where the run record goes.

    Attributes:
        base: runs/ (a new session's folder is made in it, named by the time and ``label``).
        label: the folder name's end ("apartment-seed0", "robot-ttyACM0").
        arguments: the resolved command line (session.json, for ``--resume``).
        folder: a resumed session's existing folder (``base`` and ``label`` unused).
    """

    base: Path
    label: str
    arguments: dict[str, object]
    folder: Path | None = None


@dataclass
class SessionView:
    """A running session as monitors (the progress line, the live page) and the ground
    truth see it; only the session's thread reads it."""

    config: SessionConfig
    robot: Robot
    perception: Perception
    strategy: Strategy
    navigation: Navigation | None
    log: EventLog
    clock: SessionClock
    tap: FrameTap | None
    control: SessionControl
    scans: ScanTap
    truth: GroundTruth | None = None
    folder: Path | None = None
    hello: HelloInfo | None = None  # the firmware's, at the first handshake

    def elapsed_s(self) -> float:
        """[s] session time so far."""
        return self.log.elapsed_s()

    def state_text(self) -> str:
        """What the robot is doing, in a word or three."""
        if self.control.estop_requested:
            return "emergency stop"
        if not self.robot.connected:
            return "link down"
        nav = self.navigation
        if nav is not None and not nav.localized:
            return "lost: looking"
        if isinstance(self.strategy, CoverageStrategy):
            return "exploring" if self.strategy.to_state().phase == "explore" else "cleaning"
        return "cleaning"

    def link_text(self) -> str:
        """The link's health in a few words: up or down, and how often it stumbled."""
        if not self.robot.connected:
            return "down, reconnecting"
        c = self.robot.counters
        trouble = c.timeouts + c.crc_errors + c.framing_errors + c.disconnects
        return "ok" if trouble == 0 else f"ok ({trouble} errors, {c.reconnects} reconnects)"

    def believed_coverage_percent(self) -> float | None:
        """The believed swept share of the known floor [%] (None without a map)."""
        if self.navigation is None:
            return None
        return map_summary(self.navigation).believed_coverage_percent


class SessionMonitor(Protocol):
    """Something that watches a running session (the progress line, the live page)."""

    def start(self, view: SessionView) -> None:
        """The session is connected."""
        ...

    def tick(self, view: SessionView) -> None:
        """Between the strategy's steps (often: be quick, keep your own pace)."""
        ...

    def close(self, view: SessionView, result: SessionResult | None) -> None:
        """The session is over (``result`` None: it failed before it ran)."""
        ...


class GroundTruth(ReportSection, Protocol):
    """What someone outside the robot knows of the session (the simulator's truth).

    It adds to the report (:meth:`report_fields`), the record (its own files), the
    progress line and the saved state; the session never reads it to decide anything.
    """

    def start(self, view: SessionView, keep_until_s: float | None) -> None:
        """The session is connected; ``view.folder`` is the run folder (None: no record;
        ``keep_until_s``: a resumed record's rows up to then [s] stay)."""
        ...

    def tick(self, view: SessionView) -> None:
        """Between the strategy's steps (cheap: append its rows)."""
        ...

    def plot_job(self, view: SessionView) -> Callable[[], None] | None:
        """A job drawing its pictures into the run folder (now and then, and at the end),
        run in the record's writer thread: it must hold copies of what it draws, taken
        now. None: nothing to draw."""
        ...

    def close(self) -> None:
        """Close its files."""
        ...

    def progress_text(self) -> str:
        """A few words for the progress line."""
        ...

    def to_state(self) -> tuple[object, object]:
        """(small, large) state dataclasses for ``--resume``."""
        ...

    def restore(self, saved: SavedState) -> None:
        """Hold the saved state again (before the session connects)."""
        ...


@dataclass
class SessionResult:
    """A finished session: how it ended, its report, where its record is, and its parts."""

    outcome: SessionOutcome
    report: RunReport
    folder: Path | None
    robot: Robot
    perception: Perception
    strategy: Strategy
    navigation: Navigation | None
    log: EventLog
    wall_time_s: float


@dataclass(frozen=True)
class SessionBookkeeping:
    """The session's own state: its start on the session clock [s] and its history of
    continuations (session times [s] each began, and the state each started from)."""

    start_s: float
    clock_s: float
    resumed_at_s: tuple[float, ...]
    state_from_s: tuple[float, ...]


def build_strategy(
    config: SessionConfig, navigation: Navigation | None
) -> CoverageStrategy | ReactiveStrategy:
    """The strategy ``config`` names."""
    if config.strategy == "dijkstra":
        assert navigation is not None
        return CoverageStrategy(navigation, config.profile, zones=config.zones,
                                explore_only=config.explore_only)  # fmt: skip
    return ReactiveStrategy(0.5 * config.profile.footprint.width_m)


def run_wired_session(
    config: SessionConfig,
    parts: SessionParts,
    *,
    record: RecordSpec | None = None,
    resume: SavedState | None = None,
    monitors: Sequence[SessionMonitor] = (),
    control: SessionControl | None = None,
    wall: Callable[[], float] = time.monotonic,
) -> SessionResult:
    """Wire a session from its parts and run it (module docstring).

    Args:
        config: what the session is.
        parts: the robot's side.
        record: where the run record goes, or None for none.
        resume: the saved state to go on from (``record.folder`` is its run folder).
        monitors: the progress line, the live page.
        control: the user's requests (the emergency stop), or a fresh one.
        wall: the wall clock [s] (plots, wall time).

    Raises:
        LinkError: the robot could not be reached at the start (nothing was recorded).
    """
    bookkeeping = resume.part("session", SessionBookkeeping) if resume is not None else None
    if resume is not None and parts.truth is not None:
        parts.truth.restore(resume)  # first: the simulator's clock moves to the saved time
    clock = SessionClock(parts.clock, bookkeeping.clock_s if bookkeeping else 0.0)
    log = EventLog(clock)
    navigation = None
    if config.strategy == "dijkstra":
        navigation = Navigation(config.profile, config.prior_map, config.start, log=log,
                                pose_source=parts.pose_source)  # fmt: skip
    firmware_events: list[RobotEvent] = []  # logged between the strategy's steps
    robot = Robot(parts.transport_factory, clock, firmware=config.profile.firmware_settings(),
                  on_telemetry=None if navigation is None else navigation.on_telemetry,
                  on_event=firmware_events.append)  # fmt: skip
    tap = None if parts.camera is None else FrameTap(parts.camera)
    perception = _perception(config, parts, robot, tap, navigation)
    strategy = build_strategy(config, navigation)
    control = control or SessionControl()
    scans = ScanTap(perception)
    view = SessionView(config, robot, perception, strategy, navigation, log, clock, tap, control,
                       scans, parts.truth)  # fmt: skip
    keep_until = None if resume is None else resume.elapsed_s
    if resume is not None:
        _restore(resume, view, record)
    checkpoints = _Checkpoints(view, parts.truth, bookkeeping)
    recorder: list[RunRecorder] = []
    started_wall = [wall()]
    next_plots = [wall()]

    started = [False]

    def connected() -> None:
        # the firmware's watchdog guards the link from here: every file is written by the
        # record's own thread, so that no disk holds up the heartbeat
        started[0] = True
        started_wall[0] = wall()
        view.hello = robot.hello
        if recorder:
            running = _running_report(view, parts, checkpoints, 0.0)
            recorder[0].writer.put(recorder[0].folder / "report.json", report_bytes(running))
        if resume is not None:
            checkpoints.note_resume(view.elapsed_s(), resume.elapsed_s)
            log("session", f"resumed from the state saved at {resume.elapsed_s:.1f} s "
                f"(maps of {resume.maps_elapsed_s:.1f} s)")  # fmt: skip
        if parts.truth is not None:
            parts.truth.start(view, keep_until)
        checkpoints.save(force=True, recorder=recorder[0] if recorder else None)
        for monitor in monitors:
            monitor.start(view)

    def on_tick() -> None:
        if firmware_events:
            _log_firmware_events(log, firmware_events)
        rec = recorder[0] if recorder else None
        elapsed = view.elapsed_s()
        if rec is not None:
            rec.tick(elapsed)
            if navigation is not None:
                rec.write_trajectory(navigation.trajectory)
        if parts.truth is not None:
            parts.truth.tick(view)
        checkpoints.save(force=False, recorder=rec)
        if rec is not None and rec.plots_due(next_plots):
            _submit_plots(view, parts.truth, rec)
            running = _running_report(view, parts, checkpoints, wall() - started_wall[0])
            rec.writer.put(rec.folder / "report.json", report_bytes(running))
        for monitor in monitors:
            monitor.tick(view)

    if tap is not None:
        _warm_up(tap, config)
    new_folder = record is not None and record.folder is None
    if record is not None:
        # before the link is up (the watchdog is not armed yet): the folder and its files
        view.folder = _open_folder(record)
        frames = None if tap is None else (tap, lambda: _last_mask(perception))
        recorder.append(RunRecorder(view.folder, log, frames, keep_until, wall))
        if navigation is not None:
            recorder[0].trajectory_log(len(navigation.trajectory))
        if new_folder:
            write_session_file(view.folder, record.arguments)
    hooks = SessionHooks(connected=connected, on_tick=on_tick, control=control,
                         start_s=None if bookkeeping is None else bookkeeping.start_s)  # fmt: skip
    outcome: SessionOutcome | None = None
    try:
        outcome = run_session(robot, scans, strategy, clock, config.duration_s, log,
                              hooks=hooks)  # fmt: skip
    except BaseException as exc:
        if not started[0]:  # it failed before it ran (no robot): nothing is recorded
            for monitor in monitors:
                monitor.close(view, None)
            if recorder:
                recorder[0].close()
            if new_folder and view.folder is not None:
                shutil.rmtree(view.folder, ignore_errors=True)
            raise
        outcome = SessionOutcome(False, f"crashed: {type(exc).__name__}: {exc}", end="crashed")
        with sigint_deferred():
            _finish(view, parts, checkpoints, recorder[0], outcome, wall() - started_wall[0])
        raise
    report = _report(view, parts, checkpoints, outcome, wall() - started_wall[0])
    result = SessionResult(outcome, report, view.folder, robot, perception, strategy, navigation,
                           log, wall() - started_wall[0])  # fmt: skip
    with sigint_deferred():
        if recorder:
            _finish(view, parts, checkpoints, recorder[0], outcome, result.wall_time_s)
        elif parts.truth is not None:
            parts.truth.close()
        for monitor in monitors:
            monitor.close(view, result)
    return result


def _warm_up(tap: FrameTap, config: SessionConfig) -> None:
    """Before the link is up: the frame size, and the camera geometry perception needs
    at each preset of the pan (built once, a second or more for a large frame), so that
    no first look to a side holds the session's thread up long enough for the firmware's
    watchdog to stop the robot."""
    shape = tap.frame_shape()
    settings = config.profile.firmware_settings()
    blank = FloorMask.all_unknown(shape, "warming up")
    for preset in LookPreset:
        pan = config.calibration.servo.pan_rad(settings.preset_deg(preset))
        virtual_scan(blank, config.calibration, pan)


def _log_firmware_events(log: EventLog, events: list[RobotEvent]) -> None:
    """The firmware's events that tell something went wrong, into the session's log."""
    for event in events:
        if event.code is EventCode.LINK_LOST:
            log("link", f"the firmware's watchdog stopped the robot: no frame from the "
                f"companion for {event.arg16} ms")  # fmt: skip
        elif event.code is EventCode.REPLIES_DROPPED:
            log("link", f"the firmware dropped {event.arg16} replies (the line was full)")
    events.clear()


def _perception(
    config: SessionConfig,
    parts: SessionParts,
    robot: Robot,
    tap: FrameTap | None,
    navigation: Navigation | None,
) -> Perception:
    if tap is not None:
        belief = config.calibration
        return CameraPerception(tap, belief, lambda: belief.servo.pan_rad(robot.servo_deg),
                                CameraPerceptionParams(segmenter=config.segmenter),
                                pose_source=_believed_pose(navigation),
                                footprint=config.profile.footprint)  # fmt: skip
    if parts.perception is None:
        raise ValueError("a session needs a camera or a stand-in perception")
    return parts.perception(robot)


def _believed_pose(navigation: Navigation | None) -> Callable[[], Pose2D | None] | None:
    """The camera's source of the believed pose (where the robot has been: the learnt
    floor's footprints), while the robot is localized; None without a navigation."""
    if navigation is None:
        return None
    nav = navigation

    def believed_pose() -> Pose2D | None:
        return nav.pose_now() if nav.localized else None

    return believed_pose


def _last_mask(perception: Perception) -> FloorMask | None:
    mask = getattr(perception, "last_mask", None)
    return mask if isinstance(mask, FloorMask) else None


def _open_folder(record: RecordSpec) -> Path:
    if record.folder is not None:
        return record.folder
    return new_run_folder(record.base, record.label)


class _Checkpoints:
    """The saved state, every STATE_PERIOD_S (small) and MAPS_PERIOD_S (large) of session
    time."""

    def __init__(
        self, view: SessionView, truth: GroundTruth | None, resumed: SessionBookkeeping | None
    ) -> None:
        self.view = view
        self.truth = truth
        self.resumed_at: tuple[float, ...] = () if resumed is None else resumed.resumed_at_s
        self.state_from: tuple[float, ...] = () if resumed is None else resumed.state_from_s
        self._next_state_s = -math.inf
        self._next_maps_s = -math.inf

    def note_resume(self, at_s: float, from_s: float) -> None:
        """This continuation began at ``at_s`` [s] from the state of ``from_s`` [s]."""
        self.resumed_at += (at_s,)
        self.state_from += (from_s,)

    def summary(self) -> ResumeSummary | None:
        """The report's ``resumed`` section."""
        if not self.resumed_at:
            return None
        return ResumeSummary(self.resumed_at, self.state_from)

    def save(self, force: bool, recorder: RunRecorder | None) -> None:
        """Save what is due (everything when ``force``), synchronously for the small
        state, through the recorder's writer thread for the maps."""
        view = self.view
        if view.folder is None or recorder is None:
            return
        elapsed = view.elapsed_s()
        folder = view.folder / "state"
        if force or elapsed >= self._next_maps_s:
            folder.mkdir(exist_ok=True)  # the maps first: a state is never without them
            recorder.writer.put(folder / MAPS_FILE, encode_maps(elapsed, self._large()))
            self._next_maps_s = elapsed + MAPS_PERIOD_S
        if force or elapsed >= self._next_state_s:
            recorder.writer.put(folder / STATE_FILE, encode_state(elapsed, self._small()))
            self._next_state_s = elapsed + STATE_PERIOD_S

    def _small(self) -> dict[str, object]:
        view = self.view
        parts: dict[str, object] = {
            "session": SessionBookkeeping(
                view.log.start_s, view.clock.now(), self.resumed_at, self.state_from
            ),
        }
        if view.navigation is not None:
            parts["navigation"] = view.navigation.to_state()
        if isinstance(view.strategy, CoverageStrategy):
            parts["strategy"] = view.strategy.to_state()
        if self.truth is not None:
            parts["truth"] = self.truth.to_state()[0]
        return parts

    def _large(self) -> dict[str, object]:
        view = self.view
        parts: dict[str, object] = {}
        if view.navigation is not None:
            parts["grid"] = view.navigation.map_state()
        if self.truth is not None:
            parts["truth"] = self.truth.to_state()[1]
        return parts


def _restore(saved: SavedState, view: SessionView, record: RecordSpec | None) -> None:
    """Put the saved state back into the parts (before the session connects; the ground
    truth is restored before the session clock is made)."""
    nav = view.navigation
    if nav is not None:
        trajectory = []
        if record is not None and record.folder is not None:
            trajectory = read_trajectory(record.folder / "trajectory.csv", saved.elapsed_s)
        nav.restore(saved.part("navigation", NavigationState), saved.map_part("grid", GridState),
                    trajectory, unseen_s=STATE_PERIOD_S + WATCHDOG_S)  # fmt: skip
    if isinstance(view.strategy, CoverageStrategy) and saved.has_part("strategy"):
        view.strategy.restore(saved.part("strategy", CoverageState))
    if record is not None and record.folder is not None:
        _reload_events(view.log, record.folder / "events.csv", saved.elapsed_s)


def _reload_events(log: EventLog, path: Path, until_s: float) -> None:
    """The events of the earlier processes, up to the saved state (the report counts them)."""
    if not path.is_file():
        return
    with path.open(newline="", encoding="utf-8") as handle:
        for row in list(csv.reader(handle))[1:]:
            try:
                t_s = float(row[0])
            except (IndexError, ValueError):
                continue
            if t_s <= until_s + 1e-9 and len(row) == 3:
                log.events.append(SessionEvent(t_s, row[1], row[2]))


def _submit_plots(view: SessionView, truth: GroundTruth | None, recorder: RunRecorder) -> None:
    """The map and the truth's pictures, drawn in the record's writer thread."""
    if view.folder is None:
        return
    if view.navigation is not None:
        recorder.writer.run("map", robot_map_job(view.folder, view.navigation, view.config.zones))
    job = None if truth is None else truth.plot_job(view)
    if job is not None:
        recorder.writer.run("truth-plots", job)


def _finish(
    view: SessionView,
    parts: SessionParts,
    checkpoints: _Checkpoints,
    recorder: RunRecorder,
    outcome: SessionOutcome,
    wall_time_s: float,
) -> None:
    """Close the record: the last frame, the state, the plots, the final report."""
    recorder.save_frame(view.elapsed_s(), "end")
    if view.navigation is not None:
        recorder.write_trajectory(view.navigation.trajectory)
    if parts.truth is not None:
        parts.truth.tick(view)
    checkpoints.save(force=True, recorder=recorder)
    _submit_plots(view, parts.truth, recorder)
    recorder.close()
    if parts.truth is not None:
        parts.truth.close()
    report = _report(view, parts, checkpoints, outcome, wall_time_s)
    assert view.folder is not None
    write_report(view.folder / "report.json", report)


def _running_report(
    view: SessionView, parts: SessionParts, checkpoints: _Checkpoints, wall_time_s: float
) -> RunReport:
    reason = (
        "still running when this report was written; a report that still says so after the "
        "session was killed: `floorbot clean --resume RUNDIR` continues it"
    )
    running = SessionOutcome(False, reason, end="running")
    return _report(view, parts, checkpoints, running, wall_time_s)


def _report(
    view: SessionView,
    parts: SessionParts,
    checkpoints: _Checkpoints,
    outcome: SessionOutcome,
    wall_time_s: float,
) -> RunReport:
    """The typed report of the session as it stands."""
    config, robot, nav = view.config, view.robot, view.navigation
    hello = view.hello
    summary = RobotSummary(
        port=parts.port,
        firmware_version=None if hello is None else hello.firmware_version,
        protocol_version=None if hello is None else hello.protocol_version,
        simulated_board=None if hello is None else bool(hello.capabilities & Capability.SIMULATED),
    )
    localization = planning = camera = None
    if nav is not None:
        source = nav.localizer
        localization = LocalizationSummary(
            method=config.localization,
            start="known" if config.start is not None else "unknown",
            global_map="built while cleaning"
            if config.prior_map is None
            else str(config.prior_map.source),
            relocalizations=int(getattr(source, "relocalizations", 0)),
            losses=int(getattr(source, "losses", 0)),
            lost_time_s=round(float(getattr(source, "lost_time_s", 0.0)), 1),
            reanchors=int(getattr(source, "reanchors", 0)),
        )
    if isinstance(view.strategy, CoverageStrategy):
        planning = view.strategy.stats
    if isinstance(view.perception, CameraPerception):
        i = config.calibration.intrinsics
        size = (i.width_px, i.height_px)
        if view.tap is not None and view.tap.last is not None:
            size = (int(view.tap.last.shape[1]), int(view.tap.last.shape[0]))
        camera = CameraSummary(config.camera_label, config.segmenter, size,
                               config.calibration.name)  # fmt: skip
    status = outcome.final_status
    return RunReport(
        completed=outcome.completed,
        end_reason=outcome.reason,
        end=outcome.end,
        strategy=view.strategy.name,
        perception=view.perception.name,
        duration_s=view.elapsed_s(),
        wall_time_s=wall_time_s,
        robot=summary,
        link_companion=dataclasses.replace(robot.counters),
        link_firmware=None if status is None else FirmwareCounters.of(status),
        events=view.log.counts(),
        odometry_distance_m=None if nav is None else nav.dead_reckoning.distance_m,
        odometry_rotation_deg=None
        if nav is None
        else math.degrees(nav.dead_reckoning.rotation_rad),
        localization=localization,
        map=None if nav is None else map_summary(nav),
        planning=planning,
        camera=camera,
        resumed=checkpoints.summary(),
        sections=() if parts.truth is None else (parts.truth,),
    )


def report_of(result: SessionResult) -> Mapping[str, object]:
    """report.json's content of a finished session."""
    return result.report.to_dict()
