"""``floorbot clean``: a whole cleaning session, simulated (``--sim``) or on the robot.

The simulated session (the main job): the seed's reactive strategy drives the simulated
robot through the real firmware core for ``--duration`` simulated seconds; a run folder
then holds report.json, coverage.png, trajectory.csv and events.csv.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from floorbot.control.reactive import ReactiveStrategy
from floorbot.errors import FloorbotError
from floorbot.link.robot import Robot
from floorbot.recorder import (
    new_run_folder,
    write_coverage_plot,
    write_events,
    write_report,
    write_trajectory,
)
from floorbot.robot_profile import RobotProfile
from floorbot.session import EventLog, SessionOutcome, run_session
from floorbot.sim.oracle import OracleRangeSensor
from floorbot.sim.serial_link import LinkFaults
from floorbot.sim.simulator import SimSetup, Simulator, realistic_hardware
from floorbot.sim.world import DEFAULT_WORLD, World, list_worlds

DEFAULT_PROFILE = Path("calibration") / "robot.yaml"
PORTS = ("M1", "M2", "M3", "M4")


def register(subparsers: Any) -> None:
    """Add the ``clean`` subcommand."""
    parser = subparsers.add_parser(
        "clean",
        help="run a cleaning session (--sim: on the simulated robot)",
        description="Run a whole cleaning session and write a run folder with report.json, "
        "coverage.png, trajectory.csv and events.csv. With --sim the robot is simulated: "
        "the firmware's own C++ core drives the simulated motors, in virtual time.",
    )
    target = parser.add_mutually_exclusive_group(required=True)
    target.add_argument("--sim", action="store_true", help="clean with the simulated robot")
    target.add_argument("--port", help="clean with the robot on this serial port")
    parser.add_argument("--camera", type=int, metavar="N", help="camera index (with --port)")
    parser.add_argument(
        "--world",
        default=DEFAULT_WORLD,
        help=f"a shipped world (`floorbot worlds`; default {DEFAULT_WORLD}) or a world file",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of all randomness (default 0)")
    parser.add_argument(
        "--duration", type=float, default=600.0, metavar="S",
        help="session length in simulated seconds (default 600)",
    )  # fmt: skip
    parser.add_argument(
        "--strategy",
        choices=["reactive"],
        default="reactive",
        help="how to clean (default reactive: seed 002's obstacle avoidance)",
    )
    parser.add_argument(
        "--perception",
        choices=["oracle"],
        default="oracle",
        help="what the robot sees (oracle: ranges from the world's ground truth)",
    )
    parser.add_argument(
        "--profile",
        type=Path,
        metavar="FILE",
        help=f"robot profile (default: {DEFAULT_PROFILE} if present, else seed 002's robot)",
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
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run the session the arguments ask for."""
    if not args.sim:
        raise FloorbotError(
            "`floorbot clean --port` needs the camera perception, which this version does "
            "not have yet; run `floorbot clean --sim` for a simulated session, or "
            f"`floorbot status --port {args.port}` to check the robot"
        )
    world = load_world(args.world)
    profile = load_profile(args.profile)
    try:
        faults = LinkFaults(
            byte_drop_rate=args.byte_drop_rate,
            byte_corrupt_rate=args.byte_corrupt_rate,
            unplug_at_s=args.unplug_at,
            unplug_for_s=args.unplug_for,
        )
    except ValueError as exc:
        raise FloorbotError(f"fault injection: {exc}") from exc
    if args.duration <= 0:
        raise FloorbotError(f"--duration must be positive, got {args.duration}")
    result = simulate(
        world,
        profile,
        args.seed,
        args.duration,
        faults,
        args.stuck_wheel,
        progress=not args.no_progress,
    )
    folder = record(result, args.out)
    summarize(result, folder)
    return 0 if result.outcome.completed else 1


@dataclasses.dataclass
class SimulatedRun:
    """A finished simulated session and what is needed to report it."""

    sim: Simulator
    robot: Robot
    log: EventLog
    outcome: SessionOutcome
    world: World
    seed: int
    duration_s: float
    wall_time_s: float
    faults: LinkFaults
    stuck_wheel: str | None
    strategy: str
    perception: str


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


def load_profile(path: Path | None) -> RobotProfile:
    """The robot profile asked for, the project's calibration/robot.yaml, or the seed's."""
    if path is not None:
        if not path.is_file():
            raise FloorbotError(f"robot profile {path}: no such file")
        return RobotProfile.from_file(path)
    if DEFAULT_PROFILE.is_file():
        return RobotProfile.from_file(DEFAULT_PROFILE)
    return RobotProfile()


