"""The Robot against a scripted firmware double, on fake time (no sleeps, deterministic).

Timelines: the fake clock starts at t = 100 s and moves only when the Robot sleeps on it.
"""

from __future__ import annotations

import itertools
import math

import pytest
from link_doubles import FakeClock, ScriptedFirmware, TransportSequence, idle_status_block

from floorbot.errors import FirmwareMismatchError, LinkError
from floorbot.link.channel import LinkSettings
from floorbot.link.codes import ConfigKey, ErrorCode, EventCode, MsgType, PortMapping
from floorbot.link.errors import CommandRejected
from floorbot.link.firmware_settings import FirmwareSettings
from floorbot.link.framing import Packet
from floorbot.link.protocol import (
    Ack,
    ConfigSet,
    ConfigValue,
    Drive,
    Event,
    Hello,
    Look,
    MotorTest,
    Nak,
    Pan,
    SetTelemetry,
    StatusBlock,
    TelemetryReport,
)
from floorbot.link.robot import Robot
from floorbot.link.transport import PortGone

REPLY_TIMEOUT_S = LinkSettings().reply_timeout_s


@pytest.fixture
def clock() -> FakeClock:
    return FakeClock()


@pytest.fixture
def firmware(clock: FakeClock) -> ScriptedFirmware:
    return ScriptedFirmware(clock)


@pytest.fixture
def robot(clock: FakeClock, firmware: ScriptedFirmware) -> Robot:
    robot = Robot(lambda: firmware, clock)
    robot.connect()
    firmware.received.clear()
    return robot


def _types(firmware: ScriptedFirmware) -> list[MsgType]:
    return [m.TYPE for m in firmware.commands()]


# --- handshake -------------------------------------------------------------------------


def test_connect_handshakes_configures_verifies_and_stops(
    clock: FakeClock, firmware: ScriptedFirmware
) -> None:
    robot = Robot(lambda: firmware, clock)
    assert not robot.connected
    info = robot.connect()
    assert info == firmware.hello_info and robot.hello == info
    assert robot.connected
    types = _types(firmware)
    assert types[0] == MsgType.HELLO
    assert firmware.commands(MsgType.HELLO) == [Hello(1)]
    assert types[1:18] == [MsgType.CONFIG_SET] * 17
    assert types[18:33] == [MsgType.CONFIG_GET] * 15
    assert types[33:] == [MsgType.STOP]
    assert [r.seq for r in firmware.received] == list(range(1, 35))  # 1, 2, ... never 0
    assert robot.counters.retries == 0


def test_connect_refuses_another_protocol_version(clock: FakeClock) -> None:
    firmware = ScriptedFirmware(clock, protocol_version=2)
    robot = Robot(lambda: firmware, clock)
    with pytest.raises(FirmwareMismatchError) as excinfo:
        robot.connect()
    assert str(excinfo.value) == (
        "firmware speaks protocol v2, this companion speaks v1: "
        "reflash the Uno with `pio run -e uno -t upload`"
    )
    assert not robot.connected and firmware.closed
    assert _types(firmware) == [MsgType.HELLO]  # nothing else was sent


def test_version_mismatch_is_found_even_if_hello_info_changed_layout(clock: FakeClock) -> None:
    firmware = ScriptedFirmware(clock)
    v3_body = bytes([3]) + bytes(11)  # a future, longer HELLO_INFO
    firmware.script(MsgType.HELLO, Packet(1, MsgType.HELLO_INFO, v3_body).to_wire())
    with pytest.raises(FirmwareMismatchError, match="firmware speaks protocol v3"):
        Robot(lambda: firmware, clock).connect()


def test_connect_without_an_answer_gives_up_after_the_handshake_window(clock: FakeClock) -> None:
    firmware = ScriptedFirmware(clock, drop_replies=10**6)
    robot = Robot(lambda: firmware, clock)
    start = clock.now()
    with pytest.raises(LinkError, match=r"no answer to HELLO within 2\.5 s: is the Uno running"):
        robot.connect()
    assert clock.now() - start == pytest.approx(2.5, abs=0.01)
    assert len(firmware.commands(MsgType.HELLO)) == 25  # every 100 ms
    assert len(set(firmware.writes[1:])) == 1  # the same HELLO packet, same seq, each time
    assert not robot.connected


