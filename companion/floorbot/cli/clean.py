"""``floorbot clean``: a whole cleaning session, simulated (``--sim``) or on the robot.

The simulated session (the main job): the seed's reactive strategy drives the simulated
robot through the real firmware core for ``--duration`` simulated seconds, seeing through
the synthetic camera; a run folder then holds report.json, coverage.png, trajectory.csv
and events.csv. On the robot (``--port --camera``): the same strategy and perception on
the real link, camera and clock; the report has no ground-truth coverage.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from floorbot.calibration.camera import CameraProfile
from floorbot.clock import WallClock
from floorbot.control.reactive import ReactiveStrategy
from floorbot.errors import FloorbotError
from floorbot.link.robot import Robot
from floorbot.link.transport import SerialTransport
from floorbot.mapping.map_file import OccupancyPlan, plan_from_ros_map
from floorbot.planning.zones import ZoneSet
from floorbot.recorder import (
    new_run_folder,
    write_coverage_plot,
    write_events,
    write_report,
    write_robot_map,
    write_trajectory,
)
from floorbot.robot_profile import RobotProfile
from floorbot.session import EventLog, run_session
from floorbot.sim.board.serial_link import LinkFaults
from floorbot.sim.run import PORTS, SimRunConfig, SimulatedRun, build_report, simulate
from floorbot.sim.simulator import Simulator
from floorbot.sim.world.model import DEFAULT_WORLD, World, list_worlds
from floorbot.sim.world.raster import world_bounds as world_extent
from floorbot.vision.camera_perception import CameraPerception, CameraPerceptionParams
from floorbot.vision.camera_source import OpenCVCamera

DEFAULT_PROFILE = Path("calibration") / "robot.yaml"
DEFAULT_CALIBRATION = Path("calibration") / "camera.yaml"


def register(subparsers: Any) -> None:
    """Add the ``clean`` subcommand."""
    parser = subparsers.add_parser(
        "clean",
        help="run a cleaning session (--sim: on the simulated robot)",
        description="Run a whole cleaning session and write a run folder with report.json, "
        "coverage.png, trajectory.csv and events.csv. With --sim the robot is simulated: "
        "the firmware's own C++ core drives the simulated motors, in virtual time, and the "
        "robot sees through a synthetic camera.",
    )
    target = parser.add_mutually_exclusive_group(required=True)
    target.add_argument("--sim", action="store_true", help="clean with the simulated robot")
    target.add_argument("--port", help="clean with the robot on this serial port")
    parser.add_argument(
        "--camera", type=int, metavar="N", help="camera index for OpenCV (with --port)"
    )
    parser.add_argument(
        "--world",
        default=DEFAULT_WORLD,
        help=f"a shipped world (`floorbot worlds`; default {DEFAULT_WORLD}) or a world file",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of all randomness (default 0)")
    parser.add_argument(
        "--duration",
        type=float,
        default=1800.0,
        metavar="S",
        help="the longest the session may last, in seconds (default 1800); the robot stops "
        "earlier when the floor is clean",
    )
    parser.add_argument(
        "--strategy",
        choices=["dijkstra", "reactive"],
        default="dijkstra",
        help="how to clean: dijkstra (default: maps the home, knows where it is and plans "
        "lanes over the whole floor, stopping when it is clean) or reactive (drives "
        "straight and turns away from obstacles, the simple baseline)",
    )
    parser.add_argument(
        "--localization",
        choices=["localizer", "oracle"],
        default="localizer",
        help="how the robot knows where it is (with --strategy dijkstra): localizer "
        "(default: dead reckoning and the camera matched against the map) or oracle (the "
        "simulated world's true pose, for comparison; --sim only)",
    )
    parser.add_argument(
        "--map",
        type=Path,
        metavar="FILE",
        help="a map of the home (ROS map_server YAML, e.g. from `floorbot map`) to clean "
        "with; without it the robot explores and cleans together",
    )
    parser.add_argument(
        "--start-unknown",
        action="store_true",
        help="with --map: the robot does not know where in the map it starts and finds out "
        "first (otherwise it starts where the map was made)",
    )
    parser.add_argument(
        "--zones",
        type=Path,
        metavar="FILE",
        help="no-go zones and zones to clean (YAML, docs/zones.md), in map coordinates",
    )
    parser.add_argument(
        "--perception",
        choices=["camera", "oracle"],
        default="camera",
        help="what the robot sees: camera (default; the synthetic camera with --sim) or "
        "oracle (ranges from the simulated world's ground truth, for comparison)",
    )
    parser.add_argument(
        "--segmenter",
        choices=["moments", "fused", "edges"],
        default="moments",
        help="how the floor is found in the camera image: moments (default: colour and "
        "texture), fused (colour and texture, the floor's edges and the camera's horizon; "
        "better on photos of real floors, but it can take a white wall over a light floor "
        "for floor) or edges (edges only)",
    )
    parser.add_argument(
        "--profile",
        type=Path,
        metavar="FILE",
        help=f"robot profile (default: {DEFAULT_PROFILE} if present, else seed 002's robot)",
    )
    parser.add_argument(
        "--calibration",
        type=Path,
        metavar="FILE",
        help=f"camera calibration profile (default: {DEFAULT_CALIBRATION} "
        "if present, else the default wide-angle camera)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("runs"),
        metavar="DIR",
        help="where run folders are created (default runs/)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    faults = parser.add_argument_group("fault injection (with --sim)")
    faults.add_argument(
        "--byte-drop-rate",
        type=float,
        default=0.0,
        metavar="P",
        help="probability that a byte on the USB link is lost",
    )
    faults.add_argument(
        "--byte-corrupt-rate",
        type=float,
        default=0.0,
        metavar="P",
        help="probability that a byte arrives with one bit flipped",
    )
    faults.add_argument(
        "--unplug-at", type=float, metavar="S", help="pull the USB cable at this simulated time"
    )
    faults.add_argument(
        "--unplug-for",
        type=float,
        default=2.0,
        metavar="S",
        help="how long it stays out (default 2 s)",
    )
    faults.add_argument("--stuck-wheel", choices=PORTS, help="this motor port's wheel is stuck")
    faults.add_argument(
        "--kidnap-at",
        type=float,
        metavar="S",
        help="carry the robot to another place at this simulated time (it must notice)",
    )
    faults.add_argument(
        "--camera-fails-at",
        type=float,
        metavar="S",
        help="the camera stops delivering frames at this simulated time",
    )
    parser.set_defaults(handler=run)  # fmt: skip


def run(args: argparse.Namespace) -> int:
    """Run the session the arguments ask for."""
    if args.duration <= 0:
        raise FloorbotError(f"--duration must be positive, got {args.duration}")
    profile = load_profile(args.profile)
    calibration = load_calibration(args.calibration)
    if not args.sim:
        return clean_hardware(args, profile, calibration)
    try:
        faults = LinkFaults(
            byte_drop_rate=args.byte_drop_rate,
            byte_corrupt_rate=args.byte_corrupt_rate,
            unplug_at_s=args.unplug_at,
            unplug_for_s=args.unplug_for,
        )
    except ValueError as exc:
        raise FloorbotError(f"fault injection: {exc}") from exc
    world = load_world(args.world)
    prior = load_map(args.map)
    zones = load_zones(args.zones, prior)
    if zones is not None and prior is None:
        # exploring, the map does not exist yet: the simulated home's extent stands in
        x0, x1, y0, y1 = world_extent(world)
        zones.check_inside([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
    if args.start_unknown and prior is None:
        raise FloorbotError("--start-unknown needs --map FILE (where would the robot look?)")
    config = SimRunConfig(
        world=world, profile=profile, seed=args.seed,
        duration_s=args.duration, faults=faults, stuck_wheel=args.stuck_wheel,
        perception=args.perception, segmenter=args.segmenter, calibration=calibration,
        camera_fails_at_s=args.camera_fails_at, strategy=args.strategy,
        localization=args.localization, prior_map=prior, start_known=not args.start_unknown,
        zones=zones, kidnap_at_s=args.kidnap_at,
    )  # fmt: skip
    try:
        result = simulate(
            config, progress=None if args.no_progress else progress_bar(args.duration)
        )
    except ValueError as exc:
        raise FloorbotError(f"world {config.world.name}: {exc}") from exc
    folder = record(result, args.out)
    summarize(result, folder)
    return 0 if result.outcome.completed else 1


def load_world(name_or_path: str) -> World:
    """A shipped world by name, or a world file; FloorbotError otherwise."""
    if name_or_path in list_worlds():
        return World.named(name_or_path)
    path = Path(name_or_path)
    if path.is_file():
        return World.from_file(path)
    raise FloorbotError(
        f"unknown world {name_or_path!r}: expected one of {', '.join(list_worlds())} "
        "(floorbot worlds) or the path of a world file (docs/world-format.md)"
    )


def load_map(path: Path | None) -> OccupancyPlan | None:
    """The global map a user gave (ROS map_server YAML + image), or None."""
    if path is None:
        return None
    if not path.is_file():
        raise FloorbotError(
            f"map {path}: no such file (a ROS map_server .yaml, e.g. from `floorbot map`)"
        )
    plan = plan_from_ros_map(path)
    if abs(plan.origin_yaw_rad) > 1e-9:
        raise FloorbotError(
            f"map {path}: origin yaw {plan.origin_yaw_rad:g} rad: only maps with yaw 0 "
            "are supported"
        )
    return plan


def load_zones(path: Path | None, prior: OccupancyPlan | None) -> ZoneSet | None:
    """The zones file, checked against the map's extent when there is a map."""
    if path is None:
        return None
    if not path.is_file():
        raise FloorbotError(f"zones {path}: no such file (docs/zones.md describes the format)")
    zones = ZoneSet.from_file(path)
    if prior is not None:
        zones.check_inside(prior.corners())
    return zones


