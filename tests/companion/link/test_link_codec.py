"""CRC, COBS, packets, the streaming decoder and message bodies (docs/protocol.md §1-3)."""

from __future__ import annotations

import binascii
import dataclasses
import random

import pytest

from floorbot.link import cobs
from floorbot.link.codes import (
    Capability,
    ConfigKey,
    ErrorCode,
    EventCode,
    MsgType,
    PortMapping,
)
from floorbot.link.crc import CHECK_VALUE, crc16
from floorbot.link.framing import (
    MAX_BODY,
    MAX_ENCODED,
    TOO_LONG_AT,
    FrameDecoder,
    Packet,
    decode_packet,
    encode_frame,
)
from floorbot.link.protocol import (
    MESSAGE_CLASSES,
    Ack,
    ConfigSet,
    Drive,
    Event,
    HelloInfo,
    MessageError,
    Nak,
    Ping,
    StatusBlock,
    StatusInfo,
    TelemetryReport,
    decode_message,
)


def _bitwise_crc(data: bytes) -> int:
    """CRC-16/CCITT-FALSE straight from its definition, one bit at a time."""
    crc = 0xFFFF
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


# --- CRC ---------------------------------------------------------------------------------


def test_crc_check_value() -> None:
    assert crc16(b"123456789") == 0x29B1 == CHECK_VALUE
    assert _bitwise_crc(b"123456789") == 0x29B1


def test_crc_of_nothing_is_the_initial_value() -> None:
    assert crc16(b"") == 0xFFFF


def test_crc_agrees_with_two_independent_implementations() -> None:
    rng = random.Random(16)
    for _ in range(500):
        data = rng.randbytes(rng.randrange(0, 60))
        assert crc16(data) == _bitwise_crc(data) == binascii.crc_hqx(data, 0xFFFF)


def test_crc_continues_a_running_value() -> None:
    assert crc16(b"56789", crc16(b"1234")) == 0x29B1


# --- COBS --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("packet", "encoded"),
    [
        ("", "01"),
        ("00", "0101"),
        ("0000", "010101"),
        ("11223344", "0511223344"),
        ("11220033", "0311220233"),
        ("001122", "01031122"),
        ("112200", "03112201"),
    ],
)
def test_cobs_by_hand(packet: str, encoded: str) -> None:
    assert cobs.encode(bytes.fromhex(packet)).hex() == encoded
    assert cobs.decode(bytes.fromhex(encoded)).hex() == packet


def test_cobs_254_byte_runs() -> None:
    run = bytes(range(1, 255))  # 254 non-zero bytes, the longest block
    assert cobs.encode(run) == b"\xff" + run  # no empty block after a final full one
    assert cobs.encode(run + b"\x00") == b"\xff" + run + b"\x01\x01"
    assert cobs.encode(run + b"\x42") == b"\xff" + run + b"\x02\x42"
    for data in (run, run + b"\x00", run + b"\x42", b"\x00" + run):
        assert cobs.decode(cobs.encode(data)) == data


@pytest.mark.parametrize("bad", ["", "00", "02", "0501", "030100", "ff01", "0201040102"])
def test_cobs_rejects_malformed(bad: str) -> None:
    with pytest.raises(cobs.CobsError):
        cobs.decode(bytes.fromhex(bad))


def test_cobs_round_trip_random() -> None:
    rng = random.Random(2)
    for _ in range(2000):
        n = rng.randrange(0, 600)
        # many zeros, so both long runs and dense zeros occur
        data = bytes(rng.choice((0, 0, rng.randrange(1, 256))) if rng.random() < 0.5
                     else rng.randrange(1, 256) for _ in range(n))  # fmt: skip
        encoded = cobs.encode(data)
        assert 0 not in encoded
        assert len(encoded) <= n + 1 + n // 254
        assert cobs.decode(encoded) == data


# --- frames by hand (not through the codec) ------------------------------------------------
#
# PING, seq 2:    packet 02 02 | crc 0x5b2f -> 2f 5b; no zero, one block of 4 -> code 05.
# DRIVE(200, 200), seq 3: packet 03 03 c8 00 c8 00 | crc 0x87b8 -> b8 87; blocks
#                 [03 03 c8] code 04, [c8] code 02, [b8 87] code 03.
# EVENT BOOT(power-on), seq 0: packet 00 86 04 01 00 00 | crc 0x1c84 -> 84 1c; blocks
#                 [] 01, [86 04 01] 04, [] 01, [84 1c] 03.
# NAK frame-level BAD_CRC, seq 0: packet 00 81 00 01 00 | crc 0x89b1; blocks
#                 [] 01, [81] 02, [01] 02, [b1 89] 03.
HAND_FRAMES = [
    (2, 0x02, "", 0x5B2F, "0502022f5b00"),
    (3, 0x03, "c800c800", 0x87B8, "040303c802c803b88700"),
    (0, 0x86, "04010000", 0x1C84, "01048604010103841c00"),
    (0, 0x81, "000100", 0x89B1, "010281020103b18900"),
]


