"""``floorbot status``: its core against the simulated robot, and the command line."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path

import pytest
from rich.console import Console

from floorbot.cli import status as status_cli
from floorbot.cli.main import main
from floorbot.cli.status import flag_names, show_status, telemetry_line, watch_telemetry
from floorbot.errors import FloorbotError
from floorbot.link.codes import Capability, PortMapping, ResetCause
from floorbot.link.firmware_settings import FirmwareSettings
from floorbot.link.framing import FrameDecoder, Packet, encode_frame
from floorbot.link.protocol import HelloInfo
from floorbot.link.robot import Robot
from floorbot.link.status import Status, TelemetrySample
from floorbot.robot_profile import RobotProfile
from floorbot.sim.simulator import Simulator

MakeSimRobot = Callable[..., tuple[Simulator, Robot]]


def test_status_shows_versions_capabilities_and_the_status_block(
    make_sim_robot: MakeSimRobot, console: Console
) -> None:
    sim, robot = make_sim_robot()
    robot.connect()
    status = show_status(robot, console, title="floorbot on sim")
    text = console.export_text()
    assert "floorbot on sim" in text
    assert "protocol version" in text
    assert "firmware version" in text and "0.1.0" in text
    assert "SIMULATED, MOTOR_TEST" in text  # the host build's capabilities, by name
    assert "reset cause" in text
    for row in (
        "side targets",
        "port outputs",
        "servo",
        "flags",
        "link age",
        "frames ok",
        "CRC errors",
        "framing errors",
        "command errors (NAKs)",
        "link watchdog trips",
        "rx bytes",
    ):
        assert row in text, row
    assert "115° (settled" in text  # the centre preset after boot
    assert "link ok" in text
    assert "encoder ticks" not in text  # the host build has no ENCODERS capability
    assert status.frames_ok > 0 and f"{status.rx_bytes}" in text
    assert sim.firmware.outputs().motors == (0, 0, 0, 0)


def test_status_shows_what_the_ports_are_driven_with(
    make_sim_robot: MakeSimRobot, console: Console
) -> None:
    _, robot = make_sim_robot()
    robot.connect()
    robot.drive(0.5, 0.5)
    robot.wait(1.0)  # the ramp (600 units/s) reaches 128 in 0.21 s
    show_status(robot, console)
    text = console.export_text()
    assert "left +50 %, right +50 %" in text
    assert "M1 +50 %  M2 +50 %  M3 +50 %  M4 +50 %" in text


def test_status_shows_encoder_ticks_when_the_block_has_them(
    make_sim_robot: MakeSimRobot, console: Console, monkeypatch: pytest.MonkeyPatch
) -> None:
    _, robot = make_sim_robot()
    robot.connect()
    real = robot.status()
    with_ticks = dataclasses.replace(real, ticks_left=120, ticks_right=-7)
    monkeypatch.setattr(robot, "status", lambda: with_ticks)
    show_status(robot, console)
    assert "left 120, right -7" in console.export_text()


def test_flag_names_spell_every_bit_and_unknown_ones() -> None:
    assert flag_names(0, ResetCause) == "none"
    assert flag_names(0x05, ResetCause) == "POWER_ON, BROWN_OUT"
    assert flag_names(0x0A, Capability) == "SIMULATED, MOTOR_TEST"
    assert flag_names(0x31, Capability) == "ENCODERS, GOODBYE, unknown bits 0x20"


def test_watch_streams_telemetry_lines_then_switches_it_off(
    make_sim_robot: MakeSimRobot, console: Console
) -> None:
    _, robot = make_sim_robot()
    robot.connect()
    shown = watch_telemetry(robot, console, seconds=1.0, period_s=0.1)
    text = console.export_text()
    assert 8 <= shown <= 10  # every 100 ms for 1 s, the first one 100 ms after switching on
    lines = [line for line in text.splitlines() if "servo 115°" in line]
    assert len(lines) == shown
    assert "errors crc 0 framing 0 cmd 0 wd 0" in lines[0]
    assert f"{shown} reports shown, 0 missed" in text
    assert not robot.status().telemetry_on


def test_ctrl_c_ends_the_watch_early_and_switches_telemetry_off(
    make_sim_robot: MakeSimRobot, console: Console
) -> None:
    sim, robot = make_sim_robot()
    robot.connect()
    pressed: list[float] = []

    def press_ctrl_c(sim: Simulator) -> None:
        if not pressed and sim.now_s > 1.5:
            pressed.append(sim.now_s)
            raise KeyboardInterrupt

    sim.every(0.05, press_ctrl_c)
    shown = watch_telemetry(robot, console, seconds=30.0, period_s=0.1)
    assert pressed and sim.now_s < 2.0
    assert 5 <= shown <= 10
    assert "stopped early (Ctrl-C)" in console.export_text()
    assert not robot.status().telemetry_on


def test_telemetry_line_reads_in_percent_and_ms() -> None:
    status = Status(
        uptime_s=12.5,
        target_left_duty=0.5,
        target_right_duty=0.5,
        port_duty=(0.5, -0.25, 0.0, 1.0),
        servo_deg=170,
        pan_rad=0.96,
        pan_settled=False,
        estop_latched=True,
        link_ok=True,
        watchdog_stopped=False,
        motor_test_active=False,
        telemetry_on=True,
        link_age_s=0.012,
        frames_ok=9,
        crc_errors=1,
        framing_errors=2,
        command_errors=3,
        watchdog_trips=4,
        rx_bytes=100,
        ticks_left=None,
        ticks_right=None,
    )
    line = telemetry_line(TelemetrySample(1.0, 7, status))
    assert line == (
        "   12.50 s  M1  +50% M2  -25% M3   +0% M4 +100%  servo 170°  link  12 ms"
        "  errors crc 1 framing 2 cmd 3 wd 4  e-stop latched, link ok"
    )


def test_watch_refuses_a_period_the_firmware_cannot_do(
    make_sim_robot: MakeSimRobot, console: Console
) -> None:
    _, robot = make_sim_robot()
    robot.connect()
    with pytest.raises(FloorbotError, match="--period: telemetry period must be 0"):
        watch_telemetry(robot, console, seconds=1.0, period_s=0.001)


# --- the command line -------------------------------------------------------------------


def test_a_missing_port_is_one_clear_error_without_traceback(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code = main(["status", "--port", "/dev/does-not-exist"])
    out, err = capsys.readouterr()
    assert code == 3  # LinkError
    assert "floorbot: error: cannot open /dev/does-not-exist" in err
    assert "is the Uno plugged in?" in err
    assert "Traceback" not in out + err


def _use_simulator(
    monkeypatch: pytest.MonkeyPatch, make_sim_robot: MakeSimRobot
) -> list[FirmwareSettings | None]:
    """Make ``floorbot status --port X`` open the simulated robot; records the settings."""
    sent: list[FirmwareSettings | None] = []

    def open_robot(port: str, firmware: FirmwareSettings | None = None) -> Robot:
        sent.append(firmware)
        return make_sim_robot(firmware=firmware)[1]

    monkeypatch.setattr(status_cli, "open_robot", open_robot)
    return sent


def test_the_command_prints_the_table_and_watches(
    monkeypatch: pytest.MonkeyPatch,
    make_sim_robot: MakeSimRobot,
    capsys: pytest.CaptureFixture[str],
) -> None:
    sent = _use_simulator(monkeypatch, make_sim_robot)
    code = main(["status", "--port", "sim0", "--watch", "0.5", "--period", "0.1"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert sent == [None]  # no --profile: the firmware keeps its defaults
    assert "floorbot on sim0" in out and "0.1.0" in out
    assert "reports shown, 0 missed" in out


def test_the_command_sends_the_profiles_settings(
    monkeypatch: pytest.MonkeyPatch,
    make_sim_robot: MakeSimRobot,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    profile = RobotProfile(
        motor_map=(
            PortMapping.LEFT,
            PortMapping.LEFT_INVERTED,
            PortMapping.RIGHT,
            PortMapping.UNUSED,
        ),
        trim_left_pct=90,
    )
    path = tmp_path / "robot.yaml"
    profile.to_file(path)
    sent = _use_simulator(monkeypatch, make_sim_robot)
    assert main(["status", "--port", "sim0", "--profile", str(path)]) == 0
    assert sent == [profile.firmware_settings()]
    assert "floorbot on sim0" in capsys.readouterr().out


def test_the_command_refuses_a_missing_profile_and_a_bad_watch(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    missing = tmp_path / "nope.yaml"
    assert main(["status", "--port", "sim0", "--profile", str(missing)]) == 2
    assert f"robot profile {missing}: no such file" in capsys.readouterr().err
    assert main(["status", "--port", "sim0", "--watch", "0"]) == 2
    assert "--watch must be a positive number of seconds" in capsys.readouterr().err


class _OldFirmware:
    """A transport whose firmware answers every HELLO as protocol v2 would."""

    def __init__(self) -> None:
        self._out = b""

    def write(self, data: bytes) -> None:
        for packet in FrameDecoder().feed(data):
            if isinstance(packet, Packet):
                self._out += encode_frame(packet.seq, HelloInfo(2, 0, 9, 0, 0, 0, 48))

    def read_available(self) -> bytes:
        out, self._out = self._out, b""
        return out

    def close(self) -> None:
        pass


def test_a_firmware_of_another_protocol_says_to_reflash(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    clock_s = [0.0]

    class Clock:
        def now(self) -> float:
            return clock_s[0]

        def sleep(self, seconds: float) -> None:
            clock_s[0] += max(seconds, 0.0)

    def open_robot(port: str, firmware: FirmwareSettings | None = None) -> Robot:
        return Robot(_OldFirmware, Clock(), firmware=firmware)

    monkeypatch.setattr(status_cli, "open_robot", open_robot)
    code = main(["status", "--port", "sim0"])
    err = capsys.readouterr().err
    assert code == 3
    assert "firmware speaks protocol v2, this companion speaks v1" in err
    assert "reflash the Uno with `pio run -e uno -t upload`" in err
