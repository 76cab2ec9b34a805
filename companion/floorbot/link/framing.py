"""Packets and wire frames (docs/protocol.md §1-2): pure codecs, no I/O.

``wire frame = COBS(seq, type, body, crc16 little-endian) 0x00``. :class:`FrameDecoder`
turns a byte stream back into packets and frame-level errors, resynchronising on every
0x00 exactly like the firmware's decoder (firmware/lib/protocol/frame.cpp):

- bytes accumulate until 0x00; a 0x00 with nothing accumulated is ignored silently;
- the 54th accumulated byte without a delimiter yields one FRAME_TOO_LONG at once, and
  every byte up to and including the next 0x00 is dropped (that 0x00 only ends the
  discard; the frame after it decodes normally);
- on 0x00: COBS decode (BAD_COBS), then length (< 4 bytes: FRAME_TOO_SHORT), then CRC
  (BAD_CRC). At most 53 bytes reach the COBS decoder, so a packet is at most 52 bytes.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

from floorbot.link import cobs
from floorbot.link.codes import ErrorCode
from floorbot.link.crc import crc16
from floorbot.link.protocol import Message, decode_message

MAX_BODY = 48  # [bytes]
PACKET_OVERHEAD = 4  # [bytes] seq + type + crc16
MAX_PACKET = MAX_BODY + PACKET_OVERHEAD  # [bytes] 52
MAX_ENCODED = MAX_PACKET + 1  # [bytes] 53: COBS adds exactly one byte below 254 bytes
TOO_LONG_AT = MAX_ENCODED + 1  # [bytes] 54 accumulated without a delimiter: FRAME_TOO_LONG
DELIMITER = b"\x00"


@dataclass(frozen=True)
class Packet:
    """A decoded, CRC-checked packet: ``seq`` and ``type`` bytes and 0..48 body bytes."""

    seq: int
    type: int
    body: bytes = b""

    def __post_init__(self) -> None:
        if not (0 <= self.seq <= 0xFF and 0 <= self.type <= 0xFF):
            raise ValueError(f"seq {self.seq} and type {self.type} must be bytes (0..255)")
        if len(self.body) > MAX_BODY:
            raise ValueError(f"body is {len(self.body)} bytes, at most {MAX_BODY} allowed")

    def to_bytes(self) -> bytes:
        """seq, type, body and the CRC (low byte first)."""
        payload = bytes((self.seq, self.type)) + self.body
        return payload + struct.pack("<H", crc16(payload))

    def to_wire(self) -> bytes:
        """The complete wire frame, delimiter included."""
        return cobs.encode(self.to_bytes()) + DELIMITER

    def message(self) -> Message:
        """The message this packet holds.

        Raises:
            MessageError: unknown type or a body that does not fit it.
        """
        return decode_message(self.type, self.body)


def encode_frame(seq: int, message: Message) -> bytes:
    """Wire frame (delimiter included) of ``message`` numbered ``seq``."""
    return Packet(seq, message.TYPE, message.encode_body()).to_wire()


def decode_packet(packet: bytes) -> Packet | ErrorCode:
    """Check length and CRC of a COBS-decoded packet: a Packet, or the frame-level error."""
    if len(packet) < PACKET_OVERHEAD:
        return ErrorCode.FRAME_TOO_SHORT
    payload, (crc,) = packet[:-2], struct.unpack("<H", packet[-2:])
    if crc16(payload) != crc:
        return ErrorCode.BAD_CRC
    return Packet(payload[0], payload[1], payload[2:])


class FrameDecoder:
    """Streaming decoder: bytes in, packets and frame-level errors out, in stream order."""

    def __init__(self) -> None:
        self._frame = bytearray()  # bytes since the last delimiter, at most 53
        self._discarding = False  # skipping an overlong frame up to the next 0x00

    def reset(self) -> None:
        """Forget any partial frame (a new connection)."""
        self._frame.clear()
        self._discarding = False

    def feed(self, data: bytes) -> list[Packet | ErrorCode]:
        """Feed received bytes; return what they completed (possibly nothing)."""
        out: list[Packet | ErrorCode] = []
        for byte in data:
            if byte == 0:
                if self._discarding:
                    self._discarding = False
                elif self._frame:
                    out.append(self._finish(bytes(self._frame)))
                    self._frame.clear()
            elif not self._discarding:
                self._frame.append(byte)
                if len(self._frame) == TOO_LONG_AT:
                    out.append(ErrorCode.FRAME_TOO_LONG)
                    self._frame.clear()
                    self._discarding = True
        return out

    @staticmethod
    def _finish(encoded: bytes) -> Packet | ErrorCode:
        try:
            packet = cobs.decode(encoded)
        except cobs.CobsError:
            return ErrorCode.BAD_COBS
        return decode_packet(packet)
