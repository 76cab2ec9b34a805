"""Transports: the in-memory pair, and pyserial through its loop:// URL (no hardware)."""

from __future__ import annotations

from pathlib import Path

import pytest
import serial
from link_doubles import FakeClock

from floorbot.clock import WallClock
from floorbot.errors import LinkError
from floorbot.link.robot import Robot
from floorbot.link.transport import PortGone, SerialTransport, loopback_pair


def test_loopback_pair_moves_bytes_both_ways() -> None:
    a, b = loopback_pair()
    assert a.read_available() == b""
    a.write(b"\x01\x02")
    a.write(b"\x03")
    assert b.read_available() == b"\x01\x02\x03"
    assert b.read_available() == b""
    b.write(b"\x04")
    assert a.read_available() == b"\x04"


def test_closing_one_end_makes_both_ends_gone() -> None:
    a, b = loopback_pair()
    b.close()
    for end in (a, b):
        with pytest.raises(PortGone):
            end.write(b"\x00")
        with pytest.raises(PortGone):
            end.read_available()
    assert isinstance(PortGone("x"), LinkError)


def test_serial_transport_flushes_the_firmware_on_open() -> None:
    port = SerialTransport("loop://")
    assert port.read_available() == b"\x00"  # the lone delimiter sent on opening
    port.write(b"\x05\x02\x02\x2f\x5b\x00")
    assert port.read_available() == b"\x05\x02\x02\x2f\x5b\x00"
    assert port.read_available() == b""
    port.close()
    port.close()  # idempotent


def test_serial_transport_names_a_missing_port() -> None:
    with pytest.raises(PortGone) as excinfo:
        SerialTransport("/dev/ttyFLOORBOT_NOT_THERE")
    assert str(excinfo.value) == (
        "cannot open /dev/ttyFLOORBOT_NOT_THERE: no such device — is the Uno plugged in? "
        "(floorbot status --port ...)"
    )


def test_a_file_that_is_not_a_serial_port_is_named_as_such(tmp_path: Path) -> None:
    not_a_port = tmp_path / "notes.txt"
    not_a_port.write_text("hello\n", encoding="utf-8")
    for path in (not_a_port, tmp_path):
        with pytest.raises(PortGone) as excinfo:
            SerialTransport(str(path))
        message = str(excinfo.value)
        assert message.startswith(f"cannot open {path}: not a serial port")
        assert "/dev/ttyACM0" in message and "ioctl" not in message


def test_serial_errors_become_port_gone(monkeypatch: pytest.MonkeyPatch) -> None:
    port = SerialTransport("loop://")

    def fail(*_: object) -> bytes:
        raise serial.SerialException("device reports readiness to read but returned no data")

    monkeypatch.setattr(port._serial, "read", fail)
    monkeypatch.setattr(port._serial, "write", fail)
    with pytest.raises(PortGone, match="lost the serial port loop://: device reports"):
        port.read_available()
    with pytest.raises(PortGone, match="loop://"):
        port.write(b"\x00")


def test_robot_over_a_serial_loopback_hears_only_itself() -> None:
    # loop:// echoes the Robot's own commands back: every one is a "command from the
    # firmware", so nothing answers and the handshake fails with its clear message.
    clock = FakeClock()
    robot = Robot(lambda: SerialTransport("loop://"), clock)
    with pytest.raises(LinkError, match="no answer to HELLO"):
        robot.connect()
    assert robot.counters.malformed == 25


def test_wall_clock() -> None:
    clock = WallClock()
    t0 = clock.now()
    clock.sleep(0.0)
    clock.sleep(-1.0)
    assert clock.now() >= t0
