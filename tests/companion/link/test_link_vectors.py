"""The shared vectors file, tests/vectors/protocol_v1.txt (docs/protocol.md §8).

The parser here is deliberately dumb, as a C++ one would be: split on single spaces.
"""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path
from types import ModuleType

import pytest

from floorbot.link import cobs
from floorbot.link.codes import ErrorCode, MsgType
from floorbot.link.crc import crc16
from floorbot.link.framing import FrameDecoder, Packet
from floorbot.link.protocol import MESSAGE_CLASSES, decode_message

VECTORS_DIR = Path(__file__).resolve().parents[2] / "vectors"
VECTORS = VECTORS_DIR / "protocol_v1.txt"
FIELD_COUNT = {"crc": 3, "cobs": 3, "frame": 6, "reject": 4, "stream": 4}


def _hex(field: str) -> bytes:
    return b"" if field == "-" else bytes.fromhex(field)


def _lines() -> list[list[str]]:
    out = []
    for raw in VECTORS.read_text(encoding="ascii").splitlines():
        line = raw.split("#", 1)[0]
        if line.strip():
            out.append(line.split(" "))
    return out


def _of_kind(kind: str) -> list[list[str]]:
    return [fields for fields in _lines() if fields[0] == kind]


def _frames() -> dict[str, Packet]:
    return {
        name: Packet(int(seq), int(type_, 16), _hex(body))
        for _, name, seq, type_, body, _wire in _of_kind("frame")
    }


def _load_generator() -> ModuleType:
    path = VECTORS_DIR / "generate_protocol_v1.py"
    spec = importlib.util.spec_from_file_location("generate_protocol_v1", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_file_is_what_the_generator_writes() -> None:
    assert VECTORS.read_text(encoding="ascii") == _load_generator().render()


def test_format_is_strict() -> None:
    hex_field = re.compile(r"^(-|([0-9a-f]{2})+)$")
    text = VECTORS.read_text(encoding="ascii")
    assert "\r" not in text and "\t" not in text
    for fields in _lines():
        assert fields[0] in FIELD_COUNT, fields
        assert len(fields) == FIELD_COUNT[fields[0]], fields
        assert all(fields), f"empty field (double space?) in {fields}"
    for _, _, crc in _of_kind("crc"):
        assert re.fullmatch(r"[0-9a-f]{4}", crc)
    for _, packet, encoded in _of_kind("cobs"):
        assert hex_field.match(packet) and hex_field.match(encoded)
    for _, name, seq, type_, body, wire in _of_kind("frame"):
        assert re.fullmatch(r"[a-z0-9_]+", name) and re.fullmatch(r"[0-9a-f]{2}", type_)
        assert 0 <= int(seq) <= 255 and str(int(seq)) == seq
        assert hex_field.match(body) and hex_field.match(wire)
    names = [fields[1] for fields in _lines() if fields[0] != "crc" and fields[0] != "cobs"]
    assert len(names) == len(set(names)), "names must be unique"


def test_crc_lines() -> None:
    lines = _of_kind("crc")
    assert ["crc", "123456789", "29b1"] in lines
    for _, text, crc in lines:
        assert crc16(text.encode("ascii")) == int(crc, 16)


def test_cobs_lines() -> None:
    lines = _of_kind("cobs")
    assert ["cobs", "-", "01"] in lines
    for _, packet, encoded in lines:
        assert cobs.encode(_hex(packet)) == _hex(encoded)
        assert cobs.decode(_hex(encoded)) == _hex(packet)


def test_frame_lines_both_directions() -> None:
    for _, name, seq, type_, body, wire in _of_kind("frame"):
        packet = Packet(int(seq), int(type_, 16), _hex(body))
        assert packet.to_wire() == _hex(wire), name
        assert FrameDecoder().feed(_hex(wire)) == [packet], name


def test_frame_lines_cover_every_message_type() -> None:
    covered = {packet.type for packet in _frames().values()}
    assert set(MsgType) <= covered
    for name, packet in _frames().items():
        if packet.type in MESSAGE_CLASSES:  # max_packet uses an unassigned type
            message = decode_message(packet.type, packet.body)
            assert message.encode_body() == packet.body, name
    status_sizes = {len(p.body) for p in _frames().values() if p.type == MsgType.STATUS_INFO}
    assert status_sizes == {34, 42}


def test_reject_lines() -> None:
    lines = _of_kind("reject")
    assert {ErrorCode[error] for _, _, error, _ in lines} == {
        e for e in ErrorCode if e.is_frame_error
    }
    for _, name, error, wire in lines:
        assert FrameDecoder().feed(_hex(wire)) == [ErrorCode[error]], name


@pytest.mark.parametrize("chunk", [None, 1, 7])
def test_stream_lines(chunk: int | None) -> None:
    frames = _frames()
    for _, name, wire, expected in _of_kind("stream"):
        data = _hex(wire)
        decoder = FrameDecoder()
        step = chunk or len(data) or 1
        got = [item for i in range(0, len(data), step) for item in decoder.feed(data[i : i + step])]
        want = [] if expected == "-" else expected.split(",")
        assert [item.name if isinstance(item, ErrorCode) else item for item in got] == [
            ErrorCode[w].name if w.isupper() else frames[w] for w in want
        ], name
