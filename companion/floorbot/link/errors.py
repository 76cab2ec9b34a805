"""Human text of the protocol's error codes (docs/protocol.md §5).

The firmware sends only ``NAK(rejected_type, error, detail)``; the companion owns the text.
The text can be specific because the companion knows the command the NAK answers:
``OUT_OF_RANGE`` with detail 1 on ``CONFIG_SET(RAMP_RATE, 0)`` reads
"value out of range for key RAMP_RATE (1..5000): sent 0".
"""

from __future__ import annotations

import dataclasses

from floorbot.errors import LinkError
from floorbot.link.codes import (
    DRIVE_LIMIT,
    MOTOR_PORTS,
    TELEMETRY_PERIOD_MAX_MS,
    TELEMETRY_PERIOD_MIN_MS,
    ConfigKey,
    ErrorCode,
    MsgType,
)
from floorbot.link.protocol import ConfigSet, Message, Nak

ERROR_TEXT: dict[ErrorCode, str] = {
    ErrorCode.BAD_CRC: "a frame arrived with a bad CRC (noise on the line or a baud-rate mismatch)",
    ErrorCode.FRAME_TOO_LONG: "a frame ran past 53 bytes without a 0x00 delimiter",
    ErrorCode.FRAME_TOO_SHORT: "a frame decoded to fewer than the 4 bytes of seq, type and CRC",
    ErrorCode.BAD_COBS: "a frame was not valid COBS (a code byte pointed past its end)",
    ErrorCode.UNKNOWN_TYPE: "the firmware does not know this command",
    ErrorCode.BAD_LENGTH: "the command's body has the wrong length",
    ErrorCode.OUT_OF_RANGE: "a field is out of range",
    ErrorCode.ESTOP_ACTIVE: "the e-stop is latched: clear it first",
    ErrorCode.BAD_KEY: "unknown configuration key",
    ErrorCode.NO_SESSION: "the firmware has rebooted and refuses to move before a new handshake",
}

# Field names and ranges, per command, in body order: OUT_OF_RANGE's detail indexes these.
_FIELDS: dict[MsgType, tuple[tuple[str, str], ...]] = {
    MsgType.DRIVE: (
        ("left drive value", f"-{DRIVE_LIMIT}..{DRIVE_LIMIT}"),
        ("right drive value", f"-{DRIVE_LIMIT}..{DRIVE_LIMIT}"),
    ),
    MsgType.PAN: (("pan angle [deg]", "SERVO_MIN_DEG..SERVO_MAX_DEG"),),
    MsgType.LOOK: (("look preset", "0 centre, 1 left, 2 right"),),
    MsgType.TELEMETRY: (
        (
            "telemetry period [ms]",
            f"0 = off, or {TELEMETRY_PERIOD_MIN_MS}..{TELEMETRY_PERIOD_MAX_MS}",
        ),
    ),
    MsgType.MOTOR_TEST: (
        ("motor port", f"0..{MOTOR_PORTS - 1} = M1..M{MOTOR_PORTS}"),
        ("motor test value", f"-{DRIVE_LIMIT}..{DRIVE_LIMIT}"),
    ),
    MsgType.CONFIG_SET: (("configuration key", "a key of docs/protocol.md §7"), ("value", "")),
}


def _type_name(type_: int) -> str:
    try:
        return MsgType(type_).name
    except ValueError:
        return f"type 0x{type_:02x}"


def _key_name(key: int) -> str:
    try:
        return ConfigKey(key).name
    except ValueError:
        return str(key)


def _out_of_range(rejected_type: int, detail: int, command: Message | None) -> str:
    if isinstance(command, ConfigSet) and detail == 1:
        try:
            key = ConfigKey(command.key)
        except ValueError:
            return f"value out of range for key {command.key}: sent {command.value}"
        return f"value out of range for key {key.name} ({key.constraint}): sent {command.value}"
    try:
        fields = _FIELDS[MsgType(rejected_type)]
        name, allowed = fields[detail]
    except (ValueError, KeyError, IndexError):
        return f"field {detail} of {_type_name(rejected_type)} is out of range"
    sent = ""
    if command is not None and rejected_type == command.TYPE:
        values = [getattr(command, f.name) for f in dataclasses.fields(command)]
        if detail < len(values):
            sent = f": sent {values[detail]}"
    return f"{name} out of range ({allowed}){sent}"


def describe_error(
    error: int, detail: int = 0, rejected_type: int = 0, command: Message | None = None
) -> str:
    """The human text of ``error`` with its ``detail``.

    Args:
        error: ErrorCode value (an unknown code gets a generic text).
        detail: NAK detail byte: expected length, field index or key, depending on error.
        rejected_type: the command type the NAK refuses (0 for a frame-level error).
        command: the command the NAK answers, when known, for field values and key names.
    """
    try:
        code = ErrorCode(error)
    except ValueError:
        return (
            f"unknown error code {error} (detail {detail}): "
            "is this companion older than the firmware?"
        )
    if code is ErrorCode.BAD_LENGTH:
        return f"{ERROR_TEXT[code]} (the firmware expects {detail} bytes)"
    if code is ErrorCode.OUT_OF_RANGE:
        return _out_of_range(rejected_type, detail, command)
    if code is ErrorCode.BAD_KEY:
        return f"{ERROR_TEXT[code]} {detail} (keys are 1..{len(ConfigKey)})"
    return ERROR_TEXT[code]


def describe_nak(nak: Nak, command: Message | None = None) -> str:
    """The human text of ``nak``; ``command`` is the command it answers, when known."""
    return describe_error(nak.error, nak.detail, nak.rejected_type, command)


class CommandRejected(LinkError):  # noqa: N818 (the name the project's API uses)
    """The firmware refused a command with a NAK.

    Attributes:
        nak: the NAK received.
        command: the command it refused.
    """

    def __init__(self, nak: Nak, command: Message) -> None:
        self.nak = nak
        self.command = command
        super().__init__(f"the firmware rejected {command.TYPE.name}: {describe_nak(nak, command)}")
