"""The camera calibration profile: geometry (pose, homography, floor <-> pixels, scaling)
against independent computations with OpenCV, and the floorbot-camera/1 file format."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

from floorbot.calibration.camera import CameraProfile, Intrinsics, Mount, ServoScale
from floorbot.calibration.camera_file import FORMAT
from floorbot.errors import FileFormatError

DEFAULT = CameraProfile()
PINHOLE = CameraProfile(intrinsics=Intrinsics(dist=(0.0, 0.0, 0.0, 0.0, 0.0)))
REPO = Path(__file__).resolve().parents[3]


def floor_grid(camera: CameraProfile, pan_rad: float = 0.0) -> np.ndarray:
    """Floor points (robot frame) [m] ahead of the camera that it sees inside its image."""
    x, y = np.meshgrid(np.linspace(0.2, 2.5, 40), np.linspace(-2.0, 2.0, 41))
    c, s = math.cos(pan_rad), math.sin(pan_rad)
    pts = np.column_stack([x.ravel(), y.ravel()]) @ np.array([[c, s], [-s, c]])
    px = camera.floor_to_pixels(pts, pan_rad)
    i = camera.intrinsics
    inside = (px[:, 0] >= 0) & (px[:, 0] <= i.width_px - 1)
    inside &= (px[:, 1] >= 0) & (px[:, 1] <= i.height_px - 1)
    return np.asarray(pts[inside], dtype=np.float64)


def opencv_projection(camera: CameraProfile, floor_xy: np.ndarray, pan_rad: float) -> np.ndarray:
    """Floor points -> pixels with cv2.projectPoints from the pose (an independent path)."""
    rotation, centre = camera.pose_in_robot(pan_rad)
    rvec, _ = cv2.Rodrigues(rotation.T)
    tvec = -rotation.T @ centre
    points = np.column_stack([floor_xy, np.zeros(len(floor_xy))])
    i = camera.intrinsics
    out, _ = cv2.projectPoints(points, rvec, tvec, i.K, i.D)
    return np.asarray(out).reshape(-1, 2)


# --- pose ------------------------------------------------------------------------------


@pytest.mark.parametrize("pan_deg", [0.0, 55.0, -65.0])
def test_pose_is_a_rotation_looking_along_the_pan_pitched_down(pan_deg: float) -> None:
    pan = math.radians(pan_deg)
    rotation, centre = DEFAULT.pose_in_robot(pan)
    np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(rotation) == pytest.approx(1.0)
    tilt = DEFAULT.mount.tilt_rad
    optical_axis = rotation[:, 2]
    expected = [math.cos(tilt) * math.cos(pan), math.cos(tilt) * math.sin(pan), -math.sin(tilt)]
    np.testing.assert_allclose(optical_axis, expected, atol=1e-12)
    image_right = rotation[:, 0]
    np.testing.assert_allclose(image_right, [math.sin(pan), -math.cos(pan), 0.0], atol=1e-12)
    # the optical centre swings with the pan, 2 cm ahead of the axis at (0.10, 0)
    np.testing.assert_allclose(centre, [0.10 + 0.02 * math.cos(pan), 0.02 * math.sin(pan), 0.14])


def test_roll_turns_about_the_optical_axis() -> None:
    rolled = CameraProfile(mount=Mount(roll_rad=0.2))
    r0, _ = DEFAULT.pose_in_robot(0.3)
    r1, _ = rolled.pose_in_robot(0.3)
    np.testing.assert_allclose(r1[:, 2], r0[:, 2], atol=1e-12)
    assert math.acos(float(r1[:, 0] @ r0[:, 0])) == pytest.approx(0.2)


# --- floor <-> pixels ------------------------------------------------------------------


def test_the_principal_point_sees_the_floor_where_the_optical_axis_meets_it() -> None:
    i, m = PINHOLE.intrinsics, PINHOLE.mount
    floor = PINHOLE.pixels_to_floor([[i.cx, i.cy]], 0.0)
    ahead = 0.12 + m.height_m / math.tan(m.tilt_rad)
    np.testing.assert_allclose(floor, [[ahead, 0.0]], atol=1e-12)


def test_pixels_on_or_above_the_horizon_have_no_floor_point() -> None:
    # the horizon is fy·tan(25°) = 149 px above the principal point (row 90) at pan 0
    floor = PINHOLE.pixels_to_floor([[319.5, 0.0], [319.5, 90.0], [319.5, 91.0]])
    assert np.isnan(floor[:2]).all()
    assert np.isfinite(floor[2]).all()


def test_floor_behind_the_camera_has_no_pixel() -> None:
    # behind the image plane: x = 0 is 0.12 m behind the optical centre, whose axis points
    # 25° down (depth 0.14·sin 25° − 0.12·cos 25° < 0); the floor right under the centre
    # is still ahead of the image plane (outside the image, but it has a pixel)
    px = DEFAULT.floor_to_pixels([[-0.5, 0.0], [0.0, 0.0], [0.12, 0.0]])
    assert np.isnan(px[:2]).all()
    assert np.isfinite(px[2]).all()


@pytest.mark.parametrize("pan_deg", [0.0, 40.0])
def test_floor_to_pixels_is_opencvs_projection(pan_deg: float) -> None:
    pan = math.radians(pan_deg)
    pts = floor_grid(DEFAULT, pan)
    assert len(pts) > 300
    np.testing.assert_allclose(
        DEFAULT.floor_to_pixels(pts, pan), opencv_projection(DEFAULT, pts, pan), atol=1e-9
    )


@pytest.mark.parametrize("pan_deg", [0.0, -50.0])
def test_floor_pixels_floor_round_trip_of_the_pinhole_is_exact(pan_deg: float) -> None:
    pan = math.radians(pan_deg)
    pts = floor_grid(PINHOLE, pan)
    back = PINHOLE.pixels_to_floor(PINHOLE.floor_to_pixels(pts, pan), pan)
    np.testing.assert_allclose(back, pts, atol=1e-9)


def test_pixels_floor_pixels_round_trip_of_the_pinhole_is_exact() -> None:
    u, v = np.meshgrid(np.arange(0.0, 640.0, 8.0), np.arange(100.0, 480.0, 8.0))
    uv = np.column_stack([u.ravel(), v.ravel()])
    back = PINHOLE.floor_to_pixels(PINHOLE.pixels_to_floor(uv))
    np.testing.assert_allclose(back, uv, atol=1e-9)


def test_round_trip_with_distortion_near_the_image_centre() -> None:
    # within 100 px of the principal point cv2.undistortPoints' 5 default iterations
    # converge (1.4e-6 px measured)
    pts = floor_grid(DEFAULT)
    px = DEFAULT.floor_to_pixels(pts)
    central = np.hypot(px[:, 0] - 319.5, px[:, 1] - 239.5) < 100
    assert central.sum() > 30
    np.testing.assert_allclose(DEFAULT.pixels_to_floor(px[central]), pts[central], atol=1e-6)


def test_round_trip_with_distortion_over_the_whole_image() -> None:
    u, v = np.meshgrid(np.arange(0.0, 640.0, 4.0), np.arange(0.0, 480.0, 4.0))
    uv = np.column_stack([u.ravel(), v.ravel()])
    np.testing.assert_allclose(DEFAULT.distort(DEFAULT.undistort(uv)), uv, atol=1e-6)
    pts = floor_grid(DEFAULT)
    np.testing.assert_allclose(DEFAULT.pixels_to_floor(DEFAULT.floor_to_pixels(pts)), pts,
                               atol=1e-6)  # fmt: skip


def test_undistort_leaves_the_principal_point() -> None:
    np.testing.assert_allclose(DEFAULT.undistort([[319.5, 239.5]]), [[319.5, 239.5]])
    np.testing.assert_allclose(DEFAULT.distort([[319.5, 239.5]]), [[319.5, 239.5]])


# --- homography ------------------------------------------------------------------------


@pytest.mark.parametrize("pan_deg", [0.0, 55.0])
def test_the_homography_is_what_opencv_finds_from_projected_points(pan_deg: float) -> None:
    pan = math.radians(pan_deg)
    pts = floor_grid(PINHOLE, pan)
    px = opencv_projection(PINHOLE, pts, pan)  # zero distortion: undistorted pixels
    # findHomography on exact correspondences agrees to ~1e-7 of the largest entry (its
    # normalised DLT + refinement is not exact to float64: a 0 comes out 1e-5 next to 6e3)
    found, _ = cv2.findHomography(pts, px, 0)
    ours = PINHOLE.floor_to_image_homography(pan)
    ours, found = ours / ours[2, 2], found / found[2, 2]
    np.testing.assert_allclose(ours, found, rtol=0, atol=1e-6 * np.abs(ours).max())
    found_inverse, _ = cv2.findHomography(px, pts, 0)
    found_inverse /= found_inverse[2, 2]
    inverse = PINHOLE.image_to_floor_homography(pan)
    assert inverse[2, 2] == 1.0
    np.testing.assert_allclose(inverse, found_inverse, rtol=0, atol=1e-6 * np.abs(inverse).max())
    # and as mappings: ours is exact, OpenCV's within 1e-4 px
    homogeneous = np.column_stack([pts, np.ones(len(pts))]).T
    for h, atol in ((ours, 1e-9), (found, 1e-4)):
        mapped = (h @ homogeneous).T
        np.testing.assert_allclose(mapped[:, :2] / mapped[:, 2:], px, atol=atol)


def test_the_image_to_floor_homography_inverts_the_floor_to_image_one() -> None:
    product = DEFAULT.image_to_floor_homography(0.4) @ DEFAULT.floor_to_image_homography(0.4)
    np.testing.assert_allclose(product / product[2, 2], np.eye(3), atol=1e-12)


# --- scaling, field of view, servo -----------------------------------------------------


def test_scaled_maps_the_same_floor_point_to_the_resized_pixel() -> None:
    half = DEFAULT.scaled(320, 240)
    pts = floor_grid(DEFAULT)
    full_px, half_px = DEFAULT.floor_to_pixels(pts), half.floor_to_pixels(pts)
    # pixel centres: u_320 + 0.5 = (u_640 + 0.5) / 2
    np.testing.assert_allclose(half_px, (full_px + 0.5) / 2.0 - 0.5, atol=1e-9)
    assert (half.intrinsics.width_px, half.intrinsics.height_px) == (320, 240)
    assert half.intrinsics.dist == DEFAULT.intrinsics.dist
    assert half.mount == DEFAULT.mount


def test_scaled_anisotropically_and_back() -> None:
    odd = DEFAULT.scaled(400, 200)
    pts = floor_grid(DEFAULT)
    full_px, odd_px = DEFAULT.floor_to_pixels(pts), odd.floor_to_pixels(pts)
    np.testing.assert_allclose(odd_px[:, 0], (full_px[:, 0] + 0.5) * 400 / 640 - 0.5, atol=1e-9)
    np.testing.assert_allclose(odd_px[:, 1], (full_px[:, 1] + 0.5) * 200 / 480 - 0.5, atol=1e-9)
    back = odd.scaled(640, 480).intrinsics
    np.testing.assert_allclose(
        [back.fx, back.fy, back.cx, back.cy], [320.0, 320.0, 319.5, 239.5], atol=1e-12
    )


def test_the_default_camera_has_a_90_degree_field_of_view_at_any_size() -> None:
    assert math.degrees(DEFAULT.intrinsics.horizontal_fov_rad) == pytest.approx(90.0)
    assert math.degrees(DEFAULT.scaled(320, 240).intrinsics.horizontal_fov_rad) == pytest.approx(
        90.0
    )


def test_servo_scale() -> None:
    servo = ServoScale()
    assert servo.pan_rad(115.0) == 0.0
    assert math.degrees(servo.pan_rad(170.0)) == pytest.approx(55.0)  # seed lookLeft
    assert math.degrees(servo.pan_rad(50.0)) == pytest.approx(-65.0)  # seed lookRight
    flipped = ServoScale(centre_deg=90.0, sign=-1, gain=0.5)
    assert math.degrees(flipped.pan_rad(110.0)) == pytest.approx(-10.0)


# --- file format -----------------------------------------------------------------------


def entries(profile: CameraProfile = DEFAULT) -> dict[str, object]:
    """The keys of a floorbot-camera/1 file, in to_file's order."""
    i, m, s = profile.intrinsics, profile.mount, profile.servo
    return {
        "format": FORMAT,
        "name": profile.name,
        "image_width": i.width_px,
        "image_height": i.height_px,
        "camera_matrix": i.K,
        "distortion_coefficients": i.D.reshape(1, 5),
        "pan_axis_x_m": m.pan_axis_x_m,
        "pan_axis_y_m": m.pan_axis_y_m,
        "forward_offset_m": m.forward_offset_m,
        "height_m": m.height_m,
        "tilt_rad": m.tilt_rad,
        "roll_rad": m.roll_rad,
        "servo_centre_deg": s.centre_deg,
        "servo_gain": s.gain,
        "servo_sign": s.sign,
        "image_to_floor_homography": profile.image_to_floor_homography(0.0),
    }


