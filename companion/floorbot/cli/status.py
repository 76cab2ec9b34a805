"""``floorbot status``: handshake with the robot and show what its firmware reports.

The core, :func:`show_status` and :func:`watch_telemetry`, takes a connected
:class:`~floorbot.link.robot.Robot` and a rich Console, so it runs the same against the
Uno on a serial port and against the simulator in a test.
"""

from __future__ import annotations

import argparse
import contextlib
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from floorbot.clock import WallClock
from floorbot.errors import FloorbotError, LinkError
from floorbot.link.codes import Capability, ResetCause
from floorbot.link.firmware_settings import FirmwareSettings
from floorbot.link.robot import Robot
from floorbot.link.status import Status, TelemetrySample
from floorbot.link.transport import SerialTransport
from floorbot.robot_profile import PORT_NAMES, RobotProfile

DEFAULT_WATCH_PERIOD_S = 0.25  # [s] telemetry period of --watch


def register(subparsers: Any) -> None:
    """Add the ``status`` subcommand."""
    parser = subparsers.add_parser(
        "status",
        help="handshake with the robot and show its firmware, status and error counters",
        description="Connect to the robot's Uno (the HELLO handshake), then show the protocol "
        "and firmware versions, capabilities, reset cause and one status block: side "
        "targets, port outputs, servo, flags, link age and every error counter. With "
        "--watch, stream telemetry for a while. Connecting stops the motors.",
    )
    parser.add_argument("--port", required=True, help="the Uno's serial port (/dev/ttyACM0, COM3)")
    parser.add_argument(
        "--watch",
        type=float,
        metavar="S",
        help="then stream telemetry for S seconds, one line per report (Ctrl-C ends it early)",
    )
    parser.add_argument(
        "--period",
        type=float,
        default=DEFAULT_WATCH_PERIOD_S,
        metavar="S",
        help=f"telemetry period with --watch, 0.02..5 s (default {DEFAULT_WATCH_PERIOD_S})",
    )
    parser.add_argument(
        "--profile",
        type=Path,
        metavar="FILE",
        help="send this robot profile's firmware settings (motor map, trims, servo presets) "
        "instead of the firmware's defaults",
    )
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Connect, print the status (and telemetry with --watch); 0 on success."""
    if args.watch is not None and args.watch <= 0:
        raise FloorbotError(f"--watch must be a positive number of seconds, got {args.watch}")
    firmware = None
    if args.profile is not None:
        if not args.profile.is_file():
            raise FloorbotError(f"robot profile {args.profile}: no such file")
        firmware = RobotProfile.from_file(args.profile).firmware_settings()
    console = Console()
    with open_robot(args.port, firmware) as robot:
        robot.connect()
        show_status(robot, console, title=f"floorbot on {args.port}")
        if args.watch is not None:
            watch_telemetry(robot, console, args.watch, args.period)
    return 0


def open_robot(port: str, firmware: FirmwareSettings | None = None) -> Robot:
    """A Robot (not yet connected) on serial port ``port``, timed by the wall clock."""
    return Robot(lambda: SerialTransport(port), WallClock(), firmware=firmware)


def flag_names(value: int, flags: type[Capability] | type[ResetCause]) -> str:
    """The names of the set bits ("MOTOR_TEST, SIMULATED"), unknown bits in hex, or "none"."""
    names = [member.name or "" for member in flags if member.value & value]
    unknown = value & ~sum(member.value for member in flags)
    if unknown:
        names.append(f"unknown bits 0x{unknown:02x}")
    return ", ".join(names) or "none"


def _duty(duty: float) -> str:
    return f"{100 * duty:+.0f} %"


def _flags(status: Status, *, telemetry: bool = True) -> str:
    """The set status flags by name (servo settling aside); ``telemetry``: list "telemetry on"."""
    on = [
        name
        for name, value in (
            ("e-stop latched", status.estop_latched),
            ("link ok", status.link_ok),
            ("stopped by link watchdog", status.watchdog_stopped),
            ("motor test active", status.motor_test_active),
            ("telemetry on", telemetry and status.telemetry_on),
        )
        if value
    ]
    return ", ".join(on) or "none"


def show_status(robot: Robot, console: Console, title: str = "floorbot") -> Status:
    """Print the session's HELLO_INFO and a fresh status block as one table.

    Duties are shown in % of full PWM (+ = forward for targets, AFMotor FORWARD for
    ports), times in ms or s as labelled.

    Raises:
        LinkError: the robot is not connected or does not answer STATUS.
    """
    status = robot.status()
    hello = robot.hello
    if hello is None:  # the session ended between connect() and here
        raise LinkError("status: the robot disconnected before its HELLO_INFO was read")
    table = Table(title=title, show_header=False)
    table.add_column("field", style="bold")
    table.add_column("value")
    table.add_row("protocol version", str(hello.protocol_version))
    table.add_row("firmware version", hello.firmware_version)
    table.add_row("capabilities", flag_names(hello.capabilities, Capability))
    table.add_row("reset cause", flag_names(hello.reset_cause, ResetCause))
    table.add_section()
    table.add_row("uptime", f"{status.uptime_s:.3f} s")
    table.add_row(
        "side targets",
        f"left {_duty(status.target_left_duty)}, "
        f"right {_duty(status.target_right_duty)} (before trim)",
    )
    table.add_row(
        "port outputs",
        "  ".join(f"{n} {_duty(d)}" for n, d in zip(PORT_NAMES, status.port_duty, strict=True)),
    )
    settled = "settled" if status.pan_settled else "moving"
    table.add_row("servo", f"{status.servo_deg}° ({settled}, pan {status.pan_rad:+.2f} rad)")
    table.add_row("flags", _flags(status))
    table.add_row("link age", f"{1000 * status.link_age_s:.0f} ms since the last valid frame")
    table.add_section()
    table.add_row("frames ok", str(status.frames_ok))
    table.add_row("CRC errors", str(status.crc_errors))
    table.add_row("framing errors", str(status.framing_errors))
    table.add_row("command errors (NAKs)", str(status.command_errors))
    table.add_row("link watchdog trips", str(status.watchdog_trips))
    table.add_row("rx bytes", str(status.rx_bytes))
    if status.ticks_left is not None or status.ticks_right is not None:
        table.add_row("encoder ticks", f"left {status.ticks_left}, right {status.ticks_right}")
    seen = robot.counters
    table.add_row(
        "companion side",
        f"retries {seen.retries}, timeouts {seen.timeouts}, "
        f"CRC errors {seen.crc_errors}, framing errors {seen.framing_errors}",
    )
    console.print(table)
    return status


def telemetry_line(sample: TelemetrySample) -> str:
    """One telemetry report as a line: firmware uptime [s], ports [% PWM], servo [deg],
    link age [ms], the firmware's error counters, and the flags that matter while watching."""
    s = sample.status
    ports = " ".join(f"{n} {100 * d:+4.0f}%" for n, d in zip(PORT_NAMES, s.port_duty, strict=True))
    flags = _flags(s, telemetry=False)
    return (
        f"{s.uptime_s:8.2f} s  {ports}  servo {s.servo_deg:3d}°  link {1000 * s.link_age_s:3.0f} ms"
        f"  errors crc {s.crc_errors} framing {s.framing_errors} cmd {s.command_errors}"
        f" wd {s.watchdog_trips}  {flags}"
    )


