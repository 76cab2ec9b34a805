"""Consistent Overhead Byte Stuffing (Cheshire & Baker 1999), docs/protocol.md §1.

``encode`` removes every 0x00 from a packet so that 0x00 can delimit frames on the wire;
the delimiter itself is not part of the encoding. Pure functions, any length (a floorbot
packet is at most 52 bytes, which always encodes to exactly one byte more).
"""

from __future__ import annotations


class CobsError(ValueError):
    """The bytes are not a valid COBS encoding."""


_MAX_CODE = 0xFF  # a block of 254 data bytes with no zero after it


def encode(packet: bytes) -> bytes:
    """COBS encoding of ``packet``, without the trailing 0x00 delimiter.

    A run of 254 non-zero bytes that ends the packet is not followed by an empty block
    (the canonical encoding, as in the paper): ``encode(b"\\x01" * 254)`` is 255 bytes.
    """
    out = bytearray(b"\x00")
    code_at = 0  # index of the code byte of the block being written
    code = 1  # that block's length + 1
    for i, byte in enumerate(packet):
        if byte:
            out.append(byte)
            code += 1
        if not byte or code == _MAX_CODE:
            out[code_at] = code
            code = 1
            if not byte or i + 1 < len(packet):
                code_at = len(out)
                out.append(0)
            else:
                return bytes(out)
    out[code_at] = code
    return bytes(out)


def decode(encoded: bytes) -> bytes:
    """The packet whose COBS encoding is ``encoded`` (no delimiter).

    Raises:
        CobsError: ``encoded`` is empty, holds a 0x00, or a code byte points past its end.
    """
    if not encoded:
        raise CobsError("an empty frame is not a COBS encoding")
    out = bytearray()
    i = 0
    while i < len(encoded):
        code = encoded[i]
        if code == 0:
            raise CobsError(f"0x00 inside the frame at offset {i}")
        end = i + code
        if end > len(encoded):
            raise CobsError(
                f"code byte 0x{code:02x} at offset {i} points past the end "
                f"of the {len(encoded)}-byte frame"
            )
        block = encoded[i + 1 : end]
        if 0 in block:
            raise CobsError(f"0x00 inside the frame at offset {i + 1 + block.index(0)}")
        out += block
        i = end
        # Every block shorter than 254 bytes stands for its data and a zero, except the
        # last, whose zero is the delimiter.
        if code != _MAX_CODE and i < len(encoded):
            out.append(0)
    return bytes(out)
