"""``floorbot motor-test``: find out which wheel each motor port turns, and which way.

With the wheels off the ground, each shield port M1..M4 is spun in turn with a positive
duty (MOTOR_TEST: no mapping, no trim) and the user says which wheel turned and which way
it rolled. The answers give the motor map (:mod:`floorbot.calibration.motor_test`), which
is written into the robot profile. The dialogue, :func:`run_motor_test` and
:func:`motor_test_session`, takes a connected Robot and an ``ask`` callable, so a test
runs it against the simulator with answers read from the simulated wheels.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.prompt import Prompt
from rich.table import Table

from floorbot.calibration.motor_test import (
    AGAIN,
    NOTHING_SEEN,
    READY,
    READY_QUESTION,
    Ask,
    MotorTestError,
    PortObservation,
    Question,
    claimed_by,
    derive_motor_map,
    parse_roll,
    parse_wheel,
    roll_question,
    wheel_question,
)
from floorbot.cli.status import open_robot
from floorbot.errors import FloorbotError, LinkError
from floorbot.link.channel import REFLASH_HINT
from floorbot.link.codes import MOTOR_PORTS, Capability
from floorbot.link.robot import Robot
from floorbot.robot_profile import PORT_NAMES, MotorMap, RobotProfile

DEFAULT_PROFILE = Path("calibration") / "robot.yaml"
DEFAULT_DUTY = 0.4  # fraction of full PWM: slow, but above a TT motor's deadband
DEFAULT_SPIN_S = 1.5  # [s] per port
MAX_SPIN_S = 10.0  # [s] a longer spin is a typo, not a test
MAX_TRIES = 5  # answers per question (or spins per port) before the test gives up


def register(subparsers: Any) -> None:
    """Add the ``motor-test`` subcommand."""
    parser = subparsers.add_parser(
        "motor-test",
        help="spin each motor port in turn and record which wheel it drives",
        description="With the wheels off the ground, spin the motor shield's ports M1..M4 "
        "one at a time and answer which wheel turned and which way it rolled. The measured "
        "motor map (each port's side, inverted or unused) is written into the robot "
        "profile, keeping its other settings; the file is created if it does not exist. "
        "The motors stop after each spin, on Ctrl-C and on any error.",
    )
    parser.add_argument("--port", required=True, help="the Uno's serial port (/dev/ttyACM0, COM3)")
    parser.add_argument(
        "--profile",
        type=Path,
        default=DEFAULT_PROFILE,
        metavar="FILE",
        help=f"robot profile to update (default {DEFAULT_PROFILE})",
    )
    parser.add_argument(
        "--duty",
        type=float,
        default=DEFAULT_DUTY,
        metavar="D",
        help=f"drive of each spin, a fraction of full PWM in (0, 1] (default {DEFAULT_DUTY})",
    )
    parser.add_argument(
        "--seconds",
        type=float,
        default=DEFAULT_SPIN_S,
        metavar="S",
        help=f"how long each port spins, up to {MAX_SPIN_S:g} s (default {DEFAULT_SPIN_S})",
    )
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Load the profile, connect, run the test, write the profile; 0 on success."""
    check_spin(args.duty, args.seconds)
    profile = load_profile(args.profile)
    console = Console()
    with open_robot(args.port, profile.firmware_settings()) as robot:
        hello = robot.connect()
        console.print(
            f"connected to firmware {hello.firmware_version} on {args.port}", soft_wrap=True
        )
        motor_test_session(
            robot,
            profile,
            args.profile,
            prompt_ask(console),
            console,
            duty=args.duty,
            seconds=args.seconds,
        )
    return 0