def write(path: Path, values: dict[str, object]) -> Path:
    fs: Any = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE | cv2.FILE_STORAGE_FORMAT_YAML)
    for key, value in values.items():
        fs.write(key, value)  # any type: the malformed cases write wrong ones
    fs.release()
    return path


def test_to_file_from_file_round_trip(tmp_path: Path) -> None:
    profile = CameraProfile(
        name="bench camera",
        intrinsics=Intrinsics(
            800, 600, 410.0, 405.0, 401.0, 298.0, 0.5, (-0.2, 0.05, 0.001, -0.002, 0.01)
        ),
        mount=Mount(0.08, -0.01, 0.03, 0.16, math.radians(30.0), 0.01),
        servo=ServoScale(centre_deg=100.0, sign=-1, gain=1.1),
    )
    path = tmp_path / "camera.yaml"
    profile.to_file(path)
    assert CameraProfile.from_file(path) == profile
    assert [p.name for p in tmp_path.iterdir()] == ["camera.yaml"]  # no temporary left


def test_opencv_reads_the_matrices_with_its_own_api(tmp_path: Path) -> None:
    path = tmp_path / "camera.yaml"
    DEFAULT.to_file(path)
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    try:
        np.testing.assert_array_equal(fs.getNode("camera_matrix").mat(), DEFAULT.intrinsics.K)
        d = fs.getNode("distortion_coefficients").mat()
        assert d.shape == (1, 5)
        np.testing.assert_array_equal(d.ravel(), DEFAULT.intrinsics.D)
        assert fs.getNode("image_width").real() == 640
        assert fs.getNode("format").string() == FORMAT
    finally:
        fs.release()


