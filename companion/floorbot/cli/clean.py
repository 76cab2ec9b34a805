"""``floorbot clean``: a whole cleaning session, simulated (``--sim``) or on the robot
(``--port --camera``), or the continuation of one that was cut short (``--resume``).

Argument parsing only: the session is wired by :mod:`floorbot.session.wiring` (on the
robot through :mod:`floorbot.session.hardware`, in simulation through
:mod:`floorbot.sim.run`), and its run folder written as it goes.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import signal
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from rich.console import Console

from floorbot.calibration.camera import CameraProfile
from floorbot.errors import FileFormatError, FloorbotError
from floorbot.live import LivePage
from floorbot.live.session import SessionPanels
from floorbot.mapping.map_file import OccupancyPlan, plan_from_ros_map
from floorbot.planning.zones import ZoneSet
from floorbot.robot_profile import RobotProfile
from floorbot.session.hardware import RobotRun, clean_on_robot
from floorbot.session.keys import EmergencyKey
from floorbot.session.loop import SessionControl, SessionOutcome
from floorbot.session.progress import ProgressLine, print_summary
from floorbot.session.recorder import read_session_file
from floorbot.session.state import SavedState, read_state
from floorbot.session.wiring import RecordSpec, SessionMonitor
from floorbot.sim.board.serial_link import LinkFaults
from floorbot.sim.run import PORTS, SimRunConfig, simulate
from floorbot.sim.world.model import DEFAULT_WORLD, World, list_worlds
from floorbot.sim.world.raster import world_bounds as world_extent

DEFAULT_PROFILE = Path("calibration") / "robot.yaml"
DEFAULT_CALIBRATION = Path("calibration") / "camera.yaml"
#: The project's own ``calibration/`` folder (of the checkout the package runs from): the
#: profiles a session uses when the folder it is started in has none. Without it a clean
#: started from another folder silently ran on the built-in robot (no measured motion
#: constants: in the apartment its heading was 142° off 5 s into the first look).
PROJECT_DIR = Path(__file__).resolve().parents[3]
#: Options of the simulated robot only, and their defaults.
SIM_ONLY: dict[str, tuple[str, object]] = {
    "world": ("--world", DEFAULT_WORLD),
    "seed": ("--seed", 0),
    "byte_drop_rate": ("--byte-drop-rate", 0.0),
    "byte_corrupt_rate": ("--byte-corrupt-rate", 0.0),
    "unplug_at": ("--unplug-at", None),
    "unplug_for": ("--unplug-for", 2.0),
    "stuck_wheel": ("--stuck-wheel", None),
    "kidnap_at": ("--kidnap-at", None),
    "camera_fails_at": ("--camera-fails-at", None),
}
#: Options of the real robot only.
ROBOT_ONLY = {"camera": "--camera", "fps": "--fps"}
#: Arguments that hold paths (session.json keeps them absolute).
PATH_ARGUMENTS = ("map", "zones", "profile", "calibration", "out")
EXIT_INTERRUPTED = 130


def register(subparsers: Any) -> None:
    """Add the ``clean`` subcommand."""
    parser = subparsers.add_parser(
        "clean",
        help="run a cleaning session (--sim: on the simulated robot)",
        description="Run a whole cleaning session. The run folder (runs/<time>-<name>/) is "
        "written as the session goes: report.json, events.csv, trajectory.csv (where the "
        "robot believed it was), frames/ (camera frames with the floor it saw), the robot's "
        "map (map.yaml, map.pgm, map.png) and the state --resume continues from. Ctrl-C "
        "stops the robot and closes the record (exit status 130). With --sim the robot is "
        "simulated: the firmware's own C++ core drives the simulated motors, in virtual "
        "time, the robot sees through a synthetic camera, and the folder also holds the "
        "truth (coverage.png, true_trajectory.csv).",
    )
    target = parser.add_mutually_exclusive_group()
    target.add_argument("--sim", action="store_true", help="clean with the simulated robot")
    target.add_argument(
        "--resume",
        type=Path,
        metavar="RUNDIR",
        help="go on with the session of this run folder (one killed, interrupted or whose "
        "link dropped), from its last saved state, into the same folder",
    )
    parser.add_argument(
        "--port",
        help="clean with the robot on this serial port (/dev/ttyACM0, COM3; with --resume: "
        "the port to use now)",
    )
    parser.add_argument(
        "--camera",
        metavar="SOURCE",
        help="the robot's camera (with --port): a device number (0), a device (/dev/video2), "
        "a video file (footage.mp4, played at its own frame rate) or a folder of images "
        "(played in name order at --fps)",
    )
    parser.add_argument(
        "--fps",
        type=float,
        metavar="N",
        help="frames per second of a --camera folder of images (default 15) or video file "
        "(default: the file's own rate)",
    )
    parser.add_argument(
        "--world",
        help=f"the simulated home (--sim): a shipped world (`floorbot worlds`; default "
        f"{DEFAULT_WORLD}) or a world file",
    )
    parser.add_argument(
        "--seed", type=int, help="--sim: the seed of all the simulation's randomness (default 0)"
    )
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
        help="what the robot sees: camera (default) or oracle (distances to obstacles taken "
        "from the simulated world itself, for comparison; --sim only)",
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
        help=f"robot profile: wiring, motor trims, speeds (default: {DEFAULT_PROFILE} here "
        "if present, else the project's, else the robot of docs/hardware.md)",
    )
    parser.add_argument(
        "--calibration",
        type=Path,
        metavar="FILE",
        help=f"camera calibration profile (default: {DEFAULT_CALIBRATION} here if "
        "present, else the project's, else the default wide-angle camera)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("runs"),
        metavar="DIR",
        help="where run folders are created (default runs/)",
    )
    parser.add_argument(
        "--no-progress", action="store_true", help="no live progress line (for scripts)"
    )
    parser.add_argument(
        "--live",
        action="store_true",
        help="show the session on a web page on this machine (its address is printed): the "
        "camera with the floor it sees, the virtual scan, the robot's map, pose and plan, "
        "the floor cleaned, the link, and an emergency-stop button",
    )
    parser.add_argument(
        "--live-port",
        type=int,
        default=0,
        metavar="N",
        help="with --live: the page's port on 127.0.0.1 (default: any free one)",
    )
    faults = parser.add_argument_group("fault injection (with --sim)")
    faults.add_argument(
        "--byte-drop-rate",
        type=float,
        metavar="P",
        help="probability that a byte on the USB link is lost",
    )
    faults.add_argument(
        "--byte-corrupt-rate",
        type=float,
        metavar="P",
        help="probability that a byte arrives with one bit flipped",
    )
    faults.add_argument(
        "--unplug-at", type=float, metavar="S", help="pull the USB cable at this simulated time"
    )
    faults.add_argument(
        "--unplug-for",
        type=float,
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
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run the session the arguments ask for."""
    if args.resume is not None:
        return resume(args)
    check_arguments(args)
    resolve_profiles(args)
    if args.sim:
        return clean_sim(args)
    return clean_robot(args)