def check_spin(duty: float, seconds: float) -> None:
    """Raise FloorbotError unless 0 < ``duty`` ≤ 1 and 0 < ``seconds`` [s] ≤ MAX_SPIN_S."""
    if not 0.0 < duty <= 1.0:
        raise FloorbotError(f"--duty must be in (0, 1] (a fraction of full PWM), got {duty}")
    if not 0.0 < seconds <= MAX_SPIN_S:
        raise FloorbotError(f"--seconds must be in (0, {MAX_SPIN_S:g}] s, got {seconds}")


def load_profile(path: Path) -> RobotProfile:
    """The profile at ``path``, or the seed robot's when the file does not exist yet.

    Raises:
        FileFormatError: the file exists but is not a valid robot profile (checked before
            any motor turns, so a bad file never costs a test run).
    """
    return RobotProfile.from_file(path) if path.exists() else RobotProfile()


def prompt_ask(console: Console) -> Ask:
    """An ``ask`` that prompts on the terminal (rich Prompt: choices shown and enforced)."""

    def ask(question: Question) -> str:
        try:
            return Prompt.ask(question.text, choices=list(question.choices), console=console)
        except EOFError:
            raise MotorTestError(
                "motor test: standard input closed while waiting for an answer; expected a "
                "person at the terminal (run `floorbot motor-test` interactively)"
            ) from None

    return ask


def motor_test_session(
    robot: Robot,
    profile: RobotProfile,
    profile_path: Path,
    ask: Ask,
    console: Console,
    *,
    duty: float = DEFAULT_DUTY,
    seconds: float = DEFAULT_SPIN_S,
) -> RobotProfile:
    """Run the test on a connected robot, show the map, and write it into the profile.

    Args:
        robot: connected; its motors are stopped when this returns or raises.
        profile: the profile as it is now (its motor map is shown as "before").
        profile_path: where the updated profile is written (atomically; parent folders
            are created).
        ask: answers the questions (:func:`prompt_ask` on a terminal).
        console: where the instructions and tables go.
        duty: drive of each spin, fraction of full PWM in (0, 1].
        seconds: [s] length of each spin.

    Returns:
        The profile as written: ``profile`` with the measured motor map.

    Raises:
        MotorTestError: the answers do not give a drivable map (nothing is written).
        LinkError: the robot stopped answering.
    """
    observations = run_motor_test(robot, ask, console, duty=duty, seconds=seconds)
    new_map = derive_motor_map(observations)
    console.print(map_table(profile.motor_map, new_map, observations))
    updated = dataclasses.replace(profile, motor_map=new_map)
    created = not profile_path.exists()
    write_profile(updated, profile_path)
    if created:
        console.print(f"created {profile_path} with the motor map", soft_wrap=True)
    else:
        console.print(f"wrote the motor map into {profile_path}", soft_wrap=True)
    return updated


def run_motor_test(
    robot: Robot,
    ask: Ask,
    console: Console,
    *,
    duty: float = DEFAULT_DUTY,
    seconds: float = DEFAULT_SPIN_S,
) -> tuple[PortObservation, ...]:
    """Spin each port M1..M4 for ``seconds`` [s] at ``duty`` and ask what moved.

    A wheel already given for an earlier port is refused and the port spun again. The
    motors are stopped after each spin and, whatever happens (Ctrl-C included), on the way
    out.

    Raises:
        MotorTestError: the firmware lacks MOTOR_TEST, the user is not ready, or no usable
            answer came after MAX_TRIES tries.
    """
    check_spin(duty, seconds)
    hello = robot.hello
    if hello is None:
        raise LinkError("motor test: not connected to the firmware (Robot.connect() first)")
    if not hello.capabilities & Capability.MOTOR_TEST:
        raise MotorTestError(
            f"motor test: firmware {hello.firmware_version} lacks the MOTOR_TEST capability; "
            f"expected a floorbot firmware that has it: {REFLASH_HINT}"
        )
    console.print(
        f"[bold yellow]Lift the robot so that no wheel touches the ground.[/] Each port "
        f"M1..M{MOTOR_PORTS} will spin for {seconds:g} s at {100 * duty:.0f} % PWM; then say "
        "which wheel turned and which way it rolled (forward = the way the robot would "
        f"move). Answer '{AGAIN}' to see a port spin again; Ctrl-C stops everything."
    )
    if choose(ask, console, READY_QUESTION) != READY:
        raise MotorTestError("motor test cancelled: no motor was spun, no file was changed")
    observations: list[PortObservation] = []
    try:
        for port in range(MOTOR_PORTS):
            observations.append(
                observe_port(robot, ask, console, port, observations, duty, seconds)
            )
    finally:
        stop_quietly(robot, console)
    return tuple(observations)


