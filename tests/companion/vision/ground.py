"""Seed 000's closed-form ground-plane mapping (section 3.1 "Camera", eq. 1-10).

The same image -> floor mapping as the calibration's homography
(:meth:`CameraProfile.image_to_floor_homography`), written out for a pinhole camera at
height z whose optical axis is pitched down by γ, with no roll and square pixels. Kept to
check the homography against an independent derivation, and to document where the
printed equations hold.

Symbols (the seed's, reconstructed from the garbled PDF extraction; its figure 2 is lost):

* z [m]: height of the camera's optical centre above the ground (seed: z, Z).
* γ [rad]: tilt, the angle between the optical axis and the ground (+ = looking down).
* I_cam [px]: focal length, the distance of the image plane from the lens (K's fx = fy).
* y_i [px]: image coordinate from the principal point, + towards the horizon (up in the
  image: ``y_i = cy − v``), on the undistorted image. The seed: "the magnitude of v and w
  can be considered as the positive and negative values of y_i", v being the part of the
  ground beyond E and w the part before it.
* x_i [px]: image coordinate from the principal point, + to the right (``x_i = u − cx``).
* E: where the optical axis meets the ground, ``z / tan γ`` ahead of the camera's foot.
* D = z / sin γ [m]: distance from the lens to E along the optical axis (seed, below eq. 3).
* M = D / I_cam [m/px]: the magnification at E (eq. 1).
* ϑ [rad]: in eq. 7-10; the extraction does not define it (it labels figure 2 (b)).
* y_g [m]: ground distance from E, + away from the camera (along the optical axis's
  ground track); x_g [m]: ground distance from that track, + to the right.

Derivation of eq. 6 (it is correct as printed): a pixel y_i sees the ground along a ray
α = atan(y_i / I_cam) above the optical axis, depressed γ − α below the horizontal, so it
meets the ground ``z / tan(γ − α)`` from the camera's foot, and
``y_g = z/tan(γ − α) − z/tan γ = z·sin α / (sin γ · sin(γ − α))
= z·y_i / (sin γ · (I_cam·sin γ − y_i·cos γ))``.

Eq. 10 is not correct as printed. The ground point lies ``z·cos α / sin(γ − α)`` ahead of
the lens along the optical axis, and the lateral offset of a pixel scales with that depth:
``x_g = x_i · z·cos α / (I_cam · sin(γ − α)) = z·x_i / (I_cam·sin γ − y_i·cos γ)`` —
eq. 6's denominator without its 1/sin γ, and at the row of E (y_i = 0) exactly ``M·x_i``.
The printed ``x_g = |x_i|·(Z·cos ϑ − M·x_i·sin γ) / (sin γ·(I_cam·cos ϑ − |x_i|))`` does not
depend on y_i at all, so it cannot follow the lateral scale growing with distance. With
ϑ = 0 (no roll: the scaled image plane and the ground share their x axis, the only reading
that needs no lost figure) and M = z / (I_cam·sin γ), its numerator is
``Z·(1 − x_i/I_cam)``, so it equals ``M·x_i`` for x_i ≥ 0 — right on the row of E only —
and ``M·|x_i|·(1 + |x_i|/I_cam)/(1 − |x_i|/I_cam)`` for x_i < 0, which is not even
symmetric. :func:`seed000_x_g_as_printed` keeps it for the test that documents this.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from floorbot.calibration.camera import CameraProfile

F64 = NDArray[np.float64]


def seed000_y_g(y_i_px: ArrayLike, z_m: float, gamma_rad: float, focal_px: float) -> F64:
    """Seed 000 eq. 6: ground distance from E [m] of image row offset ``y_i_px`` [px, +
    up]; NaN on and above the horizon (the ray never meets the ground)."""
    y_i = np.asarray(y_i_px, dtype=np.float64)
    denominator = math.sin(gamma_rad) * (focal_px * math.sin(gamma_rad) - y_i * math.cos(gamma_rad))
    with np.errstate(divide="ignore", invalid="ignore"):
        y_g = z_m * y_i / denominator
    return np.where(denominator > 0, y_g, np.nan)


def seed000_x_g(
    x_i_px: ArrayLike, y_i_px: ArrayLike, z_m: float, gamma_rad: float, focal_px: float
) -> F64:
    """Seed 000 eq. 10, corrected (module docstring): lateral ground offset [m, + right]
    of the pixel (``x_i_px``, ``y_i_px``) [px]; NaN on and above the horizon."""
    x_i = np.asarray(x_i_px, dtype=np.float64)
    y_i = np.asarray(y_i_px, dtype=np.float64)
    denominator = focal_px * math.sin(gamma_rad) - y_i * math.cos(gamma_rad)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_g = z_m * x_i / denominator
    return np.where(denominator > 0, x_g, np.nan)


def seed000_x_g_as_printed(
    x_i_px: ArrayLike, z_m: float, gamma_rad: float, focal_px: float, theta_rad: float = 0.0
) -> F64:
    """Seed 000 eq. 10 as printed, ``x_g = |x_i|·(Z·cos ϑ − M·x_i·sin γ) /
    (sin γ·(I_cam·cos ϑ − |x_i|))`` with M = z / (I_cam·sin γ) (eq. 1) and the sign of
    x_i; right only on the row of E for x_i ≥ 0 (module docstring). [m]"""
    x_i = np.asarray(x_i_px, dtype=np.float64)
    s, c = math.sin(gamma_rad), math.cos(theta_rad)
    magnification = z_m / (focal_px * s)
    magnitude = (
        np.abs(x_i) * (z_m * c - magnification * x_i * s) / (s * (focal_px * c - np.abs(x_i)))
    )
    return np.asarray(np.sign(x_i) * magnitude, dtype=np.float64)


def closed_form_floor_points(camera: CameraProfile, uv_undistorted_px: ArrayLike) -> F64:
    """Undistorted pixels (N, 2) -> floor points (N, 2) in the robot frame [m] at pan 0,
    through eq. 6 and the corrected eq. 10; NaN on and above the horizon.

    Raises:
        ValueError: the profile has roll, skew or non-square pixels (the seed's model
            has none of them), or does not look down (then E does not exist).
    """
    i, m = camera.intrinsics, camera.mount
    if m.roll_rad != 0.0 or i.skew != 0.0 or i.fx != i.fy or not m.tilt_rad > 0.0:
        raise ValueError("seed 000's closed form needs roll = 0, skew = 0, fx = fy, tilt > 0")
    uv = np.asarray(uv_undistorted_px, dtype=np.float64).reshape(-1, 2)
    x_i = uv[:, 0] - i.cx
    y_i = i.cy - uv[:, 1]
    z, gamma = m.height_m, m.tilt_rad
    y_g = seed000_y_g(y_i, z, gamma, i.fx)
    x_g = seed000_x_g(x_i, y_i, z, gamma, i.fx)
    _, centre = camera.pose_in_robot(0.0)
    ahead = centre[0] + z / math.tan(gamma) + y_g  # robot x: camera foot + E + y_g
    left = centre[1] - x_g  # robot y is + left, x_g + right
    return np.column_stack([ahead, left])