def test_handshake_waits_out_the_bootloader(clock: FakeClock) -> None:
    # Opening the port resets the Uno: nothing is heard for 1.2 s, then BOOT, then answers.
    firmware = ScriptedFirmware(clock, deaf_until_s=clock.now() + 1.2)
    firmware.send(Event(EventCode.BOOT, 0x02), delay_s=1.2)
    robot = Robot(lambda: firmware, clock)
    robot.connect()
    assert robot.connected
    assert 1.2 <= clock.now() - 100.0 < 1.4
    assert robot.event_counts[EventCode.BOOT] == 1
    robot.wait(0.05)
    assert robot.counters.firmware_resets == 0  # that BOOT came before the handshake


# --- commands, retries, duplicates ------------------------------------------------------


def test_drive_converts_duty_to_output_units(robot: Robot, firmware: ScriptedFirmware) -> None:
    robot.drive(1.0, -0.5)
    robot.drive(0.5, -1.0)
    robot.drive(0.002, -0.001)  # 0.51 -> 1, -0.255 -> 0
    assert firmware.commands(MsgType.DRIVE) == [Drive(255, -128), Drive(128, -255), Drive(1, 0)]
    for bad in (1.01, -1.5, math.nan):
        with pytest.raises(ValueError, match="left_duty must be within"):
            robot.drive(bad, 0.0)
    assert len(firmware.commands(MsgType.DRIVE)) == 3


def test_a_dropped_reply_is_retried_with_the_same_packet(
    clock: FakeClock, robot: Robot, firmware: ScriptedFirmware
) -> None:
    firmware.drop_replies = 1
    start = clock.now()
    robot.drive(0.5, 0.5)
    sent = firmware.received
    assert [r.message for r in sent] == [Drive(128, 128)] * 2
    assert sent[0].seq == sent[1].seq
    assert sent[1].time_s - sent[0].time_s == pytest.approx(REPLY_TIMEOUT_S)
    assert len(firmware.executed(MsgType.DRIVE)) == 1  # the retransmission was a duplicate
    assert clock.now() - start == pytest.approx(REPLY_TIMEOUT_S, abs=0.003)
    counters = robot.counters
    assert (counters.retries, counters.duplicate_acks, counters.timeouts) == (1, 1, 0)


def test_a_late_reply_and_its_duplicate_ack(
    clock: FakeClock, robot: Robot, firmware: ScriptedFirmware
) -> None:
    # The ACK takes 45 ms: the Robot retransmits at 30 ms, takes the first ACK at 45 ms,
    # and ignores the duplicate ACK that arrives at 75 ms.
    firmware.latency_s = 0.045
    robot.drive(0.2, 0.2)
    assert len(firmware.commands(MsgType.DRIVE)) == 2
    assert robot.counters.duplicate_acks == 0
    firmware.latency_s = 0.0
    robot.wait(0.05)
    robot.stop()
    counters = robot.counters
    assert counters.stray_replies == 1 and counters.retries == 1 and counters.timeouts == 0


def test_frame_level_nak_retransmits_at_once(
    clock: FakeClock, robot: Robot, firmware: ScriptedFirmware
) -> None:
    firmware.script(MsgType.DRIVE, (0, Nak(0, ErrorCode.BAD_CRC, 0)))
    start = clock.now()
    robot.drive(0.1, 0.1)
    assert len(firmware.commands(MsgType.DRIVE)) == 2
    assert clock.now() - start < REPLY_TIMEOUT_S / 2
    assert robot.counters.frame_naks == 1 and robot.counters.retries == 1


def test_no_reply_raises_after_every_try(
    clock: FakeClock, robot: Robot, firmware: ScriptedFirmware
) -> None:
    firmware.drop_replies = 10**6
    start = clock.now()
    with pytest.raises(LinkError) as excinfo:
        robot.drive(0.3, 0.3)
    assert str(excinfo.value) == (
        "no reply from the firmware to DRIVE after 5 tries (150 ms): "
        "check the USB cable and that the firmware is running"
    )
    assert clock.now() - start == pytest.approx(0.150, abs=1e-6)
    drive_writes = firmware.writes[-5:]
    assert len(set(drive_writes)) == 1
    assert (robot.counters.retries, robot.counters.timeouts) == (4, 1)


