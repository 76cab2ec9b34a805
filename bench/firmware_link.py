#!/usr/bin/env python3
"""The Uno firmware's serial link, measured on the real ELF (env uno_sim) in simavr.

Prints:
  1. bytes lost at a continuous 115200-baud command stream (goal: 0), for four streams: PING,
     STATUS, DRIVE, and a mix of every command type. The frames are written back to back
     for --seconds of line time. Two probes count: the harness's line (bytes the UART took,
     bytes a real ATmega328P would have lost to a receiver overrun) and the firmware's own
     rx_bytes and frames_ok counters (STATUS before and after), which also see the bytes
     the Arduino core's 64-byte receive ring had no room for. The replies received, and the
     replies the firmware reported dropped (EVENT REPLIES_DROPPED: its outbox was full
     because the replies need more of the line than the commands), account for every
     command;
  2. the link watchdog's stop time: the AVR time from the end of the last frame on the line
     (the harness's probe) to the motors at zero, over --trips silences (goal: <=
     WATCHDOG_MS = 250 ms).

simavr runs paced to the wall clock, and its harness puts the bytes on the UART at exactly
115200 baud without ever waiting for the firmware, as a real line does.

    .venv/bin/python bench/firmware_link.py [--seconds 5] [--trips 5] [--streams PING,mixed]
"""

from __future__ import annotations

import argparse
import random
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass

from floorbot.clock import WallClock
from floorbot.link.codes import ConfigKey, EventCode, MsgType
from floorbot.link.framing import FrameDecoder, Packet, encode_frame
from floorbot.link.protocol import (
    ConfigGet,
    ConfigReset,
    ConfigSet,
    Drive,
    EStop,
    EStopClear,
    Event,
    Hello,
    Look,
    Message,
    MotorTest,
    Pan,
    Ping,
    SetTelemetry,
    StatusBlock,
    StatusInfo,
    StatusRequest,
    Stop,
)
from floorbot.link.robot import Robot
from floorbot.link.transport import BAUD_RATE, SerialTransport
from floorbot.sim.board.simavr import BoardSample, SimavrUno, find_elf

BYTES_PER_S = BAUD_RATE / 10  # 8N1
REPLY_TYPES = (
    MsgType.ACK,
    MsgType.NAK,
    MsgType.HELLO_INFO,
    MsgType.CONFIG_VALUE,
    MsgType.STATUS_INFO,
)


def _mixed(rng: random.Random) -> Message:
    """One valid command of any type, with valid fields (seed 002's traffic and more)."""
    choices: list[Callable[[], Message]] = [
        lambda: Drive(rng.randint(-255, 255), rng.randint(-255, 255)),
        Ping,
        StatusRequest,
        Stop,
        lambda: Look(rng.randint(0, 2)),
        lambda: Pan(rng.randint(0, 180)),
        lambda: ConfigGet(rng.choice(list(ConfigKey))),
        lambda: ConfigSet(ConfigKey.RAMP_RATE, rng.randint(1, 5000)),
        lambda: SetTelemetry(rng.choice((0, 20, 50, 100, 1000))),
        lambda: MotorTest(rng.randint(0, 3), rng.randint(-255, 255)),
        EStop,
        EStopClear,
        ConfigReset,
        Hello,
    ]
    return rng.choice(choices)()


STREAMS: dict[str, Callable[[random.Random], Message]] = {
    "PING": lambda rng: Ping(),
    "STATUS": lambda rng: StatusRequest(),
    "DRIVE": lambda rng: Drive(rng.randint(-100, 100), rng.randint(-100, 100)),
    "mixed": _mixed,
}


@dataclass(frozen=True)
class StreamResult:
    """What one continuous stream did to the firmware."""

    frames: int
    sent_bytes: int
    uart_bytes: int  # bytes the UART took (harness)
    overrun_bytes: int  # bytes a real ATmega's receiver would have lost (harness)
    read_bytes: int  # the firmware's rx_bytes, minus the STATUS that asked for it
    frames_decoded: int
    crc_errors: int
    framing_errors: int
    replies: int  # replies (ACK, NAK, HELLO_INFO, CONFIG_VALUE, STATUS_INFO) received,
    # to the stream and to the TELEMETRY 0 after it
    reported_dropped: int  # replies the firmware reported dropped (EVENT REPLIES_DROPPED)
    undecodable: int  # frames from the firmware that did not decode


def _status(port: SerialTransport, seq: int) -> StatusBlock:
    port.write(encode_frame(seq, StatusRequest()))
    decoder = FrameDecoder()
    deadline = time.monotonic() + 2.0
    while time.monotonic() < deadline:
        for item in decoder.feed(port.read_available()):
            if isinstance(item, Packet) and item.type == MsgType.STATUS_INFO and item.seq == seq:
                message = item.message()
                assert isinstance(message, StatusInfo)
                return message.block
        time.sleep(0.005)
    raise SystemExit("no STATUS_INFO from the firmware in simavr")