def simulate(
    world: World,
    profile: RobotProfile,
    seed: int,
    duration_s: float,
    faults: LinkFaults,
    stuck_wheel: str | None = None,
    *,
    progress: bool = False,
    watch: Callable[[Simulator], None] | None = None,
) -> SimulatedRun:
    """Run one simulated session with the reactive strategy and the oracle.

    ``watch`` is called with the simulator before the session starts (benchmarks attach
    samplers with ``Simulator.every``).
    """
    setup = SimSetup(world=world, profile=profile, seed=seed, faults=faults)
    if stuck_wheel is not None:
        import numpy as np

        hardware = realistic_hardware(profile, np.random.default_rng(seed))
        hardware = dataclasses.replace(hardware, stuck_ports=frozenset({PORTS.index(stuck_wheel)}))
        setup = dataclasses.replace(setup, hardware=hardware)
    try:
        sim = Simulator(setup)
    except ValueError as exc:
        raise FloorbotError(f"world {world.name}: {exc}") from exc
    if watch is not None:
        watch(sim)
    robot = Robot(sim.open_port, sim.clock, firmware=profile.firmware_settings())
    perception = OracleRangeSensor(sim)
    strategy = ReactiveStrategy(0.5 * profile.footprint.width_m)
    log = EventLog(sim.clock)
    start = time.perf_counter()
    with _progress(progress, sim, duration_s) as started:
        outcome = run_session(robot, perception, strategy, sim.clock, duration_s, log, started)
    return SimulatedRun(
        sim,
        robot,
        log,
        outcome,
        world,
        seed,
        duration_s,
        time.perf_counter() - start,
        faults,
        stuck_wheel,
        strategy.name,
        perception.name,
    )


class _progress:  # noqa: N801 (used as a context manager, like open())
    """A rich progress bar fed by the simulator's clock (coverage, time, speed-up)."""

    def __init__(self, enabled: bool, sim: Simulator, duration_s: float) -> None:
        self._enabled = enabled
        self._sim = sim
        self._duration_s = duration_s
        self._bar: Progress | None = None

    def __enter__(self) -> Any:
        if not self._enabled:
            return None
        self._bar = Progress(
            TextColumn("[bold]cleaning[/]"),
            BarColumn(),
            TextColumn("{task.fields[coverage]:5.1f} % covered"),
            TextColumn("t = {task.completed:5.0f} / {task.total:.0f} s"),
            TextColumn("×{task.fields[speedup]:.0f} real time"),
            TimeElapsedColumn(),
        )
        self._bar.start()
        task = self._bar.add_task("clean", total=self._duration_s, coverage=0.0, speedup=0.0)
        wall0 = time.perf_counter()

        def started() -> None:
            t0 = self._sim.now_s

            def tick(sim: Simulator) -> None:
                assert self._bar is not None
                elapsed = sim.now_s - t0
                wall = max(time.perf_counter() - wall0, 1e-9)
                self._bar.update(
                    task,
                    completed=min(elapsed, self._duration_s),
                    coverage=100 * sim.coverage.report().fraction,
                    speedup=sim.now_s / wall,
                )

            self._sim.every(1.0, tick)

        return started

    def __exit__(self, *exc: object) -> None:
        if self._bar is not None:
            self._bar.stop()


def record(run: SimulatedRun, base: Path) -> Path:
    """Write the run folder; returns it."""
    sim = run.sim
    folder = new_run_folder(base, f"{run.world.name}-seed{run.seed}")
    cov = sim.coverage.report()
    title = (
        f"{run.world.name}, seed {run.seed}, {run.strategy}/{run.perception}: "
        f"{100 * cov.fraction:.1f} % of {cov.cleanable_area_m2:.1f} m² in "
        f"{run.duration_s / 60:.0f} min"
    )
    write_coverage_plot(folder / "coverage.png", sim, title)
    write_trajectory(folder / "trajectory.csv", sim)
    write_events(folder / "events.csv", run.log)
    write_report(folder / "report.json", build_report(run))
    return folder


def build_report(run: SimulatedRun) -> dict[str, object]:
    """The content of report.json."""
    sim = run.sim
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
    return {
        "completed": run.outcome.completed,
        "end_reason": run.outcome.reason,
        "world": run.world.name,
        "seed": run.seed,
        "strategy": run.strategy,
        "perception": run.perception,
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
        "faults": {**dataclasses.asdict(run.faults), "stuck_wheel": run.stuck_wheel},
        "events": {kind: run.log.count(kind) for kind in sorted({e.kind for e in run.log.events})},
    }


def summarize(run: SimulatedRun, folder: Path) -> None:
    """Print the session's figures and where its files are."""
    cov = run.sim.coverage.report()
    table = Table(title=f"cleaning session: {run.world.name}, seed {run.seed}", show_header=False)
    table.add_row("ended", run.outcome.reason)
    table.add_row(
        "coverage", f"{100 * cov.fraction:.1f} % of {cov.cleanable_area_m2:.1f} m² cleanable"
    )
    table.add_row("path, turns", f"{cov.path_length_m:.1f} m, {cov.turns} turns")
    table.add_row("collisions", str(run.sim.collisions))
    table.add_row(
        "simulated / wall time",
        f"{run.duration_s:.0f} s / {run.wall_time_s:.1f} s "
        f"(×{run.sim.now_s / max(run.wall_time_s, 1e-9):.0f})",
    )
    console = Console()
    console.print(table)
    # Paths on lines of their own, never cut short, so they can be copied.
    console.print(f"report: {folder / 'report.json'}", soft_wrap=True, highlight=False)
    console.print(f"plot:   {folder / 'coverage.png'}", soft_wrap=True, highlight=False)