def test_nak_raises_command_rejected_with_the_human_text(
    robot: Robot, firmware: ScriptedFirmware
) -> None:
    firmware.script(MsgType.DRIVE, Nak(MsgType.DRIVE, ErrorCode.ESTOP_ACTIVE, 0))
    with pytest.raises(CommandRejected) as excinfo:
        robot.drive(0.5, 0.5)
    assert (
        str(excinfo.value) == "the firmware rejected DRIVE: the e-stop is latched: clear it first"
    )
    assert excinfo.value.nak.error == ErrorCode.ESTOP_ACTIVE
    assert robot.counters.naks == 1
    assert len(firmware.commands(MsgType.DRIVE)) == 1  # a NAK is an answer: no retry


def test_nak_of_config_set_names_the_key_and_its_range(
    robot: Robot, firmware: ScriptedFirmware
) -> None:
    firmware.script(MsgType.CONFIG_SET, Nak(MsgType.CONFIG_SET, ErrorCode.OUT_OF_RANGE, 1))
    with pytest.raises(CommandRejected) as excinfo:
        robot.configure(FirmwareSettings())
    assert str(excinfo.value) == (
        "the firmware rejected CONFIG_SET: value out of range for key SERVO_MIN_DEG "
        "(0..180, ≤ every pan preset): sent 0"
    )


def test_replies_to_the_wrong_seq_or_type_are_not_taken(
    robot: Robot, firmware: ScriptedFirmware
) -> None:
    firmware.script(MsgType.STOP, (200, Ack(MsgType.STOP)), Ack(MsgType.DRIVE), Ack(MsgType.STOP))
    robot.stop()
    assert robot.counters.stray_replies == 2


# --- heartbeat ---------------------------------------------------------------------------


def test_heartbeat_is_sent_when_idle(
    clock: FakeClock, robot: Robot, firmware: ScriptedFirmware
) -> None:
    robot.wait(0.5)
    pings = [r.time_s for r in firmware.received if r.message.TYPE == MsgType.PING]
    assert len(pings) == 6
    gaps = [b - a for a, b in itertools.pairwise(pings)]
    assert all(0.08 - 1e-9 <= gap <= 0.09 + 1e-9 for gap in gaps)
    counters = robot.counters
    assert counters.heartbeats == 6
    assert counters.stray_replies == 0 and counters.heartbeats_unanswered == 0


def test_no_heartbeat_while_commands_flow(robot: Robot, firmware: ScriptedFirmware) -> None:
    for _ in range(10):
        robot.drive(0.2, 0.2)
        robot.wait(0.05)
    assert firmware.commands(MsgType.PING) == []


def test_unanswered_heartbeats_are_counted(robot: Robot, firmware: ScriptedFirmware) -> None:
    firmware.drop_replies = 10**6
    robot.wait(0.3)
    counters = robot.counters
    assert counters.heartbeats == 3 and counters.heartbeats_unanswered == 2
    assert robot.connected  # a silent link does not end the session by itself


def test_wait_sleeps_in_steps_of_at_most_10_ms() -> None:
    sleeps: list[float] = []

    class RecordingClock(FakeClock):
        def sleep(self, seconds: float) -> None:
            sleeps.append(seconds)
            super().sleep(seconds)

    rec = RecordingClock()
    robot = Robot(lambda: ScriptedFirmware(rec), rec)
    robot.connect()
    sleeps.clear()
    robot.wait(0.123)
    assert max(sleeps) <= 0.010 + 1e-12
    assert rec.now() - 100.0 == pytest.approx(0.123)


# --- reconnection -------------------------------------------------------------------------


