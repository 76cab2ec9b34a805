"""The 21 cm square found in rendered frames, to a fraction of a pixel, on floors of several
colours and textures; and what is said when it cannot be measured."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from floorbot.calibration.camera import CameraProfile
from floorbot.calibration.sim_rig import SquarePlacement, calibration_world
from floorbot.calibration.square import find_squares
from floorbot.geometry import Pose2D
from floorbot.sim.render.camera import SimCamera
from floorbot.sim.simulator import SimSetup, Simulator
from floorbot.sim.world.model import FloorMaterial, rectangle_corners

CAMERA = CameraProfile()
START = Pose2D(1.0, 2.0, 0.0)


def render(
    squares: list[tuple[float, float, float]],
    material: FloorMaterial = "wood",
    colour: tuple[int, int, int] = (150, 110, 80),
) -> np.ndarray:
    """The frame at the centre preset with squares at (x, y [m], yaw [deg]), robot frame."""
    placed = [SquarePlacement(START.x_m + x, START.y_m + y, yaw) for x, y, yaw in squares]
    world = calibration_world(placed, START, material, colour)
    sim = Simulator(SimSetup(world=world, camera=CAMERA))
    return SimCamera(sim, size_px=(640, 480)).grab().image_bgr


def true_corners(x: float, y: float, yaw: float) -> np.ndarray:
    corners = np.array(rectangle_corners((x, y), (0.21, 0.21), yaw))
    return CAMERA.undistort(CAMERA.floor_to_pixels(corners))


@pytest.mark.parametrize(
    ("material", "colour"),
    [
        ("plain", (150, 40, 40)),
        ("wood", (150, 110, 80)),
        ("tiles", (60, 90, 150)),
        ("texture", (90, 90, 90)),
    ],
)
def test_corners_are_found_to_a_fraction_of_a_pixel(
    material: FloorMaterial, colour: tuple[int, int, int]
) -> None:
    placements = [(0.45, 0.0, 0.0), (0.55, 0.27, 20.0), (0.6, -0.3, -35.0)]
    found = find_squares(render(placements, material, colour), CAMERA)
    assert len(found.squares) == 3
    for x, y, yaw in placements:
        truth = true_corners(x, y, yaw)
        match = min(
            found.squares, key=lambda s: np.linalg.norm(s.corners_px.mean(0) - truth.mean(0))
        )
        error = np.linalg.norm(match.corners_px[:, None] - truth[None], axis=2).min(axis=1)
        assert error.max() < 0.35, (material, x, y, error)
        # counter-clockwise on the floor, as phase 1 expects
        floor = CAMERA.pixels_to_floor(match.corners_raw_px)
        area = 0.5 * np.sum(
            floor[:, 0] * np.roll(floor[:, 1], -1) - floor[:, 1] * np.roll(floor[:, 0], -1)
        )
        assert area > 0


def test_a_square_cut_by_the_border_is_said_to_be_partly_out_of_view() -> None:
    # far to the right, half outside the picture
    found = find_squares(render([(0.4, -0.42, 0.0)]), CAMERA)
    assert found.squares == ()
    assert any("partly out of view" in p for p in found.problems)


def test_glare_around_the_square_is_said() -> None:
    frame = render([(0.45, 0.0, 0.0)])
    corners = CAMERA.floor_to_pixels(np.array(rectangle_corners((0.45, 0.0), (0.21, 0.21), 0.0)))
    centre = corners.mean(axis=0)
    # a lamp's reflection washing out the floor along one side of the sheet
    glare = frame.copy()
    cv2.circle(glare, (round(centre[0] + 90), round(centre[1])), 55, (255, 255, 255), -1)
    found = find_squares(glare, CAMERA)
    assert found.squares == ()
    assert any("glare" in p for p in found.problems)


def test_a_floor_pattern_is_not_a_square_and_no_square_is_nothing() -> None:
    found = find_squares(render([], "rug", (150, 60, 60)), CAMERA)
    assert found.squares == ()  # its light diamonds are neither white nor 21 cm squares
    nothing = find_squares(np.full((480, 640, 3), 90, np.uint8), CAMERA)
    assert nothing.squares == () and nothing.problems == ()


def test_the_square_is_found_in_a_frame_of_another_size() -> None:
    frame = np.asarray(
        cv2.resize(render([(0.45, 0.0, 10.0)]), (320, 240), interpolation=cv2.INTER_AREA), np.uint8
    )
    found = find_squares(frame, CAMERA)
    assert len(found.squares) == 1
    truth = true_corners(0.45, 0.0, 10.0) * 0.5 - 0.25  # pixel centres of the half-size image
    error = np.linalg.norm(found.squares[0].corners_px[:, None] - truth[None], axis=2).min(axis=1)
    assert error.max() < 0.35
    assert math.isfinite(found.squares[0].line_rms_px)
