"""The scan and the camera perception on frames of the simulator's renderer: a wall ahead
in an empty room, at a known distance from the camera.

The renderer traces its own rays (floorbot.sim.render.geometry), so its ground-truth floor
mask checks the scan's pixel -> floor mapping against an independent implementation of
the same camera. Pixel quantisation bounds the error: at 1 m from the camera one row of a
320×240 frame spans 4.5 cm of floor (test_vision_scan's footprint formula).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from floorbot.geometry import Pose2D
from floorbot.sim.render.camera import RenderConditions, SimCamera
from floorbot.sim.simulator import SimSetup, Simulator
from floorbot.sim.world.model import Wall, World
from floorbot.vision import FloorMask, segment_moments, segment_moments_direct
from floorbot.vision.camera_perception import (
    CameraPerception,
    CameraPerceptionParams,
    Segmenter,
    segment,
)
from floorbot.vision.scan import virtual_scan

ROOM_X_M = 4.0  # [m] the wall ahead: the room's inner face at world x = 4
CAMERA_AHEAD_M = 0.12  # [m] the camera's optical centre ahead of the axle at pan 0


def sim_facing_the_wall(distance_m: float) -> Simulator:
    """A 4 m × 3 m empty room; the robot faces +x with its camera ``distance_m`` from the
    wall (and 1.5 m from the side walls)."""
    h = 0.05
    walls = Wall(
        name="room",
        points=((-h, -h), (ROOM_X_M + h, -h), (ROOM_X_M + h, 3.0 + h), (-h, 3.0 + h)),
        closed=True,
        thickness_m=0.1,
    )
    start = Pose2D(ROOM_X_M - distance_m - CAMERA_AHEAD_M, 1.5, 0.0)
    world = World(name="room", start=start, walls=(walls,), doors=(), furniture=())
    return Simulator(SimSetup(world=world, seed=1))


class RenderedFrames:
    """SimCamera as a FrameSource: the rendered image, without its ground truth."""

    def __init__(self, camera: SimCamera) -> None:
        self.camera = camera

    def grab(self) -> np.ndarray:
        return self.camera.grab().image_bgr

    def close(self) -> None:
        pass


def along_axis_m(ranges_m: np.ndarray, bearings_rad: np.ndarray) -> np.ndarray:
    """[m] how far ahead (world/robot x) each reported point is from the camera."""
    return np.asarray(ranges_m * np.cos(bearings_rad), dtype=np.float64)


@pytest.mark.parametrize(("distance_m", "footprint_m"), [(0.5, 0.013), (1.0, 0.046)])
def test_the_scan_of_the_rendered_floor_finds_the_wall(
    distance_m: float, footprint_m: float
) -> None:
    sim = sim_facing_the_wall(distance_m)
    frame = SimCamera(sim).grab()
    truth = FloorMask(frame.floor.copy(), np.zeros_like(frame.floor), "ok")
    s = virtual_scan(truth, sim.setup.camera, sim.camera_pan_rad)
    ahead = np.abs(s.bearings_rad) < math.radians(30.0)  # the side walls are farther
    assert s.known.all()
    error = along_axis_m(s.ranges_m[ahead], s.bearings_rad[ahead]) - distance_m
    # the boundary between the last floor and the first wall pixel: within half a row's
    # footprint either side of the wall (2 mm: the renderer's bins)
    assert (np.abs(error) <= 0.5 * footprint_m + 0.002).all()
    assert np.abs(error).max() < 0.05  # the figure at 1 m


def test_camera_perception_on_rendered_frames_sees_the_wall() -> None:
    sim = sim_facing_the_wall(1.0)
    profile = sim.setup.camera  # a perfect calibration
    perception = CameraPerception(
        RenderedFrames(SimCamera(sim)),
        profile,
        lambda: profile.servo.pan_rad(sim.firmware.outputs().servo_deg),
        CameraPerceptionParams(),
    )
    s = perception.scan()
    assert perception.last_mask is not None
    assert perception.last_mask.status == "ok"
    ahead = np.abs(s.bearings_rad) < math.radians(10.0)
    assert s.known[ahead].all()
    error = along_axis_m(s.ranges_m[ahead], s.bearings_rad[ahead]) - 1.0
    # The renderer's contact shadow at the wall's base darkens the floor there and the
    # moments segmenter calls it obstacle (median −5 cm, worst −18 cm within ±10°); the
    # scan's feet go on through the shadow to the wall's step (vision/feet.py).
    assert abs(float(np.median(error))) < 0.015
    assert (error > -0.25).all()
    assert (error < 0.03).all()
    assert s.nearest_m(0.0, 0.11) == pytest.approx(1.0, abs=0.25)


@pytest.mark.parametrize(
    "conditions",
    [
        RenderConditions(),
        RenderConditions(light_level=0.35, noise_std=4.0),  # dusk
        RenderConditions(shadows=False, vignetting=0.3),
    ],
    ids=["room light", "dusk", "no shadows, strong vignetting"],
)
def test_the_moments_segmenter_finds_the_rendered_wall_in_any_light(
    conditions: RenderConditions,
) -> None:
    sim = sim_facing_the_wall(1.0)
    frame = SimCamera(sim, conditions).grab()
    mask = segment_moments(frame.image_bgr)
    assert mask.status == "ok", mask.reason
    # the rendered floor, as floor: nothing of the wall, nearly all of the floor
    assert not (mask.floor & ~frame.floor).any()
    assert np.count_nonzero(mask.floor & frame.floor) >= 0.95 * np.count_nonzero(frame.floor)
    s = virtual_scan(mask, sim.setup.camera, sim.camera_pan_rad)
    ahead = np.abs(s.bearings_rad) < math.radians(30.0)
    assert s.known[ahead].all()
    error = along_axis_m(s.ranges_m[ahead], s.bearings_rad[ahead]) - 1.0
    assert (error > -0.15).all()  # the contact shadow at the wall's foot: a little nearer
    assert (error < 0.05).all()  # never beyond the wall
    # and the fast path agrees with the literal transcription
    direct = segment_moments_direct(frame.image_bgr)
    union = np.count_nonzero(mask.floor | direct.floor)
    assert np.count_nonzero(mask.floor & direct.floor) / union >= 0.99


@pytest.mark.parametrize("segmenter", ["moments", "fused"])
def test_a_wall_filling_the_view_is_not_clear_floor(segmenter: Segmenter) -> None:
    # the robot's nose at the wall: the camera 2 cm from it sees one grey face from the
    # bottom of the image to the top, and the colour models take it for the floor the
    # reference strip shows; the face's "floor" going on above the horizon says otherwise
    sim = sim_facing_the_wall(0.02)
    profile = sim.setup.camera
    frame = SimCamera(sim).grab()
    assert not frame.floor.any()  # the renderer: no floor in view
    assert segment(segmenter, frame.image_bgr).floor.mean() > 0.9  # the colour model alone
    perception = CameraPerception(
        RenderedFrames(SimCamera(sim)),
        profile,
        lambda: profile.servo.pan_rad(sim.firmware.outputs().servo_deg),
        CameraPerceptionParams(segmenter=segmenter),
    )
    s = perception.scan()
    assert perception.last_mask is not None and not perception.last_mask.floor.any()
    assert not s.known.any()
    assert s.nearest_m(0.0, 0.11) < 0.3  # not clear: nothing is driven into it
