"""Numeric codes of the floorbot serial protocol v1 (docs/protocol.md §3, §5, §7).

Message types, error codes (mirroring firmware/lib/protocol/errors.h), event codes,
capability and flag bits, and the configuration keys with their ranges and defaults. The
firmware sends codes only; the human text lives in :mod:`floorbot.link.errors`.
"""

from __future__ import annotations

from enum import IntEnum, IntFlag
from typing import NamedTuple

PROTOCOL_VERSION = 1  # docs/protocol.md version this companion speaks


class MsgType(IntEnum):
    """Packet ``type`` byte (§3). Commands are 0x01..0x3F, replies and events 0x80..0xBF."""

    HELLO = 0x01
    PING = 0x02
    DRIVE = 0x03
    STOP = 0x04
    ESTOP = 0x05
    ESTOP_CLEAR = 0x06
    PAN = 0x07
    LOOK = 0x08
    CONFIG_SET = 0x09
    CONFIG_GET = 0x0A
    STATUS = 0x0B
    TELEMETRY = 0x0C  # the command that sets the telemetry period
    MOTOR_TEST = 0x0D
    CONFIG_RESET = 0x0E
    BYE = 0x0F  # a normal end of the session (capability GOODBYE)
    ACK = 0x80
    NAK = 0x81
    HELLO_INFO = 0x82
    CONFIG_VALUE = 0x83
    STATUS_INFO = 0x84
    TELEMETRY_REPORT = 0x85  # protocol.md calls it TELEMETRY too: the unsolicited status block
    EVENT = 0x86


class ErrorCode(IntEnum):
    """``NAK.error`` (§5), mirroring firmware/lib/protocol/errors.h."""

    BAD_CRC = 1
    FRAME_TOO_LONG = 2
    FRAME_TOO_SHORT = 3
    BAD_COBS = 4
    UNKNOWN_TYPE = 5
    BAD_LENGTH = 6
    OUT_OF_RANGE = 7
    ESTOP_ACTIVE = 8
    BAD_KEY = 9
    NO_SESSION = 10

    @property
    def is_frame_error(self) -> bool:
        """True for the errors of §1, whose NAK has seq 0 and rejected_type 0."""
        return self <= ErrorCode.BAD_COBS


class EventCode(IntEnum):
    """``EVENT.event`` (§3)."""

    PAN_SETTLED = 1  # arg8 = angle [deg]
    LINK_LOST = 2  # arg16 = ms since the last valid frame
    ESTOP_LATCHED = 3
    BOOT = 4  # arg8 = reset cause (ResetCause bits)
    REPLIES_DROPPED = 5  # arg16 = replies dropped since the last such event (saturating)


class Capability(IntFlag):
    """``HELLO_INFO.capabilities`` bits (§3)."""

    ENCODERS = 0x0001
    SIMULATED = 0x0002
    HW_WATCHDOG = 0x0004
    MOTOR_TEST = 0x0008
    GOODBYE = 0x0010  # BYE is implemented


class ResetCause(IntFlag):
    """``HELLO_INFO.reset_cause`` and ``EVENT BOOT`` arg8: the AVR MCUSR bits (§3)."""

    POWER_ON = 0x01
    EXTERNAL = 0x02
    BROWN_OUT = 0x04
    WATCHDOG = 0x08


class StatusFlag(IntFlag):
    """Status block ``flags`` (§3)."""

    PAN_SETTLED = 0x01
    ESTOP_LATCHED = 0x02
    LINK_OK = 0x04
    WATCHDOG_STOPPED = 0x08  # cleared by the next DRIVE
    MOTOR_TEST_ACTIVE = 0x10
    TELEMETRY_ON = 0x20


class AckFlag(IntFlag):
    """``ACK.flags`` (§3)."""

    DUPLICATE = 0x01  # the command was seen before and not executed again


class LookPreset(IntEnum):
    """``LOOK.preset`` (§3)."""

    CENTRE = 0
    LEFT = 1
    RIGHT = 2


class PortMapping(IntEnum):
    """Value of the ``MAP_M1..MAP_M4`` keys: which side drives a motor port (§7)."""

    LEFT = 0
    RIGHT = 1
    LEFT_INVERTED = 2
    RIGHT_INVERTED = 3
    UNUSED = 4

    @property
    def label(self) -> str:
        """The spelling in robot profile files ("left-inverted")."""
        return self.name.lower().replace("_", "-")

    @classmethod
    def from_label(cls, label: str) -> PortMapping:
        """Inverse of :attr:`label`; raises ValueError for an unknown label."""
        for mapping in cls:
            if mapping.label == label:
                return mapping
        raise ValueError(label)

    @property
    def is_left(self) -> bool:
        """True for a port on the left side."""
        return self in (PortMapping.LEFT, PortMapping.LEFT_INVERTED)

    @property
    def inverted(self) -> bool:
        """True when a positive output turns the port's wheel backwards."""
        return self in (PortMapping.LEFT_INVERTED, PortMapping.RIGHT_INVERTED)


