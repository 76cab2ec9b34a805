"""The camera part of the calibration profile: intrinsics K and distortion, where the pan
servo carries the camera, and the image <-> floor mapping they imply.

Seed 002's calibration chain, in the terms used here:

- **K** (seed: "adjustments for principal point offset, aspect ratio and non-orthogonal
  axes") is OpenCV's camera matrix ``[[fx, s, cx], [0, fy, cy], [0, 0, 1]]``, with the
  lens distortion ``(k1, k2, p1, p2, k3)`` of OpenCV's model.
- **T** (seed: "floor to robot roto-translation") is here the camera's pose in the robot
  frame, built from the mount: the pan axis at (``pan_axis_x_m``, ``pan_axis_y_m``), the
  optical centre ``forward_offset_m`` ahead of it along the pan direction and
  ``height_m`` above the floor, the optical axis pitched down by ``tilt_rad``.
- **H** (seed: "image to floor transformation using a reference white square") is the
  3×3 homography from undistorted image pixels to floor points (robot frame, z = 0) that K
  and the pose imply; for the floor plane the seed's 3×4 M collapses to it (the z column
  drops out), and its inverse formulas (S, D, seed eq. 8) are this homography's inverse.

The calibration wizard estimates and writes the same file; perception reads only it,
never the simulator's truth. Frames: robot x forward, y left, z up, origin at the centre
of the axle; camera OpenCV (x right, y down, z forward); image u right, v down [px].

File format ``floorbot-camera/1``, written and read with ``cv2.FileStorage`` (YAML), so
OpenCV tools read ``camera_matrix`` and ``distortion_coefficients`` directly.
"""

from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from floorbot.errors import FileFormatError

FORMAT = "floorbot-camera/1"
HOMOGRAPHY_TOLERANCE = 1e-6  # relative: a stored H must equal the one K and the mount imply
# Undistortion is iterative: OpenCV's default 5 steps leave ~0.1 px (and 8 px in the corners)
# with a wide-angle k1; run it to convergence instead.
_UNDISTORT_CRITERIA = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-12)
KEYS = frozenset({
    "format", "name", "image_width", "image_height", "camera_matrix",
    "distortion_coefficients", "pan_axis_x_m", "pan_axis_y_m", "forward_offset_m",
    "height_m", "tilt_rad", "roll_rad", "servo_centre_deg", "servo_sign", "servo_gain",
    "image_to_floor_homography",
})  # fmt: skip


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics and OpenCV distortion at one image size.

    Attributes:
        width_px, height_px: image size [px].
        fx, fy: focal lengths [px]; cx, cy: principal point [px]; skew: K[0, 1] [px].
        dist: (k1, k2, p1, p2, k3), OpenCV's radial-tangential model.
    """

    width_px: int = 640
    height_px: int = 480
    fx: float = 320.0  # 90° horizontal field of view at 640 px: a wide-angle USB camera
    fy: float = 320.0
    cx: float = 319.5
    cy: float = 239.5
    skew: float = 0.0
    dist: tuple[float, float, float, float, float] = (-0.28, 0.08, 0.0, 0.0, 0.0)

    @property
    def K(self) -> NDArray[np.float64]:  # noqa: N802 (the seed's and OpenCV's name)
        """The 3×3 camera matrix."""
        return np.array([[self.fx, self.skew, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def D(self) -> NDArray[np.float64]:  # noqa: N802 (OpenCV's name)
        """The distortion coefficients as OpenCV takes them, shape (5,)."""
        return np.array(self.dist, dtype=np.float64)

    @property
    def horizontal_fov_rad(self) -> float:
        """Horizontal field of view of the undistorted pinhole [rad]."""
        return 2.0 * math.atan(0.5 * self.width_px / self.fx)

    def scaled(self, width_px: int, height_px: int) -> Intrinsics:
        """The same camera delivering ``width_px`` × ``height_px`` (a resized image)."""
        sx, sy = width_px / self.width_px, height_px / self.height_px
        return replace(
            self,
            width_px=width_px,
            height_px=height_px,
            fx=self.fx * sx,
            fy=self.fy * sy,
            cx=(self.cx + 0.5) * sx - 0.5,
            cy=(self.cy + 0.5) * sy - 0.5,
            skew=self.skew * sx,
        )


@dataclass(frozen=True)
class Mount:
    """Where the pan servo carries the camera (robot frame) [m, rad].

    Attributes:
        pan_axis_x_m, pan_axis_y_m: the servo's vertical axis in the robot frame.
        forward_offset_m: the optical centre, ahead of the axis along the pan direction.
        height_m: the optical centre above the floor.
        tilt_rad: the optical axis pitched down from horizontal (+ = looking down).
        roll_rad: rotation about the optical axis (+ = clockwise in the image).
    """

    pan_axis_x_m: float = 0.10
    pan_axis_y_m: float = 0.0
    forward_offset_m: float = 0.02
    height_m: float = 0.14
    tilt_rad: float = math.radians(25.0)
    roll_rad: float = 0.0


@dataclass(frozen=True)
class ServoScale:
    """Servo position [deg] -> camera pan [rad]: ``pan = sign × radians(deg - centre_deg)
    × gain``. ``sign`` is +1 when larger servo positions turn the camera left."""

    centre_deg: float = 115.0
    sign: int = 1
    gain: float = 1.0

    def pan_rad(self, servo_deg: float) -> float:
        """Camera pan relative to the robot's x axis [rad, + = left]."""
        return self.sign * math.radians(servo_deg - self.centre_deg) * self.gain


