"""What the renderer precomputes per view or keeps between frames changes nothing it draws:
the floor view samples the texture as the per-point sampler does, warm caches give the
frame fresh ones give, and the runs it prunes as hidden are met first by no pixel."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile
from floorbot.geometry import Pose2D
from floorbot.sim.render import camera, floorview, geometry, rays
from floorbot.sim.render.camera import RenderConditions, RenderedFrame, render_view, scene_for
from floorbot.sim.world.model import DEFAULT_WORLD, World
from floorbot.sim.world.raster import WorldRaster, rasterize_world

PROFILE = CameraProfile().scaled(160, 120)
POSES = (Pose2D(3.0, 3.6, 0.0), Pose2D(3.8, 2.0, -1.5), Pose2D(6.0, 3.2, 2.6))
"""Robot poses in the apartment: the living room, the hallway, the dining area."""


@pytest.fixture(scope="module")
def apartment() -> tuple[World, WorldRaster]:
    world = World.named(DEFAULT_WORLD)
    return world, rasterize_world(world, 0.01)


def camera_pose(pose: Pose2D, pan: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    rotation, centre = PROFILE.pose_in_robot(pan)
    c, s = math.cos(pose.theta_rad), math.sin(pose.theta_rad)
    yaw = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return yaw @ rotation, yaw @ centre + np.array([pose.x_m, pose.y_m, 0.0])


def render(
    apartment: tuple[World, WorldRaster], pose: Pose2D, pan: float, conditions: RenderConditions
) -> RenderedFrame:
    world, raster = apartment
    rotation, position = camera_pose(pose, pan)
    return render_view(raster, world, PROFILE, rotation, position, conditions,
                       np.random.default_rng(3))  # fmt: skip


def test_the_floor_view_samples_the_texture_where_the_rays_meet_the_floor(
    apartment: tuple[World, WorldRaster],
) -> None:
    world, raster = apartment
    texture = scene_for(raster, world).floor
    intrinsics = PROFILE.intrinsics
    pixel_rays = rays.pixel_rays(intrinsics)
    for pose, pan in zip(POSES, (0.0, 0.8, -1.1), strict=True):
        rotation, position = camera_pose(pose, pan)
        yaw, rest = rays.split_yaw(rotation)
        view = rays.view_geometry(pixel_rays, intrinsics.fx, rest)
        height = float(position[2])
        ground = floorview.floor_view(view, texture, height, 6.0, intrinsics.fx)
        assert 0.5 < ground.ground.mean() < 0.95
        x, y = ground.points(yaw, float(position[0]), float(position[1]))
        on = ground.ground
        # the floor point is where the pixel's ray meets z = 0
        world_rays = pixel_rays.rays @ rotation.T
        depth = -height / world_rays[on, 2]
        assert np.allclose(x[on], position[0] + depth * world_rays[on, 0], atol=1e-5)
        assert np.allclose(y[on], position[1] + depth * world_rays[on, 1], atol=1e-5)
        # the per-point sampler with the pixel's footprint (render_floor.py)
        d3 = ground.distance_m[on] * view.stretch[on]
        footprint = d3 / np.float32(intrinsics.fx) * np.sqrt(d3 / np.float32(height))
        expected = np.stack(texture.sample(x[on], y[on], footprint), axis=1)
        got = ground.texels(yaw, float(position[0]), float(position[1]))[on]
        difference = np.abs(got.astype(int) - expected.astype(int))
        assert difference.max() <= 1  # the texture coordinates' float rounding
        assert (difference == 0).mean() > 0.999


def test_warm_caches_draw_the_frame_fresh_ones_draw(
    apartment: tuple[World, WorldRaster],
) -> None:
    conditions = RenderConditions(gloss=0.3, windows=True)  # the mirrored view too
    first = render(apartment, POSES[0], 0.4, conditions)
    for pose in POSES:  # other poses and pans in between
        for pan in (-1.1, 0.0, 0.9):
            render(apartment, pose, pan, conditions)
    warm = render(apartment, POSES[0], 0.4, conditions)
    rays.pixel_rays.cache_clear()
    floorview._CACHE.clear()
    camera._MIRRORS.clear()
    fresh = render(apartment, POSES[0], 0.4, conditions)
    for frame in (warm, fresh):
        assert np.array_equal(frame.image_bgr, first.image_bgr)
        assert np.array_equal(frame.floor, first.floor)
        assert np.array_equal(frame.distance_m, first.distance_m)
        assert np.array_equal(frame.object_id, first.object_id)


def test_the_runs_pruned_as_hidden_are_met_first_by_no_pixel(
    apartment: tuple[World, WorldRaster], monkeypatch: pytest.MonkeyPatch
) -> None:
    world, raster = apartment
    scene = scene_for(raster, world)
    intrinsics = PROFILE.intrinsics
    pixel_rays = rays.pixel_rays(intrinsics)

    # (The glossy floor's mirrored camera below the floor is pruned by the bin's slopes
    # alone, as it always was: its pixel search is not monotone in the distance.)
    def traced(pose: Pose2D, pan: float) -> geometry.ObjectHits:
        rotation, position = camera_pose(pose, pan)
        yaw, rest = rays.split_yaw(rotation)
        view = rays.view_geometry(pixel_rays, intrinsics.fx, rest)
        frame = geometry.prepare(raster, scene.z_min, scene.z_max, view, yaw, position, 6.0)
        return geometry.trace(view, frame)

    cases = [(pose, pan) for pose in POSES for pan in (0.0, 1.0, -1.1)]
    pruned = [traced(*case) for case in cases]
    kept_runs = []
    with monkeypatch.context() as patch:  # keep every run the march finds
        patch.setattr(geometry, "_coarse_visible", lambda view, z_min, z_max, ray, segments:
                      np.ones(segments[0].size, dtype=np.bool_))  # fmt: skip
        patch.setattr(geometry, "_prune", lambda view, b, *rest: (
            np.ones(b.size, dtype=np.bool_), np.zeros(b.size, dtype=np.bool_)))  # fmt: skip
        unpruned = [traced(*case) for case in cases]
        rotation, position = camera_pose(POSES[0], 0.0)
        yaw, rest = rays.split_yaw(rotation)
        view = rays.view_geometry(pixel_rays, intrinsics.fx, rest)
        kept_runs.append(geometry.march(raster, scene.z_min, scene.z_max, view, yaw, position, 6.0))
    rotation, position = camera_pose(POSES[0], 0.0)
    yaw, rest = rays.split_yaw(rotation)
    view = rays.view_geometry(pixel_rays, intrinsics.fx, rest)
    runs = geometry.march(raster, scene.z_min, scene.z_max, view, yaw, position, 6.0)
    assert runs.bin.size < 0.5 * kept_runs[0].bin.size  # the pruning does prune
    for a, b in zip(pruned, unpruned, strict=True):
        for field in ("pixels", "surface", "object_id", "distance_m", "x_m", "y_m", "z_m",
                      "normal_x", "normal_y", "blocked"):  # fmt: skip
            assert np.array_equal(getattr(a, field), getattr(b, field)), field
