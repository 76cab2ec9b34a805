"""Phase 1: one least-squares fit of the camera above the floor to the squares' corners,
with the side lengths, right angles and floor errors it reports."""

from __future__ import annotations

import math

import numpy as np
import pytest

from floorbot.calibration.camera import CameraProfile
from floorbot.calibration.floor import CalibrationError, calibrate_floor, square_corners
from floorbot.calibration.pinhole import CameraOnFloor, apply_homography

K = CameraProfile().intrinsics.K
TRUE = CameraOnFloor(height_m=0.1437, tilt_rad=math.radians(26.2), roll_rad=math.radians(0.8))


def seen(
    poses: list[tuple[float, float, float]], noise_px: float = 0.0, seed: int = 0
) -> list[np.ndarray]:
    """Corners (undistorted px) of squares at (x, y, θ) in F, counter-clockwise on the floor."""
    h = TRUE.floor_to_image(K)
    rng = np.random.default_rng(seed)
    out = []
    for x, y, theta in poses:
        c, s = math.cos(theta), math.sin(theta)
        floor = square_corners(0.21) @ np.array([[c, s], [-s, c]]) + [x, y]
        out.append(apply_homography(h, floor) + rng.normal(0.0, noise_px, (4, 2)))
    return out


PLACES = [(0.33, 0.0, 0.1), (0.45, 0.25, -0.3), (0.45, -0.25, 0.5), (0.7, 0.05, 0.2)]


def test_exact_corners_give_the_exact_camera() -> None:
    fit = calibrate_floor(seen(PLACES), K)
    assert fit.camera.height_m == pytest.approx(TRUE.height_m, abs=1e-9)
    assert fit.camera.tilt_rad == pytest.approx(TRUE.tilt_rad, abs=1e-9)
    assert fit.camera.roll_rad == pytest.approx(TRUE.roll_rad, abs=1e-9)
    for place, p in zip(PLACES, fit.placements, strict=True):
        assert p.pose[:2] == pytest.approx(place[:2], abs=1e-9)
        assert p.side_lengths_m == pytest.approx((0.21,) * 4, abs=1e-9)
        assert p.corner_angles_deg == pytest.approx((90.0,) * 4, abs=1e-6)
        assert p.floor_error_mm == pytest.approx(0.0, abs=1e-6)


def test_noisy_corners_report_their_errors_and_a_small_std() -> None:
    fit = calibrate_floor(seen(PLACES, noise_px=0.1), K)
    assert abs(fit.camera.height_m - TRUE.height_m) < 5e-4
    assert abs(fit.camera.tilt_rad - TRUE.tilt_rad) < math.radians(0.1)
    assert 0.05 < fit.rms_px < 0.15
    assert all(0.0 < s < 1e-3 for s in fit.std)
    for p in fit.placements:
        assert max(abs(s - 0.21) for s in p.side_lengths_m) < 0.003
        assert max(abs(a - 90.0) for a in p.corner_angles_deg) < 1.0
        assert 0.0 < p.floor_error_mm < 2.0


def test_one_placement_is_enough_and_checks_the_camera() -> None:
    fit = calibrate_floor(seen(PLACES[:1], noise_px=0.05), K)
    assert abs(fit.camera.height_m - TRUE.height_m) < 2e-3
    assert len(fit.placements) == 1


def test_the_image_to_floor_homography_maps_back_to_the_floor() -> None:
    fit = calibrate_floor(seen(PLACES), K)
    h = fit.image_to_floor(K)
    back = apply_homography(h, seen(PLACES)[0])
    c, s = math.cos(0.1), math.sin(0.1)
    np.testing.assert_allclose(
        back, square_corners(0.21) @ np.array([[c, s], [-s, c]]) + [0.33, 0.0], atol=1e-9
    )


def test_no_placement_and_mirrored_corners_are_errors() -> None:
    with pytest.raises(CalibrationError, match="no square"):
        calibrate_floor([], K)
    mirrored = [c[::-1] for c in seen(PLACES)]
    with pytest.raises(CalibrationError):
        calibrate_floor(mirrored, K)
