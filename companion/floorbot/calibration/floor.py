"""Phase 1 of seed 002's calibration: image -> floor, from the 21 cm white square.

The robot stands still; the square is laid on the floor at one or several places (near,
far, left, right) and seen by the camera, whose intrinsics K and distortion are known
(``floorbot calibrate intrinsics``). All placements go into one least-squares fit of the
floor homography H = K [r1 r2 t] (seed: M with its z column dropped, "H matrix
transformation ... image to floor"), parametrised by the camera's height, tilt and roll
above the floor (:class:`~floorbot.calibration.pinhole.CameraOnFloor`, the floor frame F
of the camera's foot point) and each placement's unknown position and turn on the floor
(x, y, θ): 3 + 3·n unknowns for 8·n corner coordinates, minimised in image pixels.

Why not the seed's free 3×3 H: four corners determine a free homography exactly, so one
placement could not tell a wrong H from a right one (no residual, no side lengths to
report), and a free H fitted near the robot says little about the floor 1.5 m away. With
K known the homography has only the camera's 3 degrees of freedom above the floor that
matter, every placement checks them, and the result is the camera's mount (height, tilt,
roll), which is what the profile stores and the plane decomposition recovers
(:func:`~floorbot.calibration.pinhole.camera_on_floor_from_homography`, the start).

Reported per placement, from the detected corners mapped to the floor through the fitted
H: the four side lengths [m], the four corner angles [deg], and the floor reprojection
error [mm] (RMS distance of those points from the fitted square's corners).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares

from floorbot.calibration.pinhole import (
    CameraOnFloor,
    apply_homography,
    camera_on_floor_from_homography,
)
from floorbot.calibration.square import SQUARE_SIDE_M
from floorbot.errors import FloorbotError

F64 = NDArray[np.float64]


class CalibrationError(FloorbotError):
    """A calibration step could not produce a result; the message says what to do next."""


@dataclass(frozen=True)
class PlacementFit:
    """One placement of the square after the fit.

    Attributes:
        pose: (x [m], y [m], θ [rad]) of the square's centre and turn in the floor frame F.
        corners_floor_m: (4, 2) the detected corners mapped to the floor through H [m].
        side_lengths_m: the four sides of that quadrilateral [m].
        corner_angles_deg: its four corner angles [deg].
        floor_error_mm: RMS distance of the mapped corners from the fitted square's [mm].
        image_rms_px: RMS of the corner residuals in the image [px].
    """

    pose: tuple[float, float, float]
    corners_floor_m: F64
    side_lengths_m: tuple[float, float, float, float]
    corner_angles_deg: tuple[float, float, float, float]
    floor_error_mm: float
    image_rms_px: float

    @property
    def distance_m(self) -> float:
        """[m] from the camera's foot point to the square's centre."""
        return math.hypot(self.pose[0], self.pose[1])


@dataclass(frozen=True)
class FloorCalibration:
    """Phase 1's result (module docstring).

    Attributes:
        camera: height, tilt and roll of the camera above the floor.
        std: one standard deviation of (height [m], tilt [rad], roll [rad]).
        placements: every placement, in the order given.
        rms_px: RMS corner residual over all placements [px].
        side_m: the square's side used [m].
    """

    camera: CameraOnFloor
    std: tuple[float, float, float]
    placements: tuple[PlacementFit, ...]
    rms_px: float
    side_m: float

    def image_to_floor(self, camera_matrix: ArrayLike) -> F64:
        """H⁻¹: undistorted pixels -> floor frame F [m], normalised H[2, 2] = 1."""
        inverse = np.linalg.inv(self.camera.floor_to_image(camera_matrix))
        return np.asarray(inverse / inverse[2, 2], dtype=np.float64)


def square_corners(side_m: float) -> F64:
    """The square's corners in its own frame [m], counter-clockwise."""
    h = 0.5 * side_m
    return np.array([[-h, -h], [h, -h], [h, h], [-h, h]])


def _place(pose: F64, model: F64) -> F64:
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return np.asarray(model @ np.array([[c, s], [-s, c]]) + pose[:2], dtype=np.float64)


def _project(k: F64, camera: F64, floor_xy: F64) -> F64:
    h = CameraOnFloor(float(camera[0]), float(camera[1]), float(camera[2])).floor_to_image(k)
    return apply_homography(h, floor_xy)


