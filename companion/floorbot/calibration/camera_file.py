"""The camera profile file: ``floorbot-camera/2`` (``/1`` still read), OpenCV FileStorage
YAML, so OpenCV tools read ``camera_matrix`` and ``distortion_coefficients`` directly.

Keys of both versions (all required): ``format``, ``name`` (optional text),
``image_width``, ``image_height`` [px], ``camera_matrix`` (3×3), ``distortion_coefficients``
(1×5: k1, k2, p1, p2, k3), ``pan_axis_x_m``, ``pan_axis_y_m``, ``forward_offset_m``,
``height_m`` [m], ``tilt_rad``, ``roll_rad`` [rad], ``servo_centre_deg``, ``servo_sign``,
``servo_gain``, and ``image_to_floor_homography`` (optional; when given it must be the H
at pan 0 that the rest implies, so a hand edit of the mount cannot leave a stale H).

``/2`` adds, all optional: ``servo_preset_deg`` and ``servo_preset_pan_rad`` (1×N, both or
neither: the pan measured at the presets), and the record of how the profile was made:
``calibrated_steps`` and ``calibrated_at`` (text), ``intrinsics_rms_px``,
``intrinsics_views``, ``camera_matrix_std`` (1×4: σ of fx, fy, cx, cy [px]),
``floor_rms_px``, ``floor_placements``, ``mount_residual_mm``.

Writing is atomic (a temporary file renamed over the target); :func:`write_with_backup`
also keeps the profile it replaces (``NAME.YYYYmmdd-HHMMSS.bak`` beside it).
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import (
    CalibrationRecord,
    CameraProfile,
    Intrinsics,
    Mount,
    ServoScale,
)
from floorbot.errors import FileFormatError
from floorbot.fileformat import write_text_atomic

FORMAT = "floorbot-camera/2"
FORMAT_1 = "floorbot-camera/1"
HOMOGRAPHY_TOLERANCE = 1e-6  # relative: a stored H must equal the one K and the mount imply
KEYS_1 = frozenset(
    {
        "format",
        "name",
        "image_width",
        "image_height",
        "camera_matrix",
        "distortion_coefficients",
        "pan_axis_x_m",
        "pan_axis_y_m",
        "forward_offset_m",
        "height_m",
        "tilt_rad",
        "roll_rad",
        "servo_centre_deg",
        "servo_sign",
        "servo_gain",
        "image_to_floor_homography",
    }
)
RECORD_KEYS = (
    "calibrated_steps",
    "calibrated_at",
    "intrinsics_rms_px",
    "intrinsics_views",
    "camera_matrix_std",
    "floor_rms_px",
    "floor_placements",
    "mount_residual_mm",
)
"""The keys of the record of how a /2 profile was made."""
KEYS_2 = KEYS_1 | {"servo_preset_deg", "servo_preset_pan_rad"} | set(RECORD_KEYS)


def write_camera_profile(profile: CameraProfile, target: Path) -> None:
    """Write ``profile`` as ``floorbot-camera/2``, atomically."""
    fd, temp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".yaml", dir=target.parent)
    os.close(fd)
    try:
        fs = cv2.FileStorage(temp, cv2.FILE_STORAGE_WRITE | cv2.FILE_STORAGE_FORMAT_YAML)
        i, m, s = profile.intrinsics, profile.mount, profile.servo
        fs.write("format", FORMAT)
        fs.write("name", profile.name)
        fs.write("image_width", i.width_px)
        fs.write("image_height", i.height_px)
        fs.write("camera_matrix", i.K)
        fs.write("distortion_coefficients", i.D.reshape(1, 5))
        for key, value in (
            ("pan_axis_x_m", m.pan_axis_x_m),
            ("pan_axis_y_m", m.pan_axis_y_m),
            ("forward_offset_m", m.forward_offset_m),
            ("height_m", m.height_m),
            ("tilt_rad", m.tilt_rad),
            ("roll_rad", m.roll_rad),
            ("servo_centre_deg", s.centre_deg),
            ("servo_gain", s.gain),
        ):
            fs.write(key, float(value))
        fs.write("servo_sign", s.sign)
        if s.presets:
            fs.write("servo_preset_deg", np.array([[p[0] for p in s.presets]], dtype=np.float64))
            fs.write("servo_preset_pan_rad", np.array([[p[1] for p in s.presets]]))
        fs.write("image_to_floor_homography", profile.image_to_floor_homography(0.0))
        r = profile.record
        if r is not None:
            fs.write("calibrated_steps", r.steps)
            fs.write("calibrated_at", r.made_at)
            for key, number in (
                ("intrinsics_rms_px", r.intrinsics_rms_px),
                ("floor_rms_px", r.floor_rms_px),
                ("mount_residual_mm", r.mount_residual_mm),
            ):
                if number is not None:
                    fs.write(key, float(number))
            for key, count in (
                ("intrinsics_views", r.intrinsics_views),
                ("floor_placements", r.floor_placements),
            ):
                if count is not None:
                    fs.write(key, int(count))
            if r.camera_matrix_std is not None:
                fs.write("camera_matrix_std", np.array([r.camera_matrix_std], dtype=np.float64))
        fs.release()
        os.replace(temp, target)
    except BaseException:
        Path(temp).unlink(missing_ok=True)
        raise


def write_with_backup(profile: CameraProfile, target: Path) -> Path | None:
    """Write ``profile`` to ``target`` atomically, first copying a file already there to
    ``NAME.YYYYmmdd-HHMMSS.bak`` beside it; returns the backup's path (None if there was
    nothing to keep)."""
    backup = backup_path(target) if target.exists() else None
    if backup is not None:
        shutil.copy2(target, backup)
    write_camera_profile(profile, target)
    return backup


def write_text_with_backup(target: Path, text: str) -> Path | None:
    """Write ``text`` atomically, keeping the file it replaces as :func:`write_with_backup`
    does (any profile: the robot profile's motion constants are written so)."""
    backup = backup_path(target) if target.exists() else None
    if backup is not None:
        shutil.copy2(target, backup)
    write_text_atomic(target, text)
    return backup


def backup_path(target: Path) -> Path:
    """Where :func:`write_with_backup` keeps the file it replaces (never an existing one)."""
    stamp = time.strftime("%Y%m%d-%H%M%S")
    candidate = target.with_name(f"{target.name}.{stamp}.bak")
    n = 1
    while candidate.exists():
        candidate = target.with_name(f"{target.name}.{stamp}-{n}.bak")
        n += 1
    return candidate


def read_camera_profile(source: Path) -> CameraProfile:
    """Read and validate a ``floorbot-camera/1`` or ``/2`` file (FileFormatError)."""
    if not source.is_file():
        raise FileFormatError(source, "", "an existing camera profile file")
    try:
        fs = cv2.FileStorage(str(source), cv2.FILE_STORAGE_READ)
    except (cv2.error, SystemError) as exc:  # OpenCV 5 wraps its parser error so
        raise FileFormatError(
            source, "", "a YAML file cv2.FileStorage can read", str(exc).strip().splitlines()[-1]
        ) from exc
    try:
        return _read(source, fs)
    finally:
        fs.release()


def _node(source: Path, fs: cv2.FileStorage, key: str) -> cv2.FileNode:
    node = fs.getNode(key)
    if node.empty() or node.isNone():
        raise FileFormatError(source, key, "a value (the key is required)")
    return node


def _present(fs: cv2.FileStorage, key: str) -> bool:
    node = fs.getNode(key)
    return not (node.empty() or node.isNone())


def _real(source: Path, fs: cv2.FileStorage, key: str, lo: float, hi: float) -> float:
    node = _node(source, fs, key)
    if not (node.isReal() or node.isInt()):
        raise FileFormatError(source, key, f"a number in {lo}..{hi}", node.string() or "?")
    value = float(node.real())
    if not (lo <= value <= hi and math.isfinite(value)):
        raise FileFormatError(source, key, f"a number in {lo}..{hi}", value)
    return value


def _int(source: Path, fs: cv2.FileStorage, key: str, lo: int, hi: int) -> int:
    node = _node(source, fs, key)
    if not node.isInt() or not lo <= int(node.real()) <= hi:
        raise FileFormatError(
            source,
            key,
            f"an integer in {lo}..{hi}",
            node.real() if node.isReal() or node.isInt() else node.string(),
        )
    return int(node.real())


def _text(source: Path, fs: cv2.FileStorage, key: str) -> str:
    node = _node(source, fs, key)
    if not node.isString():
        raise FileFormatError(source, key, "text", node.real())
    return str(node.string())


def _matrix(
    source: Path, fs: cv2.FileStorage, key: str, shape: tuple[int, ...]
) -> NDArray[np.float64]:
    node = _node(source, fs, key)
    value = node.mat() if node.isMap() else None
    if value is None or value.size != math.prod(shape):
        raise FileFormatError(source, key, f"an opencv-matrix of {shape[0]}x{shape[-1]} numbers")
    out = np.asarray(value, dtype=np.float64).reshape(shape)
    if not np.all(np.isfinite(out)):
        raise FileFormatError(source, key, "finite numbers")
    return out


def _row(source: Path, fs: cv2.FileStorage, key: str) -> NDArray[np.float64]:
    node = _node(source, fs, key)
    value = node.mat() if node.isMap() else None
    if value is None or value.size < 2 or min(value.shape) != 1:
        raise FileFormatError(source, key, "an opencv-matrix of 1xN numbers, N >= 2")
    out = np.asarray(value, dtype=np.float64).ravel()
    if not np.all(np.isfinite(out)):
        raise FileFormatError(source, key, "finite numbers")
    return out


def _read(source: Path, fs: cv2.FileStorage) -> CameraProfile:
    fmt = _node(source, fs, "format")
    if not fmt.isString() or fmt.string() not in (FORMAT, FORMAT_1):
        raise FileFormatError(
            source, "format", f"{FORMAT!r} (or {FORMAT_1!r})", fmt.string() or fmt.real()
        )
    version_2 = fmt.string() == FORMAT
    keys = KEYS_2 if version_2 else KEYS_1
    unknown = sorted(set(fs.root().keys()) - keys)
    if unknown:
        raise FileFormatError(
            source, unknown[0], f"a known key (one of: {', '.join(sorted(keys))})"
        )
    name_node = fs.getNode("name")
    if name_node.empty() or name_node.isNone():
        name = CameraProfile().name
    elif name_node.isString():
        name = name_node.string()
    else:
        raise FileFormatError(source, "name", "text", name_node.real())
    width = _int(source, fs, "image_width", 16, 8192)
    height = _int(source, fs, "image_height", 16, 8192)
    k = _matrix(source, fs, "camera_matrix", (3, 3))
    if not (k[1, 0] == 0 and k[2, 0] == 0 and k[2, 1] == 0 and k[2, 2] == 1):
        raise FileFormatError(source, "camera_matrix", "[[fx, s, cx], [0, fy, cy], [0, 0, 1]]")
    if not (k[0, 0] > 0 and k[1, 1] > 0):
        raise FileFormatError(source, "camera_matrix", "positive focal lengths fx, fy")
    dist = _matrix(source, fs, "distortion_coefficients", (5,))
    intrinsics = Intrinsics(
        width,
        height,
        float(k[0, 0]),
        float(k[1, 1]),
        float(k[0, 2]),
        float(k[1, 2]),
        float(k[0, 1]),
        (float(dist[0]), float(dist[1]), float(dist[2]), float(dist[3]), float(dist[4])),
    )
    mount = Mount(
        pan_axis_x_m=_real(source, fs, "pan_axis_x_m", -1.0, 1.0),
        pan_axis_y_m=_real(source, fs, "pan_axis_y_m", -1.0, 1.0),
        forward_offset_m=_real(source, fs, "forward_offset_m", -0.5, 0.5),
        height_m=_real(source, fs, "height_m", 0.01, 2.0),
        tilt_rad=_real(source, fs, "tilt_rad", -math.pi / 2, math.pi / 2),
        roll_rad=_real(source, fs, "roll_rad", -math.pi, math.pi),
    )
    sign = _int(source, fs, "servo_sign", -1, 1)
    if sign == 0:
        raise FileFormatError(source, "servo_sign", "+1 or -1", 0)
    servo = ServoScale(
        centre_deg=_real(source, fs, "servo_centre_deg", 0.0, 180.0),
        sign=sign,
        gain=_real(source, fs, "servo_gain", 0.1, 10.0),
        presets=_read_presets(source, fs) if version_2 else (),
    )
    record = _read_record(source, fs) if version_2 else None
    profile = CameraProfile(name, intrinsics, mount, servo, record)
    if _present(fs, "image_to_floor_homography"):
        stored = _matrix(source, fs, "image_to_floor_homography", (3, 3))
        implied = profile.image_to_floor_homography(0.0)
        scale = float(np.abs(implied).max())
        if float(np.abs(stored - implied).max()) > HOMOGRAPHY_TOLERANCE * scale:
            raise FileFormatError(
                source,
                "image_to_floor_homography",
                "the homography that camera_matrix and the mount imply (recalibrate, or "
                "delete the key to have it recomputed)",
            )
    return profile


def _read_presets(source: Path, fs: cv2.FileStorage) -> tuple[tuple[float, float], ...]:
    has_deg, has_pan = _present(fs, "servo_preset_deg"), _present(fs, "servo_preset_pan_rad")
    if not has_deg and not has_pan:
        return ()
    if not has_deg:
        raise FileFormatError(
            source, "servo_preset_deg", "a value (given with servo_preset_pan_rad)"
        )
    if not has_pan:
        raise FileFormatError(
            source, "servo_preset_pan_rad", "a value (given with servo_preset_deg)"
        )
    deg = _row(source, fs, "servo_preset_deg")
    pan = _row(source, fs, "servo_preset_pan_rad")
    if len(deg) != len(pan):
        raise FileFormatError(
            source, "servo_preset_pan_rad", f"{len(deg)} numbers, one per servo_preset_deg"
        )
    if not (np.all(np.diff(deg) > 0) and deg[0] >= 0.0 and deg[-1] <= 180.0):
        raise FileFormatError(source, "servo_preset_deg", "servo positions in 0..180, ascending")
    steps = np.diff(pan)
    if not (np.all(steps > 0) or np.all(steps < 0)) or np.abs(pan).max() > math.pi:
        raise FileFormatError(
            source,
            "servo_preset_pan_rad",
            "pan angles within ±π that turn one way as the servo turns",
        )
    return tuple((float(d), float(p)) for d, p in zip(deg, pan, strict=True))


def _read_record(source: Path, fs: cv2.FileStorage) -> CalibrationRecord | None:
    keys = RECORD_KEYS
    if not any(_present(fs, k) for k in keys):
        return None

    def real(key: str, hi: float) -> float | None:
        return _real(source, fs, key, 0.0, hi) if _present(fs, key) else None

    def count(key: str) -> int | None:
        return _int(source, fs, key, 0, 100_000) if _present(fs, key) else None

    std = None
    if _present(fs, "camera_matrix_std"):
        values = _matrix(source, fs, "camera_matrix_std", (4,))
        if np.any(values < 0):
            raise FileFormatError(source, "camera_matrix_std", "4 numbers >= 0")
        std = (float(values[0]), float(values[1]), float(values[2]), float(values[3]))
    return CalibrationRecord(
        steps=_text(source, fs, "calibrated_steps") if _present(fs, "calibrated_steps") else "",
        made_at=_text(source, fs, "calibrated_at") if _present(fs, "calibrated_at") else "",
        intrinsics_rms_px=real("intrinsics_rms_px", 100.0),
        intrinsics_views=count("intrinsics_views"),
        camera_matrix_std=std,
        floor_rms_px=real("floor_rms_px", 100.0),
        floor_placements=count("floor_placements"),
        mount_residual_mm=real("mount_residual_mm", 1000.0),
    )