def observe_port(
    robot: Robot,
    ask: Ask,
    console: Console,
    port: int,
    earlier: list[PortObservation],
    duty: float,
    seconds: float,
) -> PortObservation:
    """Spin ``port`` (0..3) and ask until the answer names a wheel no earlier port turned."""
    name = PORT_NAMES[port]
    for _ in range(MAX_TRIES):
        console.print(f"spinning {name}…")
        robot.motor_test(port, duty)
        robot.wait(seconds)  # services the link: heartbeats keep the watchdog fed
        robot.stop()
        answer = choose(ask, console, wheel_question(port))
        if answer == AGAIN:
            continue
        wheel = parse_wheel(answer)
        if wheel is None:
            return NOTHING_SEEN
        seen = PortObservation(wheel, parse_roll(choose(ask, console, roll_question(port, wheel))))
        first = claimed_by(earlier, wheel)
        if first is None:
            return seen
        console.print(
            f"[yellow]The {wheel.value} wheel was already given for {PORT_NAMES[first]}.[/] "
            f"Watch {name} again (if the answer for {PORT_NAMES[first]} was wrong, press Ctrl-C "
            "and run the test again)."
        )
    raise MotorTestError(
        f"motor test: no usable answer for {name} after {MAX_TRIES} spins; expected a wheel "
        "that no other port turned, or 'none'"
    )


def choose(ask: Ask, console: Console, question: Question) -> str:
    """Ask ``question`` until the answer is one of its choices (normalised to lower case)."""
    for _ in range(MAX_TRIES):
        answer = ask(question).strip().lower()
        if answer in question.choices:
            return answer
        console.print(f"please answer one of: {', '.join(question.choices)}", markup=False)
    raise MotorTestError(
        f"motor test: no valid answer to {question.text!r} after {MAX_TRIES} tries; expected "
        f"one of {', '.join(question.choices)}"
    )


def stop_quietly(robot: Robot, console: Console) -> None:
    """STOP, telling the user (not raising) when it cannot be sent."""
    try:
        robot.stop()
    except LinkError as exc:
        watchdog_s = robot.firmware_settings.watchdog_s
        console.print(
            f"[bold red]could not send STOP ({exc});[/] the firmware's link watchdog stops "
            f"the motors {watchdog_s:g} s after the link went quiet",
            highlight=False,
        )


def map_table(
    before: MotorMap, after: MotorMap, observations: tuple[PortObservation, ...]
) -> Table:
    """The motor map before and after, with what was seen for each port."""
    table = Table(title="motor map")
    table.add_column("port")
    table.add_column("seen (positive duty)")
    table.add_column("before")
    table.add_column("now")
    for name, old, new, seen in zip(PORT_NAMES, before, after, observations, strict=True):
        now = new.label if new is old else f"[bold]{new.label}[/] (changed)"
        table.add_row(name, seen.describe(), old.label, now)
    return table


def write_profile(profile: RobotProfile, path: Path) -> None:
    """Write ``profile`` to ``path`` atomically, creating its folder; FloorbotError on failure."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        profile.to_file(path)
    except OSError as exc:
        raise FloorbotError(
            f"robot profile {path}: cannot write it ({exc.strerror or exc}); expected a "
            "writable file (or pass --profile FILE)"
        ) from exc
