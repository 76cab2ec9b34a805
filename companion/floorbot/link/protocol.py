"""Message bodies of the floorbot serial protocol v1 (docs/protocol.md §3).

Pure codecs, no I/O. Every message is a frozen dataclass holding the *wire* values (firmware
units: drive −255..255, degrees, milliseconds); conversion to SI happens in
:mod:`floorbot.link.robot` and :mod:`floorbot.link.units` only. Encoding packs exactly the
fields given (a field must fit its wire type, but protocol ranges such as −255..255 are the
receiver's to check, so tests can build out-of-range commands); decoding checks the body
length exactly.
"""

from __future__ import annotations

import dataclasses
import struct
from dataclasses import dataclass
from typing import ClassVar, TypeVar

from floorbot.link.codes import PROTOCOL_VERSION, AckFlag, MsgType


class MessageError(ValueError):
    """A CRC-valid packet whose type is unknown or whose body does not fit its type."""


_M = TypeVar("_M", bound="Message")


@dataclass(frozen=True)
class Message:
    """Base of every message: a fixed-layout body packed with ``struct`` (little-endian)."""

    TYPE: ClassVar[MsgType]
    FORMAT: ClassVar[str] = "<"  # struct format of the body, fields in declaration order

    def encode_body(self) -> bytes:
        """The body bytes of this message.

        Raises:
            ValueError: a field does not fit its wire type (e.g. 70000 in an i16).
        """
        try:
            return struct.pack(self.FORMAT, *dataclasses.astuple(self))
        except struct.error as exc:
            raise ValueError(f"{self!r} does not fit the {self.TYPE.name} body: {exc}") from exc

    @classmethod
    def decode_body(cls: type[_M], body: bytes) -> _M:
        """The message of this type whose body is ``body``.

        Raises:
            MessageError: the body length is not the one the type fixes.
        """
        expected = struct.calcsize(cls.FORMAT)
        if len(body) != expected:
            raise MessageError(f"{cls.TYPE.name} body is {len(body)} bytes, expected {expected}")
        return cls(*struct.unpack(cls.FORMAT, body))


# --- commands (companion -> firmware) -----------------------------------------------------


@dataclass(frozen=True)
class Hello(Message):
    """Handshake; the firmware answers HELLO_INFO."""

    TYPE = MsgType.HELLO
    FORMAT = "<B"
    protocol_version: int = PROTOCOL_VERSION


@dataclass(frozen=True)
class Ping(Message):
    """Heartbeat: only feeds the link watchdog."""

    TYPE = MsgType.PING


@dataclass(frozen=True)
class Drive(Message):
    """Side targets [output units, −255..255], before trim."""

    TYPE = MsgType.DRIVE
    FORMAT = "<hh"
    left: int
    right: int


@dataclass(frozen=True)
class Stop(Message):
    """Every target and output to 0 at once."""

    TYPE = MsgType.STOP


@dataclass(frozen=True)
class EStop(Message):
    """STOP, and latch: DRIVE and MOTOR_TEST are refused until ESTOP_CLEAR."""

    TYPE = MsgType.ESTOP


@dataclass(frozen=True)
class EStopClear(Message):
    """Clear the e-stop latch (motors stay stopped)."""

    TYPE = MsgType.ESTOP_CLEAR


@dataclass(frozen=True)
class Pan(Message):
    """Servo to ``angle_deg`` [deg, servo position]."""

    TYPE = MsgType.PAN
    FORMAT = "<B"
    angle_deg: int


@dataclass(frozen=True)
class Look(Message):
    """Servo to a preset (LookPreset value)."""

    TYPE = MsgType.LOOK
    FORMAT = "<B"
    preset: int


@dataclass(frozen=True)
class ConfigSet(Message):
    """Set configuration ``key`` (ConfigKey value) to ``value`` [the key's unit]."""

    TYPE = MsgType.CONFIG_SET
    FORMAT = "<Bh"
    key: int
    value: int


@dataclass(frozen=True)
class ConfigGet(Message):
    """Read configuration ``key``; the firmware answers CONFIG_VALUE."""

    TYPE = MsgType.CONFIG_GET
    FORMAT = "<B"
    key: int


