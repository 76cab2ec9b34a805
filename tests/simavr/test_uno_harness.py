"""The simavr harness as a double of the Uno's board: its serial line behaves as a real
115200-baud line into a real ATmega328P's UART, and what it reports of the outputs is what
the firmware wrote, never half a write.

Times are the AVR's (cycle counts), so a loaded machine cannot make them flaky.
"""

from __future__ import annotations

import itertools
import time

import pytest

from floorbot.clock import WallClock
from floorbot.link.firmware_settings import FirmwareSettings
from floorbot.link.framing import encode_frame
from floorbot.link.protocol import Drive, Hello
from floorbot.link.robot import Robot
from floorbot.link.transport import BAUD_RATE, SerialTransport
from floorbot.sim.board.simavr import LineSample, SimavrUno

pytestmark = pytest.mark.simavr

BYTE_S = 10 / BAUD_RATE  # [s] one 8N1 byte on the line


def _line_after(board: SimavrUno, delivered: int, timeout_s: float = 5.0) -> LineSample:
    """The first line count with at least ``delivered`` bytes accounted for."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for sample in board.line_samples:
            if sample.delivered + sample.overrun + sample.refused >= delivered:
                return sample
        time.sleep(0.01)
    raise AssertionError(f"the line never accounted for {delivered} bytes: {board.line()}")


def test_a_long_stream_enters_the_uart_at_line_rate_without_waiting(board: SimavrUno) -> None:
    # The harness announces its pty before the AVR runs: on a loaded machine bytes sent at
    # once reach the UART before Serial.begin() and are refused (as a real Uno drops what
    # comes during its reset; CI lost 1, then 4, of a HELLO so). A handshake first: the
    # firmware answered, its receiver is on.
    robot = Robot(lambda: SerialTransport(board.port), WallClock())
    robot.connect()
    robot.close()
    port = SerialTransport(board.port, write_timeout_s=5.0)
    port.write(encode_frame(1, Hello(1)))  # after the 0x00 the transport sends on open
    time.sleep(0.3)
    start = board.line()
    assert start is not None
    # 4000 bytes: simavr's own UART model (11-bit bytes) would have fallen 300 bytes behind
    # such a stream and stopped the old harness's line for the rest.
    frames = b"".join(encode_frame(seq % 255 + 1, Drive(20, 20)) for seq in range(400))
    port.write(frames)
    end = _line_after(board, start.delivered + start.overrun + len(frames))
    port.close()
    assert end.delivered - start.delivered == len(frames)
    assert end.refused == start.refused  # the receiver is on for the whole stream
    assert end.overrun == start.overrun  # the firmware's receive ISR keeps up
    # The first frame's 0x00 came 10 bytes into the stream, the last one at its end.
    first = next(s for s in board.line_samples if s.delivered == start.delivered + 10)
    line_time_s = end.avr_time_s - first.avr_time_s
    assert line_time_s == pytest.approx((len(frames) - 10) * BYTE_S, rel=1e-3)


def test_outputs_are_never_seen_half_written(board: SimavrUno) -> None:
    """Reversing through zero rewrites both bytes of each output (e.g. 1 -> -4 is 0x0001 ->
    0xFFFC): a sample between the two byte stores would show a jump of ~250 units."""
    fast_ramp = FirmwareSettings(ramp_rate_per_s=5000 / 255)  # 5 units/ms
    robot = Robot(lambda: SerialTransport(board.port), WallClock(), firmware=fast_ramp)
    robot.connect()
    for _ in range(5):
        robot.drive(0.1, 0.1)
        robot.wait(0.03)
        robot.drive(-0.1, -0.1)
        robot.wait(0.03)
    robot.close()
    samples = board.samples
    crossings = 0
    for before, after in itertools.pairwise(samples):
        for port in range(4):
            was, now = before.motors[port], after.motors[port]
            crossings += was * now < 0
            # A ramp step is 5 units a millisecond (10 when millis() skips one); STOP and
            # the watchdog jump to 0.
            assert now == 0 or abs(now - was) <= 10, f"torn sample {after} after {before}"
    assert crossings >= 5 * 4  # forward -> reverse on every port, each time
