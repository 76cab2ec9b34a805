"""Seed 002's pinhole model: K from (f, u0, v0, a, α), M = K[R|t], the floor homography,
the seed's closed-form inverse (S, D) against the homography's inverse, the plane
decomposition and the seed's T."""

from __future__ import annotations

import math

import numpy as np
import pytest

from floorbot.calibration.camera import CameraProfile, Mount
from floorbot.calibration.pinhole import (
    CameraOnFloor,
    SeedIntrinsics,
    angles_of_camera_rotation,
    apply_homography,
    camera_on_floor_from_homography,
    camera_rotation,
    floor_homography,
    projection_matrix,
    seed_camera_matrix,
    seed_floor_to_robot,
    seed_image_to_floor,
    seed_intrinsics,
)


def test_seed_k_is_opencv_k_with_aspect_and_skew() -> None:
    p = SeedIntrinsics(f=500.0, u0=320.0, v0=240.0, a=1.02, alpha=0.01)
    k = seed_camera_matrix(p)
    np.testing.assert_allclose(
        k, [[500.0, 1.02 * 0.01 * 500.0, 320.0], [0.0, 510.0, 240.0], [0.0, 0.0, 1.0]]
    )
    back = seed_intrinsics(k)
    assert (back.f, back.u0, back.v0) == (500.0, 320.0, 240.0)
    assert back.a == pytest.approx(1.02) and back.alpha == pytest.approx(0.01)


def test_m_projects_like_a_pinhole() -> None:
    k = seed_camera_matrix(SeedIntrinsics(400.0, 300.0, 200.0, 1.0, 0.0))
    m = projection_matrix(k, np.eye(3), [0.1, -0.2, 2.0])
    uvw = m @ np.array([0.3, 0.4, 1.0, 1.0])
    # camera point (0.4, 0.2, 3.0): u = 400·0.4/3 + 300, v = 400·0.2/3 + 200
    assert uvw[0] / uvw[2] == pytest.approx(400 * 0.4 / 3 + 300)
    assert uvw[1] / uvw[2] == pytest.approx(400 * 0.2 / 3 + 200)


@pytest.mark.parametrize("skew", [0.0, 0.8])
def test_seed_inverse_s_d_equals_the_homography_inverse(skew: float) -> None:
    camera = CameraProfile(mount=Mount(height_m=0.15, tilt_rad=math.radians(28), roll_rad=0.02))
    k = camera.intrinsics.K
    k[0, 1] = skew
    rotation, centre = camera.pose_in_robot(0.3)
    m = projection_matrix(k, rotation.T, -rotation.T @ centre)
    rng = np.random.default_rng(3)
    floor = np.column_stack([rng.uniform(0.2, 2.0, 200), rng.uniform(-1.0, 1.0, 200)])
    pixels = apply_homography(floor_homography(m), floor)
    via_seed = seed_image_to_floor(m, pixels)
    via_inverse = apply_homography(np.linalg.inv(floor_homography(m)), pixels)
    np.testing.assert_allclose(via_seed, via_inverse, atol=1e-9)
    np.testing.assert_allclose(via_seed, floor, atol=1e-9)


def test_camera_rotation_angles_round_trip() -> None:
    for yaw, tilt, roll in [(0.0, 0.4, 0.0), (1.2, -0.3, 0.1), (-2.5, 1.1, -0.4)]:
        r = camera_rotation(yaw, tilt, roll)
        np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
        assert angles_of_camera_rotation(r) == pytest.approx((yaw, tilt, roll))


def test_plane_decomposition_recovers_height_tilt_roll_yaw_and_foot() -> None:
    cam = CameraOnFloor(height_m=0.142, tilt_rad=math.radians(26.5), roll_rad=math.radians(-1.2))
    k = CameraProfile().intrinsics.K
    # a floor frame W in which the camera's foot is at (0.3, -0.1) and it looks 20° left
    yaw, foot = math.radians(20.0), np.array([0.3, -0.1])
    r = cam.rotation(yaw)
    centre = np.array([foot[0], foot[1], cam.height_m])
    h = floor_homography(projection_matrix(k, r.T, -r.T @ centre))
    for scale in (1.0, -3.7):  # a homography is defined up to scale, sign included
        got = camera_on_floor_from_homography(k, scale * h, (0.8, 0.2))
        assert got.camera.height_m == pytest.approx(cam.height_m)
        assert got.camera.tilt_rad == pytest.approx(cam.tilt_rad)
        assert got.camera.roll_rad == pytest.approx(cam.roll_rad)
        assert got.yaw_rad == pytest.approx(yaw)
        assert got.foot_m == pytest.approx(tuple(foot))
    mirrored = h @ np.diag([1.0, -1.0, 1.0])
    with pytest.raises(ValueError, match="below the floor"):
        camera_on_floor_from_homography(k, mirrored, (0.8, -0.2))


def test_camera_on_floor_homography_matches_the_profile() -> None:
    profile = CameraProfile()
    m = profile.mount
    cam = CameraOnFloor(m.height_m, m.tilt_rad, m.roll_rad)
    h_f = cam.floor_to_image(profile.intrinsics.K)
    # F is the robot frame shifted to the camera's foot (pan 0)
    foot = np.array([m.pan_axis_x_m + m.forward_offset_m, m.pan_axis_y_m])
    shift = np.array([[1.0, 0.0, -foot[0]], [0.0, 1.0, -foot[1]], [0.0, 0.0, 1.0]])
    expected = profile.floor_to_image_homography(0.0) @ np.linalg.inv(shift)
    np.testing.assert_allclose(h_f / h_f[2, 2], expected / expected[2, 2], rtol=1e-9)


def test_seed_t_is_a_rotation_meeting_the_seed_conditions() -> None:
    t = seed_floor_to_robot(0.3, 0.12, -0.01)
    a, b, c, d = t[0, 0], t[0, 1], t[1, 0], t[1, 1]
    assert a * a + c * c == pytest.approx(1.0)
    assert b * b + d * d == pytest.approx(1.0)
    assert a * b + c * d == pytest.approx(0.0)
    assert np.linalg.det(t[:2, :2]) == pytest.approx(1.0)
    np.testing.assert_allclose(t @ [1.0, 0.0, 0.0, 1.0], [a + 0.12, c - 0.01, 0.0, 1.0])
