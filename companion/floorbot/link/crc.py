"""CRC-16/CCITT-FALSE, the checksum of every packet (docs/protocol.md §2).

Polynomial 0x1021, initial value 0xFFFF, no reflection, no final XOR.
Check value: ``crc16(b"123456789") == 0x29B1``.
"""

from __future__ import annotations

POLYNOMIAL = 0x1021
INITIAL = 0xFFFF
CHECK_VALUE = 0x29B1  # CRC of the ASCII bytes "123456789"


def _make_table() -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ POLYNOMIAL) if crc & 0x8000 else (crc << 1)
        table.append(crc & 0xFFFF)
    return tuple(table)


_TABLE = _make_table()


def crc16(data: bytes, crc: int = INITIAL) -> int:
    """CRC-16/CCITT-FALSE of ``data``; pass ``crc`` to continue a running CRC."""
    for byte in data:
        crc = ((crc << 8) & 0xFFFF) ^ _TABLE[(crc >> 8) ^ byte]
    return crc
