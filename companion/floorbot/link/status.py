"""What the robot reports, in SI: status, telemetry samples and events."""

from __future__ import annotations

from dataclasses import dataclass

from floorbot.link.codes import EventCode, StatusFlag
from floorbot.link.firmware_settings import FirmwareSettings
from floorbot.link.protocol import StatusBlock
from floorbot.link.units import ms_to_seconds, output_to_duty


@dataclass(frozen=True)
class Status:
    """The firmware's status block (docs/protocol.md §3) in companion units.

    Attributes:
        uptime_s: [s] since the firmware booted.
        target_left_duty, target_right_duty: commanded side targets, duty fraction
            [−1, 1], before trim.
        port_duty: what ports M1..M4 are driven with now, duty fraction [−1, 1]
            (+ = AFMotor FORWARD), after mapping, trim and ramp.
        servo_deg: [deg] commanded servo position.
        pan_rad: [rad] the same as a pan angle relative to the centre preset (+ = left),
            by the presets the Robot was configured with.
        pan_settled, estop_latched, link_ok, watchdog_stopped, motor_test_active,
        telemetry_on: the status flags.
        link_age_s: [s] since the firmware's last valid frame (saturates at 65.535 s).
        frames_ok, crc_errors, framing_errors, command_errors, watchdog_trips: the
            firmware's counters (wrap at 65536).
        rx_bytes: bytes the firmware received since boot (wraps at 2**32).
        ticks_left, ticks_right: wheel encoder ticks, None without the ENCODERS capability.
    """

    uptime_s: float
    target_left_duty: float
    target_right_duty: float
    port_duty: tuple[float, float, float, float]
    servo_deg: int
    pan_rad: float
    pan_settled: bool
    estop_latched: bool
    link_ok: bool
    watchdog_stopped: bool
    motor_test_active: bool
    telemetry_on: bool
    link_age_s: float
    frames_ok: int
    crc_errors: int
    framing_errors: int
    command_errors: int
    watchdog_trips: int
    rx_bytes: int
    ticks_left: int | None
    ticks_right: int | None

    @classmethod
    def from_block(cls, block: StatusBlock, firmware: FirmwareSettings) -> Status:
        """Convert a status block; ``firmware`` supplies the pan presets."""
        flags = StatusFlag(block.flags)
        m1, m2, m3, m4 = (output_to_duty(o) for o in block.outputs)
        return cls(
            uptime_s=ms_to_seconds(block.uptime_ms),
            target_left_duty=output_to_duty(block.target_left),
            target_right_duty=output_to_duty(block.target_right),
            port_duty=(m1, m2, m3, m4),
            servo_deg=block.servo_deg,
            pan_rad=firmware.pan_rad_for_servo(block.servo_deg),
            pan_settled=StatusFlag.PAN_SETTLED in flags,
            estop_latched=StatusFlag.ESTOP_LATCHED in flags,
            link_ok=StatusFlag.LINK_OK in flags,
            watchdog_stopped=StatusFlag.WATCHDOG_STOPPED in flags,
            motor_test_active=StatusFlag.MOTOR_TEST_ACTIVE in flags,
            telemetry_on=StatusFlag.TELEMETRY_ON in flags,
            link_age_s=ms_to_seconds(block.link_age_ms),
            frames_ok=block.frames_ok,
            crc_errors=block.crc_errors,
            framing_errors=block.framing_errors,
            command_errors=block.command_errors,
            watchdog_trips=block.watchdog_trips,
            rx_bytes=block.rx_bytes,
            ticks_left=block.ticks_left,
            ticks_right=block.ticks_right,
        )


@dataclass(frozen=True)
class TelemetrySample:
    """One TELEMETRY frame.

    Attributes:
        time_s: [s] companion clock when it was decoded.
        seq: the firmware's unsolicited-frame counter (gaps = frames missed).
        status: the status block it carried.
    """

    time_s: float
    seq: int
    status: Status


@dataclass(frozen=True)
class RobotEvent:
    """One EVENT frame.

    Attributes:
        time_s: [s] companion clock when it was decoded.
        seq: the firmware's unsolicited-frame counter.
        code: which event.
        arg8, arg16: its raw arguments; the properties below read them in SI.
    """

    time_s: float
    seq: int
    code: EventCode
    arg8: int = 0
    arg16: int = 0

    @property
    def servo_deg(self) -> int:
        """PAN_SETTLED: the servo position reached [deg]."""
        return self.arg8

    @property
    def link_age_s(self) -> float:
        """LINK_LOST: time since the last valid frame when the watchdog tripped [s]."""
        return ms_to_seconds(self.arg16)

    @property
    def reset_cause(self) -> int:
        """BOOT: the AVR MCUSR bits (ResetCause)."""
        return self.arg8