def check_arguments(args: argparse.Namespace) -> None:
    """Options that do not fit the target are errors (nothing is silently ignored); the
    simulator's defaults are filled in for --sim."""
    if not args.sim and args.port is None:
        raise FloorbotError("say where to clean: --sim (the simulated robot) or --port PORT")
    if args.duration <= 0:
        raise FloorbotError(f"--duration must be positive, got {args.duration}")
    if args.sim:
        for name, flag in ROBOT_ONLY.items():
            if getattr(args, name) is not None:
                raise FloorbotError(
                    f"{flag} is for the robot's camera (with --port); the simulated robot "
                    "sees through its own synthetic camera"
                )
        if args.port is not None:
            raise FloorbotError("--sim and --port: choose one (the simulated or the real robot)")
        for name in ("kidnap_at", "camera_fails_at"):
            at = getattr(args, name)
            flag = SIM_ONLY[name][0]
            if at is not None and not 0.0 <= at < args.duration:
                raise FloorbotError(
                    f"{flag} {at:g}: must be a time within the session, 0 to --duration "
                    f"{args.duration:g} s (the fault would never happen)"
                )
        for name, (_, default) in SIM_ONLY.items():
            if getattr(args, name) is None:
                setattr(args, name, default)
        return
    given = [flag for name, (flag, _) in SIM_ONLY.items() if getattr(args, name) is not None]
    if given:
        raise FloorbotError(f"{', '.join(given)}: only for the simulated robot (--sim)")
    if args.perception != "camera":
        raise FloorbotError("--perception oracle exists only in simulation (--sim)")
    if args.localization != "localizer":
        raise FloorbotError("--localization oracle exists only in simulation (--sim)")
    if args.camera is None:
        raise FloorbotError(
            "`floorbot clean --port` needs --camera SOURCE (a device number such as 0, a "
            "device path, a video file or a folder of images)"
        )
    if args.fps is not None and not args.fps > 0:
        raise FloorbotError(f"--fps must be positive, got {args.fps}")