@pytest.mark.parametrize(("seq", "type_", "body", "crc", "wire"), HAND_FRAMES)
def test_frames_by_hand(seq: int, type_: int, body: str, crc: int, wire: str) -> None:
    payload = bytes((seq, type_)) + bytes.fromhex(body)
    assert binascii.crc_hqx(payload, 0xFFFF) == crc  # the stdlib's CRC, not ours
    assert Packet(seq, type_, bytes.fromhex(body)).to_wire().hex() == wire
    assert FrameDecoder().feed(bytes.fromhex(wire)) == [Packet(seq, type_, bytes.fromhex(body))]


def test_messages_encode_to_the_hand_frames() -> None:
    assert encode_frame(2, Ping()).hex() == "0502022f5b00"
    assert encode_frame(3, Drive(200, 200)).hex() == "040303c802c803b88700"
    assert encode_frame(0, Event(EventCode.BOOT, 1, 0)).hex() == "01048604010103841c00"
    assert encode_frame(0, Nak(0, ErrorCode.BAD_CRC)).hex() == "010281020103b18900"


# --- packets -----------------------------------------------------------------------------


def test_packet_crc_is_little_endian() -> None:
    raw = Packet(2, 0x02).to_bytes()
    assert raw == bytes.fromhex("02022f5b")


def test_packet_limits() -> None:
    Packet(255, 255, bytes(MAX_BODY))
    with pytest.raises(ValueError, match="at most 48"):
        Packet(1, 1, bytes(MAX_BODY + 1))
    with pytest.raises(ValueError):
        Packet(256, 1)
    assert len(Packet(1, 1, bytes(MAX_BODY)).to_wire()) == MAX_ENCODED + 1


def test_decode_packet_errors() -> None:
    assert decode_packet(b"\x01\x02\x03") is ErrorCode.FRAME_TOO_SHORT
    good = Packet(9, 0x0B).to_bytes()
    assert decode_packet(good) == Packet(9, 0x0B)
    assert decode_packet(good[:-1] + bytes([good[-1] ^ 0x80])) is ErrorCode.BAD_CRC


# --- streaming decoder -------------------------------------------------------------------


def test_decoder_ignores_empty_frames() -> None:
    assert FrameDecoder().feed(b"\x00\x00\x00") == []


def test_decoder_keeps_partial_frames_across_feeds() -> None:
    wire = encode_frame(5, Drive(-1, 1))
    decoder = FrameDecoder()
    assert [item for byte in wire for item in decoder.feed(bytes([byte]))] == [
        Packet(5, MsgType.DRIVE, Drive(-1, 1).encode_body())
    ]


def test_decoder_too_long_fires_at_the_54th_byte() -> None:
    decoder = FrameDecoder()
    assert decoder.feed(b"\x01" * (TOO_LONG_AT - 1)) == []
    assert decoder.feed(b"\x01") == [ErrorCode.FRAME_TOO_LONG]
    assert decoder.feed(b"\x01" * 500) == []  # still discarding: one error per frame
    assert decoder.feed(b"\x00") == []  # the delimiter ends the discard silently
    assert decoder.feed(encode_frame(1, Ping())) == [Packet(1, MsgType.PING)]


def test_decoder_53_bytes_are_still_decoded() -> None:
    assert FrameDecoder().feed(b"\x01" * MAX_ENCODED + b"\x00") == [ErrorCode.BAD_CRC]


def test_decoder_reset_drops_partial_frame() -> None:
    decoder = FrameDecoder()
    decoder.feed(encode_frame(1, Ping())[:-2])
    decoder.reset()
    assert decoder.feed(encode_frame(2, Ping())) == [Packet(2, MsgType.PING)]


def _random_packet(rng: random.Random) -> Packet:
    body = bytes(rng.choice((0, rng.randrange(256))) for _ in range(rng.randrange(MAX_BODY + 1)))
    return Packet(rng.randrange(256), rng.randrange(256), body)


def test_property_random_packets_round_trip() -> None:
    rng = random.Random(7)
    for _ in range(3000):
        packet = _random_packet(rng)
        wire = packet.to_wire()
        assert wire.count(0) == 1 and wire[-1] == 0
        assert len(wire) <= MAX_ENCODED + 1
        assert FrameDecoder().feed(wire) == [packet]


