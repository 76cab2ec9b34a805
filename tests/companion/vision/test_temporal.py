"""The temporal checks of the camera perception on rendered frames: parallax tells a floor
marking from a standing obstacle, persistence holds a foot back where the floor was seen
free a moment ago, and both run in the perception only with a believed pose."""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import pytest
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile
from floorbot.geometry import Pose2D
from floorbot.sim.render.camera import RenderConditions, render_view
from floorbot.sim.world.model import Box, Floor, FloorRegion, Wall, World
from floorbot.sim.world.raster import WorldRaster, rasterize_world
from floorbot.vision import FloorMask, segment_moments
from floorbot.vision.camera_perception import CameraPerception, CameraPerceptionParams
from floorbot.vision.camera_source import ScriptedFrames
from floorbot.vision.parallax import ParallaxParams, baseline_m, clear_markings, view_of
from floorbot.vision.persistence import Seen, hold_new_feet
from floorbot.vision.scan import virtual_scan

from .floor_scenes import box_outline, render_mask

CAMERA = CameraProfile().scaled(320, 240)
HALF_WIDTH_M = 0.11  # [m] the reactive strategy's corridor


def room_with(floor_rgb: tuple[int, int, int], regions: tuple[FloorRegion, ...],
              furniture: tuple[Box, ...]) -> World:  # fmt: skip
    """A 3 m × 2 m room with a ``texture`` floor of ``floor_rgb``, its far wall at x = 2 m,
    the robot starting at (0.2, 1 m) facing +x."""
    wall = Wall("room", ((-0.05, -0.05), (2.05, -0.05), (2.05, 2.05), (-0.05, 2.05)),
                closed=True, thickness_m=0.1)  # fmt: skip
    return World("room", Pose2D(0.2, 1.0, 0.0), Floor("texture", floor_rgb, regions),
                 (wall,), (), furniture)  # fmt: skip


def room(marking: bool, box: bool) -> World:
    """The room of :func:`room_with` on a light floor. ``marking``: a patch of textured
    blue floor 1 m wide from x = 0.65 m; ``box``: a textured box from x = 0.6 m (both
    across the robot's path at y = 1 m)."""
    regions = (
        (FloorRegion("patch", (0.9, 1.0), (0.5, 1.0), 0.0, "rug", (60, 70, 140)),)
        if marking
        else ()
    )
    furniture = (Box("box", (0.8, 1.0), (0.4, 0.6), 0.0, 0.0, 0.3, (150, 60, 40)),) if box else ()
    return room_with((190, 180, 160), regions, furniture)


@lru_cache(maxsize=4)
def raster_of(marking: bool, box: bool) -> tuple[World, WorldRaster]:
    world = room(marking, box)
    return world, rasterize_world(world, 0.01)


def frame_at(marking: bool, box: bool, x_m: float) -> NDArray[np.uint8]:
    """The frame of a robot at (x_m, 1 m) facing +x in :func:`room`, the servo centred."""
    return render_at(*raster_of(marking, box), x_m)


def render_at(world: World, raster: WorldRaster, x_m: float) -> NDArray[np.uint8]:
    """The frame of a robot at (x_m, 1 m) facing +x in ``world``, the servo centred."""
    rotation, centre = CAMERA.pose_in_robot(0.0)
    position = centre + np.array([x_m, 1.0, 0.0])
    rng = np.random.default_rng(int(x_m * 1000))
    return render_view(raster, world, CAMERA, rotation, position, RenderConditions(), rng).image_bgr


def nearest_m(mask: FloorMask, frame: NDArray[np.uint8] | None = None) -> float:
    return virtual_scan(mask, CAMERA, 0.0, frame_bgr=frame).nearest_m(0.0, HALF_WIDTH_M)


