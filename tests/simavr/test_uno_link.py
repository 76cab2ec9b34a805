"""The Uno ELF's serial link under a continuous 115200-baud stream of commands, in simavr
with the harness's real-line double: not a byte lost, every command answered or reported.

A shorter run of what bench/firmware_link.py measures.
"""

from __future__ import annotations

import time

import pytest

from floorbot.link.codes import EventCode, MsgType
from floorbot.link.framing import FrameDecoder, Packet, encode_frame
from floorbot.link.protocol import Event, Hello, Message, Ping, StatusInfo, StatusRequest
from floorbot.link.transport import BAUD_RATE, SerialTransport
from floorbot.sim.board.simavr import SimavrUno

pytestmark = pytest.mark.simavr

BYTES_PER_S = BAUD_RATE / 10


def _stream(board: SimavrUno, message: Message, count: int) -> tuple[int, int, int]:
    """Writes ``count`` frames back to back; returns (bytes the firmware read of them,
    replies received, replies reported dropped)."""
    port = SerialTransport(board.port, write_timeout_s=5.0)
    port.write(encode_frame(1, Hello(1)))
    time.sleep(0.3)
    decoder = FrameDecoder()
    replies = dropped = 0
    status: list[StatusInfo] = []

    def take(before_stream: bool = False) -> None:
        nonlocal replies, dropped
        for item in decoder.feed(port.read_available()):
            if before_stream and not isinstance(item, Packet):
                # what the firmware sent before the port was opened, cut mid-frame by the
                # open's input flush (SerialTransport resets the input buffer): not a byte
                # of the stream measured here
                continue
            assert isinstance(item, Packet), f"undecodable frame from the firmware: {item}"
            reply = item.message()
            if isinstance(reply, StatusInfo) and item.seq == 250:
                status.append(reply)
            elif item.type in (MsgType.ACK, MsgType.STATUS_INFO):
                replies += 1
            elif isinstance(reply, Event) and reply.event == EventCode.REPLIES_DROPPED:
                dropped += reply.arg16

    take(before_stream=True)
    port.write(encode_frame(250, StatusRequest()))
    time.sleep(0.1)
    take()
    payload = b"".join(encode_frame(seq % 200 + 1, message) for seq in range(count))
    port.write(payload)
    deadline = time.monotonic() + len(payload) / BYTES_PER_S + 1.0
    while time.monotonic() < deadline:
        take()
        time.sleep(0.01)
    port.write(encode_frame(250, StatusRequest()))
    time.sleep(0.1)
    take()
    port.close()
    assert len(status) == 2, "no STATUS_INFO before and after the stream"
    read = (
        status[1].block.rx_bytes
        - status[0].block.rx_bytes
        - len(encode_frame(250, StatusRequest()))
    )
    return read, replies, dropped


@pytest.mark.parametrize("message", [Ping(), StatusRequest()], ids=["PING", "STATUS"])
def test_a_stream_at_line_rate_is_read_whole_and_every_command_accounted_for(
    board: SimavrUno, message: Message
) -> None:
    count = 800  # 4800 bytes, 0.42 s of line; each reply longer than its command
    read, replies, dropped = _stream(board, message, count)
    assert read == count * len(encode_frame(1, message))
    line = board.line()
    assert line is not None and line.overrun == 0
    assert replies + dropped == count
    assert replies > 0 and dropped > 0  # the line could not carry every reply back