@dataclass(frozen=True)
class CameraProfile:
    """The camera part of a calibration profile (module docstring)."""

    name: str = "floorbot wide-angle camera"
    intrinsics: Intrinsics = field(default_factory=Intrinsics)
    mount: Mount = field(default_factory=Mount)
    servo: ServoScale = field(default_factory=ServoScale)

    # --- geometry -------------------------------------------------------------------

    def pose_in_robot(self, pan_rad: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(R, t): a camera-frame point p maps to the robot frame as ``R @ p + t`` [m].

        The camera looks along robot +x turned by ``pan_rad`` about z, pitched down by the
        tilt, rolled about its axis.
        """
        m = self.mount
        # camera axes (x right, y down, z forward) in the robot frame for pan = tilt = 0
        base = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
        cr, sr = math.cos(m.roll_rad), math.sin(m.roll_rad)
        roll = np.array([[cr, -sr, 0.0], [sr, cr, 0.0], [0.0, 0.0, 1.0]])  # about camera z
        ct, st = math.cos(m.tilt_rad), math.sin(m.tilt_rad)
        pitch = np.array([[ct, 0.0, st], [0.0, 1.0, 0.0], [-st, 0.0, ct]])  # about robot y
        cp, sp = math.cos(pan_rad), math.sin(pan_rad)
        yaw = np.array([[cp, -sp, 0.0], [sp, cp, 0.0], [0.0, 0.0, 1.0]])  # about robot z
        rotation = yaw @ pitch @ base @ roll
        centre = np.array(
            [
                m.pan_axis_x_m + m.forward_offset_m * cp,
                m.pan_axis_y_m + m.forward_offset_m * sp,
                m.height_m,
            ]
        )
        return rotation, centre

    def floor_to_image_homography(self, pan_rad: float = 0.0) -> NDArray[np.float64]:
        """H mapping a floor point (robot frame x, y, z = 0) to undistorted pixels:
        ``[u, v, 1] ~ H @ [x, y, 1]`` (K [R^T | -R^T t] with the z column dropped)."""
        rotation, centre = self.pose_in_robot(pan_rad)
        world_to_cam = rotation.T
        t = -world_to_cam @ centre
        projection = self.intrinsics.K @ np.column_stack([world_to_cam, t])
        return projection[:, [0, 1, 3]]

    def image_to_floor_homography(self, pan_rad: float = 0.0) -> NDArray[np.float64]:
        """H⁻¹: undistorted pixels -> floor points (robot frame), the seed's image-to-floor
        transformation, normalised so H[2, 2] = 1."""
        inverse = np.asarray(np.linalg.inv(self.floor_to_image_homography(pan_rad)), np.float64)
        return np.asarray(inverse / inverse[2, 2], dtype=np.float64)

    def undistort(self, uv_px: ArrayLike) -> NDArray[np.float64]:
        """Distorted pixels (N, 2) as the camera delivers them -> undistorted pixels."""
        points = np.asarray(uv_px, dtype=np.float64).reshape(-1, 1, 2)
        k = self.intrinsics.K
        out = cv2.undistortPoints(
            points, k, self.intrinsics.D, R=None, P=k, criteria=_UNDISTORT_CRITERIA
        )
        return np.asarray(out, dtype=np.float64).reshape(-1, 2)

    def distort(self, uv_px: ArrayLike) -> NDArray[np.float64]:
        """Undistorted pixels (N, 2) -> where the real lens puts them."""
        points = np.asarray(uv_px, dtype=np.float64).reshape(-1, 2)
        k = self.intrinsics.K
        rays = np.linalg.solve(k, np.column_stack([points, np.ones(len(points))]).T).T
        out, _ = cv2.projectPoints(rays, np.zeros(3), np.zeros(3), k, self.intrinsics.D)
        return np.asarray(out, dtype=np.float64).reshape(-1, 2)

    def pixels_to_floor(self, uv_px: ArrayLike, pan_rad: float = 0.0) -> NDArray[np.float64]:
        """Camera pixels (N, 2), distorted as delivered -> floor points (N, 2) in the robot
        frame [m]; NaN for pixels on or above the horizon (their ray never meets the floor).
        """
        undistorted = self.undistort(uv_px)
        h = self.image_to_floor_homography(pan_rad)
        ones = np.ones((len(undistorted), 1))
        floor = (h @ np.hstack([undistorted, ones]).T).T
        # a ray meets the floor only if it points down: the camera-frame ray's robot z < 0
        rotation, _ = self.pose_in_robot(pan_rad)
        rays = np.linalg.solve(self.intrinsics.K, np.hstack([undistorted, ones]).T)
        down = (rotation @ rays)[2] < -1e-12
        out = floor[:, :2] / floor[:, 2:3]
        out[~down] = np.nan
        return out

    def floor_to_pixels(self, xy_m: ArrayLike, pan_rad: float = 0.0) -> NDArray[np.float64]:
        """Floor points (N, 2) in the robot frame [m] -> camera pixels as delivered
        (distorted); NaN for points behind the camera."""
        points = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
        rotation, centre = self.pose_in_robot(pan_rad)
        cam = (rotation.T @ (np.column_stack([points, np.zeros(len(points))]) - centre).T).T
        out = np.full((len(points), 2), np.nan)
        ahead = cam[:, 2] > 1e-9
        if ahead.any():
            k = self.intrinsics.K
            projected, _ = cv2.projectPoints(cam[ahead], np.zeros(3), np.zeros(3), k,
                                             self.intrinsics.D)  # fmt: skip
            out[ahead] = projected.reshape(-1, 2)
        return out

    def scaled(self, width_px: int, height_px: int) -> CameraProfile:
        """The profile for images resized to ``width_px`` × ``height_px``."""
        return replace(self, intrinsics=self.intrinsics.scaled(width_px, height_px))

    # --- file -----------------------------------------------------------------------

    def to_file(self, path: str | Path) -> None:
        """Write the profile atomically with cv2.FileStorage (YAML)."""
        target = Path(path)
        fd, temp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".yaml", dir=target.parent)
        os.close(fd)
        try:
            fs = cv2.FileStorage(temp, cv2.FILE_STORAGE_WRITE | cv2.FILE_STORAGE_FORMAT_YAML)
            i, m, s = self.intrinsics, self.mount, self.servo
            fs.write("format", FORMAT)
            fs.write("name", self.name)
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
            fs.write("image_to_floor_homography", self.image_to_floor_homography(0.0))
            fs.release()
            os.replace(temp, target)
        except BaseException:
            Path(temp).unlink(missing_ok=True)
            raise

    @classmethod
    def from_file(cls, path: str | Path) -> CameraProfile:
        """Read and validate a ``floorbot-camera/1`` file; raises FileFormatError naming
        the file, the key and what was expected."""
        source = Path(path)
        if not source.is_file():
            raise FileFormatError(source, "", "an existing camera profile file")
        try:
            fs = cv2.FileStorage(str(source), cv2.FILE_STORAGE_READ)
        except (cv2.error, SystemError) as exc:  # OpenCV 5 wraps its parser error so
            raise FileFormatError(source, "", "a YAML file cv2.FileStorage can read",
                                  str(exc).strip().splitlines()[-1]) from exc  # fmt: skip
        try:
            return _read(source, fs)
        finally:
            fs.release()


def _node(source: Path, fs: cv2.FileStorage, key: str) -> cv2.FileNode:
    node = fs.getNode(key)
    if node.empty() or node.isNone():
        raise FileFormatError(source, key, "a value (the key is required)")
    return node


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


def _matrix(
    source: Path, fs: cv2.FileStorage, key: str, shape: tuple[int, ...]
) -> NDArray[np.float64]:
    node = _node(source, fs, key)
    value = node.mat() if node.isMap() else None
    if value is None or value.size != math.prod(shape):
        raise FileFormatError(source, key, f"an opencv-matrix of {shape[0]}x{shape[-1]} numbers")
    return np.asarray(value, dtype=np.float64).reshape(shape)


def _read(source: Path, fs: cv2.FileStorage) -> CameraProfile:
    fmt = _node(source, fs, "format")
    if not fmt.isString() or fmt.string() != FORMAT:
        raise FileFormatError(source, "format", repr(FORMAT), fmt.string() or fmt.real())
    unknown = sorted(set(fs.root().keys()) - KEYS)
    if unknown:
        raise FileFormatError(
            source, unknown[0], f"a known key (one of: {', '.join(sorted(KEYS))})"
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
    intrinsics = Intrinsics(width, height, float(k[0, 0]), float(k[1, 1]), float(k[0, 2]),
                            float(k[1, 2]), float(k[0, 1]),
                            (float(dist[0]), float(dist[1]), float(dist[2]), float(dist[3]),
                             float(dist[4])))  # fmt: skip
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
    )
    profile = CameraProfile(name, intrinsics, mount, servo)
    if not fs.getNode("image_to_floor_homography").empty():
        stored = _matrix(source, fs, "image_to_floor_homography", (3, 3))
        implied = profile.image_to_floor_homography(0.0)
        scale = float(np.abs(implied).max())
        if float(np.abs(stored - implied).max()) > HOMOGRAPHY_TOLERANCE * scale:
            raise FileFormatError(
                source, "image_to_floor_homography",
                "the homography that camera_matrix and the mount imply (recalibrate, or "
                "delete the key to have it recomputed)",
            )  # fmt: skip
    return profile