def clean_sim(args: argparse.Namespace, resume_from: SavedState | None = None) -> int:
    """The simulated session."""
    config = sim_config(args)
    folder = None if resume_from is None else resume_from.folder.parent
    record = RecordSpec(args.out, f"{config.world.name}-seed{config.seed}",
                        session_arguments(args, "sim"), folder)  # fmt: skip
    console = Console()
    control = SessionControl()
    with _session_ui(args, console, control) as monitors, _sigterm_as_interrupt():
        run = simulate(config, record=record, resume=resume_from, monitors=monitors,
                       control=control)  # fmt: skip
    assert run.result is not None
    print_summary(run.result.report.to_dict(), run.result.folder, console)
    return exit_status(run.outcome)


def sim_config(args: argparse.Namespace) -> SimRunConfig:
    """The simulated session the arguments describe."""
    profile = load_profile(args.profile)
    calibration = load_calibration(args.calibration)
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
    return SimRunConfig(
        world=world, profile=profile, seed=args.seed,
        duration_s=args.duration, faults=faults, stuck_wheel=args.stuck_wheel,
        perception=args.perception, segmenter=args.segmenter, calibration=calibration,
        camera_fails_at_s=args.camera_fails_at, strategy=args.strategy,
        localization=args.localization, prior_map=prior, start_known=not args.start_unknown,
        zones=zones, kidnap_at_s=args.kidnap_at,
    )  # fmt: skip


def clean_robot(args: argparse.Namespace, resume_from: SavedState | None = None) -> int:
    """The session on the robot."""
    profile = load_profile(args.profile)
    calibration = load_calibration(args.calibration) or CameraProfile()
    prior = load_map(args.map)
    zones = load_zones(args.zones, prior)
    if args.start_unknown and prior is None:
        raise FloorbotError("--start-unknown needs --map FILE (where would the robot look?)")
    folder = None if resume_from is None else resume_from.folder.parent
    record = RecordSpec(args.out, f"robot-{Path(args.port).name}",
                        session_arguments(args, "robot"), folder)  # fmt: skip
    console = Console()
    robot_run = RobotRun(
        port=args.port, camera=args.camera, fps=args.fps, profile=profile,
        calibration=calibration, duration_s=args.duration, strategy=args.strategy,
        prior_map=prior, start_known=not args.start_unknown, zones=zones,
        segmenter=args.segmenter,
    )  # fmt: skip
    control = SessionControl()
    with _session_ui(args, console, control) as monitors, _sigterm_as_interrupt():
        result = clean_on_robot(robot_run, record, resume_from, monitors, control)
    print_summary(result.report.to_dict(), result.folder, console)
    return exit_status(result.outcome)


def resume(args: argparse.Namespace) -> int:
    """Go on with the session of a run folder."""
    folder: Path = args.resume
    if not folder.is_dir():
        raise FloorbotError(f"--resume {folder}: no such folder (a run folder of runs/)")
    saved = read_session_file(folder)
    report_path = folder / "report.json"
    if report_path.is_file():
        try:
            report = json.loads(report_path.read_text())
        except ValueError as exc:
            raise FileFormatError(report_path, "", "a JSON report", str(exc)) from exc
        if isinstance(report, dict) and report.get("completed") is True:
            raise FloorbotError(
                f"--resume {folder}: that session completed ({report.get('end_reason')}); "
                "there is nothing left to resume"
            )
    state = read_state(folder / "state")
    resumed = restore_arguments(saved, report_path.parent / "session.json")
    resumed.no_progress = args.no_progress
    resumed.live, resumed.live_port = args.live, args.live_port
    if resumed.mode == "sim":
        if args.port is not None or args.camera is not None:
            raise FloorbotError(f"--resume {folder}: a simulated session takes no --port/--camera")
        return clean_sim(resumed, state)
    for name in ("port", "camera", "fps"):
        if getattr(args, name) is not None:
            setattr(resumed, name, getattr(args, name))
    return clean_robot(resumed, state)


