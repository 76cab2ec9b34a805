"""Robot profile: seed defaults, round trip, firmware mapping, atomic write, loader errors."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from floorbot.errors import FileFormatError
from floorbot.link.codes import ConfigKey, PortMapping
from floorbot.link.firmware_settings import FirmwareSettings
from floorbot.robot_profile import (
    Footprint,
    RobotProfile,
    ServoPresets,
)


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "robot.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def test_defaults_are_the_seed_robot() -> None:
    profile = RobotProfile()
    assert profile.footprint == Footprint(0.26, 0.18, 0.0)
    assert profile.height_m == 0.12
    assert profile.cleaning_width_m == 0.16
    assert profile.track_width_m == 0.15
    assert profile.wheel_speed_at_full_m_s == 0.30
    assert profile.motor_map == (
        PortMapping.RIGHT,
        PortMapping.RIGHT,
        PortMapping.LEFT,
        PortMapping.LEFT,
    )
    assert (profile.trim_left_pct, profile.trim_right_pct) == (100, 100)
    assert profile.ramp_time_s == 0.425
    assert profile.watchdog_s == 0.25
    assert profile.servo == ServoPresets(0, 180, 115, 170, 50, 0.5)


def test_footprint_radii() -> None:
    footprint = Footprint(0.26, 0.18, 0.02)
    assert footprint.inscribed_radius_m == pytest.approx(0.09)
    assert footprint.reach_radius_m == pytest.approx((0.15**2 + 0.09**2) ** 0.5)


def test_firmware_mapping_values_match_the_protocol() -> None:
    assert [int(m) for m in PortMapping] == [0, 1, 2, 3, 4]
    assert [m.label for m in PortMapping] == [
        "left",
        "right",
        "left-inverted",
        "right-inverted",
        "unused",
    ]
    assert RobotProfile().firmware_settings().port_map == (1, 1, 0, 0)
    assert tuple(PortMapping(v) for v in (2, 3, 4, 0)) == (
        PortMapping.LEFT_INVERTED,
        PortMapping.RIGHT_INVERTED,
        PortMapping.UNUSED,
        PortMapping.LEFT,
    )
    with pytest.raises(ValueError):
        PortMapping(5)
    with pytest.raises(ValueError):
        PortMapping.from_label("sideways")


def test_a_file_with_only_the_format_gives_the_defaults(tmp_path: Path) -> None:
    assert RobotProfile.from_file(write(tmp_path, "format: floorbot-robot/1\n")) == RobotProfile()


def test_round_trip(tmp_path: Path) -> None:
    profile = RobotProfile(
        name="bench bot",
        footprint=Footprint(0.3, 0.2, 0.03),
        height_m=0.1,
        cleaning_width_m=0.15,
        motor_map=(PortMapping(3), PortMapping(1), PortMapping(2), PortMapping(0)),
        trim_left_pct=97,
        trim_right_pct=104,
        ramp_time_s=0.2125,
        watchdog_s=0.3,
        servo=ServoPresets(10, 170, 100, 160, 40, 0.25),
    )
    path = tmp_path / "robot.yaml"
    profile.to_file(path)
    assert path.read_text(encoding="utf-8").startswith("format: floorbot-robot/1\n")
    assert "M1: right-inverted" in path.read_text(encoding="utf-8")
    assert RobotProfile.from_file(path) == profile


def test_to_file_replaces_atomically_and_leaves_no_temporary(tmp_path: Path) -> None:
    path = tmp_path / "robot.yaml"
    path.write_text("old", encoding="utf-8")
    RobotProfile().to_file(path)
    assert RobotProfile.from_file(path) == RobotProfile()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["robot.yaml"]


def test_a_failed_write_keeps_the_old_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "robot.yaml"
    path.write_text("format: floorbot-robot/1\nname: old\n", encoding="utf-8")

    def fail(src: str, dst: str) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError, match="disk full"):
        RobotProfile(name="new").to_file(path)
    assert RobotProfile.from_file(path).name == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["robot.yaml"]


def test_loading_does_not_touch_the_file(tmp_path: Path) -> None:
    path = write(tmp_path, "format: floorbot-robot/1\nheight_m: 0.1\n")
    before = path.read_bytes()
    RobotProfile.from_file(path)
    assert path.read_bytes() == before


ERRORS = [
    # (file body after the format line, key, expected text, found)
    ("height_m: tall", "height_m", "a number > 0", "tall"),
    ("height_m: 0", "height_m", "a number > 0", 0),
    ("ramp_time_s: true", "ramp_time_s", "a number in 0.051..255", True),
    ("ramp_time_s: 0.01", "ramp_time_s", "a number in 0.051..255", 0.01),
    ("max_duty: 1.5", "max_duty", "a number in 0.00392157..1", 1.5),
    ("max_duty: 0", "max_duty", "a number in 0.00392157..1", 0),
    ("trim_pct: {left: 160}", "trim_pct.left", "an integer in 50..150", 160),
    ("trim_pct: {middle: 100}", "trim_pct.middle", "a known key (one of: left, right)", None),
    ("trim_pct: 100", "trim_pct", "a mapping", 100),
    (
        "motor_map: {M2: sideways}",
        "motor_map.M2",
        "one of left, right, left-inverted, right-inverted, unused",
        "sideways",
    ),
    ("motor_map: {M5: left}", "motor_map.M5", "a known key (one of: M1, M2, M3, M4)", None),
    ("watchdog_s: 3.0", "watchdog_s", "a number in 0.05..2", 3.0),
    ("watchdog_s: 0.2505", "watchdog_s", "a whole number of milliseconds", 0.2505),
    ("cleaning_width_m: 0.2", "cleaning_width_m", "a number in 0..0.18", 0.2),
    ("footprint: {length_m: -1}", "footprint.length_m", "a number > 0", -1),
    ("servo: {max_deg: 150}", "servo.left_deg", "an angle within min_deg..max_deg (0..150)", 170),
    ("servo: {min_deg: 100, max_deg: 90}", "servo.max_deg", "an integer >= min_deg (100)", 90),
    ("servo: {settle_s: -0.1}", "servo.settle_s", "a number in 0..5", -0.1),
    ("heigth_m: 0.1", "heigth_m", "a known key", None),
    ("name: ''", "name", "a non-empty string", ""),
]


@pytest.mark.parametrize(("body", "key", "expected", "found"), ERRORS)
def test_loader_errors_name_file_key_and_expectation(
    tmp_path: Path, body: str, key: str, expected: str, found: object
) -> None:
    path = write(tmp_path, f"format: floorbot-robot/1\n{body}\n")
    with pytest.raises(FileFormatError) as info:
        RobotProfile.from_file(path)
    err = info.value
    assert err.path == str(path)
    assert err.key == key
    assert err.expected.startswith(expected)
    if found is not None:
        assert err.found == found
    assert str(err).startswith(f"{path}: {key}: expected {expected}")


def test_wrong_format_is_named(tmp_path: Path) -> None:
    path = write(tmp_path, "format: floorbot-robot/2\n")
    with pytest.raises(FileFormatError) as info:
        RobotProfile.from_file(path)
    assert str(info.value) == (
        f"{path}: format: expected 'floorbot-robot/1', found 'floorbot-robot/2'"
    )


def test_missing_format(tmp_path: Path) -> None:
    path = write(tmp_path, "height_m: 0.1\n")
    with pytest.raises(FileFormatError) as info:
        RobotProfile.from_file(path)
    assert str(info.value) == f"{path}: format: expected a non-empty string (the key is missing)"


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("- a list\n", "a YAML mapping at the top level"),
        ("format: [unclosed\n", "valid YAML"),
        ("", "a YAML mapping at the top level"),
    ],
)
def test_whole_file_errors(tmp_path: Path, text: str, expected: str) -> None:
    path = write(tmp_path, text)
    with pytest.raises(FileFormatError) as info:
        RobotProfile.from_file(path)
    assert info.value.key == ""
    assert info.value.expected == expected


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(FileFormatError) as info:
        RobotProfile.from_file(tmp_path / "nope.yaml")
    assert info.value.expected == "a readable file"


def test_default_profile_asks_for_the_firmware_defaults() -> None:
    assert RobotProfile().firmware_settings() == FirmwareSettings()
    fast = RobotProfile(ramp_time_s=0.051).firmware_settings()
    assert fast.to_config_values()[ConfigKey.RAMP_RATE] == 5000


def test_the_shipped_profile_loads() -> None:
    shipped = Path(__file__).resolve().parents[2] / "calibration" / "robot.yaml"
    assert RobotProfile.from_file(shipped).motor_map[0] is PortMapping.RIGHT


def test_unmeasured_motion_is_an_ideal_differential_drive() -> None:
    motion = RobotProfile().motion
    assert not motion.measured
    assert motion.twist(1.0, 1.0) == pytest.approx((0.30, 0.0))
    # spin left at full: right side +0.3 m/s, left -0.3 m/s over a 0.15 m track
    assert motion.twist(-1.0, 1.0) == pytest.approx((0.0, 4.0))
    assert motion.twist(0.5, -0.5) == pytest.approx((0.0, -2.0))


def test_measured_motion_round_trip_and_model(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        "format: floorbot-robot/1\n"
        "motion: {forward_m_s_at_full: 0.3, backward_m_s_at_full: 0.25,\n"
        "         spin_left_rad_s_at_full: 3.0, spin_right_rad_s_at_full: 2.0,\n"
        "         deadband_duty: 0.2, straight_curvature_rad_per_m: 0.1, response_s: 0.08}\n",
    )
    profile = RobotProfile.from_file(path)
    motion = profile.motion
    assert motion.measured
    # below the dead band nothing moves; at 0.6 the effective duty is (0.6-0.2)/0.8 = 0.5
    assert motion.twist(0.2, 0.2) == (0.0, 0.0)
    assert motion.twist(0.6, 0.6) == pytest.approx((0.15, 0.015))
    assert motion.twist(-1.0, -1.0) == pytest.approx((-0.25, -0.025))
    assert motion.twist(-1.0, 1.0) == pytest.approx((0.0, 3.0))
    assert motion.twist(1.0, -1.0) == pytest.approx((0.0, -2.0))
    profile.to_file(tmp_path / "again.yaml")
    assert RobotProfile.from_file(tmp_path / "again.yaml") == profile


def test_motion_needs_its_four_speeds(tmp_path: Path) -> None:
    path = write(tmp_path, "format: floorbot-robot/1\nmotion: {forward_m_s_at_full: 0.3}\n")
    with pytest.raises(FileFormatError, match=r"motion\.backward_m_s_at_full"):
        RobotProfile.from_file(path)
