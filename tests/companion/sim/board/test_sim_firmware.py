"""The firmware core built for the host (floorbot.sim.board._firmware) behind the companion's
own link: the same C++ as on the Uno, so these are protocol-agreement tests between the
two real implementations, run in virtual time."""

from __future__ import annotations

import numpy as np
import pytest

from floorbot.link.codes import ConfigKey, ErrorCode, EventCode, MsgType
from floorbot.link.framing import FrameDecoder, Packet, encode_frame
from floorbot.link.protocol import (
    Ack,
    ConfigGet,
    ConfigReset,
    ConfigSet,
    ConfigValue,
    Event,
    Hello,
    Message,
    Nak,
)
from floorbot.link.robot import Robot
from floorbot.sim.board.firmware import HostFirmware
from floorbot.sim.board.serial_link import LinkFaults, SimSerialLink


class LinkClock:
    """A virtual clock whose sleep moves the cable and the firmware (a minimal simulator)."""

    def __init__(self, link: SimSerialLink) -> None:
        self.link = link

    def now(self) -> float:
        return self.link.now_us / 1e6

    def sleep(self, seconds: float) -> None:
        self.link.advance(self.link.now_us + max(1, round(seconds * 1e6)))


def _exchange(fw: HostFirmware, message: Message, seq: int) -> list[Message]:
    """One command to the firmware, 5 ms of its time, its decoded replies."""
    fw.receive(encode_frame(seq, message))
    fw.run_until(fw.now_ms + 5)
    return [p.message() for p in FrameDecoder().feed(fw.transmitted()) if isinstance(p, Packet)]


def _fresh() -> HostFirmware:
    """A booted firmware whose BOOT event has been read."""
    fw = HostFirmware()
    fw.run_until(1)
    fw.transmitted()
    return fw


@pytest.fixture
def linked() -> tuple[SimSerialLink, Robot]:
    link = SimSerialLink(HostFirmware(), LinkFaults(boot_delay_s=0.0), np.random.default_rng(1))
    robot = Robot(link.open_port, LinkClock(link))
    robot.connect()
    return link, robot


def test_boot_state_and_event() -> None:
    fw = HostFirmware()
    fw.run_until(2)
    out = fw.outputs()
    assert out.motors == (0, 0, 0, 0)
    assert out.servo_deg == 115
    [boot] = [p.message() for p in FrameDecoder().feed(fw.transmitted()) if isinstance(p, Packet)]
    assert boot == Event(EventCode.BOOT, 0, 0)


def test_every_key_has_the_companions_default_and_range() -> None:
    fw = _fresh()
    seq = 1
    for key in ConfigKey:
        [held] = _exchange(fw, ConfigGet(key), seq)
        assert held == ConfigValue(key, key.default), key.name
        seq += 1
    servo_keys = {
        ConfigKey.SERVO_MIN_DEG,
        ConfigKey.SERVO_MAX_DEG,
        ConfigKey.PAN_CENTRE_DEG,
        ConfigKey.PAN_LEFT_DEG,
        ConfigKey.PAN_RIGHT_DEG,
    }
    for key in ConfigKey:
        if key in servo_keys:  # bounded by each other, checked below
            continue
        for value, ok in (
            (key.minimum, True),
            (key.maximum, True),
            (key.minimum - 1, False),
            (key.maximum + 1, False),
        ):
            [reply] = _exchange(fw, ConfigSet(key, value), seq)
            seq = seq % 255 + 1
            want: Message = (
                Ack(MsgType.CONFIG_SET, 0)
                if ok
                else Nak(MsgType.CONFIG_SET, ErrorCode.OUT_OF_RANGE, 1)
            )
            assert reply == want, (key.name, value)
        _exchange(fw, ConfigReset(), seq)
        seq = seq % 255 + 1
    [reply] = _exchange(fw, ConfigSet(ConfigKey.SERVO_MIN_DEG, 51), seq)
    assert reply == Nak(MsgType.CONFIG_SET, ErrorCode.OUT_OF_RANGE, 1)  # right preset is 50


def test_receive_buffer_holds_64_bytes_like_the_unos() -> None:
    fw = HostFirmware()
    assert fw.receive(bytes(100)) == 64
    assert fw.rx_overruns == 36


def test_robot_drives_the_host_firmware(linked: tuple[SimSerialLink, Robot]) -> None:
    link, robot = linked
    robot.drive(0.4, -0.4)
    robot.wait(0.5)
    # seed wiring: right side (M1, M2) at -102, left side (M3, M4) at +102
    assert link.firmware.outputs().motors == (-102, -102, 102, 102)
    robot.stop()
    assert link.firmware.outputs().motors == (0, 0, 0, 0)


def test_silence_trips_the_firmware_watchdog(linked: tuple[SimSerialLink, Robot]) -> None:
    link, robot = linked
    robot.drive(0.5, 0.5)
    robot.wait(0.5)
    assert link.firmware.outputs().motors == (128, 128, 128, 128)
    robot.ping()  # the last frame: its ACK is back ~1.5 ms after the firmware read it
    quiet_from_us = link.now_us
    link.advance(quiet_from_us + 245_000)  # the companion says nothing for 245 ms...
    assert link.firmware.outputs().motors == (128, 128, 128, 128)
    link.advance(quiet_from_us + 250_000)  # ...and the firmware stops the robot at 250 ms
    assert link.firmware.outputs().motors == (0, 0, 0, 0)
    robot.wait(0.05)
    assert robot.event_counts[EventCode.LINK_LOST] == 1


def test_a_reboot_mid_session_is_resynchronised(linked: tuple[SimSerialLink, Robot]) -> None:
    link, robot = linked
    robot.configure(robot.firmware_settings)  # the session's configuration
    link.firmware.reset()
    link.firmware.run_until(link.firmware.now_ms + 1)
    link.firmware.transmitted()  # the BOOT event is lost on the line
    robot.drive(0.2, 0.2)  # NAK NO_SESSION -> handshake, configure, drive again
    robot.wait(0.5)
    assert link.firmware.outputs().motors == (51, 51, 51, 51)
    assert robot.counters.firmware_resets == 1


def test_hello_is_answered_by_the_real_core() -> None:
    fw = _fresh()
    [info] = _exchange(fw, Hello(1), 9)
    assert info.TYPE is MsgType.HELLO_INFO