def stream(
    board: SimavrUno, make: Callable[[random.Random], Message], seconds: float
) -> StreamResult:
    """Write commands made by ``make`` back to back for ``seconds`` of line time."""
    # Writes block while the line drains the pty's buffer: allow for that.
    port = SerialTransport(board.port, write_timeout_s=10.0)
    port.write(encode_frame(1, Hello(1)))
    time.sleep(0.3)
    port.read_available()
    port.write(encode_frame(2, Stop()) + encode_frame(3, EStopClear()))
    time.sleep(0.1)
    port.read_available()
    before = _status(port, 4)
    line_before = board.line()
    assert line_before is not None
    rng = random.Random(12)
    frames: list[bytes] = []
    total = 0
    seq = 5
    while total < seconds * BYTES_PER_S:
        frames.append(encode_frame(seq, make(rng)))
        total += len(frames[-1])
        seq = seq % 255 + 1  # 1..255, never 0
    payload = b"".join(frames)
    decoder = FrameDecoder()
    replies = reported_dropped = undecodable = 0

    def take() -> None:
        nonlocal replies, reported_dropped, undecodable
        for item in decoder.feed(port.read_available()):
            if not isinstance(item, Packet):
                undecodable += 1
            elif item.type in REPLY_TYPES and item.seq != 0:  # seq 0: a frame-level NAK
                replies += 1
            elif item.type == MsgType.EVENT:
                event = item.message()
                assert isinstance(event, Event)
                if event.event == EventCode.REPLIES_DROPPED:
                    reported_dropped += event.arg16

    start = time.monotonic()
    sent = 0
    while sent < len(payload):  # as fast as the pty takes it: the line is never idle
        chunk = payload[sent : sent + 1024]
        port.write(chunk)
        sent += len(chunk)
        take()
    while time.monotonic() - start < len(payload) / BYTES_PER_S + 1.0:
        take()
        time.sleep(0.01)
    port.write(encode_frame(2, SetTelemetry(0)))  # the mix may have turned telemetry on
    time.sleep(0.05)
    take()
    after = _status(port, 1)
    port.close()
    line_after = board.line()
    assert line_after is not None
    request_bytes = len(encode_frame(2, SetTelemetry(0))) + len(encode_frame(1, StatusRequest()))
    return StreamResult(
        frames=len(frames),
        sent_bytes=len(payload),
        uart_bytes=line_after.delivered - line_before.delivered - request_bytes,
        overrun_bytes=line_after.overrun - line_before.overrun,
        read_bytes=(after.rx_bytes - before.rx_bytes - request_bytes) % 2**32,
        frames_decoded=(after.frames_ok - before.frames_ok - 2) % 2**16,
        crc_errors=(after.crc_errors - before.crc_errors) % 2**16,
        framing_errors=(after.framing_errors - before.framing_errors) % 2**16,
        replies=replies,
        reported_dropped=reported_dropped,
        undecodable=undecodable,
    )


def print_stream(name: str, r: StreamResult) -> None:
    lost = r.sent_bytes - r.read_bytes
    print(
        f"{name} stream: {r.frames} frames, {r.sent_bytes} bytes "
        f"({r.sent_bytes / BYTES_PER_S:.1f} s of line time at {BAUD_RATE} baud)"
    )
    print(
        f"  bytes lost:             {lost} ({100 * lost / r.sent_bytes:.2f} %)   (goal 0)"
        f"   [the UART took {r.uart_bytes}, a receiver overrun lost {r.overrun_bytes};"
        f" the firmware read {r.read_bytes}]"
    )
    print(
        f"  frames decoded:         {r.frames_decoded} of {r.frames}; CRC errors {r.crc_errors},"
        f" framing errors {r.framing_errors}"
    )
    print(
        f"  replies received:       {r.replies}, reported dropped {r.reported_dropped}: "
        f"{r.frames + 1 - r.replies - r.reported_dropped} commands unaccounted for (goal 0);"
        f" undecodable frames: {r.undecodable}"
    )


def watchdog(board: SimavrUno, trips: int) -> None:
    robot = Robot(lambda: SerialTransport(board.port), WallClock())
    robot.connect()
    times_ms = []
    for _ in range(trips):
        robot.drive(0.5, 0.5)
        robot.wait(0.6)
        robot.status()  # the last frame; the robot says nothing more
        time.sleep(0.05)
        last = board.line()
        assert last is not None

        def stopped_after(sample: BoardSample, t: float = last.avr_time_s) -> bool:
            return sample.avr_time_s > t and sample.motors == (0, 0, 0, 0)

        stopped = board.wait_for(stopped_after, 2.0)
        if stopped is None:
            raise SystemExit("the watchdog did not stop the motors within 2 s")
        times_ms.append((stopped.avr_time_s - last.avr_time_s) * 1000)
    robot.close()
    print(
        f"link watchdog stop time over {trips} silences "
        "(AVR time, last frame's 0x00 on the line -> motors 0):"
    )
    print(
        f"  min {min(times_ms):.2f} ms, median {statistics.median(times_ms):.2f} ms, "
        f"max {max(times_ms):.2f} ms   (WATCHDOG_MS = 250)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="line time per stream [s]")
    parser.add_argument("--trips", type=int, default=5, help="watchdog silences to time (0: none)")
    parser.add_argument(
        "--streams",
        default=",".join(STREAMS),
        help=f"comma-separated streams to run, of {', '.join(STREAMS)} ('' for none)",
    )
    args = parser.parse_args()
    names = [name for name in args.streams.split(",") if name]
    unknown = sorted(set(names) - set(STREAMS))
    if unknown:
        parser.error(f"unknown streams {unknown}: expected some of {', '.join(STREAMS)}")
    print(f"firmware: {find_elf()}")
    for name in names:
        with SimavrUno() as board:
            print_stream(name, stream(board, STREAMS[name], args.seconds))
    if args.trips > 0:
        with SimavrUno() as board:
            watchdog(board, args.trips)


if __name__ == "__main__":
    main()
