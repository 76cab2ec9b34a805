#!/usr/bin/env python3
"""The Uno firmware's serial link, measured on the real ELF (env uno_sim) in simavr.

Prints:
  1. bytes lost at a continuous 115200-baud command stream (goal: 0): DRIVE frames are
     written back to back for --seconds of line time; the firmware's own rx_bytes and
     frames_ok counters (STATUS before and after) say what it read, the ACKs what it did;
  2. the link watchdog's stop time: the AVR time from the last frame the firmware read to
     the motors at zero, over --trips silences (goal: <= WATCHDOG_MS = 250 ms).

simavr runs paced to the wall clock, and its harness delivers received bytes to the UART
at exactly 115200 baud, as a real line would.

    .venv/bin/python bench/firmware_link.py [--seconds 5] [--trips 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

from floorbot.clock import WallClock
from floorbot.link.codes import MsgType
from floorbot.link.framing import FrameDecoder, Packet, encode_frame
from floorbot.link.protocol import Drive, Hello, StatusInfo, StatusRequest
from floorbot.link.robot import Robot
from floorbot.link.transport import BAUD_RATE, SerialTransport
from floorbot.sim.board.simavr import BoardSample, SimavrUno

BYTES_PER_S = BAUD_RATE / 10  # 8N1


def _status(port: SerialTransport, seq: int) -> StatusInfo:
    port.write(encode_frame(seq, StatusRequest()))
    decoder = FrameDecoder()
    deadline = time.monotonic() + 2.0
    while time.monotonic() < deadline:
        for item in decoder.feed(port.read_available()):
            if isinstance(item, Packet) and item.type == MsgType.STATUS_INFO and item.seq == seq:
                message = item.message()
                assert isinstance(message, StatusInfo)
                return message
        time.sleep(0.005)
    raise SystemExit("no STATUS_INFO from the firmware in simavr")


def stream(board: SimavrUno, seconds: float) -> None:
    # Writes block while the line drains the pty's buffer: allow for that.
    port = SerialTransport(board.port, write_timeout_s=10.0)
    port.write(encode_frame(1, Hello(1)))
    time.sleep(0.3)
    port.read_available()
    before = _status(port, 2).block
    frames: list[bytes] = []
    total = 0
    seq = 3
    while total < seconds * BYTES_PER_S:
        level = (seq * 37) % 200 - 100
        frames.append(encode_frame(seq, Drive(level, -level)))
        total += len(frames[-1])
        seq = seq % 255 + 1  # 1..255, never 0
    payload = b"".join(frames)
    decoder = FrameDecoder()
    acks = errors = 0
    start = time.monotonic()
    sent = 0
    while sent < len(payload):  # as fast as the pty takes it: the line is never idle
        chunk = payload[sent : sent + 1024]
        port.write(chunk)
        sent += len(chunk)
        for item in decoder.feed(port.read_available()):
            acks += isinstance(item, Packet) and item.type == MsgType.ACK
            errors += not isinstance(item, Packet)
    while time.monotonic() - start < len(payload) / BYTES_PER_S + 1.0:
        for item in decoder.feed(port.read_available()):
            acks += isinstance(item, Packet) and item.type == MsgType.ACK
            errors += not isinstance(item, Packet)
        time.sleep(0.01)
    after = _status(port, 1).block
    port.close()
    received = after.rx_bytes - before.rx_bytes - len(encode_frame(2, StatusRequest()))
    print(
        f"continuous stream: {len(frames)} DRIVE frames, {len(payload)} bytes "
        f"({len(payload) / BYTES_PER_S:.1f} s of line time at {BAUD_RATE} baud)"
    )
    print(f"  bytes the firmware read:   {received}")
    print(f"  bytes lost:                {len(payload) - received}   (goal 0)")
    print(
        f"  frames decoded:            {after.frames_ok - before.frames_ok - 1}"
        f" of {len(frames)}; CRC errors {after.crc_errors - before.crc_errors}, "
        f"framing errors {after.framing_errors - before.framing_errors}"
    )
    print(f"  ACKs received back:        {acks}; undecodable replies: {errors}")


def watchdog(board: SimavrUno, trips: int) -> None:
    robot = Robot(lambda: SerialTransport(board.port), WallClock())
    robot.connect()
    times_ms = []
    for _ in range(trips):
        robot.drive(0.5, 0.5)
        robot.wait(0.6)
        last_frame_s = robot.status().uptime_s

        def stopped_after(sample: BoardSample, t: float = last_frame_s) -> bool:
            return sample.avr_time_s > t and sample.motors == (0, 0, 0, 0)

        stopped = board.wait_for(stopped_after, 2.0)
        if stopped is None:
            raise SystemExit("the watchdog did not stop the motors within 2 s")
        times_ms.append((stopped.avr_time_s - last_frame_s) * 1000)
    robot.close()
    print(f"link watchdog stop time over {trips} silences (AVR time, last frame -> motors 0):")
    print(
        f"  min {min(times_ms):.1f} ms, median {statistics.median(times_ms):.1f} ms, "
        f"max {max(times_ms):.1f} ms   (WATCHDOG_MS = 250)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="line time to stream [s]")
    parser.add_argument("--trips", type=int, default=5, help="watchdog silences to time")
    args = parser.parse_args()
    with SimavrUno() as board:
        print(f"firmware: {board.elf}")
        stream(board, args.seconds)
    with SimavrUno() as board:
        watchdog(board, args.trips)


if __name__ == "__main__":
    main()
