"""The robot profile: what the companion believes about the robot's body and wiring.

File format ``floorbot-robot/1`` (YAML)::

    format: floorbot-robot/1
    name: floorbot
    footprint: {length_m: 0.26, width_m: 0.18, centre_offset_x_m: 0.0}
    height_m: 0.12
    cleaning_width_m: 0.16
    track_width_m: 0.15
    wheel_speed_at_full_m_s: 0.30
    motor_map: {M1: right, M2: right, M3: left, M4: left}
    trim_pct: {left: 100, right: 100}
    ramp_time_s: 0.425
    max_duty: 1.0
    watchdog_s: 0.25
    servo: {min_deg: 0, max_deg: 180, centre_deg: 115, left_deg: 170, right_deg: 50,
            settle_s: 0.5}
    motion: {forward_m_s_at_full: 0.30, backward_m_s_at_full: 0.30,
             spin_left_rad_s_at_full: 2.86, spin_right_rad_s_at_full: 2.86,
             deadband_duty: 0.12, straight_curvature_rad_per_m: 0.0, response_s: 0.08}

Every key but ``format`` may be left out and then takes the seed robot's value above,
except ``motion``: left out, the motion constants are derived from
``wheel_speed_at_full_m_s`` and ``track_width_m`` (an ideal differential drive, no dead
band), which is what a robot nobody has measured yet is believed to do;
``floorbot calibrate motion`` measures them (seed 002's robot has no encoders, so dead
reckoning rests on these constants).
Robot frame: x forward, y left, origin at the centre of the axle. The ranges of the
firmware-side settings (trims, ramp, watchdog, servo) are those of docs/protocol.md §7.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from floorbot.fileformat import Fields, dump_yaml, open_document, write_text_atomic
from floorbot.link.codes import DRIVE_LIMIT, ConfigKey, PortMapping
from floorbot.link.firmware_settings import SEED_PORT_MAP, FirmwareSettings, PortMap

FORMAT = "floorbot-robot/1"
PORT_NAMES = ("M1", "M2", "M3", "M4")


PORT_MAPPING_LABELS = tuple(mapping.label for mapping in PortMapping)

MotorMap = PortMap
"""Mapping of ports M1, M2, M3, M4, in that order."""

SEED_MOTOR_MAP: MotorMap = SEED_PORT_MAP


@dataclass(frozen=True)
class Footprint:
    """The robot's outline: a rectangle in the robot frame.

    Attributes:
        length_m: extent along robot x [m].
        width_m: extent along robot y [m].
        centre_offset_x_m: robot-frame x of the rectangle's centre, measured from the
            axle centre [m] (positive = the body sticks out further in front).
    """

    length_m: float = 0.26
    width_m: float = 0.18
    centre_offset_x_m: float = 0.0

    @property
    def inscribed_radius_m(self) -> float:
        """Radius of the largest disc inside the rectangle [m]."""
        return 0.5 * min(self.length_m, self.width_m)

    @property
    def reach_radius_m(self) -> float:
        """Distance from the axle centre to the farthest corner [m]."""
        return math.hypot(abs(self.centre_offset_x_m) + 0.5 * self.length_m, 0.5 * self.width_m)


@dataclass(frozen=True)
class ServoPresets:
    """Pan servo limits and presets [deg]; settle time after a move [s]."""

    min_deg: int = 0
    max_deg: int = 180
    centre_deg: int = 115
    left_deg: int = 170
    right_deg: int = 50
    settle_s: float = 0.5


@dataclass(frozen=True)
class MotionConstants:
    """How the robot moves for a side duty, the constants dead reckoning integrates.

    A side driven at duty d (the firmware's output after its ramp, [-1, 1]) rolls at
    ``speed * e`` with the effective duty ``e = sign(d) * max(0, |d| - deadband) /
    (1 - deadband)``; body motion from the two sides' effective duties e_r, e_l:

        v = forward_m_s_at_full * (e_r + e_l) / 2        (backward_m_s_at_full if < 0)
        omega = spin * (e_r - e_l) / 2 + straight_curvature_rad_per_m * v
        (spin = spin_left_rad_s_at_full if e_r > e_l else spin_right_rad_s_at_full)

    so duty (+1, +1) drives at ``forward_m_s_at_full`` and (-1, +1) spins left at
    ``spin_left_rad_s_at_full``. Skid steer scrubs its wheels sideways when turning, so the
    spin rate is below ``2 * speed / track_width`` of a differential drive.

    Attributes:
        forward_m_s_at_full: [m/s] ground speed at duty +1 on both sides.
        backward_m_s_at_full: [m/s] ground speed (positive) at duty -1 on both sides.
        spin_left_rad_s_at_full: [rad/s] turn rate (positive) spinning left, duty (-1, +1).
        spin_right_rad_s_at_full: [rad/s] turn rate (positive) spinning right, (+1, -1).
        deadband_duty: [-] the largest duty that does not move a wheel, 0..0.9.
        straight_curvature_rad_per_m: [rad/m] how much the robot turns per metre driven
            with equal duties (+ = drifts left): the two sides' motors differ.
        response_s: [s] time constant of the wheels' speed behind the firmware's output.
        measured: True when ``floorbot calibrate motion`` measured them; False when derived
            from the wheel speed and the track width.
    """

    forward_m_s_at_full: float
    backward_m_s_at_full: float
    spin_left_rad_s_at_full: float
    spin_right_rad_s_at_full: float
    deadband_duty: float = 0.0
    straight_curvature_rad_per_m: float = 0.0
    response_s: float = 0.0
    measured: bool = False

    @classmethod
    def ideal(cls, wheel_speed_at_full_m_s: float, track_width_m: float) -> MotionConstants:
        """An ideal differential drive: what a robot nobody has measured is believed to do."""
        spin = 2.0 * wheel_speed_at_full_m_s / track_width_m
        return cls(wheel_speed_at_full_m_s, wheel_speed_at_full_m_s, spin, spin)

    def effective_duty(self, duty: float) -> float:
        """The fraction of full speed a side driven at ``duty`` [-1, 1] rolls at."""
        magnitude = abs(duty) - self.deadband_duty
        if magnitude <= 0.0:
            return 0.0
        return math.copysign(min(1.0, magnitude / (1.0 - self.deadband_duty)), duty)

    def twist(self, left_duty: float, right_duty: float) -> tuple[float, float]:
        """Steady (v [m/s], omega [rad/s]) for side duties (robot frame, omega CCW +)."""
        return self.twist_of_effective(
            self.effective_duty(left_duty), self.effective_duty(right_duty)
        )

    def twist_of_effective(self, e_l: float, e_r: float) -> tuple[float, float]:
        """(v [m/s], omega [rad/s]) for the sides' effective duties (:meth:`effective_duty`)."""
        mean = 0.5 * (e_r + e_l)
        v = mean * (self.forward_m_s_at_full if mean >= 0.0 else self.backward_m_s_at_full)
        half_diff = 0.5 * (e_r - e_l)
        spin = self.spin_left_rad_s_at_full if half_diff > 0.0 else self.spin_right_rad_s_at_full
        return v, spin * half_diff + self.straight_curvature_rad_per_m * v


@dataclass(frozen=True)
class RobotProfile:
    """Body, cleaning head and wiring of one robot, as the companion believes them.

    Attributes:
        name: free text shown in reports.
        footprint: outline in the robot frame.
        height_m: top of the robot above the floor [m]; it fits under anything higher.
        cleaning_width_m: width of the brush/suction strip, centred on the robot's x axis [m].
        track_width_m: distance between the left and right wheel contact lines [m].
        wheel_speed_at_full_m_s: nominal ground speed at PWM 255 [m/s].
        motor_map: mapping of ports M1..M4.
        trim_left_pct, trim_right_pct: firmware trims [% of the side target], 50..150.
        ramp_time_s: [s] time the firmware's ramp takes from stop to full duty
            (0.051..255 s; the seed's "gradually increase speed from 0 to MAX_SPEED").
        max_duty: cap on every motor port, as a duty fraction 0..1 (the seed's MAX_SPEED).
        watchdog_s: firmware link watchdog [s], 0.05..2.0 in whole milliseconds.
        servo: pan servo limits and presets.
        measured_motion: the motion constants ``floorbot calibrate motion`` measured, or
            None (then :attr:`motion` derives them from the wheel speed and the track).
    """

    name: str = "floorbot"
    footprint: Footprint = field(default_factory=Footprint)
    height_m: float = 0.12
    cleaning_width_m: float = 0.16
    track_width_m: float = 0.15
    wheel_speed_at_full_m_s: float = 0.30
    motor_map: MotorMap = SEED_MOTOR_MAP
    trim_left_pct: int = 100
    trim_right_pct: int = 100
    ramp_time_s: float = DRIVE_LIMIT / ConfigKey.RAMP_RATE.default
    max_duty: float = 1.0
    watchdog_s: float = 0.25
    servo: ServoPresets = field(default_factory=ServoPresets)
    measured_motion: MotionConstants | None = None

    @property
    def motion(self) -> MotionConstants:
        """The motion constants dead reckoning uses: measured, else derived (ideal)."""
        if self.measured_motion is not None:
            return self.measured_motion
        return MotionConstants.ideal(self.wheel_speed_at_full_m_s, self.track_width_m)

    @classmethod
    def from_file(cls, path: str | Path) -> RobotProfile:
        """Load and validate a ``floorbot-robot/1`` file; raises FileFormatError."""
        doc = open_document(path, FORMAT)
        defaults = cls()
        name = doc.str_("name", defaults.name)
        footprint = _read_footprint(doc.mapping("footprint"), defaults.footprint)
        height_m = doc.float_("height_m", defaults.height_m, lo=0.0, lo_open=True)
        cleaning_width_m = doc.float_(
            "cleaning_width_m",
            defaults.cleaning_width_m,
            lo=0.0,
            hi=footprint.width_m,
            lo_open=True,
        )
        track_width_m = doc.float_("track_width_m", defaults.track_width_m, lo=0.0, lo_open=True)
        speed = doc.float_(
            "wheel_speed_at_full_m_s", defaults.wheel_speed_at_full_m_s, lo=0.0, lo_open=True
        )
        motor_map = _read_motor_map(doc.mapping("motor_map"), defaults.motor_map)
        trims = doc.mapping("trim_pct")
        trim_left = trims.int_("left", defaults.trim_left_pct, lo=50, hi=150)
        trim_right = trims.int_("right", defaults.trim_right_pct, lo=50, hi=150)
        trims.finish()
        ramp_time_s = doc.float_(
            "ramp_time_s",
            defaults.ramp_time_s,
            lo=DRIVE_LIMIT / ConfigKey.RAMP_RATE.maximum,
            hi=DRIVE_LIMIT / ConfigKey.RAMP_RATE.minimum,
        )
        max_duty = doc.float_("max_duty", defaults.max_duty, lo=1.0 / DRIVE_LIMIT, hi=1.0)
        watchdog_s = doc.float_("watchdog_s", defaults.watchdog_s, lo=0.05, hi=2.0)
        if abs(watchdog_s * 1000.0 - round(watchdog_s * 1000.0)) > 1e-6:
            raise doc.error("watchdog_s", "a whole number of milliseconds", watchdog_s)
        servo = _read_servo(doc.mapping("servo"), defaults.servo)
        motion = _read_motion(doc.mapping("motion")) if doc.has("motion") else None
        doc.finish()
        return cls(
            name=name,
            footprint=footprint,
            height_m=height_m,
            cleaning_width_m=cleaning_width_m,
            track_width_m=track_width_m,
            wheel_speed_at_full_m_s=speed,
            motor_map=motor_map,
            trim_left_pct=trim_left,
            trim_right_pct=trim_right,
            ramp_time_s=ramp_time_s,
            max_duty=max_duty,
            watchdog_s=watchdog_s,
            servo=servo,
            measured_motion=motion,
        )

    def to_dict(self) -> dict[str, object]:
        """The file's data tree (what :meth:`to_file` writes)."""
        fp, servo = self.footprint, self.servo
        return {
            "format": FORMAT,
            "name": self.name,
            "footprint": {
                "length_m": fp.length_m,
                "width_m": fp.width_m,
                "centre_offset_x_m": fp.centre_offset_x_m,
            },
            "height_m": self.height_m,
            "cleaning_width_m": self.cleaning_width_m,
            "track_width_m": self.track_width_m,
            "wheel_speed_at_full_m_s": self.wheel_speed_at_full_m_s,
            "motor_map": {
                port: m.label for port, m in zip(PORT_NAMES, self.motor_map, strict=True)
            },
            "trim_pct": {"left": self.trim_left_pct, "right": self.trim_right_pct},
            "ramp_time_s": self.ramp_time_s,
            "max_duty": self.max_duty,
            "watchdog_s": self.watchdog_s,
            "servo": {
                "min_deg": servo.min_deg,
                "max_deg": servo.max_deg,
                "centre_deg": servo.centre_deg,
                "left_deg": servo.left_deg,
                "right_deg": servo.right_deg,
                "settle_s": servo.settle_s,
            },
            **(
                {}
                if self.measured_motion is None
                else {"motion": _motion_dict(self.measured_motion)}
            ),
        }

    def to_file(self, path: str | Path) -> None:
        """Write the profile atomically (temporary file + rename)."""
        write_text_atomic(path, dump_yaml(self.to_dict()))

    def firmware_settings(self) -> FirmwareSettings:
        """The firmware configuration this profile asks for (sent after every handshake)."""
        servo = self.servo
        return FirmwareSettings(
            ramp_rate_per_s=1.0 / self.ramp_time_s,
            watchdog_s=self.watchdog_s,
            trim_left_pct=self.trim_left_pct,
            trim_right_pct=self.trim_right_pct,
            port_map=self.motor_map,
            servo_min_deg=servo.min_deg,
            servo_max_deg=servo.max_deg,
            pan_centre_deg=servo.centre_deg,
            pan_left_deg=servo.left_deg,
            pan_right_deg=servo.right_deg,
            pan_settle_s=servo.settle_s,
            max_duty=self.max_duty,
        )


def _read_footprint(fields: Fields, default: Footprint) -> Footprint:
    length = fields.float_("length_m", default.length_m, lo=0.0, lo_open=True)
    width = fields.float_("width_m", default.width_m, lo=0.0, lo_open=True)
    offset = fields.float_("centre_offset_x_m", default.centre_offset_x_m)
    fields.finish()
    return Footprint(length_m=length, width_m=width, centre_offset_x_m=offset)


def _read_motor_map(fields: Fields, default: MotorMap) -> MotorMap:
    ports = []
    for port, default_mapping in zip(PORT_NAMES, default, strict=True):
        label = fields.str_(port, default_mapping.label, choices=PORT_MAPPING_LABELS)
        ports.append(PortMapping.from_label(label))
    fields.finish()
    return (ports[0], ports[1], ports[2], ports[3])


def _read_servo(fields: Fields, default: ServoPresets) -> ServoPresets:
    min_deg = fields.int_("min_deg", default.min_deg, lo=0, hi=180)
    max_deg = fields.int_("max_deg", default.max_deg, lo=0, hi=180)
    if max_deg < min_deg:
        raise fields.error("max_deg", f"an integer >= min_deg ({min_deg})", max_deg)
    presets = {}
    for key, preset_default in (
        ("centre_deg", default.centre_deg),
        ("left_deg", default.left_deg),
        ("right_deg", default.right_deg),
    ):
        value = fields.int_(key, preset_default, lo=0, hi=180)
        if not min_deg <= value <= max_deg:
            raise fields.error(
                key, f"an angle within min_deg..max_deg ({min_deg}..{max_deg})", value
            )
        presets[key] = value
    settle = fields.float_("settle_s", default.settle_s, lo=0.0, hi=5.0)
    if abs(settle * 1000.0 - round(settle * 1000.0)) > 1e-6:
        raise fields.error("settle_s", "a whole number of milliseconds", settle)
    fields.finish()
    return ServoPresets(
        min_deg, max_deg, presets["centre_deg"], presets["left_deg"], presets["right_deg"], settle
    )


_MOTION_KEYS = (
    "forward_m_s_at_full",
    "backward_m_s_at_full",
    "spin_left_rad_s_at_full",
    "spin_right_rad_s_at_full",
)


def _read_motion(fields: Fields) -> MotionConstants:
    forward, backward, spin_left, spin_right = (
        fields.float_(key, lo=0.0, lo_open=True) for key in _MOTION_KEYS
    )
    deadband = fields.float_("deadband_duty", 0.0, lo=0.0, hi=0.9)
    curvature = fields.float_("straight_curvature_rad_per_m", 0.0, lo=-2.0, hi=2.0)
    response = fields.float_("response_s", 0.0, lo=0.0, hi=2.0)
    fields.finish()
    return MotionConstants(
        forward, backward, spin_left, spin_right, deadband, curvature, response, measured=True
    )


def _motion_dict(motion: MotionConstants) -> dict[str, float]:
    return {
        "forward_m_s_at_full": motion.forward_m_s_at_full,
        "backward_m_s_at_full": motion.backward_m_s_at_full,
        "spin_left_rad_s_at_full": motion.spin_left_rad_s_at_full,
        "spin_right_rad_s_at_full": motion.spin_right_rad_s_at_full,
        "deadband_duty": motion.deadband_duty,
        "straight_curvature_rad_per_m": motion.straight_curvature_rad_per_m,
        "response_s": motion.response_s,
    }
