"""The Uno firmware as built for the ATmega328P (env uno_sim), running in simavr with its
UART on a pseudo-terminal, driven by the companion's own link over pyserial.

Times here are the AVR's (cycle counts), not the test machine's, wherever a bound is
checked, so a loaded machine cannot make them flaky.
"""

from __future__ import annotations

import os
import time

import pytest

from floorbot.clock import WallClock
from floorbot.link.codes import Capability, ErrorCode, EventCode, MsgType
from floorbot.link.firmware_settings import FirmwareSettings
from floorbot.link.framing import FrameDecoder, Packet, encode_frame
from floorbot.link.protocol import Drive, Nak, Stop
from floorbot.link.robot import Robot
from floorbot.link.transport import SerialTransport
from floorbot.sim.board.simavr import SimavrUno

pytestmark = pytest.mark.simavr

WATCHDOG_S = 0.250  # the firmware's default link watchdog
WATCHDOG_EARLY_S = 0.001  # it trips this much early (config::kWatchdogEarlyUs)


def test_handshake_reports_the_uno_build(robot: Robot) -> None:
    hello = robot.hello
    assert hello is not None
    assert hello.protocol_version == 1
    caps = Capability(hello.capabilities)
    assert Capability.SIMULATED in caps
    assert Capability.HW_WATCHDOG in caps
    assert Capability.MOTOR_TEST in caps


def test_drive_ramps_and_the_heartbeat_keeps_it_going(board: SimavrUno, robot: Robot) -> None:
    robot.drive(0.5, -0.5)  # 128 left, -128 right: M1, M2 right; M3, M4 left
    target = (-128, -128, 128, 128)
    reached = None
    deadline = time.monotonic() + 2.0
    while reached is None and time.monotonic() < deadline:
        robot.wait(0.05)
        reached = board.wait_for(lambda s: s.motors == target, 0.0)
    assert reached is not None, f"outputs never reached {target}: {board.latest()}"
    ramp = [s for s in board.samples if s.motors[2] > 0]
    # A ramp, not a jump: the first non-zero output is small (600 units/s).
    assert 0 < ramp[0].motors[2] <= 5
    robot.wait(1.0)  # the Robot's heartbeat keeps the link alive
    latest = board.latest()
    assert latest is not None and latest.motors == target
    assert robot.status().watchdog_trips == 0


def test_pan_moves_the_servo_and_reports_settled(board: SimavrUno, robot: Robot) -> None:
    robot.look("left")
    assert board.wait_for(lambda s: s.servo_deg == 170, 1.0) is not None
    assert robot.wait_pan_settled(2.0)
    robot.look("right")
    assert board.wait_for(lambda s: s.servo_deg == 50, 1.0) is not None
    assert robot.wait_pan_settled(2.0)
    assert robot.event_counts[EventCode.PAN_SETTLED] >= 2


def test_telemetry_streams_status_blocks(robot: Robot) -> None:
    robot.drive(0.2, 0.2)
    robot.telemetry(0.05)
    robot.wait(1.0)
    samples = list(robot.telemetry_queue)
    assert len(samples) >= 10  # 20 Hz for 1 s, minus start-up
    last = samples[-1].status
    assert last.link_ok
    assert last.target_left_duty == pytest.approx(0.2, abs=0.01)


def test_silence_stops_the_motors_within_the_watchdog_timeout(
    board: SimavrUno, robot: Robot
) -> None:
    robot.drive(0.6, 0.6)
    assert _keep(robot, board, 153)
    robot.status()  # the last frame the firmware gets
    # Now the companion stops talking: no service(), no heartbeat. The harness timed the
    # last frame's 0x00 on the line.
    time.sleep(0.05)
    last = board.line()
    assert last is not None
    stopped = board.wait_for(
        lambda s: s.avr_time_s > last.avr_time_s and s.motors == (0, 0, 0, 0), 2.0
    )
    assert stopped is not None, f"motors still driven: {board.latest()}"
    stop_time_s = stopped.avr_time_s - last.avr_time_s
    print(f"watchdog stop time in simavr: {stop_time_s * 1000:.2f} ms after the last frame")
    assert WATCHDOG_S - WATCHDOG_EARLY_S <= stop_time_s <= WATCHDOG_S


def _keep(robot: Robot, board: SimavrUno, level: int) -> bool:
    """Service the link until every port is driven at ``level`` (the ramp takes ~0.4 s)."""
    deadline = time.monotonic() + 3.0
    while time.monotonic() < deadline:
        robot.wait(0.02)
        latest = board.latest()
        if latest is not None and latest.motors == (level,) * 4:
            return True
    return False