def test_property_garbage_never_crashes_and_resync_always_works() -> None:
    rng = random.Random(11)
    for _ in range(3000):
        garbage = bytes(rng.choice((0, rng.randrange(256), rng.randrange(1, 256)))
                        for _ in range(rng.randrange(200)))  # fmt: skip
        packet = _random_packet(rng)
        decoder = FrameDecoder()
        out = decoder.feed(garbage)
        assert all(isinstance(item, Packet | ErrorCode) for item in out)
        assert all(item.is_frame_error for item in out if isinstance(item, ErrorCode))
        out = decoder.feed(b"\x00" + packet.to_wire())
        assert out[-1] == packet


def test_property_chunking_does_not_change_the_result() -> None:
    rng = random.Random(5)
    for _ in range(300):
        stream = b"".join(
            _random_packet(rng).to_wire()
            if rng.random() < 0.7
            else rng.randbytes(rng.randrange(80))
            for _ in range(rng.randrange(1, 8))
        )
        whole = FrameDecoder().feed(stream)
        decoder, pieces, i = FrameDecoder(), [], 0
        while i < len(stream):
            n = rng.randrange(1, 20)
            pieces += decoder.feed(stream[i : i + n])
            i += n
        assert pieces == whole


# --- messages ----------------------------------------------------------------------------


def _block(encoders: bool) -> StatusBlock:
    return StatusBlock(
        uptime_ms=0xFFFFFFFF, target_left=-255, target_right=255, outputs=(1, -2, 3, -4),
        servo_deg=180, flags=0x3F, link_age_ms=65535, frames_ok=1, crc_errors=2,
        framing_errors=3, command_errors=4, watchdog_trips=5, rx_bytes=6,
        ticks_left=-(2**31) if encoders else None, ticks_right=2**31 - 1 if encoders else None,
    )  # fmt: skip


def test_status_block_sizes_and_round_trip() -> None:
    for encoders, size in ((False, 34), (True, 42)):
        block = _block(encoders)
        data = block.encode()
        assert len(data) == size
        assert StatusBlock.decode(data) == block
    with pytest.raises(MessageError, match="expected 34 or 42"):
        StatusBlock.decode(bytes(35))


def test_status_block_layout_by_hand() -> None:
    data = _block(False).encode()
    assert data[0:4] == b"\xff\xff\xff\xff"  # u32 uptime
    assert data[4:6] == b"\x01\xff"  # i16 -255
    assert data[8:16] == bytes.fromhex("0100feff0300fcff")  # outputs M1..M4
    assert data[16] == 180 and data[17] == 0x3F
    assert data[30:34] == b"\x06\x00\x00\x00"  # u32 rx_bytes


def test_every_message_round_trips() -> None:
    samples = {
        MsgType.ACK: Ack(MsgType.STOP, 1),
        MsgType.NAK: Nak(MsgType.DRIVE, ErrorCode.OUT_OF_RANGE, 1),
        MsgType.HELLO_INFO: HelloInfo(1, 2, 3, 4, Capability.ENCODERS, 8, 48),
        MsgType.STATUS_INFO: StatusInfo(_block(False)),
        MsgType.TELEMETRY_REPORT: TelemetryReport(_block(True)),
        MsgType.CONFIG_SET: ConfigSet(ConfigKey.MAP_M1, PortMapping.UNUSED),
    }
    for type_, cls in MESSAGE_CLASSES.items():
        message = samples.get(type_)
        if message is None:
            message = cls(*(1 for _ in dataclasses.fields(cls)))
        assert message.TYPE is type_
        assert decode_message(type_, message.encode_body()) == message


def test_decode_message_rejects_bad_lengths_and_types() -> None:
    with pytest.raises(MessageError, match="DRIVE body is 3 bytes, expected 4"):
        decode_message(MsgType.DRIVE, b"\x00\x00\x00")
    with pytest.raises(MessageError, match="unknown message type 0x3f"):
        decode_message(0x3F, b"")


def test_encode_refuses_values_that_do_not_fit_the_wire_type() -> None:
    Drive(300, -300).encode_body()  # out of protocol range, but fits an i16: allowed
    with pytest.raises(ValueError, match="does not fit the DRIVE body"):
        Drive(40000, 0).encode_body()


def test_codes_mirror_protocol_md() -> None:
    assert [e.value for e in ErrorCode] == list(range(1, 11))
    assert [e for e in ErrorCode if e.is_frame_error] == [
        ErrorCode.BAD_CRC, ErrorCode.FRAME_TOO_LONG, ErrorCode.FRAME_TOO_SHORT, ErrorCode.BAD_COBS
    ]  # fmt: skip
    assert ConfigKey.RAMP_RATE.minimum == 1 and ConfigKey.RAMP_RATE.maximum == 5000
    assert ConfigKey.RAMP_RATE.default == 600
    assert [k.default for k in ConfigKey] == [
        600, 250, 100, 100, 1, 1, 0, 0, 0, 180, 115, 170, 50, 500, 255
    ]  # fmt: skip
    assert ConfigKey.SERVO_MIN_DEG.constraint == "0..180, ≤ every pan preset"
