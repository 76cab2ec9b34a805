"""One simulated cleaning session, wired: the simulator, the companion's Robot on its
cable, a perception, the strategy, the session loop; and its report.

``--perception camera`` (the default): the synthetic camera renders what the true camera
sees; the perception segments it and builds its scan from the CALIBRATION profile it is
given, never the simulator's truth. ``--perception oracle``: ranges from ground truth, for
comparison.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from floorbot.calibration.camera import CameraProfile
from floorbot.control.coverage import CoverageStrategy
from floorbot.control.navigation import Navigation
from floorbot.control.reactive import ReactiveStrategy
from floorbot.geometry import Pose2D
from floorbot.link.robot import Robot
from floorbot.mapping.map_file import OccupancyPlan
from floorbot.perception import Perception
from floorbot.planning.zones import ZoneSet
from floorbot.robot_profile import RobotProfile
from floorbot.session import EventLog, SessionOutcome, Strategy, run_session
from floorbot.sim.board.serial_link import LinkFaults
from floorbot.sim.eval.localization import localization_errors
from floorbot.sim.oracle import OracleLocalizer, OracleRangeSensor
from floorbot.sim.render.camera import RenderConditions, SimCamera, SimCameraSource
from floorbot.sim.simulator import SimSetup, Simulator, realistic_hardware
from floorbot.sim.world.model import World
from floorbot.vision.camera_perception import CameraPerception, CameraPerceptionParams, Segmenter

PORTS = ("M1", "M2", "M3", "M4")
PerceptionName = Literal["camera", "oracle"]
StrategyName = Literal["dijkstra", "reactive"]
COVERAGE_SAMPLE_S = 5.0  # [s] how often the true coverage is sampled (time to 95 %)
LocalizationName = Literal["localizer", "oracle"]


@dataclass(frozen=True)
class SimRunConfig:
    """What a simulated session is made of.

    Attributes:
        world, profile, seed: the world, the robot as believed, all randomness.
        duration_s: [s] simulated session length.
        faults: what goes wrong on the USB cable.
        stuck_wheel: a port ("M1".."M4") whose wheel does not turn, or None.
        perception: "camera" (rendered frames, segmented) or "oracle" (ground truth).
        segmenter: the camera perception's segmenter: "moments" (the default, seed 002;
            with the believed pose, the parallax and persistence checks around it: the
            fewest phantom stops that miss nothing, docs/vision.md), "fused" or "edges"
            (seed 000 alone).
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


def build_perception(
    config: SimRunConfig,
    sim: Simulator,
    robot: Robot,
    pose_source: Callable[[], Pose2D | None] | None = None,
) -> Perception:
    """The perception a run config asks for, on ``sim``, reading the pan from ``robot`` and
    the believed pose from ``pose_source`` (the learnt floor; None: per frame)."""
    if config.perception == "oracle":
        return OracleRangeSensor(sim)
    camera = SimCamera(sim, config.conditions, config.camera_size_px)
    source = SimCameraSource(camera, config.camera_rate_hz, config.camera_fails_at_s)
    belief = config.calibration or config.true_camera
    return CameraPerception(
        source,
        belief,
        lambda: belief.servo.pan_rad(robot.servo_deg),
        CameraPerceptionParams(segmenter=config.segmenter),
        pose_source=pose_source,
        footprint=config.profile.footprint,
    )