def _initial(k: F64, corners: F64, model: F64) -> tuple[CameraOnFloor, F64]:
    """Camera and square pose in F from one placement (homography + decomposition)."""
    h, _ = cv2.findHomography(model, corners, 0)
    if h is None:
        raise CalibrationError("a placement's corners do not form a square seen in perspective")
    try:
        d = camera_on_floor_from_homography(k, h)
    except ValueError as exc:
        raise CalibrationError(f"a placement cannot be seen from above the floor: {exc}") from exc
    # the square's centre and turn in F (F: origin at the foot, x along the camera's yaw)
    c, s = math.cos(d.yaw_rad), math.sin(d.yaw_rad)
    to_f = np.array([[c, s], [-s, c]])
    centre = to_f @ (np.zeros(2) - np.asarray(d.foot_m))
    return d.camera, np.array([centre[0], centre[1], -d.yaw_rad])


def calibrate_floor(
    placements: Sequence[ArrayLike],
    camera_matrix: ArrayLike,
    side_m: float = SQUARE_SIDE_M,
) -> FloorCalibration:
    """Fit phase 1 (module docstring) to the squares seen from one camera pose.

    Args:
        placements: each a (4, 2) array of the square's corners in undistorted pixels
            [px], counter-clockwise on the floor (as :func:`~floorbot.calibration.
            square.find_squares` orders them).
        camera_matrix: K at the image size of the corners.
        side_m: the square's side [m].

    Raises:
        CalibrationError: no placement, or corners that no camera above the floor sees.
    """
    k = np.asarray(camera_matrix, dtype=np.float64)
    corners = [np.asarray(p, dtype=np.float64).reshape(4, 2) for p in placements]
    if not corners:
        raise CalibrationError("no square was seen: lay the 21 cm square on the floor in view")
    model = square_corners(side_m)
    starts = [_initial(k, c, model) for c in corners]
    camera0 = np.median([[s[0].height_m, s[0].tilt_rad, s[0].roll_rad] for s in starts], axis=0)
    poses0 = [s[1] for s in starts]
    x0 = np.concatenate([camera0, *poses0])
    observed = np.concatenate([c.ravel() for c in corners])

    def residuals(x: F64) -> F64:
        out = [
            _project(k, x[:3], _place(x[3 + 3 * j : 6 + 3 * j], model)).ravel()
            for j in range(len(corners))
        ]
        return np.asarray(np.concatenate(out) - observed, dtype=np.float64)

    fit = least_squares(residuals, x0, method="lm", x_scale="jac")
    x = fit.x
    r = fit.fun
    dof = max(1, r.size - x.size)
    sigma2 = float(r @ r) / dof
    try:
        covariance = np.linalg.inv(fit.jac.T @ fit.jac) * sigma2
        std3 = np.sqrt(np.clip(np.diag(covariance)[:3], 0.0, None))
    except np.linalg.LinAlgError:
        std3 = np.full(3, np.inf)
    camera = CameraOnFloor(float(x[0]), float(x[1]), float(x[2]))
    if camera.height_m <= 0.0:
        raise CalibrationError(
            "the squares seen put the camera below the floor: recalibrate "
            "the intrinsics (floorbot calibrate intrinsics)"
        )
    to_floor = np.linalg.inv(camera.floor_to_image(k))
    fits = []
    for j, c in enumerate(corners):
        pose = x[3 + 3 * j : 6 + 3 * j]
        on_floor = apply_homography(to_floor, c)
        expected = _place(pose, model)
        error_mm = 1000.0 * float(np.sqrt(np.mean(np.sum((on_floor - expected) ** 2, axis=1))))
        image_r = r[8 * j : 8 * j + 8]
        fits.append(
            PlacementFit(
                pose=(float(pose[0]), float(pose[1]), float(math.remainder(pose[2], math.tau))),
                corners_floor_m=on_floor,
                side_lengths_m=_sides(on_floor),
                corner_angles_deg=_angles(on_floor),
                floor_error_mm=error_mm,
                image_rms_px=float(np.sqrt(np.mean(image_r**2))),
            )
        )
    return FloorCalibration(
        camera=camera,
        std=(float(std3[0]), float(std3[1]), float(std3[2])),
        placements=tuple(fits),
        rms_px=float(np.sqrt(np.mean(r**2))),
        side_m=side_m,
    )


def _sides(quad: F64) -> tuple[float, float, float, float]:
    s = np.linalg.norm(np.roll(quad, -1, axis=0) - quad, axis=1)
    return float(s[0]), float(s[1]), float(s[2]), float(s[3])


def _angles(quad: F64) -> tuple[float, float, float, float]:
    out = []
    for i in range(4):
        a = quad[i - 1] - quad[i]
        b = quad[(i + 1) % 4] - quad[i]
        cosine = float(np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b)))
        out.append(math.degrees(math.acos(max(-1.0, min(1.0, cosine)))))
    return out[0], out[1], out[2], out[3]