def test_a_floor_marking_moves_with_the_floor_and_is_cleared() -> None:
    before, now = frame_at(True, False, 0.10), frame_at(True, False, 0.15)
    mask = segment_moments(now)
    assert mask.status == "ok"
    seen = nearest_m(mask)
    assert seen < 0.45  # the patch's near edge (0.65 m from the axle) is an "obstacle"
    p = ParallaxParams()
    views = (
        view_of(now, Pose2D(0.15, 1.0, 0.0), 0.0, p),
        view_of(before, Pose2D(0.10, 1.0, 0.0), 0.0, p),
    )
    assert baseline_m(CAMERA, *views) == pytest.approx(0.05)
    checked = clear_markings(mask, *views, CAMERA, params=p)
    assert not (mask.floor & ~checked.floor).any()  # nothing is ever made an obstacle
    assert nearest_m(checked) > 1.2  # the wall at 2 m (1.73 m from the camera) remains


def test_a_standing_box_does_not_move_with_the_floor_and_stays() -> None:
    before, now = frame_at(False, True, 0.10), frame_at(False, True, 0.15)
    mask = segment_moments(now)
    p = ParallaxParams()
    views = (
        view_of(now, Pose2D(0.15, 1.0, 0.0), 0.0, p),
        view_of(before, Pose2D(0.10, 1.0, 0.0), 0.0, p),
    )
    checked = clear_markings(mask, *views, CAMERA, params=p)
    # the box's face at x = 0.6 m: 0.33 m from the camera (the feet through the contact
    # shadow to the box's step)
    assert nearest_m(checked) == pytest.approx(nearest_m(mask), abs=0.01)
    assert nearest_m(checked, now) == pytest.approx(0.33, abs=0.015)
    assert nearest_m(checked) < 0.31  # the mask alone: the shadow's edge, in front


def plain_room(patch: bool, box_height_m: float) -> tuple[World, WorldRaster]:
    """The room of :func:`room_with` on brown textured floor, with ``patch``: a plain light
    patch (another floor material with next to no texture, as a doorway's tiles) from
    x = 0.65 m to 1.3 m; ``box_height_m`` > 0: a red box that high from x = 0.6 m."""
    regions = (
        (FloorRegion("patch", (0.975, 1.0), (0.65, 1.0), 0.0, "plain", (200, 196, 186)),)
        if patch
        else ()
    )
    furniture = (
        (Box("box", (0.8, 1.0), (0.4, 0.6), 0.0, 0.0, box_height_m, (150, 60, 40)),)
        if box_height_m > 0.0
        else ()
    )
    world = room_with((150, 110, 80), regions, furniture)
    return world, rasterize_world(world, 0.01)


def checked_pair(
    world: World, raster: WorldRaster, x0_m: float, x1_m: float, params: ParallaxParams
) -> tuple[FloorMask, FloorMask]:
    """(mask, checked) of the frame at x1_m against the one at x0_m (robot facing +x)."""
    before, now = render_at(world, raster, x0_m), render_at(world, raster, x1_m)
    mask = segment_moments(now)
    views = (
        view_of(now, Pose2D(x1_m, 1.0, 0.0), 0.0, params),
        view_of(before, Pose2D(x0_m, 1.0, 0.0), 0.0, params),
    )
    return mask, clear_markings(mask, *views, CAMERA, params=params)


def test_a_plain_patch_is_followed_up_to_where_it_votes_and_cleared() -> None:
    world, raster = plain_room(patch=True, box_height_m=0.0)
    off = ParallaxParams(beyond_plain_range_m=0.0)
    # the same two frames, 15 cm apart, without step 5 and with it
    mask, without = checked_pair(world, raster, 0.10, 0.25, off)
    # the patch's near edge, 0.65 m from the axle (0.28 m from the camera), is an obstacle
    # and its plain band above the foot gives steps 1-4 nothing
    assert nearest_m(mask) < 0.3
    assert nearest_m(without) == pytest.approx(nearest_m(mask))
    mask, checked = checked_pair(world, raster, 0.10, 0.25, ParallaxParams())
    assert not (mask.floor & ~checked.floor).any()
    assert nearest_m(checked) > 0.6  # the floor reaches well into the patch


