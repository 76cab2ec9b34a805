"""The camera part of the calibration profile: intrinsics K and distortion, where the pan
servo carries the camera, and the image <-> floor mapping they imply.

Seed 002's calibration chain, in the terms used here:

- **K** (seed: "adjustments for principal point offset, aspect ratio and non-orthogonal
  axes") is OpenCV's camera matrix ``[[fx, s, cx], [0, fy, cy], [0, 0, 1]]``, with the
  lens distortion ``(k1, k2, p1, p2, k3)`` of OpenCV's model
  (:mod:`floorbot.calibration.pinhole` has the seed's own parameters and its M).
- **T** (seed: "floor to robot roto-translation") is here the camera's pose in the robot
  frame, built from the mount: the pan axis at (``pan_axis_x_m``, ``pan_axis_y_m``), the
  optical centre ``forward_offset_m`` ahead of it along the pan direction and
  ``height_m`` above the floor, the optical axis pitched down by ``tilt_rad``.
- **H** (seed: "image to floor transformation using a reference white square") is the
  3×3 homography from undistorted image pixels to floor points (robot frame, z = 0) that K
  and the pose imply; for the floor plane the seed's 3×4 M collapses to it (the z column
  drops out), and its inverse formulas (S, D, seed eq. 8) are this homography's inverse.

``floorbot calibrate`` estimates and writes the same file; perception reads only it,
never the simulator's truth. Frames: robot x forward, y left, z up, origin at the centre
of the axle; camera OpenCV (x right, y down, z forward); image u right, v down [px].

The file (``floorbot-camera/2``, ``/1`` still read) is written and read with
``cv2.FileStorage`` (YAML) by :mod:`floorbot.calibration.camera_file`, so OpenCV tools
read ``camera_matrix`` and ``distortion_coefficients`` directly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from floorbot.calibration.pinhole import camera_rotation

# Undistortion is iterative: OpenCV's default 5 steps leave ~0.1 px (and 8 px in the corners)
# with a wide-angle k1; run it to convergence instead.
_UNDISTORT_CRITERIA = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-12)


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
    × gain``. ``sign`` is +1 when larger servo positions turn the camera left.

    ``presets``: the pan measured at servo positions (``floorbot calibrate servo``), as
    (deg, rad) pairs in ascending deg; when given (two or more), the pan follows them
    exactly, linearly between them and along the end pieces beyond (a servo that is not
    linear, or whose presets are not where its scale says).
    """

    centre_deg: float = 115.0
    sign: int = 1
    gain: float = 1.0
    presets: tuple[tuple[float, float], ...] = ()

    def pan_rad(self, servo_deg: float) -> float:
        """Camera pan relative to the robot's x axis [rad, + = left]."""
        if len(self.presets) >= 2:
            degs = [p[0] for p in self.presets]
            k = 0
            while k < len(degs) - 2 and servo_deg > degs[k + 1]:
                k += 1
            (d0, p0), (d1, p1) = self.presets[k], self.presets[k + 1]
            return p0 + (p1 - p0) * (servo_deg - d0) / (d1 - d0)
        return self.sign * math.radians(servo_deg - self.centre_deg) * self.gain


@dataclass(frozen=True)
class CalibrationRecord:
    """How the profile was made (``floorbot calibrate``; None for a hand-made one). A
    figure of a step that was not run is None.

    Attributes:
        steps: the steps that measured it ("intrinsics floor mount servo").
        made_at: when (ISO 8601 text).
        intrinsics_rms_px: RMS reprojection error of the board views [px].
        intrinsics_views: board views used.
        camera_matrix_std: one standard deviation of fx, fy, cx, cy [px].
        floor_rms_px: RMS corner residual of the square placements [px].
        floor_placements: square placements used.
        mount_residual_mm: RMS of phase 2's motion equations [mm].
    """

    steps: str = ""
    made_at: str = ""
    intrinsics_rms_px: float | None = None
    intrinsics_views: int | None = None
    camera_matrix_std: tuple[float, float, float, float] | None = None
    floor_rms_px: float | None = None
    floor_placements: int | None = None
    mount_residual_mm: float | None = None


@dataclass(frozen=True)
class CameraProfile:
    """The camera part of a calibration profile (module docstring)."""

    name: str = "floorbot wide-angle camera"
    intrinsics: Intrinsics = field(default_factory=Intrinsics)
    mount: Mount = field(default_factory=Mount)
    servo: ServoScale = field(default_factory=ServoScale)
    record: CalibrationRecord | None = None

    # --- geometry -------------------------------------------------------------------

    def pose_in_robot(self, pan_rad: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(R, t): a camera-frame point p maps to the robot frame as ``R @ p + t`` [m].

        The camera looks along robot +x turned by ``pan_rad`` about z, pitched down by the
        tilt, rolled about its axis.
        """
        m = self.mount
        rotation = camera_rotation(pan_rad, m.tilt_rad, m.roll_rad)
        cp, sp = math.cos(pan_rad), math.sin(pan_rad)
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
        """Undistorted pixels (N, 2) -> where the real lens puts them: OpenCV's model as
        cv2.projectPoints applies it (which, like cv2.undistortPoints, leaves out K's
        skew; OpenCV's calibration never has one), in numpy, many times faster."""
        points = np.asarray(uv_px, dtype=np.float64).reshape(-1, 2)
        i = self.intrinsics
        k1, k2, p1, p2, k3 = i.dist
        y = (points[:, 1] - i.cy) / i.fy
        x = (points[:, 0] - i.cx) / i.fx
        r2 = x * x + y * y
        radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
        xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
        yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
        return np.column_stack([i.fx * xd + i.cx, i.fy * yd + i.cy])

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
        """Write the profile atomically (``floorbot-camera/2``, cv2.FileStorage YAML)."""
        from floorbot.calibration.camera_file import write_camera_profile

        write_camera_profile(self, Path(path))

    @classmethod
    def from_file(cls, path: str | Path) -> CameraProfile:
        """Read and validate a ``floorbot-camera/1`` or ``/2`` file; raises
        FileFormatError naming the file, the key and what was expected."""
        from floorbot.calibration.camera_file import read_camera_profile

        return read_camera_profile(Path(path))