@dataclass(frozen=True)
class StatusRequest(Message):
    """Ask for the status block; the firmware answers STATUS_INFO."""

    TYPE = MsgType.STATUS


@dataclass(frozen=True)
class SetTelemetry(Message):
    """Telemetry period [ms]: 0 = off, else 20..5000."""

    TYPE = MsgType.TELEMETRY
    FORMAT = "<H"
    period_ms: int


@dataclass(frozen=True)
class MotorTest(Message):
    """Drive one port (0..3 = M1..M4) with ``value`` [output units], no mapping or trim."""

    TYPE = MsgType.MOTOR_TEST
    FORMAT = "<Bh"
    port: int
    value: int


@dataclass(frozen=True)
class ConfigReset(Message):
    """Every setting back to its default."""

    TYPE = MsgType.CONFIG_RESET


@dataclass(frozen=True)
class Bye(Message):
    """A normal end of the session: stop, telemetry off, no motion before the next HELLO,
    and the silence after it is no watchdog trip."""

    TYPE = MsgType.BYE


# --- replies and events (firmware -> companion) -------------------------------------------


@dataclass(frozen=True)
class Ack(Message):
    """Success reply to ``acked_type``."""

    TYPE = MsgType.ACK
    FORMAT = "<BB"
    acked_type: int
    flags: int = 0

    @property
    def duplicate(self) -> bool:
        """The command was a retransmission and was not executed again."""
        return bool(self.flags & AckFlag.DUPLICATE)


@dataclass(frozen=True)
class Nak(Message):
    """Refusal of ``rejected_type`` with ``error`` (ErrorCode value) and its ``detail``."""

    TYPE = MsgType.NAK
    FORMAT = "<BBB"
    rejected_type: int
    error: int
    detail: int = 0


@dataclass(frozen=True)
class HelloInfo(Message):
    """Reply to HELLO: versions, capabilities (Capability bits), reset cause, max body."""

    TYPE = MsgType.HELLO_INFO
    FORMAT = "<BBBBHBB"
    protocol_version: int
    fw_major: int
    fw_minor: int
    fw_patch: int
    capabilities: int
    reset_cause: int
    max_body: int

    @property
    def firmware_version(self) -> str:
        """The firmware version as "major.minor.patch"."""
        return f"{self.fw_major}.{self.fw_minor}.{self.fw_patch}"


@dataclass(frozen=True)
class ConfigValue(Message):
    """Reply to CONFIG_GET."""

    TYPE = MsgType.CONFIG_VALUE
    FORMAT = "<Bh"
    key: int
    value: int


@dataclass(frozen=True)
class StatusBlock:
    """The status block of STATUS_INFO and TELEMETRY (§3), in firmware units.

    ``outputs`` are ports M1..M4 [output units, + = AFMotor FORWARD]; the counters wrap at
    2**16 (``rx_bytes`` at 2**32). ``ticks_*`` are None unless the firmware has ENCODERS.
    """

    uptime_ms: int
    target_left: int
    target_right: int
    outputs: tuple[int, int, int, int]
    servo_deg: int
    flags: int
    link_age_ms: int
    frames_ok: int
    crc_errors: int
    framing_errors: int
    command_errors: int
    watchdog_trips: int
    rx_bytes: int
    ticks_left: int | None = None
    ticks_right: int | None = None

    FORMAT: ClassVar[str] = "<Ihh4hBBHHHHHHI"
    ENCODERS_FORMAT: ClassVar[str] = "<ii"
    SIZE: ClassVar[int] = 34  # [bytes] without encoders
    SIZE_WITH_ENCODERS: ClassVar[int] = 42  # [bytes]

    def __post_init__(self) -> None:
        if (self.ticks_left is None) != (self.ticks_right is None):
            raise ValueError("ticks_left and ticks_right must both be given or both be None")

    def encode(self) -> bytes:
        """The 34-byte block, or 42 bytes with ticks."""
        try:
            data = struct.pack(
                self.FORMAT,
                self.uptime_ms,
                self.target_left,
                self.target_right,
                *self.outputs,
                self.servo_deg,
                self.flags,
                self.link_age_ms,
                self.frames_ok,
                self.crc_errors,
                self.framing_errors,
                self.command_errors,
                self.watchdog_trips,
                self.rx_bytes,
            )
            if self.ticks_left is not None and self.ticks_right is not None:
                data += struct.pack(self.ENCODERS_FORMAT, self.ticks_left, self.ticks_right)
        except struct.error as exc:
            raise ValueError(f"{self!r} does not fit the status block: {exc}") from exc
        return data

    @classmethod
    def decode(cls, data: bytes) -> StatusBlock:
        """Decode a 34- or 42-byte block.

        Raises:
            MessageError: any other length.
        """
        if len(data) not in (cls.SIZE, cls.SIZE_WITH_ENCODERS):
            raise MessageError(
                f"status block is {len(data)} bytes, expected {cls.SIZE} "
                f"or {cls.SIZE_WITH_ENCODERS} (with encoders)"
            )
        f = struct.unpack(cls.FORMAT, data[: cls.SIZE])
        ticks: tuple[int | None, int | None] = (None, None)
        if len(data) == cls.SIZE_WITH_ENCODERS:
            ticks = struct.unpack(cls.ENCODERS_FORMAT, data[cls.SIZE :])
        return cls(
            uptime_ms=f[0],
            target_left=f[1],
            target_right=f[2],
            outputs=(f[3], f[4], f[5], f[6]),
            servo_deg=f[7],
            flags=f[8],
            link_age_ms=f[9],
            frames_ok=f[10],
            crc_errors=f[11],
            framing_errors=f[12],
            command_errors=f[13],
            watchdog_trips=f[14],
            rx_bytes=f[15],
            ticks_left=ticks[0],
            ticks_right=ticks[1],
        )