def test_reconnects_after_port_gone(clock: FakeClock) -> None:
    first, second = ScriptedFirmware(clock), ScriptedFirmware(clock)
    factory = TransportSequence(first, PortGone("gone"), PortGone("still gone"), second)
    trimmed = FirmwareSettings(trim_left_pct=95)
    robot = Robot(factory, clock)
    robot.connect()
    robot.configure(trimmed)
    robot.drive(0.5, 0.5)

    first.gone = True
    lost_at = clock.now()
    robot.wait(0.05)
    assert not robot.connected
    assert robot.counters.disconnects == 1
    with pytest.raises(LinkError, match="not connected to the firmware: the link was lost"):
        robot.drive(0.5, 0.5)

    robot.wait(3.5)
    assert robot.connected
    assert factory.calls == 4
    counters = robot.counters
    assert (counters.reconnects, counters.reconnect_failures) == (1, 2)
    hello_at = second.received[0].time_s
    assert hello_at - lost_at == pytest.approx(3.0, abs=0.011)  # at the reconnect period
    # the new session: handshake, the last configuration, stopped, and no stale DRIVE
    types = _types(second)
    assert types[0] == MsgType.HELLO and types[33] == MsgType.STOP
    assert ConfigSet(ConfigKey.TRIM_LEFT_PCT, 95) in second.commands(MsgType.CONFIG_SET)
    assert second.commands(MsgType.DRIVE) == []
    robot.drive(0.1, 0.1)
    assert second.commands(MsgType.DRIVE) == [Drive(26, 26)]


def test_port_gone_during_a_command_raises_and_reconnects_later(clock: FakeClock) -> None:
    first, second = ScriptedFirmware(clock), ScriptedFirmware(clock)
    robot = Robot(TransportSequence(first, second), clock)
    robot.connect()
    first.gone = True
    with pytest.raises(PortGone):
        robot.stop()
    assert not robot.connected
    robot.wait(1.0)
    assert robot.connected and robot.counters.reconnects == 1


def test_commands_need_a_connection(clock: FakeClock, firmware: ScriptedFirmware) -> None:
    robot = Robot(lambda: firmware, clock)
    with pytest.raises(LinkError, match=r"call Robot.connect\(\) first"):
        robot.stop()
    robot.connect()
    robot.close()
    assert firmware.commands()[-1].TYPE == MsgType.STOP and firmware.closed
    with pytest.raises(LinkError, match=r"call Robot.connect\(\) first"):
        robot.stop()
    robot.wait(2.0)  # no reconnection after close()
    assert not robot.connected


def test_firmware_reboot_mid_session_resends_the_configuration(
    robot: Robot, firmware: ScriptedFirmware
) -> None:
    robot.configure(FirmwareSettings(trim_right_pct=90))
    firmware.received.clear()
    firmware.config = {k: k.default for k in ConfigKey}  # what a reboot does
    firmware.send(Event(EventCode.BOOT, 0x08))
    robot.wait(0.02)
    assert _types(firmware)[0] == MsgType.HELLO
    assert firmware.config[ConfigKey.TRIM_RIGHT_PCT] == 90
    assert robot.counters.firmware_resets == 1 and robot.connected


# --- e-stop across resets ------------------------------------------------------------------
# The firmware's latch lives in RAM: any reset (DTR on reconnect, brown-out, the hardware
# watchdog) clears it. The Robot re-asserts a user's e-stop in every new session.


def _after_hello(firmware: ScriptedFirmware) -> list[MsgType]:
    """The last session's HELLO and the command that ends its handshake, after the
    configuration (heartbeats follow)."""
    types = _types(firmware)
    start = len(types) - 1 - types[::-1].index(MsgType.HELLO)
    configuration = (MsgType.CONFIG_SET, MsgType.CONFIG_GET)
    session: list[MsgType] = [t for t in types[start:] if t not in configuration]
    return session[:2]


def test_an_estop_is_asserted_again_after_a_reconnect(clock: FakeClock) -> None:
    first, second = ScriptedFirmware(clock), ScriptedFirmware(clock)
    robot = Robot(TransportSequence(first, second), clock)
    robot.connect()
    robot.estop()
    assert robot.estop_requested
    first.gone = True
    robot.wait(1.5)
    assert robot.connected
    assert _after_hello(second) == [MsgType.HELLO, MsgType.ESTOP]  # latched before anything


