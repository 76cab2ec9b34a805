"""The companion's protocol tables are the firmware's: every numeric code in the C++
headers (firmware/lib/protocol/*.h, settings.h) has the same name and value in
floorbot.link.codes, and the other way round."""

from __future__ import annotations

import re
from enum import IntEnum, IntFlag
from pathlib import Path

import pytest

from floorbot.link.codes import Capability, ConfigKey, ErrorCode, EventCode, MsgType

FIRMWARE_LIB = Path(__file__).resolve().parents[3] / "firmware" / "lib"

# The one name that differs on purpose: 0x85 is TELEMETRY_REPORT in Python, because
# TELEMETRY is already the command 0x0C.
RENAMED = {"REP_TELEMETRY": "TELEMETRY_REPORT"}


def _snake(camel: str) -> str:
    return re.sub(r"(?<!^)(?=[A-Z])", "_", camel).upper()


def _cpp_enum(header: str, enum_name: str, prefix: str) -> dict[str, int]:
    """The enumerators of ``enum enum_name`` in a firmware header, names in UPPER_SNAKE."""
    text = (FIRMWARE_LIB / header).read_text()
    block = re.search(rf"enum {enum_name}\b[^{{]*\{{(.*?)\}};", text, re.S)
    assert block, f"no enum {enum_name} in {header}"
    pairs = re.findall(rf"\b{prefix}(\w+) = (0x[0-9A-Fa-f]+|\d+)", block.group(1))
    return {_snake(name): int(value, 0) for name, value in pairs}


def _py_enum(enum: type[IntEnum] | type[IntFlag]) -> dict[str, int]:
    return {name: int(member.value) for name, member in enum.__members__.items()}


@pytest.mark.parametrize(
    ("header", "enum_name", "prefix", "enum"),
    [
        ("protocol/errors.h", "Error", "kErr", ErrorCode),
        ("protocol/messages.h", "Event", "kEvent", EventCode),
        ("protocol/messages.h", "Capability", "kCap", Capability),
        ("settings/settings.h", "Key", "k", ConfigKey),
    ],
)
def test_enum_mirrors_the_firmware(
    header: str, enum_name: str, prefix: str, enum: type[IntEnum]
) -> None:
    cpp = _cpp_enum(header, enum_name, prefix)
    cpp.pop("NONE", None)  # kErrNone: "no error" is never sent
    cpp.pop("KEY_END", None)  # the sentinel one past the last key
    assert cpp == _py_enum(enum)


def test_message_types_mirror_the_firmware() -> None:
    commands = _cpp_enum("protocol/messages.h", "Command", "kCmd")
    replies = {
        RENAMED.get("REP_" + name, name): v
        for name, v in _cpp_enum("protocol/messages.h", "Reply", "kRep").items()
    }
    assert {**commands, **replies} == _py_enum(MsgType)