def test_the_test_writer_matches_to_file(tmp_path: Path) -> None:
    ours = CameraProfile.from_file(write(tmp_path / "w.yaml", entries()))
    assert ours == DEFAULT


def test_the_repository_profile_is_the_default_camera() -> None:
    assert CameraProfile.from_file(REPO / "calibration" / "camera.yaml") == DEFAULT


def test_the_homography_key_may_be_left_out(tmp_path: Path) -> None:
    values = entries()
    del values["image_to_floor_homography"]
    assert CameraProfile.from_file(write(tmp_path / "c.yaml", values)) == DEFAULT


K_BAD_ROW = np.array([[320.0, 0.0, 319.5], [0.0, 320.0, 239.5], [0.0, 0.0, 2.0]])
K_NEGATIVE = np.array([[-320.0, 0.0, 319.5], [0.0, 320.0, 239.5], [0.0, 0.0, 1.0]])
NUMBERS = ["pan_axis_x_m", "pan_axis_y_m", "forward_offset_m", "height_m", "tilt_rad",
           "roll_rad", "servo_centre_deg", "servo_gain"]  # fmt: skip
MISSING = object()
MALFORMED: list[tuple[str, object]] = [
    ("format", MISSING),
    ("format", "floorbot-camera/3"),
    ("format", 1),
    ("image_width", MISSING),
    ("image_width", 640.5),
    ("image_width", "wide"),
    ("image_width", 0),
    ("image_height", 100000),
    ("camera_matrix", MISSING),
    ("camera_matrix", 320.0),
    ("camera_matrix", np.eye(2)),
    ("camera_matrix", K_BAD_ROW),
    ("camera_matrix", K_NEGATIVE),
    ("distortion_coefficients", MISSING),
    ("distortion_coefficients", np.zeros((1, 4))),
    ("distortion_coefficients", "none"),
    *[(key, MISSING) for key in NUMBERS],
    *[(key, "abc") for key in NUMBERS],
    *[(key, 1e6) for key in NUMBERS],
    ("height_m", 0.0),
    ("tilt_rad", float("nan")),
    ("servo_sign", MISSING),
    ("servo_sign", 0),
    ("servo_sign", 2),
    ("servo_sign", 1.0),
    ("image_to_floor_homography", 2.0 * DEFAULT.image_to_floor_homography(0.0)),
    ("image_to_floor_homography", np.eye(2)),
]