def test_a_plain_low_box_is_not_followed_past_its_top() -> None:
    for height in (0.05, 0.3):
        world, raster = plain_room(patch=False, box_height_m=height)
        for x0, x1 in ((0.10, 0.15), (0.10, 0.25)):
            mask, checked = checked_pair(world, raster, x0, x1, ParallaxParams())
            assert nearest_m(checked) == pytest.approx(nearest_m(mask), abs=0.005)
            assert nearest_m(checked) < 0.35


def test_a_foot_where_the_floor_was_free_waits_a_frame() -> None:
    shape = (240, 320)
    clear = render_mask(CAMERA, shape)
    box = render_mask(CAMERA, shape, obstacles=box_outline((0.3, 0.0), 0.1))
    pose = Pose2D(0.0, 0.0, 0.0)
    assert nearest_m(box) < 0.2
    held = hold_new_feet(box, pose, 0.0, Seen(clear, pose, 0.0), CAMERA)
    assert nearest_m(held) == 2.5
    # seen a moment ago too (from 2 cm farther back): it stays
    behind = Pose2D(-0.02, 0.0, 0.0)
    before = render_mask(CAMERA, shape, obstacles=box_outline((0.32, 0.0), 0.1))
    kept = hold_new_feet(box, pose, 0.0, Seen(before, behind, 0.0), CAMERA)
    assert nearest_m(kept) == pytest.approx(nearest_m(box))


def test_a_foot_the_previous_frame_could_not_see_is_not_held() -> None:
    shape = (240, 320)
    box = render_mask(CAMERA, shape, obstacles=box_outline((0.3, 0.0), 0.1))
    clear = render_mask(CAMERA, shape)
    # the previous frame looked the other way: it saw nothing of that place
    turned = Seen(clear, Pose2D(0.0, 0.0, math.pi), 0.0)
    kept = hold_new_feet(box, Pose2D(0.0, 0.0, 0.0), 0.0, turned, CAMERA)
    assert nearest_m(kept) == pytest.approx(nearest_m(box))


def test_the_perception_runs_the_temporal_checks_with_a_pose_only() -> None:
    xs = [0.05 + 0.025 * k for k in range(5)]
    frames = [frame_at(True, False, x) for x in xs]
    index = [0]
    with_pose = CameraPerception(ScriptedFrames(list(frames)), CAMERA, lambda: 0.0,
                                 pose_source=lambda: Pose2D(xs[index[0]], 1.0, 0.0))  # fmt: skip
    alone = CameraPerception(ScriptedFrames(list(frames)), CAMERA, lambda: 0.0)
    off = CameraPerception(ScriptedFrames(list(frames)), CAMERA, lambda: 0.0,
                           CameraPerceptionParams(parallax=None, persistence=None),
                           pose_source=lambda: Pose2D(xs[index[0]], 1.0, 0.0))  # fmt: skip
    for k in range(len(xs)):
        index[0] = k
        seen = with_pose.scan().nearest_m(0.0, HALF_WIDTH_M)
        stand_alone = alone.scan().nearest_m(0.0, HALF_WIDTH_M)
        switched_off = off.scan().nearest_m(0.0, HALF_WIDTH_M)
        assert stand_alone < 0.5 and switched_off == pytest.approx(stand_alone)
    assert seen > 1.2  # the last frame: the marking cleared against one 5 cm back
    assert with_pose.last_timing is not None and with_pose.last_timing.parallax_ms > 0.0


def test_parallax_params_are_checked() -> None:
    from floorbot.vision import ParamsError

    with pytest.raises(ParamsError, match="min_baseline_m"):
        ParallaxParams(min_baseline_m=0.5, max_baseline_m=0.3)
    with pytest.raises(ParamsError, match="ratio"):
        ParallaxParams(ratio=1.5)
    with pytest.raises(ParamsError, match="edge_levels"):
        ParallaxParams(edge_levels=0.0)