def test_an_estop_is_asserted_again_after_a_firmware_reboot(
    robot: Robot, firmware: ScriptedFirmware
) -> None:
    robot.estop()
    firmware.received.clear()
    firmware.send(Event(EventCode.BOOT, 0x08))  # e.g. the brown-out of a stalled motor
    robot.wait(0.02)
    assert _after_hello(firmware) == [MsgType.HELLO, MsgType.ESTOP]


def test_an_estop_asked_for_while_disconnected_is_asserted_on_reconnection(
    clock: FakeClock,
) -> None:
    first, second = ScriptedFirmware(clock), ScriptedFirmware(clock)
    robot = Robot(TransportSequence(first, PortGone("gone"), second), clock)
    robot.connect()
    first.gone = True
    robot.wait(0.05)
    with pytest.raises(LinkError):
        robot.estop()
    assert robot.estop_requested
    robot.wait(2.5)
    assert robot.connected
    assert _after_hello(second) == [MsgType.HELLO, MsgType.ESTOP]


def test_a_cleared_estop_is_not_asserted_again(clock: FakeClock) -> None:
    first, second = ScriptedFirmware(clock), ScriptedFirmware(clock)
    robot = Robot(TransportSequence(first, second), clock)
    robot.connect()
    robot.estop()
    robot.clear_estop()
    assert not robot.estop_requested
    first.gone = True
    robot.wait(1.5)
    assert _after_hello(second) == [MsgType.HELLO, MsgType.STOP]


def test_an_estop_clear_that_fails_leaves_the_estop_requested(
    robot: Robot, firmware: ScriptedFirmware
) -> None:
    robot.estop()
    firmware.gone = True
    with pytest.raises(LinkError):
        robot.clear_estop()
    assert robot.estop_requested


# --- configuration -------------------------------------------------------------------------


def test_configure_orders_servo_keys_so_no_step_is_refused(
    robot: Robot, firmware: ScriptedFirmware
) -> None:
    settings = FirmwareSettings(
        servo_min_deg=60, servo_max_deg=160, pan_centre_deg=100, pan_left_deg=150,
        pan_right_deg=70, port_map=(PortMapping.LEFT, PortMapping.RIGHT_INVERTED,
                                    PortMapping.UNUSED, PortMapping.LEFT_INVERTED),
    )  # fmt: skip
    robot.configure(settings)
    sets = [
        (m.key, m.value) for m in firmware.commands(MsgType.CONFIG_SET) if isinstance(m, ConfigSet)
    ]
    assert sets[:2] == [(ConfigKey.SERVO_MIN_DEG, 0), (ConfigKey.SERVO_MAX_DEG, 180)]
    assert sets[-2:] == [(ConfigKey.SERVO_MIN_DEG, 60), (ConfigKey.SERVO_MAX_DEG, 160)]
    assert (ConfigKey.MAP_M2, 3) in sets and (ConfigKey.MAP_M3, 4) in sets
    assert len(firmware.commands(MsgType.CONFIG_GET)) == 15
    assert robot.firmware_settings == settings
    assert robot.config_get(ConfigKey.PAN_CENTRE_DEG) == 100


def test_configure_detects_a_value_that_did_not_stick(
    robot: Robot, firmware: ScriptedFirmware
) -> None:
    firmware.script(MsgType.CONFIG_GET, ConfigValue(ConfigKey.RAMP_RATE, 1))
    with pytest.raises(LinkError, match="the firmware holds RAMP_RATE=1 after CONFIG_SET 600"):
        robot.configure(FirmwareSettings())


def test_configure_refuses_a_watchdog_shorter_than_two_heartbeats(robot: Robot) -> None:
    with pytest.raises(ValueError, match="at least two heartbeat periods"):
        robot.configure(FirmwareSettings(watchdog_s=0.1))


def test_reset_config(robot: Robot, firmware: ScriptedFirmware) -> None:
    robot.configure(FirmwareSettings(trim_left_pct=120))
    robot.reset_config()
    assert firmware.config[ConfigKey.TRIM_LEFT_PCT] == 100
    assert robot.firmware_settings == FirmwareSettings()


