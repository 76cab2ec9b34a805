"""floorbot-camera/2: presets and the calibration record round trip, /1 still reads, every
new key validated by name, and a replaced profile kept as a backup."""

from __future__ import annotations

import math
import shutil
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

from floorbot.calibration.camera import CalibrationRecord, CameraProfile, ServoScale
from floorbot.calibration.camera_file import FORMAT, write_text_with_backup, write_with_backup
from floorbot.errors import FileFormatError

REPO = Path(__file__).resolve().parents[3]
MEASURED = CameraProfile(
    servo=ServoScale(113.4, 1, 0.959, ((50.0, -1.0606), (115.0, 0.0256), (170.0, 0.9475))),
    record=CalibrationRecord(
        "intrinsics floor mount servo",
        "2026-01-02T03:04:05",
        0.07,
        20,
        (0.22, 0.23, 0.12, 0.17),
        0.08,
        6,
        0.19,
    ),
)


def test_a_measured_profile_round_trips(tmp_path: Path) -> None:
    path = tmp_path / "camera.yaml"
    MEASURED.to_file(path)
    assert CameraProfile.from_file(path) == MEASURED
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    assert fs.getNode("format").string() == FORMAT == "floorbot-camera/2"
    fs.release()


def test_the_shipped_version_1_profile_still_reads() -> None:
    assert "floorbot-camera/1" in (REPO / "calibration" / "camera.yaml").read_text()
    assert CameraProfile.from_file(REPO / "calibration" / "camera.yaml") == CameraProfile()


def test_the_presets_are_followed_between_and_beyond() -> None:
    servo = MEASURED.servo
    assert servo.pan_rad(115.0) == pytest.approx(0.0256)
    assert servo.pan_rad(142.5) == pytest.approx((0.0256 + 0.9475) / 2)
    assert servo.pan_rad(180.0) == pytest.approx(0.9475 + 10 * (0.9475 - 0.0256) / 55)
    assert ServoScale().pan_rad(170.0) == pytest.approx(math.radians(55.0))


def rewrite(path: Path, key: str, value: object) -> Path:
    """A copy of MEASURED's file with ``key`` replaced (or removed: value None)."""
    MEASURED.to_file(path)
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    keys = list(fs.root().keys())
    values: dict[str, Any] = {}
    for k in keys:
        node = fs.getNode(k)
        values[k] = (
            node.mat()
            if node.isMap()
            else (
                node.string()
                if node.isString()
                else (int(node.real()) if node.isInt() else node.real())
            )
        )
    fs.release()
    if value is None:
        del values[key]
    else:
        values[key] = value
    out: Any = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE | cv2.FILE_STORAGE_FORMAT_YAML)
    for k, v in values.items():
        out.write(k, v)
    out.release()
    return path


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("servo_preset_deg", np.array([[115.0, 50.0, 170.0]])),
        ("servo_preset_deg", None),
        ("servo_preset_pan_rad", np.array([[0.0, 0.1, 0.05]])),
        ("servo_preset_pan_rad", np.array([[0.0, 0.1]])),
        ("camera_matrix_std", np.array([[0.1, -0.1, 0.1, 0.1]])),
        ("intrinsics_rms_px", "low"),
        ("intrinsics_views", 2.5),
        ("calibrated_at", 3.0),
        ("floor_rms_px", -1.0),
    ],
)
def test_every_new_key_is_validated_by_name(tmp_path: Path, key: str, value: object) -> None:
    path = rewrite(tmp_path / "camera.yaml", key, value)
    with pytest.raises(FileFormatError) as caught:
        CameraProfile.from_file(path)
    assert caught.value.key == key
    assert str(path) in str(caught.value)


def test_version_1_files_cannot_carry_version_2_keys(tmp_path: Path) -> None:
    path = tmp_path / "camera.yaml"
    shutil.copy(REPO / "calibration" / "camera.yaml", path)
    with path.open("a") as f:
        f.write("intrinsics_rms_px: 0.2\n")
    with pytest.raises(FileFormatError) as caught:
        CameraProfile.from_file(path)
    assert caught.value.key == "intrinsics_rms_px"


def test_a_replaced_profile_is_kept_beside_it(tmp_path: Path) -> None:
    path = tmp_path / "camera.yaml"
    assert write_with_backup(CameraProfile(), path) is None
    backup = write_with_backup(MEASURED, path)
    assert backup is not None and backup.parent == tmp_path and backup.suffix == ".bak"
    assert CameraProfile.from_file(backup) == CameraProfile()
    assert CameraProfile.from_file(path) == MEASURED
    again = write_with_backup(MEASURED, path)
    assert again is not None and again != backup  # a second backup never overwrites the first
    text = tmp_path / "robot.yaml"
    text.write_text("old\n")
    kept = write_text_with_backup(text, "new\n")
    assert kept is not None and kept.read_text() == "old\n" and text.read_text() == "new\n"
