"""Unit conversions, FirmwareSettings, and the human text of error codes."""

from __future__ import annotations

import math

import pytest

from floorbot.link.codes import ConfigKey, ErrorCode, MsgType, PortMapping
from floorbot.link.errors import ERROR_TEXT, describe_error, describe_nak
from floorbot.link.firmware_settings import FirmwareSettings
from floorbot.link.protocol import ConfigSet, Drive, MotorTest, Nak, SetTelemetry
from floorbot.link.units import duty_to_output, output_to_duty, round_half_away, seconds_to_ms


@pytest.mark.parametrize(
    ("x", "n"),
    [(0.5, 1), (-0.5, -1), (1.5, 2), (2.5, 3), (-2.5, -3), (0.4999, 0), (-0.0, 0), (127.5, 128)],
)
def test_round_half_away(x: float, n: int) -> None:
    assert round_half_away(x) == n


def test_round_half_away_refuses_non_finite() -> None:
    for x in (math.nan, math.inf):
        with pytest.raises(ValueError):
            round_half_away(x)


@pytest.mark.parametrize(
    ("duty", "output"), [(1.0, 255), (-1.0, -255), (0.5, 128), (-0.5, -128), (0.0, 0)]
)
def test_duty_to_output(duty: float, output: int) -> None:
    assert duty_to_output(duty) == output


def test_duty_conversion_is_symmetric_and_invertible() -> None:
    for output in range(-255, 256):
        assert duty_to_output(output_to_duty(output)) == output
        assert duty_to_output(-output_to_duty(output)) == -output
    assert seconds_to_ms(0.0255) == 26


def test_firmware_settings_defaults_are_the_firmware_defaults() -> None:
    values = FirmwareSettings().to_config_values()
    assert list(values) == list(ConfigKey)
    assert values == {key: key.default for key in ConfigKey}
    assert FirmwareSettings.from_config_values(values) == FirmwareSettings()
    assert FirmwareSettings().ramp_rate_per_s == pytest.approx(600 / 255)


def test_firmware_settings_si_conversions() -> None:
    settings = FirmwareSettings(
        ramp_rate_per_s=2.0, watchdog_s=0.3, pan_settle_s=0.25, max_duty=0.8,
        port_map=(PortMapping.LEFT_INVERTED, PortMapping.UNUSED, PortMapping.RIGHT,
                  PortMapping.RIGHT_INVERTED),
    )  # fmt: skip
    values = settings.to_config_values()
    assert values[ConfigKey.RAMP_RATE] == 510
    assert values[ConfigKey.WATCHDOG_MS] == 300
    assert values[ConfigKey.PAN_SETTLE_MS] == 250
    assert values[ConfigKey.MAX_OUTPUT] == 204
    assert [values[k] for k in (ConfigKey.MAP_M1, ConfigKey.MAP_M2, ConfigKey.MAP_M3,
                                ConfigKey.MAP_M4)] == [2, 4, 1, 3]  # fmt: skip
    assert FirmwareSettings.from_config_values(values).to_config_values() == values


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"ramp_rate_per_s": 0.001}, r"ramp_rate_per_s=0.001 gives RAMP_RATE=0, expected an "
                                     r"integer in 1..5000 output units per second"),
        ({"watchdog_s": 3.0}, "WATCHDOG_MS=3000"),
        ({"trim_left_pct": 151}, "TRIM_LEFT_PCT=151"),
        ({"max_duty": 1.2}, "MAX_OUTPUT=306"),
        ({"max_duty": 0.0}, r"MAX_OUTPUT=0, expected an integer in 1..255"),  # moves nothing
        ({"servo_max_deg": 160}, r"pan presets \(115, 170, 50\) \[deg\] must lie within"),
        ({"pan_left_deg": 60}, "must lie on opposite sides of pan_centre_deg 115"),
    ],
)  # fmt: skip
def test_firmware_settings_validation(changes: dict[str, object], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        FirmwareSettings(**changes)  # type: ignore[arg-type]


def test_pan_angle_conversion() -> None:
    settings = FirmwareSettings()
    assert settings.servo_deg_for_pan(0.0) == 115
    assert settings.servo_deg_for_pan(math.radians(55)) == 170
    assert settings.servo_deg_for_pan(math.radians(-65)) == 50
    assert settings.pan_rad_for_servo(50) == pytest.approx(math.radians(-65))
    with pytest.raises(ValueError, match="needs servo position 181 deg"):
        settings.servo_deg_for_pan(math.radians(66))


# --- error text ------------------------------------------------------------------------


def test_every_error_code_has_a_text() -> None:
    assert set(ERROR_TEXT) == set(ErrorCode)
    for code in ErrorCode:
        assert describe_error(code)


@pytest.mark.parametrize(
    ("nak", "command", "text"),
    [
        (Nak(MsgType.CONFIG_SET, ErrorCode.OUT_OF_RANGE, 1), ConfigSet(ConfigKey.RAMP_RATE, 0),
         "value out of range for key RAMP_RATE (1..5000): sent 0"),
        (Nak(MsgType.CONFIG_SET, ErrorCode.OUT_OF_RANGE, 1),
         ConfigSet(ConfigKey.PAN_LEFT_DEG, 179),
         "value out of range for key PAN_LEFT_DEG (0..180, within SERVO_MIN_DEG..SERVO_MAX_DEG)"
         ": sent 179"),
        (Nak(MsgType.DRIVE, ErrorCode.OUT_OF_RANGE, 1), Drive(0, 300),
         "right drive value out of range (-255..255): sent 300"),
        (Nak(MsgType.MOTOR_TEST, ErrorCode.OUT_OF_RANGE, 0), MotorTest(7, 0),
         "motor port out of range (0..3 = M1..M4): sent 7"),
        (Nak(MsgType.TELEMETRY, ErrorCode.OUT_OF_RANGE, 0), SetTelemetry(5),
         "telemetry period [ms] out of range (0 = off, or 20..5000): sent 5"),
        (Nak(MsgType.DRIVE, ErrorCode.OUT_OF_RANGE, 5), None,
         "field 5 of DRIVE is out of range"),
        (Nak(MsgType.DRIVE, ErrorCode.BAD_LENGTH, 4), None,
         "the command's body has the wrong length (the firmware expects 4 bytes)"),
        (Nak(MsgType.CONFIG_GET, ErrorCode.BAD_KEY, 42), None,
         "unknown configuration key 42 (keys are 1..15)"),
        (Nak(0x3F, ErrorCode.UNKNOWN_TYPE, 0), None, "the firmware does not know this command"),
        (Nak(MsgType.DRIVE, 200, 3), None,
         "unknown error code 200 (detail 3): is this companion older than the firmware?"),
        (Nak(0, ErrorCode.BAD_CRC, 0), None, ERROR_TEXT[ErrorCode.BAD_CRC]),
    ],
)  # fmt: skip
def test_describe_nak(nak: Nak, command: ConfigSet | None, text: str) -> None:
    assert describe_nak(nak, command) == text