def test_a_stop_written_right_behind_a_drive_always_wins(board: SimavrUno) -> None:
    """DRIVE then STOP in one write, with a ramp fast enough (5 units/ms) that a single
    millisecond of the DRIVE would show; 20 trials (the old firmware moved in 3 of 10)."""
    fast_ramp = FirmwareSettings(ramp_rate_per_s=5000 / 255)
    robot = Robot(lambda: SerialTransport(board.port), WallClock(), firmware=fast_ramp)
    robot.connect()
    robot.close()  # configured; the raw port now writes both frames at once
    port = SerialTransport(board.port)
    for trial in range(20):
        seq = 2 * trial + 10
        port.write(encode_frame(seq, Drive(255, 255)) + encode_frame(seq + 1, Stop()))
        time.sleep(0.02 + 0.0013 * trial)  # a different phase against millis() each time
        port.read_available()
    port.close()
    assert all(s.motors == (0, 0, 0, 0) for s in board.samples), [
        s for s in board.samples if s.motors != (0, 0, 0, 0)
    ][:3]


def test_garbage_and_corrupted_frames_move_nothing_and_the_link_recovers(
    board: SimavrUno,
) -> None:
    port = SerialTransport(board.port)
    drive = encode_frame(1, Drive(200, 200))
    corrupted = []
    for i in range(len(drive) - 1):
        bad = bytearray(drive)
        bad[i] ^= 0x10
        corrupted.append(bytes(bad) + b"\x00")  # a 0x00 after each, in case the flip ate it
    garbage = os.urandom(4096).replace(b"\x00", b"\x01")  # no delimiter: one long frame
    port.write(b"".join(corrupted) + garbage + b"\x00")
    port.write(bytes(range(256)) * 4 + b"\x00")  # delimiters and noise mixed
    time.sleep(1.0)
    port.read_available()
    assert all(s.motors == (0, 0, 0, 0) for s in board.samples)
    port.close()
    # The same port, the real companion: the link works at once.
    robot = Robot(lambda: SerialTransport(board.port), WallClock())
    robot.connect()
    status = robot.status()
    assert status.crc_errors + status.framing_errors >= len(corrupted)
    robot.drive(0.1, 0.1)
    assert _keep(robot, board, 26)
    robot.close()


def test_a_stale_drive_after_reboot_is_refused(board: SimavrUno) -> None:
    """Before any HELLO the firmware does not move (a rebooted board is unconfigured)."""
    port = SerialTransport(board.port)
    # Bytes that arrive while the board still boots are lost (a frame cut short gets a
    # frame-level NAK): send the DRIVE until the firmware answers the DRIVE itself.
    decoder = FrameDecoder()
    drive_naks: list[Nak] = []
    deadline = time.monotonic() + 3.0
    seq = 7
    while not drive_naks and time.monotonic() < deadline:
        port.write(b"\x00" + encode_frame(seq, Drive(100, 100)))
        time.sleep(0.1)
        for item in decoder.feed(port.read_available()):
            if isinstance(item, Packet) and item.type == MsgType.NAK:
                nak = item.message()
                assert isinstance(nak, Nak)
                if nak.rejected_type == MsgType.DRIVE:
                    drive_naks.append(nak)
        seq += 1
    port.close()
    assert drive_naks, "the firmware never answered the DRIVE"
    assert all(n == Nak(MsgType.DRIVE, ErrorCode.NO_SESSION, 0) for n in drive_naks)
    assert all(s.motors == (0, 0, 0, 0) for s in board.samples)


def test_a_session_that_says_goodbye_is_no_watchdog_trip(board: SimavrUno) -> None:
    # simavr's pty does not reset the board when it is opened (a real Uno's DTR would):
    # what one session leaves, the next one's STATUS shows, as `floorbot status` would
    first = Robot(lambda: SerialTransport(board.port), WallClock())
    first.connect()
    hello = first.hello
    assert hello is not None and Capability.GOODBYE in Capability(hello.capabilities)
    first.drive(0.4, 0.4)
    first.wait(0.3)
    first.close()  # STOP is not enough: BYE
    assert board.wait_for(lambda s: s.motors == (0, 0, 0, 0), 0.5) is not None
    time.sleep(2 * WATCHDOG_S)  # the silence after a normal end
    second = Robot(lambda: SerialTransport(board.port), WallClock())
    second.connect()
    status = second.status()
    second.close()
    assert status.watchdog_trips == 0
    assert not status.watchdog_stopped