class _KeySpec(NamedTuple):
    minimum: int
    maximum: int
    default: int
    unit: str


class ConfigKey(IntEnum):
    """``CONFIG_SET``/``CONFIG_GET`` keys (§7), with ``minimum``, ``maximum``, ``default``.

    The servo keys have a second, dynamic constraint: SERVO_MIN_DEG ≤ every preset ≤
    SERVO_MAX_DEG (see ``constraint``).
    """

    RAMP_RATE = 1
    WATCHDOG_MS = 2
    TRIM_LEFT_PCT = 3
    TRIM_RIGHT_PCT = 4
    MAP_M1 = 5
    MAP_M2 = 6
    MAP_M3 = 7
    MAP_M4 = 8
    SERVO_MIN_DEG = 9
    SERVO_MAX_DEG = 10
    PAN_CENTRE_DEG = 11
    PAN_LEFT_DEG = 12
    PAN_RIGHT_DEG = 13
    PAN_SETTLE_MS = 14
    MAX_OUTPUT = 15

    @property
    def minimum(self) -> int:
        """Smallest accepted value, in the key's unit."""
        return _KEY_SPECS[self].minimum

    @property
    def maximum(self) -> int:
        """Largest accepted value, in the key's unit."""
        return _KEY_SPECS[self].maximum

    @property
    def default(self) -> int:
        """Value after boot and after CONFIG_RESET."""
        return _KEY_SPECS[self].default

    @property
    def unit(self) -> str:
        """The unit of the value, as §7 states it."""
        return _KEY_SPECS[self].unit

    @property
    def constraint(self) -> str:
        """The key's range as a user reads it: "1..5000", "0..180, ≤ every pan preset"."""
        text = f"{self.minimum}..{self.maximum}"
        if self is ConfigKey.SERVO_MIN_DEG:
            text += ", ≤ every pan preset"
        elif self is ConfigKey.SERVO_MAX_DEG:
            text += ", ≥ every pan preset"
        elif self in _PRESET_KEYS:
            text += ", within SERVO_MIN_DEG..SERVO_MAX_DEG"
        return text


_KEY_SPECS: dict[ConfigKey, _KeySpec] = {
    ConfigKey.RAMP_RATE: _KeySpec(1, 5000, 600, "output units per second"),
    ConfigKey.WATCHDOG_MS: _KeySpec(50, 2000, 250, "ms"),
    ConfigKey.TRIM_LEFT_PCT: _KeySpec(50, 150, 100, "% of the left target"),
    ConfigKey.TRIM_RIGHT_PCT: _KeySpec(50, 150, 100, "% of the right target"),
    ConfigKey.MAP_M1: _KeySpec(0, 4, PortMapping.RIGHT, "port mapping"),
    ConfigKey.MAP_M2: _KeySpec(0, 4, PortMapping.RIGHT, "port mapping"),
    ConfigKey.MAP_M3: _KeySpec(0, 4, PortMapping.LEFT, "port mapping"),
    ConfigKey.MAP_M4: _KeySpec(0, 4, PortMapping.LEFT, "port mapping"),
    ConfigKey.SERVO_MIN_DEG: _KeySpec(0, 180, 0, "deg"),
    ConfigKey.SERVO_MAX_DEG: _KeySpec(0, 180, 180, "deg"),
    ConfigKey.PAN_CENTRE_DEG: _KeySpec(0, 180, 115, "deg"),
    ConfigKey.PAN_LEFT_DEG: _KeySpec(0, 180, 170, "deg"),
    ConfigKey.PAN_RIGHT_DEG: _KeySpec(0, 180, 50, "deg"),
    ConfigKey.PAN_SETTLE_MS: _KeySpec(0, 5000, 500, "ms"),
    ConfigKey.MAX_OUTPUT: _KeySpec(1, 255, 255, "output units"),  # 0 would move nothing
}
_PRESET_KEYS = (ConfigKey.PAN_CENTRE_DEG, ConfigKey.PAN_LEFT_DEG, ConfigKey.PAN_RIGHT_DEG)

DRIVE_LIMIT = 255  # [output units] |DRIVE.left|, |DRIVE.right|, |MOTOR_TEST.value| maximum
MOTOR_PORTS = 4  # M1..M4
TELEMETRY_PERIOD_MIN_MS = 20  # [ms] fastest telemetry period; 0 = off
TELEMETRY_PERIOD_MAX_MS = 5000  # [ms]
