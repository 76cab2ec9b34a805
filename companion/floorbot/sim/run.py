"""One simulated cleaning session: the simulator hands the session wiring
(:mod:`floorbot.session.wiring`) its robot (the simulated cable), its camera (or the
oracle), its clock, and its ground truth (:class:`SimTruth`: report section, record files,
saved state).

``--perception camera`` (the default): the synthetic camera renders what the true camera
sees; the perception segments it and builds its scan from the CALIBRATION profile it is
given, never the simulator's truth. ``--perception oracle``: ranges from ground truth, for
comparison.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile
from floorbot.control.coverage import CoverageStrategy
from floorbot.control.navigation import Navigation
from floorbot.errors import FloorbotError
from floorbot.geometry import Pose2D
from floorbot.link.robot import Robot
from floorbot.mapping.map_file import OccupancyPlan
from floorbot.perception import Perception
from floorbot.planning.zones import ZoneSet
from floorbot.robot_profile import RobotProfile
from floorbot.session.loop import EventLog, SessionControl, SessionOutcome
from floorbot.session.plots import write_plot_atomic
from floorbot.session.recorder import CsvLog
from floorbot.session.state import SavedState
from floorbot.session.wiring import (
    RecordSpec,
    SessionConfig,
    SessionMonitor,
    SessionParts,
    SessionResult,
    SessionView,
    StrategyName,
    run_wired_session,
)
from floorbot.sim.board.serial_link import LinkFaults
from floorbot.sim.eval.coverage import TrackerState
from floorbot.sim.eval.localization import localization_errors
from floorbot.sim.eval.plot import plot_coverage
from floorbot.sim.oracle import OracleLocalizer, OracleRangeSensor
from floorbot.sim.render.camera import RenderConditions, SimCamera, SimCameraSource
from floorbot.sim.simulator import SimSetup, Simulator, TruePose, TruthState, realistic_hardware
from floorbot.sim.world.model import World
from floorbot.vision.camera_perception import Segmenter

PORTS = ("M1", "M2", "M3", "M4")
PerceptionName = Literal["camera", "oracle"]
COVERAGE_SAMPLE_S = 5.0  # [s] how often the true coverage is sampled (time to 95 %)
LocalizationName = Literal["localizer", "oracle"]
TRUE_TRAJECTORY_HEADER = ("t_s", "x_m", "y_m", "theta_rad")


@dataclass(frozen=True)
class SimRunConfig:
    """What a simulated session is made of.

    Attributes:
        world, profile, seed: the world, the robot as believed, all randomness.
        duration_s: [s] simulated session length.
        faults: what goes wrong on the USB cable.
        stuck_wheel: a port ("M1".."M4") whose wheel does not turn, or None.
        perception: "camera" (rendered frames, segmented) or "oracle" (ground truth).
        segmenter: the camera perception's segmenter: "moments" (the default, seed 002),
            "fused" or "edges" (seed 000 alone).
        calibration: the camera profile perception uses; None = the true camera (a
            perfect calibration).
        true_camera: the simulated robot's real camera (renderer, oracle).
        camera_size_px: (width, height) of the rendered frames.
        camera_rate_hz: frames the camera delivers per second.
        conditions: the synthetic camera's light and sensor.
        camera_fails_at_s: [s] the camera stops delivering frames from then on.
        strategy: "dijkstra" (seed 002's coverage with the map and the localizer) or
            "reactive" (seed 002's obstacle-avoiding loop, the baseline).
        localization: "localizer" (seed 002's self-localization) or "oracle" (the
            simulator's true pose, a test double for comparison); dijkstra only.
        prior_map: a global map (``floorbot map`` made it, or a floor plan) in the world
            frame, or None to explore and clean together.
        start_known: with a prior map, whether the robot knows where it starts (its dock,
            where the map was made); False: it relocalizes first.
        zones: no-go zones and zones to clean, or None.
        kidnap_at_s: [s] carry the robot to another free place at this simulated time (the
            kidnapped-robot test), or None.
        explore_only: map the home and stop (``floorbot map``), dijkstra only.

    Frames: the simulator's world frame is also the map frame of the session; exploring,
    the robot is told its start pose in it, which is only a choice of frame (where its
    map begins), not knowledge of the home.
    """

    world: World
    profile: RobotProfile = field(default_factory=RobotProfile)
    seed: int = 0
    duration_s: float = 600.0
    faults: LinkFaults = field(default_factory=LinkFaults)
    stuck_wheel: str | None = None
    perception: PerceptionName = "camera"
    segmenter: Segmenter = "moments"
    calibration: CameraProfile | None = None
    true_camera: CameraProfile = field(default_factory=CameraProfile)
    camera_size_px: tuple[int, int] = (320, 240)
    camera_rate_hz: float = 15.0
    conditions: RenderConditions = field(default_factory=RenderConditions)
    camera_fails_at_s: float | None = None
    strategy: StrategyName = "dijkstra"
    localization: LocalizationName = "localizer"
    prior_map: OccupancyPlan | None = None
    start_known: bool = True
    zones: ZoneSet | None = None
    kidnap_at_s: float | None = None
    explore_only: bool = False

    def session_config(self) -> SessionConfig:
        """What the session is, as the wiring sees it."""
        start = self.world.start if (self.prior_map is None or self.start_known) else None
        return SessionConfig(
            profile=self.profile,
            duration_s=self.duration_s,
            strategy=self.strategy,
            prior_map=self.prior_map,
            start=start,
            zones=self.zones,
            calibration=self.calibration or self.true_camera,
            segmenter=self.segmenter,
            camera_label="simulated camera",
            localization=self.localization,
            explore_only=self.explore_only,
        )


@dataclass
class SimulatedRun:
    """A finished simulated session and what is needed to report it."""

    config: SimRunConfig
    sim: Simulator
    robot: Robot
    log: EventLog
    outcome: SessionOutcome
    wall_time_s: float
    strategy: str
    perception: Perception
    navigation: Navigation | None = None
    coverage: CoverageStrategy | None = None
    coverage_series: list[tuple[float, float]] = field(default_factory=list)
    result: SessionResult | None = None


def build_simulator(config: SimRunConfig) -> Simulator:
    """The simulator a run config describes (hardware with a stuck wheel if asked)."""
    setup = SimSetup(world=config.world, profile=config.profile, seed=config.seed,
                     faults=config.faults, camera=config.true_camera)  # fmt: skip
    if config.stuck_wheel is not None:
        hardware = realistic_hardware(config.profile, np.random.default_rng(config.seed))
        stuck = frozenset({PORTS.index(config.stuck_wheel)})
        setup = dataclasses.replace(
            setup, hardware=dataclasses.replace(hardware, stuck_ports=stuck)
        )
    return Simulator(setup)


def simulated_camera(config: SimRunConfig, sim: Simulator) -> SimCameraSource:
    """The simulated robot's camera as a frame source."""
    camera = SimCamera(sim, config.conditions, config.camera_size_px)
    return SimCameraSource(camera, config.camera_rate_hz, config.camera_fails_at_s)


def build_perception(
    config: SimRunConfig,
    sim: Simulator,
    robot: Robot,
    pose_source: Callable[[], Pose2D | None] | None = None,
) -> Perception:
    """The perception a run config asks for, on ``sim``, reading the pan from ``robot`` and
    the believed pose from ``pose_source`` (the learnt floor; None: per frame), for
    benchmarks that run the session loop themselves."""
    from floorbot.vision.camera_perception import CameraPerception, CameraPerceptionParams

    if config.perception == "oracle":
        return OracleRangeSensor(sim)
    belief = config.calibration or config.true_camera
    return CameraPerception(
        simulated_camera(config, sim),
        belief,
        lambda: belief.servo.pan_rad(robot.servo_deg),
        CameraPerceptionParams(segmenter=config.segmenter),
        pose_source=pose_source,
        footprint=config.profile.footprint,
    )


def simulate(
    config: SimRunConfig,
    *,
    watch: Callable[[Simulator], None] | None = None,
    record: RecordSpec | None = None,
    resume: SavedState | None = None,
    monitors: Sequence[SessionMonitor] = (),
    control: SessionControl | None = None,
) -> SimulatedRun:
    """Run one simulated session.

    Args:
        config: the run.
        watch: called with the simulator before the session starts (benchmarks attach
            samplers with ``Simulator.every``).
        record: where the run record goes (None: none).
        resume: the saved state of a session to go on from (its ``record.folder``).
        monitors: the progress line, the live page.
        control: the user's requests (the emergency stop).

    Raises:
        FloorbotError: the world's start pose collides.
    """
    try:
        sim = build_simulator(config)
    except ValueError as exc:
        raise FloorbotError(f"world {config.world.name}: {exc}") from exc
    truth = SimTruth(sim, config)
    if watch is not None:
        watch(sim)
    if config.kidnap_at_s is not None:
        sim.every(config.kidnap_at_s, _kidnapper(config, truth))
    pose_source = None
    if config.strategy == "dijkstra" and config.localization == "oracle":
        pose_source = OracleLocalizer(sim)
    parts = SessionParts(
        transport_factory=sim.open_port,
        clock=sim.clock,
        port="simulated USB cable",
        camera=simulated_camera(config, sim) if config.perception == "camera" else None,
        perception=lambda robot: OracleRangeSensor(sim),
        pose_source=pose_source,
        truth=truth,
    )
    result = run_wired_session(config.session_config(), parts, record=record, resume=resume,
                               monitors=monitors, control=control)  # fmt: skip
    coverage = result.strategy if isinstance(result.strategy, CoverageStrategy) else None
    return SimulatedRun(config, sim, result.robot, result.log, result.outcome,
                        result.wall_time_s, result.strategy.name, result.perception,
                        result.navigation, coverage, truth.coverage_series, result)  # fmt: skip


def build_report(run: SimulatedRun) -> dict[str, object]:
    """The content of report.json for a simulated session."""
    assert run.result is not None
    return run.result.report.to_dict()


def _kidnapper(config: SimRunConfig, truth: SimTruth) -> Callable[[Simulator], None]:
    """Once, at ``kidnap_at_s``: put the robot down at a random free place, facing a random
    way (the kidnapped robot: carried off while it cleans)."""
    rng = np.random.default_rng(config.seed + 1_000_003)

    def kidnap(sim: Simulator) -> None:
        if sim.teleports:  # once (also across a resume)
            return
        sim.teleport(sim.random_free_pose(rng, min_distance_m=1.0))

    return kidnap


def time_to_fraction(
    series: list[tuple[float, float]], fraction: float, start_s: float
) -> float | None:
    """[s] from the session's start until the coverage first reached ``fraction``, None if
    it never did."""
    for t_s, f in series:
        if f >= fraction:
            return round(t_s - start_s, 1)
    return None


@dataclass(frozen=True)
class SimTruthSmall:
    """The simulator's small saved state: its truth (the coverage mask apart, in
    :class:`SimTruthMaps`), the coverage series (sim time [s], fraction) and where the
    session started in simulated time [s]."""

    truth: TruthState
    coverage_series: list[tuple[float, float]]
    session_start_sim_s: float


@dataclass(frozen=True)
class SimTruthMaps:
    """The simulator's large saved state: the true coverage mask ``[row, col]``."""

    covered: NDArray[np.uint8]


class SimTruth:
    """The simulator's ground truth of a session (a
    :class:`~floorbot.session.wiring.GroundTruth`): the report's truth section
    (true coverage, path, turns, collisions, localization errors against the true pose,
    the cable's counters), the record's ``true_trajectory.csv`` and ``coverage.png``,
    the progress line's true coverage and speed-up, the saved truth."""

    def __init__(self, sim: Simulator, config: SimRunConfig) -> None:
        self.sim = sim
        self.config = config
        self.coverage_series: list[tuple[float, float]] = []
        sim.every(COVERAGE_SAMPLE_S, self._sample)
        self._view: SessionView | None = None
        self._csv: CsvLog | None = None
        self._written = 0
        self._start_sim_s = 0.0
        self._wall_start = time.perf_counter()
        self._sim_at_start_s = 0.0
        self._restored_at_s = 0.0

    def _sample(self, sim: Simulator) -> None:
        self.coverage_series.append((sim.now_s, sim.coverage.report().fraction))

    # --- the session's GroundTruth --------------------------------------------------------

    def start(self, view: SessionView, keep_until_s: float | None) -> None:
        """The session is connected: its truth files open."""
        self._view = view
        self._wall_start = time.perf_counter()
        self._sim_at_start_s = self.sim.now_s
        if keep_until_s is None:
            self._start_sim_s = self.sim.now_s - view.elapsed_s()
        if view.folder is not None:
            keep = None if keep_until_s is None else self._restored_at_s
            path = view.folder / "true_trajectory.csv"
            self._csv = CsvLog(path, TRUE_TRAJECTORY_HEADER, keep)
            self._written = len(self.sim.trajectory)

    def tick(self, view: SessionView) -> None:
        """Append the true poses not written yet."""
        if self._csv is None:
            return
        trajectory = self.sim.trajectory
        new = trajectory[self._written :]
        self._written = len(trajectory)
        self._csv.append(
            (f"{s.t_s:.3f}", f"{s.pose.x_m:.4f}", f"{s.pose.y_m:.4f}", f"{s.pose.theta_rad:.4f}")
            for s in new
        )

    def plot_job(self, view: SessionView) -> Callable[[], None] | None:
        """A job drawing coverage.png (the world, covered and missed floor, the true and
        believed paths) from copies taken now."""
        if view.folder is None:
            return None
        sim, config = self.sim, self.config
        title = (f"{config.world.name}, seed {config.seed}, {view.strategy.name}/"
                 f"{view.perception.name}, {view.elapsed_s() / 60:.0f} min")  # fmt: skip
        believed = None
        if view.navigation is not None:
            believed = [(b.pose.x_m, b.pose.y_m) for b in view.navigation.trajectory]
        covered = sim.coverage.covered
        path = [(s.pose.x_m, s.pose.y_m) for s in sim.trajectory]
        hits = list(sim.collision_points)
        out = view.folder / "coverage.png"

        def draw() -> None:
            write_plot_atomic(
                out,
                lambda temp: plot_coverage(
                    sim.raster, sim.area, covered, path, hits, temp,
                    robot_height_m=sim.profile.height_m, title=title, believed_xy=believed,
                    zones=config.zones,
                ),
            )  # fmt: skip

        return draw

    def close(self) -> None:
        """Close the truth's files."""
        if self._csv is not None:
            self._csv.close()
            self._csv = None

    def progress_text(self) -> str:
        """True coverage and the speed-up, for the progress line."""
        wall = max(time.perf_counter() - self._wall_start, 1e-9)
        speedup = (self.sim.now_s - self._sim_at_start_s) / wall
        return f"true {100 * self.sim.coverage.report().fraction:.0f} % ×{speedup:.0f}"

    def to_state(self) -> tuple[object, object]:
        """(small, large) saved truth."""
        truth = self.sim.truth_state()
        covered = truth.coverage.covered
        empty = np.zeros((0, 0), dtype=np.uint8)
        without_mask = dataclasses.replace(truth.coverage, covered=empty)
        small = dataclasses.replace(truth, coverage=without_mask)
        series = list(self.coverage_series)
        return SimTruthSmall(small, series, self._start_sim_s), SimTruthMaps(covered)

    def restore(self, saved: SavedState) -> None:
        """Go on from the saved truth: the simulator at its time and pose, the coverage
        mask of the maps (up to 2 s older: what the robot swept since is lost too)."""
        small = saved.part("truth", SimTruthSmall)
        maps = saved.map_part("truth", SimTruthMaps)
        coverage: TrackerState = dataclasses.replace(small.truth.coverage, covered=maps.covered)
        trajectory = self._read_trajectory(saved, small.truth.now_us / 1e6)
        self.sim.restore_truth(dataclasses.replace(small.truth, coverage=coverage), trajectory)
        self.coverage_series = list(small.coverage_series)
        self._start_sim_s = small.session_start_sim_s
        self._restored_at_s = self.sim.now_s

    def _read_trajectory(self, saved: SavedState, until_s: float) -> list[TruePose]:
        path = saved.folder.parent / "true_trajectory.csv"
        if not path.is_file():
            return []
        out = []
        with path.open(newline="", encoding="utf-8") as handle:
            for row in list(csv.reader(handle))[1:]:
                try:
                    t, x, y, theta = (float(v) for v in row)
                except ValueError:
                    continue
                if t <= until_s + 1e-9:
                    out.append(TruePose(t, Pose2D(x, y, theta)))
        return out

    # --- the report's truth section -------------------------------------------------------

    def report_fields(self) -> Mapping[str, object]:
        """The report's ground-truth fields (merged into the companion's)."""
        sim, config = self.sim, self.config
        cov = sim.coverage.report()
        wall = max(time.perf_counter() - self._wall_start, 1e-9)
        fields: dict[str, object] = {
            "world": config.world.name,
            "seed": config.seed,
            "firmware": "firmware/lib core built for the host (cffi), in the loop",
            "speedup": round((sim.now_s - self._sim_at_start_s) / wall, 1),
            "coverage_percent": round(100 * cov.fraction, 2),
            "covered_area_m2": round(cov.covered_area_m2, 3),
            "cleanable_area_m2": round(cov.cleanable_area_m2, 3),
            "path_length_m": round(cov.path_length_m, 3),
            "turns": cov.turns,
            "collisions": sim.collisions,
            "link_errors": {
                "firmware": {"rx_overruns": sim.firmware.rx_overruns},
                "line_to_firmware": dataclasses.asdict(sim.link.to_firmware.counters),
                "line_to_companion": dataclasses.asdict(sim.link.to_companion.counters),
                "port_opens": sim.link.opens,
            },
            "faults": {
                **dataclasses.asdict(config.faults),
                "stuck_wheel": config.stuck_wheel,
                "camera_fails_at_s": config.camera_fails_at_s,
            },
            "path_lower_bound_m": round(cov.cleanable_area_m2 / config.profile.cleaning_width_m, 2),
            "total_rotation_deg": round(math.degrees(self._total_rotation()), 1),
            "time_to_95_percent_s": time_to_fraction(self.coverage_series, 0.95, self._start_sim_s),
            "time_to_80_percent_s": time_to_fraction(self.coverage_series, 0.80, self._start_sim_s),
        }
        view = self._view
        if view is not None and view.navigation is not None:
            offset = self._start_sim_s - view.log.start_s  # sim time of session clock 0
            times = [s.t_s for s in sim.trajectory]
            poses = [s.pose for s in sim.trajectory]
            believed = [dataclasses.replace(b, t_s=b.t_s + offset)
                        for b in view.navigation.trajectory]  # fmt: skip
            errors = localization_errors(believed, times, poses)
            fields["localization"] = {**errors.as_dict(), "kidnapped_at_s": config.kidnap_at_s}
        return fields

    def _total_rotation(self) -> float:
        """[rad] the robot's total rotation (absolute), from the true trajectory."""
        thetas = np.array([s.pose.theta_rad for s in self.sim.trajectory])
        return float(np.abs(np.diff(thetas)).sum()) if len(thetas) > 1 else 0.0