def simulate(
    config: SimRunConfig,
    *,
    progress: Callable[[Simulator], AbstractContextManager[Callable[[], None] | None]]
    | None = None,
    watch: Callable[[Simulator], None] | None = None,
) -> SimulatedRun:
    """Run one simulated session.

    Args:
        config: the run.
        progress: a context manager factory (a progress bar) given the simulator; what it
            yields is called once the handshake is done.
        watch: called with the simulator before the session starts (benchmarks attach
            samplers with ``Simulator.every``).

    Raises:
        ValueError: the world's start pose collides.
    """
    sim = build_simulator(config)
    series: list[tuple[float, float]] = []
    sim.every(COVERAGE_SAMPLE_S, lambda s: series.append((s.now_s, s.coverage.report().fraction)))
    if watch is not None:
        watch(sim)
    if config.kidnap_at_s is not None:
        sim.every(config.kidnap_at_s, _kidnapper(config))
    log = EventLog(sim.clock)
    navigation: Navigation | None = None
    coverage: CoverageStrategy | None = None
    if config.strategy == "dijkstra":
        pose_source = OracleLocalizer(sim) if config.localization == "oracle" else None
        start = config.world.start if (config.prior_map is None or config.start_known) else None
        navigation = Navigation(
            config.profile, config.prior_map, start, log=log, pose_source=pose_source
        )
        robot = Robot(
            sim.open_port,
            sim.clock,
            firmware=config.profile.firmware_settings(),
            on_telemetry=navigation.on_telemetry,
        )
        coverage = CoverageStrategy(
            navigation, config.profile, zones=config.zones, explore_only=config.explore_only
        )
        strategy: Strategy = coverage
    else:
        robot = Robot(sim.open_port, sim.clock, firmware=config.profile.firmware_settings())
        strategy = ReactiveStrategy(0.5 * config.profile.footprint.width_m)
    believed: Callable[[], Pose2D | None] | None = None
    if navigation is not None:
        nav = navigation

        def believed_pose() -> Pose2D | None:
            return nav.pose_now() if nav.localized else None

        believed = believed_pose
    perception = build_perception(config, sim, robot, believed)
    start_wall = time.perf_counter()
    with progress(sim) if progress is not None else nullcontext() as started:
        outcome = run_session(robot, perception, strategy, sim.clock, config.duration_s, log,
                              started)  # fmt: skip
    return SimulatedRun(config, sim, robot, log, outcome, time.perf_counter() - start_wall,
                        strategy.name, perception, navigation, coverage, series)  # fmt: skip


def _kidnapper(config: SimRunConfig) -> Callable[[Simulator], None]:
    """Once, at ``kidnap_at_s``: put the robot down at a random free place, facing a random
    way (the kidnapped robot: carried off while it cleans)."""
    rng = np.random.default_rng(config.seed + 1_000_003)
    done = [False]

    def kidnap(sim: Simulator) -> None:
        if done[0]:
            return
        done[0] = True
        sim.teleport(sim.random_free_pose(rng, min_distance_m=1.0))

    return kidnap


def build_report(run: SimulatedRun) -> dict[str, object]:
    """The content of report.json for a simulated session."""
    sim, config = run.sim, run.config
    cov = sim.coverage.report()
    status = run.outcome.final_status
    firmware: dict[str, object] = {"rx_overruns": sim.firmware.rx_overruns}
    if status is not None:
        firmware.update(
            crc_errors=status.crc_errors,
            framing_errors=status.framing_errors,
            command_errors=status.command_errors,
            watchdog_trips=status.watchdog_trips,
            frames_ok=status.frames_ok,
        )
    report: dict[str, object] = {
        "completed": run.outcome.completed,
        "end_reason": run.outcome.reason,
        "world": config.world.name,
        "seed": config.seed,
        "strategy": run.strategy,
        "perception": run.perception.name,
        "firmware": "firmware/lib core built for the host (cffi), in the loop",
        "duration_s": round(sim.now_s - run.log.start_s, 3),
        "wall_time_s": round(run.wall_time_s, 3),
        "speedup": round(sim.now_s / max(run.wall_time_s, 1e-9), 1),
        "coverage_percent": round(100 * cov.fraction, 2),
        "covered_area_m2": round(cov.covered_area_m2, 3),
        "cleanable_area_m2": round(cov.cleanable_area_m2, 3),
        "path_length_m": round(cov.path_length_m, 3),
        "turns": cov.turns,
        "collisions": sim.collisions,
        "link_errors": {
            "companion": dataclasses.asdict(run.robot.counters),
            "firmware": firmware,
            "line_to_firmware": dataclasses.asdict(sim.link.to_firmware.counters),
            "line_to_companion": dataclasses.asdict(sim.link.to_companion.counters),
            "port_opens": sim.link.opens,
        },
        "faults": {
            **dataclasses.asdict(config.faults),
            "stuck_wheel": config.stuck_wheel,
            "camera_fails_at_s": config.camera_fails_at_s,
        },
        "events": {kind: run.log.count(kind) for kind in sorted({e.kind for e in run.log.events})},
    }
    report.update(_navigation_report(run))
    if isinstance(run.perception, CameraPerception):
        report["camera"] = {
            "segmenter": config.segmenter,
            "size_px": list(config.camera_size_px),
            "calibration": (config.calibration or config.true_camera).name,
        }
    return report