def watch_telemetry(robot: Robot, console: Console, seconds: float, period_s: float) -> int:
    """Stream telemetry for ``seconds`` [s] at ``period_s`` [s]; returns the reports shown.

    Each report is printed as it is read, one line each (:func:`telemetry_line`). Ctrl-C
    ends the watch early (not an error); telemetry is switched off again afterwards.

    Raises:
        FloorbotError: ``period_s`` outside 0.02..5 s.
    """
    try:
        robot.telemetry(period_s)
    except ValueError as exc:
        raise FloorbotError(f"--period: {exc}") from exc
    robot.telemetry_queue.clear()
    missed_before = robot.counters.unsolicited_missed
    shown = 0
    console.print(f"telemetry every {period_s:g} s for {seconds:g} s (firmware uptime first):")
    try:
        remaining_s = seconds
        while remaining_s > 0:
            step_s = min(period_s, remaining_s)
            robot.wait(step_s)
            remaining_s -= step_s
            while robot.telemetry_queue:
                line = telemetry_line(robot.telemetry_queue.popleft())
                console.print(line, highlight=False, markup=False)
                shown += 1
    except KeyboardInterrupt:
        console.print("stopped early (Ctrl-C)")
    finally:
        with contextlib.suppress(LinkError):  # never hide why the loop ended
            robot.telemetry(0)
    missed = robot.counters.unsolicited_missed - missed_before
    console.print(f"{shown} reports shown, {missed} missed")
    return shown
