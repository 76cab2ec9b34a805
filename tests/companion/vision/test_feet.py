"""Obstacle feet through the floor's contact shadow to the step (vision/feet.py), on frames
painted from the camera model: a plain floor darkened towards a wall's foot as ambient
occlusion darkens it, and an isolated patch of shadow."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile
from floorbot.vision import segment_moments
from floorbot.vision.scan import virtual_scan

CAMERA = CameraProfile().scaled(320, 240)
FLOOR_BGR = np.array([150.0, 165.0, 185.0])
WALL_BGR = np.array([70.0, 80.0, 95.0])


def floor_points() -> NDArray[np.float64]:
    """(H, W, 2) robot-frame floor point of every pixel [m] (NaN above the horizon)."""
    cols, rows = np.meshgrid(np.arange(320.0), np.arange(240.0))
    pts = CAMERA.pixels_to_floor(np.column_stack([cols.ravel(), rows.ravel()]))
    return pts.reshape(240, 320, 2)


def painted(shade: NDArray[np.float64], wall_x_m: float | None) -> NDArray[np.uint8]:
    """The floor colour times ``shade`` (H×W), a wall beyond robot x = wall_x_m, noise."""
    pts = floor_points()
    image = FLOOR_BGR[np.newaxis, np.newaxis, :] * shade[..., np.newaxis]
    if wall_x_m is not None:
        beyond = ~(pts[..., 0] < wall_x_m)  # NaN (above the horizon) is beyond
        image[beyond] = WALL_BGR
    image += np.random.default_rng(3).normal(0.0, 2.0, image.shape)
    return np.clip(np.rint(image), 0, 255).astype(np.uint8)


def centre_range_m(frame: NDArray[np.uint8], refine: bool) -> float:
    mask = segment_moments(frame)
    assert mask.status == "ok"
    s = virtual_scan(mask, CAMERA, 0.0, frame_bgr=frame if refine else None)
    ahead = np.abs(s.bearings_rad) < np.radians(10.0)
    return float(np.median(s.ranges_m[ahead] * np.cos(s.bearings_rad[ahead])))


def test_the_foot_goes_through_the_contact_shadow_to_the_wall() -> None:
    wall_x = 0.7  # [m] robot frame: 0.58 m ahead of the camera
    pts = floor_points()
    gap = np.nan_to_num(wall_x - pts[..., 0], nan=10.0)
    shade = 1.0 - 0.3 * np.exp(-np.maximum(gap, 0.0) / 0.05)  # 30 % darker at the wall
    frame = painted(shade, wall_x)
    true_m = wall_x - 0.12
    # the moment segmenter calls floor more than ~15 % darker an obstacle: ~3.5 cm early
    assert centre_range_m(frame, refine=False) < true_m - 0.02
    assert centre_range_m(frame, refine=True) == pytest.approx(true_m, abs=0.01)


def test_a_patch_of_shadow_on_open_floor_is_no_obstacle() -> None:
    pts = floor_points()
    # a soft shadow across the path at x = 0.4 m (a chair leg's halo, seen beside the
    # leg), 25 % darker at its middle, fading over a few centimetres
    # 20 cm wide (the floor beyond it joins the floor in front round its ends)
    depth = np.nan_to_num(pts[..., 0] - 0.4, nan=10.0)
    across = np.abs(np.nan_to_num(pts[..., 1], nan=10.0)) < 0.1
    shade = 1.0 - 0.25 * np.exp(-((depth / 0.025) ** 2)) * across
    frame = painted(shade, None)
    assert centre_range_m(frame, refine=False) < 0.35  # the mask alone: an obstacle
    assert centre_range_m(frame, refine=True) > 2.4  # with the image: floor in shadow


def test_a_dark_object_of_another_colour_stays_an_obstacle() -> None:
    pts = floor_points()
    frame = painted(np.ones((240, 320)), None).astype(np.float64)
    band = np.abs(np.nan_to_num(pts[..., 0], nan=10.0) - 0.4) < 0.02
    frame[band] = [40.0, 90.0, 60.0]  # a green strip 4 cm wide: not the floor's chroma
    strip = np.clip(frame, 0, 255).astype(np.uint8)
    seen = centre_range_m(strip, refine=True)
    assert seen == pytest.approx(0.4 - 0.02 - 0.12, abs=0.01)