# --- status, telemetry, events -------------------------------------------------------------


def test_status_in_si(robot: Robot, firmware: ScriptedFirmware) -> None:
    firmware.status_block = idle_status_block(
        uptime_ms=61_500, target_left=255, target_right=-51, outputs=(102, 102, -255, 0),
        servo_deg=170, flags=0b101110, link_age_ms=250,
    )  # fmt: skip
    status = robot.status()
    assert status.uptime_s == 61.5
    assert (status.target_left_duty, status.target_right_duty) == (1.0, -0.2)
    assert status.port_duty == (0.4, 0.4, -1.0, 0.0)
    assert status.servo_deg == 170
    assert status.pan_rad == pytest.approx(math.radians(55))  # 170 - 115, left is +
    assert not status.pan_settled and status.estop_latched and status.link_ok
    assert status.watchdog_stopped and not status.motor_test_active and status.telemetry_on
    assert status.link_age_s == 0.25
    assert status.ticks_left is None


def test_telemetry_goes_to_the_queue_and_callback(clock: FakeClock) -> None:
    firmware = ScriptedFirmware(clock)
    seen: list[float] = []
    robot = Robot(lambda: firmware, clock, on_telemetry=lambda s: seen.append(s.status.uptime_s))
    robot.connect()
    robot.telemetry(0.05)
    assert firmware.commands(MsgType.TELEMETRY) == [SetTelemetry(50)]
    block = idle_status_block(ticks_left=-5, ticks_right=7)
    for uptime_ms in (1000, 1050):
        firmware.send(TelemetryReport(StatusBlock(**{**block.__dict__, "uptime_ms": uptime_ms})))
    firmware.skip_unsolicited()
    firmware.send(TelemetryReport(block), delay_s=0.1)
    robot.wait(0.2)
    assert [s.seq for s in robot.telemetry_queue] == [0, 1, 3]
    assert seen == [1.0, 1.05, 5.0]
    assert robot.telemetry_queue[-1].status.ticks_right == 7
    assert robot.telemetry_queue[-1].time_s == pytest.approx(100.1, abs=0.011)
    assert robot.counters.unsolicited_missed == 1
    robot.telemetry(0)
    assert firmware.commands(MsgType.TELEMETRY)[-1] == SetTelemetry(0)
    with pytest.raises(ValueError, match="telemetry period must be 0"):
        robot.telemetry(0.01)


def test_events_are_queued_and_counted(robot: Robot, firmware: ScriptedFirmware) -> None:
    firmware.send(Event(EventCode.LINK_LOST, 0, 260))
    firmware.send(Event(EventCode.ESTOP_LATCHED))
    firmware.send(Event(99))  # unknown to v1
    robot.wait(0.01)
    assert [e.code for e in robot.event_queue] == [EventCode.LINK_LOST, EventCode.ESTOP_LATCHED]
    assert robot.event_queue[0].link_age_s == 0.26
    assert robot.event_counts[EventCode.LINK_LOST] == 1
    assert robot.counters.malformed == 1


def test_replies_the_firmware_could_not_send_are_counted(
    robot: Robot, firmware: ScriptedFirmware
) -> None:
    """EVENT REPLIES_DROPPED: the firmware's outbox was full (docs/protocol.md §6)."""
    firmware.send(Event(EventCode.REPLIES_DROPPED, 0, 7))
    firmware.send(Event(EventCode.REPLIES_DROPPED, 0, 2))
    robot.wait(0.01)
    assert robot.counters.firmware_replies_dropped == 9
    assert robot.event_counts[EventCode.REPLIES_DROPPED] == 2
    assert robot.counters.malformed == 0


def test_corrupt_bytes_from_the_firmware_are_counted(
    robot: Robot, firmware: ScriptedFirmware
) -> None:
    firmware.send_raw(bytes.fromhex("deadbeef00") + bytes.fromhex("040303c902c803b88700"))
    robot.wait(0.01)
    assert (robot.counters.framing_errors, robot.counters.crc_errors) == (1, 1)


# --- pan -------------------------------------------------------------------------------------