def time_to_fraction(
    series: list[tuple[float, float]], fraction: float, start_s: float
) -> float | None:
    """[s] from the session's start until the coverage first reached ``fraction``, None if
    it never did."""
    for t_s, f in series:
        if f >= fraction:
            return round(t_s - start_s, 1)
    return None


def _navigation_report(run: SimulatedRun) -> dict[str, object]:
    """report.json's sections for a session that planned: localization against the truth,
    the map, the planning."""
    sim, config = run.sim, run.config
    cov = sim.coverage.report()
    section: dict[str, object] = {
        "path_lower_bound_m": round(cov.cleanable_area_m2 / config.profile.cleaning_width_m, 2),
        "total_rotation_deg": round(math.degrees(_total_rotation(sim)), 1),
        "time_to_95_percent_s": time_to_fraction(run.coverage_series, 0.95, run.log.start_s),
        "time_to_80_percent_s": time_to_fraction(run.coverage_series, 0.80, run.log.start_s),
    }
    nav = run.navigation
    if nav is not None:
        times = [s.t_s for s in sim.trajectory]
        poses = [s.pose for s in sim.trajectory]
        errors = localization_errors(nav.trajectory, times, poses)
        source = nav.localizer
        section["localization"] = {
            "method": config.localization,
            "start": "known" if (config.prior_map is None or config.start_known) else "unknown",
            "global_map": "built while cleaning"
            if config.prior_map is None
            else str(config.prior_map.source),
            **errors.as_dict(),
            "relocalizations": int(getattr(source, "relocalizations", 0)),
            "losses": int(getattr(source, "losses", 0)),
            "lost_time_s": round(float(getattr(source, "lost_time_s", 0.0)), 1),
            "kidnapped_at_s": config.kidnap_at_s,
        }
        known = np.abs(nav.map.log_odds) >= -nav.map.params.free_log_odds
        section["map"] = {
            "resolution_m": nav.map.resolution_m,
            "known_area_m2": round(float(known.sum()) * nav.map.resolution_m**2, 2),
            "believed_cleaned_m2": round(nav.swept_area_m2(), 2),
        }
    if run.coverage is not None:
        st = run.coverage.stats
        plan_ms = st.plan_ms or [math.nan]
        section["planning"] = {
            "planner": "dijkstra",
            "plans": st.plans,
            "plan_ms_median": round(float(np.median(plan_ms)), 2),
            "plan_ms_max": round(float(np.max(plan_ms)), 2),
            "replans_for_obstacles": st.replans_blocked,
            "explore_plans": st.explore_plans,
            "edge_plans": st.edge_plans,
            "side_looks": st.side_looks,
            "lost_turns": st.lost_turns,
            "stalls": st.stalls,
        }
    return section


def _total_rotation(sim: Simulator) -> float:
    """[rad] the robot's total rotation (absolute), from the true trajectory."""
    thetas = np.array([s.pose.theta_rad for s in sim.trajectory])
    return float(np.abs(np.diff(thetas)).sum()) if len(thetas) > 1 else 0.0