def session_arguments(args: argparse.Namespace, mode: str) -> dict[str, object]:
    """The resolved arguments as session.json keeps them (paths absolute)."""
    out: dict[str, object] = {"mode": mode}
    for key, value in vars(args).items():
        if key in ("handler", "resume", "sim", "no_progress") or callable(value):
            continue
        if key in PATH_ARGUMENTS and value is not None:
            value = str(Path(value).resolve())
        out[key] = value
    return out


def restore_arguments(saved: dict[str, object], where: Path) -> argparse.Namespace:
    """The arguments session.json holds, as the parser would have made them."""
    if saved.get("mode") not in ("sim", "robot"):
        raise FileFormatError(where, "arguments.mode", "'sim' or 'robot'", saved.get("mode"))
    args = argparse.Namespace(**saved)
    for key in PATH_ARGUMENTS:
        value = getattr(args, key, None)
        setattr(args, key, None if value is None else Path(str(value)))
    args.sim = args.mode == "sim"
    return args


def exit_status(outcome: SessionOutcome) -> int:
    """0 for a completed session, 130 for Ctrl-C, 1 for any other end."""
    if outcome.completed:
        return 0
    return EXIT_INTERRUPTED if outcome.end == "interrupted" else 1


@contextlib.contextmanager
def _session_ui(
    args: argparse.Namespace, console: Console, control: SessionControl
) -> Iterator[list[SessionMonitor]]:
    """What watches the session: the progress line, the E key (an emergency stop, when the
    input is a terminal) and, with --live, the web page (its address printed)."""
    monitors: list[SessionMonitor] = []
    key = EmergencyKey(control)
    if not args.no_progress:
        monitors.append(ProgressLine(args.duration, console))
    if key.on_terminal:
        monitors.append(key)
        console.print("press e for an emergency stop, Ctrl-C to stop and close the record",
                      highlight=False)  # fmt: skip
    page: LivePage | None = None
    if args.live:
        page = LivePage("floorbot clean", port=args.live_port)
        try:
            page.start()
        except OSError as exc:
            raise FloorbotError(
                f"--live-port {args.live_port}: cannot serve the page ({exc.strerror})"
            ) from exc
        monitors.append(SessionPanels(page, control))
        console.print(f"live page: {page.url}", highlight=False, soft_wrap=True)
    try:
        yield monitors
    finally:
        key.close()
        if page is not None:
            page.close()


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """SIGTERM ends the session as Ctrl-C does: robot stopped, record closed."""

    def interrupt(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    try:
        previous = signal.signal(signal.SIGTERM, interrupt)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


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


def default_file(relative: Path) -> Path | None:
    """``relative`` (e.g. ``calibration/robot.yaml``) in the folder the command runs in,
    else in the project's checkout (``PROJECT_DIR``), else None."""
    for candidate in (relative, PROJECT_DIR / relative):
        if candidate.is_file():
            return candidate.resolve()
    return None


def resolve_profiles(args: argparse.Namespace) -> None:
    """Fill in the default robot and camera profiles (``default_file``) where none was
    given, so session.json names the files used (a resumed session reads the same)."""
    if args.profile is None:
        args.profile = default_file(DEFAULT_PROFILE)
    if args.calibration is None:
        args.calibration = default_file(DEFAULT_CALIBRATION)


def load_profile(path: Path | None) -> RobotProfile:
    """The robot profile asked for, calibration/robot.yaml (``default_file``), or the
    seed's robot."""
    path = path if path is not None else default_file(DEFAULT_PROFILE)
    if path is None:
        return RobotProfile()
    if not path.is_file():
        raise FloorbotError(f"robot profile {path}: no such file")
    return RobotProfile.from_file(path)


def load_calibration(path: Path | None) -> CameraProfile | None:
    """The camera profile asked for, calibration/camera.yaml (``default_file``), or None
    (the default camera)."""
    path = path if path is not None else default_file(DEFAULT_CALIBRATION)
    if path is None:
        return None
    if not path.is_file():
        raise FloorbotError(f"camera calibration profile {path}: no such file")
    return CameraProfile.from_file(path)