@pytest.mark.parametrize(("key", "value"), MALFORMED, ids=[f"{k}={v!r:.20}" for k, v in MALFORMED])
def test_every_malformed_key_is_named(tmp_path: Path, key: str, value: object) -> None:
    values = entries()
    if value is MISSING:
        del values[key]
    else:
        values[key] = value
    path = write(tmp_path / "camera.yaml", values)
    with pytest.raises(FileFormatError) as caught:
        CameraProfile.from_file(path)
    assert caught.value.key == key
    assert str(path) in str(caught.value)
    assert f": {key}: expected " in str(caught.value)


def test_a_name_that_is_not_text_is_named(tmp_path: Path) -> None:
    values = entries()
    values["name"] = 42
    with pytest.raises(FileFormatError, match="name"):
        CameraProfile.from_file(write(tmp_path / "camera.yaml", values))


def test_an_unknown_key_is_named(tmp_path: Path) -> None:
    values = entries()
    values["tilt_deg"] = 25.0
    with pytest.raises(FileFormatError, match="tilt_deg"):
        CameraProfile.from_file(write(tmp_path / "camera.yaml", values))


def test_a_missing_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(FileFormatError, match="an existing camera profile file") as caught:
        CameraProfile.from_file(tmp_path / "nope.yaml")
    assert caught.value.key == ""


def test_a_file_that_is_not_yaml_is_a_file_format_error(tmp_path: Path) -> None:
    path = tmp_path / "camera.yaml"
    path.write_text("%YAML 1.2\n---\nformat: [unclosed\n", encoding="utf-8")
    with pytest.raises(FileFormatError) as caught:
        CameraProfile.from_file(path)
    assert caught.value.key in ("", "format")
    assert str(path) in str(caught.value)
