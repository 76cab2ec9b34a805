"""Seed 000's closed-form ground mapping (eq. 6, eq. 10) against the calibration's
homography, and the discrepancy of eq. 10 as printed.

Tolerance: eq. 6 with the corrected eq. 10 and the homography are both exact for the
undistorted pinhole, so they differ by floating-point rounding only. The homography path
rounds through cv2.undistortPoints (K⁻¹ then K, ~1e-13 px even with zero distortion) and a
3×3 inverse of condition number ~1e3 (≈1e-13 relative); at 2.5 m one pixel row spans
0.15 m of floor (640×480), so the differences are ~1e-13 m. 1e-9 m is far above rounding
and far below anything physical (measured: 4e-15 m within 2.5 m, 5e-14 m out to 15 m).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from floorbot.calibration.camera import CameraProfile, Intrinsics, Mount

from .ground import (
    closed_form_floor_points,
    seed000_x_g,
    seed000_x_g_as_printed,
    seed000_y_g,
)

PINHOLE = CameraProfile(intrinsics=Intrinsics(dist=(0.0, 0.0, 0.0, 0.0, 0.0)))
TOLERANCE_M = 1e-9  # see the module docstring
Z_M, GAMMA, FOCAL = PINHOLE.mount.height_m, PINHOLE.mount.tilt_rad, PINHOLE.intrinsics.fx


def pixel_grid(camera: CameraProfile, step_px: float = 3.0) -> np.ndarray:
    i = camera.intrinsics
    u, v = np.meshgrid(np.arange(0.0, i.width_px, step_px), np.arange(0.0, i.height_px, step_px))
    return np.column_stack([u.ravel(), v.ravel()])


@pytest.mark.parametrize(
    "camera",
    [
        PINHOLE,
        CameraProfile(
            intrinsics=Intrinsics(320, 240, 200.0, 200.0, 150.0, 130.0, 0.0, (0.0,) * 5),
            mount=Mount(
                pan_axis_x_m=0.05,
                pan_axis_y_m=0.03,
                forward_offset_m=0.0,
                height_m=0.3,
                tilt_rad=math.radians(40.0),
            ),
        ),
    ],
    ids=["default-mount", "other-mount"],
)
def test_eq6_and_corrected_eq10_agree_with_the_homography(camera: CameraProfile) -> None:
    uv = pixel_grid(camera)
    closed = closed_form_floor_points(camera, uv)
    homography = camera.pixels_to_floor(uv, 0.0)  # zero distortion: uv is undistorted
    below = np.isfinite(homography[:, 0])
    assert (np.isfinite(closed[:, 0]) == below).all()  # the same horizon
    _, centre = camera.pose_in_robot(0.0)
    near = np.hypot(homography[:, 0] - centre[0], homography[:, 1] - centre[1]) <= 2.5
    assert (below & near).sum() > 1000
    np.testing.assert_allclose(closed[below & near], homography[below & near], atol=TOLERANCE_M)
    # and far beyond the range of interest, out to the horizon, still at rounding level
    np.testing.assert_allclose(closed[below], homography[below], atol=1e-6)


def test_eq6_is_the_trigonometry_of_the_tilted_ray() -> None:
    y_i = np.linspace(-240.0, 140.0, 50)  # up to just below the horizon (149 px up)
    alpha = np.arctan(y_i / FOCAL)
    direct = Z_M / np.tan(GAMMA - alpha) - Z_M / math.tan(GAMMA)
    np.testing.assert_allclose(seed000_y_g(y_i, Z_M, GAMMA, FOCAL), direct, atol=1e-12)
    assert seed000_y_g(0.0, Z_M, GAMMA, FOCAL) == 0.0  # the principal point sees E


def test_on_and_above_the_horizon_there_is_no_ground() -> None:
    horizon = FOCAL * math.tan(GAMMA)  # [px] above the principal point
    y_i = np.array([horizon + 1e-6, horizon + 10.0, 400.0])
    assert np.isnan(seed000_y_g(y_i, Z_M, GAMMA, FOCAL)).all()
    assert np.isnan(seed000_x_g(np.full(3, 50.0), y_i, Z_M, GAMMA, FOCAL)).all()


def test_corrected_eq10_is_the_magnification_on_the_row_of_e() -> None:
    x_i = np.linspace(-300.0, 300.0, 13)
    magnification = (Z_M / math.sin(GAMMA)) / FOCAL  # eq. 1: M = D / I_cam
    np.testing.assert_allclose(seed000_x_g(x_i, 0.0, Z_M, GAMMA, FOCAL), magnification * x_i)


def test_eq10_as_printed_holds_only_on_the_row_of_e_to_the_right() -> None:
    # x_i ≥ 0 on the row through E (y_i = 0): the printed form equals M·x_i, exactly
    right = np.linspace(0.0, 300.0, 7)
    np.testing.assert_allclose(
        seed000_x_g_as_printed(right, Z_M, GAMMA, FOCAL),
        seed000_x_g(right, 0.0, Z_M, GAMMA, FOCAL),
        atol=1e-12,
    )
    # to the left of the principal point it is not even symmetric: 1.9× at x_i = −100 px
    left = seed000_x_g_as_printed(-100.0, Z_M, GAMMA, FOCAL)
    assert float(left) / float(seed000_x_g_as_printed(100.0, Z_M, GAMMA, FOCAL)) == pytest.approx(
        -(1 + 100 / FOCAL) / (1 - 100 / FOCAL)
    )


def test_eq10_as_printed_ignores_the_distance_and_misses_by_centimetres() -> None:
    # a pixel 100 px right of the centre, 60 px up: the floor 0.55 m ahead of the camera,
    # 17.3 cm to the right; the printed eq. 10 says 10.4 cm (its scale is that of row E)
    x_i, y_i = 100.0, 60.0
    uv = np.array([[PINHOLE.intrinsics.cx + x_i, PINHOLE.intrinsics.cy - y_i]])
    truth_right_m = -PINHOLE.pixels_to_floor(uv)[0, 1]
    assert truth_right_m == pytest.approx(0.1731, abs=1e-4)
    assert float(seed000_x_g(x_i, y_i, Z_M, GAMMA, FOCAL)) == pytest.approx(truth_right_m)
    printed = float(seed000_x_g_as_printed(x_i, Z_M, GAMMA, FOCAL))
    assert printed == pytest.approx(0.1035, abs=1e-4)
    assert truth_right_m - printed > 0.06
    # and it is the same for every row: no ϑ-free reading can follow the distance
    near_row = np.array([[PINHOLE.intrinsics.cx + x_i, PINHOLE.intrinsics.cy + 100.0]])
    assert -PINHOLE.pixels_to_floor(near_row)[0, 1] == pytest.approx(0.0620, abs=1e-4)


@pytest.mark.parametrize(
    "camera",
    [
        CameraProfile(mount=Mount(roll_rad=0.01)),
        CameraProfile(intrinsics=Intrinsics(fy=330.0)),
        CameraProfile(intrinsics=Intrinsics(skew=1.0)),
        CameraProfile(mount=Mount(tilt_rad=0.0)),
    ],
    ids=["roll", "non-square", "skew", "level"],
)
def test_the_closed_form_refuses_what_the_seed_does_not_model(camera: CameraProfile) -> None:
    with pytest.raises(ValueError, match="closed form"):
        closed_form_floor_points(camera, np.zeros((1, 2)))
