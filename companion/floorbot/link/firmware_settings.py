"""The firmware's configuration (docs/protocol.md §7) in the companion's units.

:class:`FirmwareSettings` is what the Robot sends after every handshake. Its fields are
SI or dimensionless, except servo angles, which are servo positions [deg] (the servo's own
scale, as the profile's calibration measures them).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from floorbot.link.codes import DRIVE_LIMIT, ConfigKey, LookPreset, PortMapping
from floorbot.link.units import ms_to_seconds, output_to_duty, round_half_away, seconds_to_ms

PortMap = tuple[PortMapping, PortMapping, PortMapping, PortMapping]
"""Mapping of motor ports M1, M2, M3, M4, in that order."""

SEED_PORT_MAP: PortMap = (
    PortMapping.RIGHT,
    PortMapping.RIGHT,
    PortMapping.LEFT,
    PortMapping.LEFT,
)  # seed 002's wiring: right side on M1+M2, left side on M3+M4

_MAP_KEYS = (ConfigKey.MAP_M1, ConfigKey.MAP_M2, ConfigKey.MAP_M3, ConfigKey.MAP_M4)


@dataclass(frozen=True)
class FirmwareSettings:
    """Every §7 setting. The defaults are the firmware's own defaults.

    Attributes:
        ramp_rate_per_s: [1/s] how fast a port's output may change, in duty fraction per
            second (1.0 = zero to full PWM in 1 s); RAMP_RATE = this × 255, 1..5000.
        watchdog_s: [s] link watchdog timeout, 0.05..2.0.
        trim_left_pct, trim_right_pct: [%] scale of each side's target, 50..150.
        port_map: what each port M1..M4 drives.
        servo_min_deg, servo_max_deg: [deg] servo limits, 0..180.
        pan_centre_deg, pan_left_deg, pan_right_deg: [deg] servo presets, within the
            limits; left and right must lie on opposite sides of centre.
        pan_settle_s: [s] time from a pan command to a settled camera, 0..5.
        max_duty: cap on every port's output, as a duty fraction (0..1]: at least 1/255,
            since MAX_OUTPUT 0 would leave the robot unable to move.
    """

    ramp_rate_per_s: float = ConfigKey.RAMP_RATE.default / DRIVE_LIMIT
    watchdog_s: float = ms_to_seconds(ConfigKey.WATCHDOG_MS.default)
    trim_left_pct: int = ConfigKey.TRIM_LEFT_PCT.default
    trim_right_pct: int = ConfigKey.TRIM_RIGHT_PCT.default
    port_map: PortMap = SEED_PORT_MAP
    servo_min_deg: int = ConfigKey.SERVO_MIN_DEG.default
    servo_max_deg: int = ConfigKey.SERVO_MAX_DEG.default
    pan_centre_deg: int = ConfigKey.PAN_CENTRE_DEG.default
    pan_left_deg: int = ConfigKey.PAN_LEFT_DEG.default
    pan_right_deg: int = ConfigKey.PAN_RIGHT_DEG.default
    pan_settle_s: float = ms_to_seconds(ConfigKey.PAN_SETTLE_MS.default)
    max_duty: float = ConfigKey.MAX_OUTPUT.default / DRIVE_LIMIT

    def __post_init__(self) -> None:
        if len(self.port_map) != len(_MAP_KEYS):
            raise ValueError(f"port_map must map {len(_MAP_KEYS)} ports, got {self.port_map}")
        for key, value in self.to_config_values().items():
            name = _FIELD_OF_KEY[key]
            if not isinstance(value, int) or not key.minimum <= value <= key.maximum:
                raise ValueError(
                    f"{name}={getattr(self, name)!r} gives {key.name}={value!r}, expected an "
                    f"integer in {key.minimum}..{key.maximum} {key.unit}"
                )
        presets = (self.pan_centre_deg, self.pan_left_deg, self.pan_right_deg)
        if not all(self.servo_min_deg <= p <= self.servo_max_deg for p in presets):
            raise ValueError(
                f"pan presets {presets} [deg] must lie within the servo limits "
                f"{self.servo_min_deg}..{self.servo_max_deg} deg"
            )
        left_side = self.pan_left_deg - self.pan_centre_deg
        right_side = self.pan_right_deg - self.pan_centre_deg
        if left_side * right_side >= 0:
            raise ValueError(
                f"pan_left_deg {self.pan_left_deg} and pan_right_deg {self.pan_right_deg} must "
                f"lie on opposite sides of pan_centre_deg {self.pan_centre_deg}"
            )

    def to_config_values(self) -> dict[ConfigKey, int]:
        """The wire value of every key, in key order (ranges not checked here)."""
        values = {
            ConfigKey.RAMP_RATE: round_half_away(self.ramp_rate_per_s * DRIVE_LIMIT),
            ConfigKey.WATCHDOG_MS: seconds_to_ms(self.watchdog_s),
            ConfigKey.TRIM_LEFT_PCT: self.trim_left_pct,
            ConfigKey.TRIM_RIGHT_PCT: self.trim_right_pct,
        }
        values |= {key: int(m) for key, m in zip(_MAP_KEYS, self.port_map, strict=True)}
        values |= {
            ConfigKey.SERVO_MIN_DEG: self.servo_min_deg,
            ConfigKey.SERVO_MAX_DEG: self.servo_max_deg,
            ConfigKey.PAN_CENTRE_DEG: self.pan_centre_deg,
            ConfigKey.PAN_LEFT_DEG: self.pan_left_deg,
            ConfigKey.PAN_RIGHT_DEG: self.pan_right_deg,
            ConfigKey.PAN_SETTLE_MS: seconds_to_ms(self.pan_settle_s),
            ConfigKey.MAX_OUTPUT: round_half_away(self.max_duty * DRIVE_LIMIT),
        }
        return values

    @classmethod
    def from_config_values(cls, values: Mapping[ConfigKey, int]) -> FirmwareSettings:
        """Settings from wire values (e.g. read back with CONFIG_GET); missing keys default.

        Raises:
            ValueError: a value outside its key's range.
        """

        def v(key: ConfigKey) -> int:
            return values.get(key, key.default)

        m1, m2, m3, m4 = (PortMapping(v(key)) for key in _MAP_KEYS)
        return cls(
            ramp_rate_per_s=v(ConfigKey.RAMP_RATE) / DRIVE_LIMIT,
            watchdog_s=ms_to_seconds(v(ConfigKey.WATCHDOG_MS)),
            trim_left_pct=v(ConfigKey.TRIM_LEFT_PCT),
            trim_right_pct=v(ConfigKey.TRIM_RIGHT_PCT),
            port_map=(m1, m2, m3, m4),
            servo_min_deg=v(ConfigKey.SERVO_MIN_DEG),
            servo_max_deg=v(ConfigKey.SERVO_MAX_DEG),
            pan_centre_deg=v(ConfigKey.PAN_CENTRE_DEG),
            pan_left_deg=v(ConfigKey.PAN_LEFT_DEG),
            pan_right_deg=v(ConfigKey.PAN_RIGHT_DEG),
            pan_settle_s=ms_to_seconds(v(ConfigKey.PAN_SETTLE_MS)),
            max_duty=output_to_duty(v(ConfigKey.MAX_OUTPUT)),
        )

    def preset_deg(self, preset: LookPreset) -> int:
        """Servo position [deg] of a LOOK preset."""
        return {
            LookPreset.CENTRE: self.pan_centre_deg,
            LookPreset.LEFT: self.pan_left_deg,
            LookPreset.RIGHT: self.pan_right_deg,
        }[preset]

    @property
    def _pan_sign(self) -> int:
        # +1 when a larger servo position turns the camera left (CCW seen from above).
        return 1 if self.pan_left_deg > self.pan_centre_deg else -1

    def servo_deg_for_pan(self, angle_rad: float) -> int:
        """Servo position [deg] for a pan angle [rad] relative to the centre preset.

        Positive angles turn the camera left (counter-clockwise seen from above); one
        degree of servo position is taken as one degree of pan. Rounded half away from 0.

        Raises:
            ValueError: the position falls outside the servo limits, or the angle is NaN.
        """
        deg = round_half_away(self.pan_centre_deg + self._pan_sign * math.degrees(angle_rad))
        if not self.servo_min_deg <= deg <= self.servo_max_deg:
            raise ValueError(
                f"pan angle {angle_rad:.3f} rad needs servo position {deg} deg, outside the "
                f"servo limits {self.servo_min_deg}..{self.servo_max_deg} deg"
            )
        return deg

    def pan_rad_for_servo(self, servo_deg: int) -> float:
        """Pan angle [rad, + = left] relative to the centre preset of a servo position [deg]."""
        return self._pan_sign * math.radians(servo_deg - self.pan_centre_deg)


_FIELD_OF_KEY: dict[ConfigKey, str] = {
    ConfigKey.RAMP_RATE: "ramp_rate_per_s",
    ConfigKey.WATCHDOG_MS: "watchdog_s",
    ConfigKey.TRIM_LEFT_PCT: "trim_left_pct",
    ConfigKey.TRIM_RIGHT_PCT: "trim_right_pct",
    ConfigKey.MAP_M1: "port_map",
    ConfigKey.MAP_M2: "port_map",
    ConfigKey.MAP_M3: "port_map",
    ConfigKey.MAP_M4: "port_map",
    ConfigKey.SERVO_MIN_DEG: "servo_min_deg",
    ConfigKey.SERVO_MAX_DEG: "servo_max_deg",
    ConfigKey.PAN_CENTRE_DEG: "pan_centre_deg",
    ConfigKey.PAN_LEFT_DEG: "pan_left_deg",
    ConfigKey.PAN_RIGHT_DEG: "pan_right_deg",
    ConfigKey.PAN_SETTLE_MS: "pan_settle_s",
    ConfigKey.MAX_OUTPUT: "max_duty",
}