def load_profile(path: Path | None) -> RobotProfile:
    """The robot profile asked for, the project's calibration/robot.yaml, or the seed's."""
    if path is not None:
        if not path.is_file():
            raise FloorbotError(f"robot profile {path}: no such file")
        return RobotProfile.from_file(path)
    if DEFAULT_PROFILE.is_file():
        return RobotProfile.from_file(DEFAULT_PROFILE)
    return RobotProfile()


def load_calibration(path: Path | None) -> CameraProfile | None:
    """The camera profile asked for, calibration/camera.yaml, or None (the default one)."""
    if path is not None:
        if not path.is_file():
            raise FloorbotError(f"camera calibration profile {path}: no such file")
        return CameraProfile.from_file(path)
    if DEFAULT_CALIBRATION.is_file():
        return CameraProfile.from_file(DEFAULT_CALIBRATION)
    return None


def progress_bar(duration_s: float) -> Callable[[Simulator], Any]:
    """A rich progress bar fed by the simulator's clock: coverage, time, speed-up."""

    @contextmanager
    def bar(sim: Simulator) -> Iterator[Callable[[], None]]:
        progress = Progress(
            TextColumn("[bold]cleaning[/]"),
            BarColumn(),
            TextColumn("{task.fields[coverage]:5.1f} % covered"),
            TextColumn("t = {task.completed:5.0f} / {task.total:.0f} s"),
            TextColumn("×{task.fields[speedup]:.0f} real time"),
            TimeElapsedColumn(),
        )
        task = progress.add_task("clean", total=duration_s, coverage=0.0, speedup=0.0)
        wall0 = time.perf_counter()

        def started() -> None:
            t0 = sim.now_s

            def tick(s: Simulator) -> None:
                wall = max(time.perf_counter() - wall0, 1e-9)
                progress.update(task, completed=min(s.now_s - t0, duration_s),
                                coverage=100 * s.coverage.report().fraction,
                                speedup=s.now_s / wall)  # fmt: skip

            sim.every(1.0, tick)

        with progress:
            yield started

    return bar


