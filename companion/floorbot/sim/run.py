"""One simulated cleaning session, wired: the simulator, the companion's Robot on its
cable, a perception, the strategy, the session loop; and its report.

``--perception camera`` (the default): the synthetic camera renders what the true camera
sees; the perception segments it and builds its scan from the CALIBRATION profile it is
given, never the simulator's truth. ``--perception oracle``: ranges from ground truth, for
comparison.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from floorbot.calibration.camera import CameraProfile
from floorbot.control.reactive import ReactiveStrategy
from floorbot.link.robot import Robot
from floorbot.perception import Perception
from floorbot.robot_profile import RobotProfile
from floorbot.session import EventLog, SessionOutcome, run_session
from floorbot.sim.board.serial_link import LinkFaults
from floorbot.sim.oracle import OracleRangeSensor
from floorbot.sim.render.camera import RenderConditions, SimCamera, SimCameraSource
from floorbot.sim.simulator import SimSetup, Simulator, realistic_hardware
from floorbot.sim.world.model import World
from floorbot.vision.camera_perception import CameraPerception, CameraPerceptionParams, Segmenter

PORTS = ("M1", "M2", "M3", "M4")
PerceptionName = Literal["camera", "oracle"]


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


def build_perception(config: SimRunConfig, sim: Simulator, robot: Robot) -> Perception:
    """The perception a run config asks for, on ``sim``, reading the pan from ``robot``."""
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
    )


def simulate(
    config: SimRunConfig,
    *,
    progress: Callable[[Simulator], AbstractContextManager[Callable[[], None] | None]]
    | None = None,
    watch: Callable[[Simulator], None] | None = None,
) -> SimulatedRun:
    """Run one simulated session with the reactive strategy.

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
    if watch is not None:
        watch(sim)
    robot = Robot(sim.open_port, sim.clock, firmware=config.profile.firmware_settings())
    perception = build_perception(config, sim, robot)
    strategy = ReactiveStrategy(0.5 * config.profile.footprint.width_m)
    log = EventLog(sim.clock)
    start = time.perf_counter()
    with progress(sim) if progress is not None else nullcontext() as started:
        outcome = run_session(robot, perception, strategy, sim.clock, config.duration_s, log,
                              started)  # fmt: skip
    return SimulatedRun(config, sim, robot, log, outcome, time.perf_counter() - start,
                        strategy.name, perception)  # fmt: skip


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
    if isinstance(run.perception, CameraPerception):
        report["camera"] = {
            "segmenter": config.segmenter,
            "size_px": list(config.camera_size_px),
            "calibration": (config.calibration or config.true_camera).name,
        }
    return report