def test_pan_converts_radians_with_the_presets(robot: Robot, firmware: ScriptedFirmware) -> None:
    robot.pan(0.0)
    robot.pan(math.radians(20))  # left: towards the left preset (170 > 115)
    robot.pan(math.radians(-30.5))  # 84.5 rounds half away from zero -> 85 (down to 84.5)
    robot.look("left")
    robot.look("right")
    assert firmware.commands(MsgType.PAN) == [Pan(115), Pan(135), Pan(85)]
    assert firmware.commands(MsgType.LOOK) == [Look(1), Look(2)]
    with pytest.raises(ValueError, match=r"outside the servo limits 0\.\.180"):
        robot.pan(math.radians(70))
    with pytest.raises(ValueError, match="preset must be"):
        robot.look("center")  # type: ignore[arg-type]


def test_pan_direction_follows_the_presets(clock: FakeClock) -> None:
    mirrored = FirmwareSettings(pan_centre_deg=90, pan_left_deg=30, pan_right_deg=150)
    firmware = ScriptedFirmware(clock)
    robot = Robot(lambda: firmware, clock, firmware=mirrored)
    robot.connect()
    robot.pan(math.radians(10))
    assert firmware.commands(MsgType.PAN) == [Pan(80)]


def test_wait_pan_settled_on_the_event(
    clock: FakeClock, robot: Robot, firmware: ScriptedFirmware
) -> None:
    robot.pan(math.radians(20))
    firmware.send(Event(EventCode.PAN_SETTLED, 115), delay_s=0.1)  # a stale angle: ignored
    firmware.send(Event(EventCode.PAN_SETTLED, 135), delay_s=0.3)
    start = clock.now()
    assert robot.wait_pan_settled(2.0)
    assert clock.now() - start == pytest.approx(0.3, abs=0.011)
    assert firmware.commands(MsgType.STATUS) == []


def test_wait_pan_settled_polls_status_when_the_event_is_lost(
    clock: FakeClock, robot: Robot, firmware: ScriptedFirmware
) -> None:
    robot.pan(math.radians(20))
    firmware.status_block = idle_status_block(servo_deg=135, flags=0x05)
    start = clock.now()
    assert robot.wait_pan_settled(2.0)
    assert clock.now() - start == pytest.approx(0.55, abs=0.011)  # settle time + 50 ms
    assert len(firmware.commands(MsgType.STATUS)) == 1


def test_wait_pan_settled_times_out(
    clock: FakeClock, robot: Robot, firmware: ScriptedFirmware
) -> None:
    robot.look("right")
    firmware.status_block = idle_status_block(servo_deg=50, flags=0x04)  # never settles
    start = clock.now()
    assert not robot.wait_pan_settled(1.0)
    assert clock.now() - start == pytest.approx(1.0, abs=0.011)
    assert len(firmware.commands(MsgType.STATUS)) == 5  # at 0.55, 0.65, ... 0.95 s


def test_rejected_pan_keeps_the_previous_state(robot: Robot, firmware: ScriptedFirmware) -> None:
    firmware.send(Event(EventCode.PAN_SETTLED, 115))
    robot.pan(0.0)
    robot.wait(0.01)
    firmware.script(MsgType.PAN, Nak(MsgType.PAN, ErrorCode.OUT_OF_RANGE, 0))
    with pytest.raises(CommandRejected, match=r"pan angle \[deg\] out of range .*: sent 135"):
        robot.pan(math.radians(20))
    assert robot.wait_pan_settled(0.0)


# --- motor test -------------------------------------------------------------------------------


def test_motor_test(robot: Robot, firmware: ScriptedFirmware) -> None:
    robot.motor_test(3, -0.25)
    assert firmware.commands(MsgType.MOTOR_TEST) == [MotorTest(3, -64)]
    with pytest.raises(ValueError, match=r"port must be 0\.\.3"):
        robot.motor_test(4, 0.1)


def test_ping_measures_the_round_trip(robot: Robot, firmware: ScriptedFirmware) -> None:
    firmware.latency_s = 0.004
    assert robot.ping() == pytest.approx(0.004, abs=0.0021)