def record(run: SimulatedRun, base: Path) -> Path:
    """Write the run folder; returns it."""
    sim, config = run.sim, run.config
    folder = new_run_folder(base, f"{config.world.name}-seed{config.seed}")
    title = (f"{config.world.name}, seed {config.seed}, {run.strategy}/{run.perception.name}, "
             f"{config.duration_s / 60:.0f} min")  # fmt: skip
    believed = None
    if run.navigation is not None:
        believed = [(b.pose.x_m, b.pose.y_m) for b in run.navigation.trajectory]
        write_robot_map(folder, run.navigation)
    write_coverage_plot(folder / "coverage.png", sim, title, believed, config.zones)
    write_trajectory(folder / "trajectory.csv", sim)
    write_events(folder / "events.csv", run.log)
    write_report(folder / "report.json", build_report(run))
    return folder


def summarize(run: SimulatedRun, folder: Path) -> None:
    """Print the session's figures and where its files are."""
    cov = run.sim.coverage.report()
    wall = max(run.wall_time_s, 1e-9)
    table = Table(title=f"cleaning session: {run.config.world.name}, seed {run.config.seed}",
                  show_header=False)  # fmt: skip
    table.add_row("ended", run.outcome.reason)
    table.add_row("perception", run.perception.name)
    table.add_row("coverage", f"{100 * cov.fraction:.1f} % of {cov.cleanable_area_m2:.1f} m² "
                  "cleanable")  # fmt: skip
    table.add_row("path, turns ≥ 45°", f"{cov.path_length_m:.1f} m, {cov.turns}")
    table.add_row("collisions", str(run.sim.collisions))
    table.add_row("simulated / wall time",
                  f"{run.config.duration_s:.0f} s / {run.wall_time_s:.1f} s "
                  f"(×{run.sim.now_s / wall:.0f})")  # fmt: skip
    console = Console()
    console.print(table)
    # Paths on lines of their own, never cut short, so they can be copied.
    console.print(f"report: {folder.resolve() / 'report.json'}", soft_wrap=True, highlight=False)
    console.print(f"plot:   {folder.resolve() / 'coverage.png'}", soft_wrap=True, highlight=False)