_S = TypeVar("_S", bound="_StatusMessage")


@dataclass(frozen=True)
class _StatusMessage(Message):
    """A message whose body is the status block."""

    block: StatusBlock

    def encode_body(self) -> bytes:
        return self.block.encode()

    @classmethod
    def decode_body(cls: type[_S], body: bytes) -> _S:
        return cls(StatusBlock.decode(body))


@dataclass(frozen=True)
class StatusInfo(_StatusMessage):
    """Reply to STATUS."""

    TYPE = MsgType.STATUS_INFO


@dataclass(frozen=True)
class TelemetryReport(_StatusMessage):
    """Unsolicited status block, every telemetry period (protocol.md: type TELEMETRY)."""

    TYPE = MsgType.TELEMETRY_REPORT


@dataclass(frozen=True)
class Event(Message):
    """Unsolicited event (EventCode value) with its two arguments (§3 Events)."""

    TYPE = MsgType.EVENT
    FORMAT = "<BBh"
    event: int
    arg8: int = 0
    arg16: int = 0


MESSAGE_CLASSES: dict[MsgType, type[Message]] = {
    cls.TYPE: cls
    for cls in (
        Hello, Ping, Drive, Stop, EStop, EStopClear, Pan, Look, ConfigSet, ConfigGet,
        StatusRequest, SetTelemetry, MotorTest, ConfigReset, Bye,
        Ack, Nak, HelloInfo, ConfigValue, StatusInfo, TelemetryReport, Event,
    )
}  # fmt: skip

# The reply a command gets when it succeeds (a NAK is always possible instead).
REPLY_TO: dict[MsgType, MsgType] = {t: MsgType.ACK for t in MsgType if t < 0x40} | {
    MsgType.HELLO: MsgType.HELLO_INFO,
    MsgType.CONFIG_GET: MsgType.CONFIG_VALUE,
    MsgType.STATUS: MsgType.STATUS_INFO,
}

UNSOLICITED = frozenset({MsgType.TELEMETRY_REPORT, MsgType.EVENT})


def is_command(type_: int) -> bool:
    """True for the command range 0x01..0x3F."""
    return 0x01 <= type_ <= 0x3F


def decode_message(type_: int, body: bytes) -> Message:
    """The message a packet of ``type_`` with ``body`` holds.

    Raises:
        MessageError: unknown type, or a body that does not fit the type.
    """
    try:
        cls = MESSAGE_CLASSES[MsgType(type_)]
    except ValueError:
        raise MessageError(f"unknown message type 0x{type_:02x}") from None
    return cls.decode_body(body)