def clean_hardware(args: argparse.Namespace, profile: RobotProfile,
                   calibration: CameraProfile | None) -> int:  # fmt: skip
    """The session on the robot: serial link, OpenCV camera, wall clock."""
    if args.camera is None:
        raise FloorbotError("`floorbot clean --port` needs --camera N (the camera's index)")
    if args.perception != "camera":
        raise FloorbotError("--perception oracle exists only in simulation (--sim)")
    belief = calibration or CameraProfile()
    clock = WallClock()
    robot = Robot(lambda: SerialTransport(args.port), clock, firmware=profile.firmware_settings())
    size = (belief.intrinsics.width_px, belief.intrinsics.height_px)
    with OpenCVCamera(args.camera, size=size) as camera:
        perception = CameraPerception(
            camera,
            belief,
            lambda: belief.servo.pan_rad(robot.servo_deg),
            CameraPerceptionParams(segmenter=args.segmenter),
        )
        strategy = ReactiveStrategy(0.5 * profile.footprint.width_m)
        log = EventLog(clock)
        start = time.perf_counter()
        outcome = run_session(robot, perception, strategy, clock, args.duration, log)
    folder = new_run_folder(args.out, f"robot-{Path(args.port).name}")
    write_events(folder / "events.csv", log)
    write_report(folder / "report.json", {
        "completed": outcome.completed,
        "end_reason": outcome.reason,
        "robot_port": args.port,
        "camera": args.camera,
        "strategy": strategy.name,
        "perception": perception.name,
        "duration_s": round(time.perf_counter() - start, 3),
        "coverage_percent": None,  # no ground truth on the robot
        "link_errors": {"companion": dataclasses.asdict(robot.counters)},
        "events": {kind: log.count(kind) for kind in sorted({e.kind for e in log.events})},
    })  # fmt: skip
    Console().print(json.dumps({"ended": outcome.reason, "report": str(folder / "report.json")}))
    return 0 if outcome.completed else 1
