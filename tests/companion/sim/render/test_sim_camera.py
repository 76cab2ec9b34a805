"""The synthetic camera renders what the calibration model predicts: geometry against
CameraProfile's own projections, colours, the raster's heights, the sensor, the servo."""

from __future__ import annotations

import math
from dataclasses import replace

import cv2
import numpy as np
import pytest
from numpy.typing import NDArray
from sim_worlds import room

from floorbot.calibration.camera import CameraProfile, Intrinsics
from floorbot.geometry import Pose2D
from floorbot.link.robot import Robot
from floorbot.sim.render.camera import (
    NOTHING_ID,
    RenderConditions,
    RenderedFrame,
    SimCamera,
    render_view,
)
from floorbot.sim.simulator import SimSetup, Simulator
from floorbot.sim.world.model import Box, Floor, World
from floorbot.sim.world.raster import WorldRaster, rasterize_world

PROFILE = CameraProfile().scaled(320, 240)
FLAT = RenderConditions(ambient=1.0, noise_std=0.0, vignetting=0.0, blur_px=0.0, shadows=False)
"""Every surface shows exactly its colour (up to its ±4 % texture)."""
ROBOT = (1.0, 1.5, 0.0)
"""Robot pose (x, y, heading) in a 4 m x 3 m room: the camera 2.88 m from the x = 4 wall."""


def camera_pose(
    profile: CameraProfile, x: float, y: float, heading: float, pan: float = 0.0
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    rotation, centre = profile.pose_in_robot(pan)
    c, s = math.cos(heading), math.sin(heading)
    yaw = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return yaw @ rotation, yaw @ centre + np.array([x, y, 0.0])


def render(
    world: World,
    *,
    pan: float = 0.0,
    conditions: RenderConditions = FLAT,
    profile: CameraProfile = PROFILE,
    seed: int = 0,
    raster: WorldRaster | None = None,
) -> RenderedFrame:
    raster = raster or rasterize_world(world, 0.01)
    rotation, position = camera_pose(profile, *ROBOT, pan)
    return render_view(raster, world, profile, rotation, position, conditions,
                       np.random.default_rng(seed))  # fmt: skip


def project(
    profile: CameraProfile, pan: float, points_world: NDArray[np.float64]
) -> NDArray[np.float64]:
    """World points (n, 3) [m] -> distorted pixels (n, 2), with cv2.projectPoints."""
    rotation, position = camera_pose(profile, *ROBOT, pan)
    camera = (points_world - position) @ rotation  # R^T (p - t), row-wise
    pixels, _ = cv2.projectPoints(camera, np.zeros(3), np.zeros(3), profile.intrinsics.K,
                                  profile.intrinsics.D)  # fmt: skip
    return np.asarray(pixels, dtype=np.float64).reshape(-1, 2)


def first_floor_row(floor: NDArray[np.bool_]) -> NDArray[np.int64]:
    """Per column, the first row from the top that shows floor."""
    return np.asarray(np.argmax(floor, axis=0), dtype=np.int64)


def wall_foot_rows(
    profile: CameraProfile, pan: float, y_from: float, y_to: float
) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Columns and the rows CameraProfile.floor_to_pixels predicts for the foot of the
    x = 4 wall (robot frame: 3 m ahead) between world y_from and y_to."""
    ys = np.linspace(y_from, y_to, 2000)
    foot = np.column_stack([np.full_like(ys, 4.0 - ROBOT[0]), ys - ROBOT[1]])
    uv = profile.floor_to_pixels(foot, pan)
    order = np.argsort(uv[:, 0])
    u, v = uv[order, 0], uv[order, 1]
    columns = np.arange(math.ceil(u.min()), math.floor(u.max()) + 1)
    columns = columns[(columns >= 0) & (columns < profile.intrinsics.width_px)]
    return columns, np.interp(columns, u, v)


@pytest.mark.parametrize("pan_deg", [0.0, 25.0, -40.0])
def test_the_floor_ends_at_the_wall_foot_where_the_profile_projects_it(pan_deg: float) -> None:
    pan = math.radians(pan_deg)
    frame = render(room(4.0, 3.0), pan=pan)
    columns, rows = wall_foot_rows(PROFILE, pan, 0.3, 2.7)  # clear of the side walls
    assert columns.size > 100
    measured = first_floor_row(frame.floor)[columns]
    # pixel v shows floor when its centre is below the foot: the first floor row is ceil(v)
    assert np.abs(measured - np.ceil(rows)).max() <= 1
    # above the foot the wall, below it the floor, at the wall's distance
    wall_id = next(
        i for i, info in enumerate(rasterize_world(room()).objects) if info.kind == "wall"
    )
    assert (frame.object_id[measured - 2, columns] == wall_id).all()
    assert frame.floor[measured + 1, columns].all()


def test_a_rolled_camera_on_a_higher_mount_still_agrees_with_its_profile() -> None:
    mount = replace(PROFILE.mount, roll_rad=math.radians(8.0), tilt_rad=math.radians(15.0),
                    height_m=0.3, pan_axis_y_m=0.03)  # fmt: skip
    profile = replace(PROFILE, mount=mount)
    pan = math.radians(10.0)
    frame = render(room(4.0, 3.0), pan=pan, profile=profile)
    columns, rows = wall_foot_rows(profile, pan, 0.3, 2.7)
    assert columns.size > 100
    assert np.ptp(rows) > 10  # the roll tilts the foot across the image
    assert np.abs(first_floor_row(frame.floor)[columns] - np.ceil(rows)).max() <= 1


def test_the_wall_foot_is_curved_as_the_lens_distortion_says() -> None:
    frame = render(room(4.0, 3.0))
    columns, rows = wall_foot_rows(PROFILE, 0.0, 0.3, 2.7)
    measured = first_floor_row(frame.floor)[columns]
    # the undistorted pinhole would draw the foot on one straight row (pan 0, no roll)
    pinhole = replace(PROFILE, intrinsics=replace(PROFILE.intrinsics, dist=(0.0,) * 5))
    straight = first_floor_row(render(room(4.0, 3.0), profile=pinhole).floor)[columns]
    assert np.ptp(straight) <= 1
    # barrel distortion (k1 < 0) pulls the line's ends towards the image centre: the foot,
    # above the centre, droops at the sides
    assert PROFILE.intrinsics.dist[0] < 0
    centre = int(np.argmin(np.abs(columns - PROFILE.intrinsics.cx)))
    assert measured[centre] < PROFILE.intrinsics.cy
    assert measured[0] - measured[centre] >= 2 and measured[-1] - measured[centre] >= 2
    # and by the amount cv2.projectPoints gives for the 3-D foot points
    ys = np.linspace(0.3, 2.7, 200)
    foot = project(PROFILE, 0.0, np.column_stack([np.full_like(ys, 4.0), ys, np.zeros_like(ys)]))
    predicted = np.interp(columns, foot[::-1, 0], foot[::-1, 1])
    assert np.abs(measured - np.ceil(predicted)).max() <= 1
    assert np.abs(rows - predicted).max() < 0.01  # the profile agrees with projectPoints


def test_floor_pixels_are_at_the_distance_pixels_to_floor_gives() -> None:
    pan = math.radians(15.0)
    frame = render(room(4.0, 3.0), pan=pan)
    v, u = np.nonzero(frame.floor)
    pick = slice(None, None, 37)
    uv = np.column_stack([u[pick], v[pick]]).astype(np.float64)
    # CameraProfile.undistort runs OpenCV's default 5 iterations, which do not converge in
    # the strongly distorted corners; compare where its round trip is exact
    converged = np.linalg.norm(PROFILE.distort(PROFILE.undistort(uv)) - uv, axis=1) < 1e-3
    assert converged.sum() > 500
    uv = uv[converged]
    floor_xy = PROFILE.pixels_to_floor(uv, pan)
    _, centre = PROFILE.pose_in_robot(pan)
    expected = np.hypot(floor_xy[:, 0] - centre[0], floor_xy[:, 1] - centre[1])
    measured = frame.distance_m[uv[:, 1].astype(int), uv[:, 0].astype(int)]
    assert np.abs(measured - expected).max() < 0.01
    assert frame.object_id[frame.floor].max() == 0


def test_nothing_beyond_the_range_is_drawn() -> None:
    world = room(4.0, 3.0)
    raster = rasterize_world(world, 0.01)
    rotation, position = camera_pose(PROFILE, *ROBOT)
    near = render_view(raster, world, PROFILE, rotation, position, FLAT,
                       np.random.default_rng(0), max_range_m=1.0)  # fmt: skip
    assert np.isinf(near.distance_m[~near.floor]).all()
    assert (near.object_id[~near.floor] == NOTHING_ID).all()
    assert near.distance_m[near.floor].max() <= 1.0
    assert (near.distance_m[near.floor] > 0.95).any()
    # so close that nothing but floor is in range, horizontal rays included
    level = replace(PROFILE, mount=replace(PROFILE.mount, tilt_rad=0.0))
    rotation, position = camera_pose(level, *ROBOT)
    bare = render_view(raster, world, level, rotation, position, FLAT,
                       np.random.default_rng(0), max_range_m=0.3)  # fmt: skip
    assert set(np.unique(bare.object_id)) == {0, NOTHING_ID}
    assert (bare.floor == (bare.object_id == 0)).all()


def box_pixel(box_point: tuple[float, float, float]) -> tuple[int, int]:
    u, v = project(PROFILE, 0.0, np.array([box_point]))[0]
    return round(v), round(u)


def test_a_box_shows_its_colour_where_it_stands() -> None:
    red = Box("red box", (2.5, 1.5), (0.4, 0.4), 0.0, 0.0, 0.3, (200, 40, 40))
    world = room(4.0, 3.0, furniture=(red,))
    raster = rasterize_world(world, 0.01)
    box_id = next(i for i, info in enumerate(raster.objects) if info.name == "red box")
    frame = render(world, raster=raster)
    row, col = box_pixel((2.3, 1.5, 0.15))  # the middle of its face towards the camera
    patch = frame.image_bgr[row - 3 : row + 4, col - 3 : col + 4].reshape(-1, 3)
    assert (frame.object_id[row - 3 : row + 4, col - 3 : col + 4] == box_id).all()
    assert np.abs(patch.mean(axis=0) - (40, 40, 200)).max() < 0.02 * 200
    assert np.abs(patch.astype(int) - (40, 40, 200)).max() <= 0.04 * 200 + 1  # its texture
    assert frame.distance_m[row, col] == pytest.approx(2.3 - 1.12, abs=0.011)
    # the floor before it, the wall behind it
    assert frame.floor[row + 25, col]
    top_row = box_pixel((2.3, 1.5, 0.3))[0]
    assert frame.object_id[top_row - 3, col] != box_id


def test_a_face_turned_to_the_light_is_brighter_by_lamberts_law() -> None:
    red = Box("red box", (2.5, 1.5), (0.4, 0.4), 0.0, 0.0, 0.3, (200, 40, 40))
    world = room(4.0, 3.0, furniture=(red,))
    raster = rasterize_world(world, 0.01)
    row, col = box_pixel((2.3, 1.5, 0.2))
    lit = RenderConditions(ambient=0.5, light_azimuth_deg=180.0, light_elevation_deg=0.0,
                           noise_std=0.0, vignetting=0.0, blur_px=0.0, shadows=False)  # fmt: skip
    away = replace(lit, light_azimuth_deg=0.0)
    red_lit = render(world, raster=raster, conditions=lit).image_bgr[row, col, 2]
    red_away = render(world, raster=raster, conditions=away).image_bgr[row, col, 2]
    # the face looks along -x: the light from -x gives ambient + direct, from +x ambient
    assert int(red_lit) == pytest.approx(2 * int(red_away), abs=2)
    flat = render(world, raster=raster).image_bgr[row, col, 2]
    assert int(red_lit) == pytest.approx(int(flat), abs=1)


def test_a_table_top_is_seen_above_the_horizon_and_the_floor_under_it() -> None:
    # far enough to be in view: the camera at 0.14 m looks 25° down
    top = Box("top", (5.5, 1.5), (1.0, 1.0), 0.0, 0.70, 0.03, (120, 80, 40))
    world = room(8.0, 3.0, furniture=(top,))
    raster = rasterize_world(world, 0.01)
    top_id = next(i for i, info in enumerate(raster.objects) if info.name == "top")
    frame = render(world, raster=raster)
    cx = round(PROFILE.intrinsics.cx)
    columns = slice(cx - 10, cx + 11)
    horizon = project(PROFILE, 0.0, np.array([[1000.0, 1.5, PROFILE.mount.height_m]]))[0, 1]
    rows_top = np.nonzero(frame.object_id[:, columns] == top_id)[0]
    assert rows_top.size > 20
    assert rows_top.max() < horizon  # seen from below: its front edge and its underside
    d_top = frame.distance_m[:, columns][frame.object_id[:, columns] == top_id]
    assert d_top.min() == pytest.approx(5.0 - 1.12, abs=0.011)
    assert d_top.max() <= 6.0 - 1.12 + 0.011
    # under it the floor, below the horizon, at the distances of its footprint
    under = frame.floor[:, columns] & (frame.distance_m[:, columns] > 5.0 - 1.12)
    under &= frame.distance_m[:, columns] < 6.0 - 1.12
    assert under.sum() >= 20
    assert np.nonzero(under)[0].min() > horizon
    # nothing of the top below the horizon: the raster's height range is respected
    assert not (frame.object_id[math.ceil(horizon) :] == top_id).any()


def test_a_sofa_on_feet_shades_the_floor_under_it() -> None:
    sofa = Box("sofa", (2.0, 1.5), (0.8, 1.6), 0.0, 0.08, 0.7, (70, 90, 120))
    world = room(4.0, 3.0, furniture=(sofa,))
    raster = rasterize_world(world, 0.01)
    shaded = replace(FLAT, shadows=True)
    col = round(PROFILE.intrinsics.cx)
    with_shadow = render(world, raster=raster, conditions=shaded)
    without = render(world, raster=raster)
    under = with_shadow.floor[:, col] & (with_shadow.distance_m[:, col] > 1.7 - 1.12)
    assert under.sum() > 2  # the camera at 0.14 m sees under the 8 cm gap
    ratio = with_shadow.image_bgr[under, col].mean() / without.image_bgr[under, col].mean()
    assert ratio < 0.6
    open_floor = with_shadow.floor[:, col] & (with_shadow.distance_m[:, col] < 0.4)
    assert (with_shadow.image_bgr[open_floor, col] == without.image_bgr[open_floor, col]).all()


def test_exposure_saturates_and_the_sensor_is_deterministic() -> None:
    world = room(4.0, 3.0)
    raster = rasterize_world(world, 0.01)
    bright = render(world, raster=raster, conditions=RenderConditions(exposure=3.0))
    assert (bright.image_bgr.max(axis=2) == 255).mean() > 0.9
    normal = render(world, raster=raster, conditions=RenderConditions(noise_std=0.0))
    assert normal.image_bgr.max() < 255
    quiet = RenderConditions(noise_std=0.0)
    a = render(world, raster=raster, conditions=quiet, seed=1).image_bgr
    b = render(world, raster=raster, conditions=quiet, seed=2).image_bgr
    assert np.array_equal(a, b)
    noisy = RenderConditions(noise_std=3.0, shot_noise=0.05)
    c = render(world, raster=raster, conditions=noisy, seed=1).image_bgr
    d = render(world, raster=raster, conditions=noisy, seed=1).image_bgr
    e = render(world, raster=raster, conditions=noisy, seed=2).image_bgr
    assert np.array_equal(c, d)
    assert not np.array_equal(c, e)
    spread = c.astype(float) - a
    expected = math.sqrt(3.0**2 + 0.05 * float(a.mean()))  # read noise and shot noise
    assert spread.std() == pytest.approx(expected, rel=0.1)
    assert abs(spread.mean()) < 0.3


def test_the_noise_has_the_asked_standard_deviation() -> None:
    world = room(4.0, 3.0)
    raster = rasterize_world(world, 0.01)
    quiet = render(world, raster=raster, conditions=replace(FLAT, exposure=0.47)).image_bgr
    noisy = render(world, raster=raster, conditions=replace(FLAT, exposure=0.47, noise_std=2.0))
    spread = noisy.image_bgr.astype(float) - quiet
    assert spread.std() == pytest.approx(2.0, rel=0.05)
    assert abs(spread.mean()) < 0.05


def test_light_level_vignetting_and_blur() -> None:
    world = room(4.0, 3.0)
    raster = rasterize_world(world, 0.01)
    full = render(world, raster=raster).image_bgr.astype(float)
    dim = render(world, raster=raster, conditions=replace(FLAT, light_level=0.5)).image_bgr
    assert np.abs(dim - full * 0.5).max() <= 1.0
    vignetted = render(world, raster=raster, conditions=replace(FLAT, vignetting=0.3)).image_bgr
    assert vignetted[0, 0].astype(float) == pytest.approx(full[0, 0] * 0.7, abs=1.0)
    centre = (round(PROFILE.intrinsics.cy), round(PROFILE.intrinsics.cx))
    assert abs(float(vignetted[centre].mean()) - float(full[centre].mean())) <= 1.0
    blurred = render(world, raster=raster, conditions=replace(FLAT, blur_px=1.5)).image_bgr
    edges = np.abs(np.diff(full[:, :, 1], axis=0)).max()
    assert np.abs(np.diff(blurred[:, :, 1].astype(float), axis=0)).max() < 0.6 * edges


def test_a_ceiling_lamp_lights_the_floor_under_it_fully_and_falls_off() -> None:
    world = room(4.0, 3.0)
    raster = rasterize_world(world, 0.01)
    lamp = replace(FLAT, ambient=0.5, lamp_xyz_m=(2.0, 1.5, 2.4), lamp_falloff_m=1.0)
    lit = render(world, raster=raster, conditions=lamp).image_bgr.astype(float)
    flat = render(world, raster=raster).image_bgr.astype(float)
    under = project(PROFILE, 0.0, np.array([[2.0, 1.5, 0.0]]))[0]
    row, col = round(under[1]), round(under[0])
    assert lit[row, col] == pytest.approx(flat[row, col], abs=1.5)  # ambient + all of it
    # a floor point 1 m from the spot under it: Lambert's cosine times the falloff
    r = math.hypot(1.0, 2.4)
    factor = 0.5 + 0.5 * (2.4 / r) * (1 + 2.4**2) / (1 + r**2)
    far = project(PROFILE, 0.0, np.array([[3.0, 1.5, 0.0]]))[0]
    row, col = round(far[1]), round(far[0])
    assert 0 <= row < 240 and 0 <= col < 320
    assert lit[row, col] == pytest.approx(flat[row, col] * factor, abs=2.0)


def test_every_floor_material_renders_within_its_colour() -> None:
    for material in ("plain", "texture", "tiles", "wood", "rug"):
        world = replace(room(4.0, 3.0), floor=Floor(material=material, colour=(150, 130, 110)))
        frame = render(world)
        floor = frame.image_bgr[frame.floor].astype(float)
        mean = floor.mean(axis=0)
        assert np.abs(mean - (110, 130, 150)).max() < 0.3 * 150, material
        assert floor.std(axis=0).max() > 0.5, material  # textured, not flat


def test_a_rotated_box_is_shaded_by_its_true_faces() -> None:
    turned = Box("turned", (2.5, 1.5), (0.6, 0.6), 30.0, 0.0, 0.4, (180, 180, 180))
    world = room(4.0, 3.0, furniture=(turned,))
    raster = rasterize_world(world, 0.01)
    conditions = replace(FLAT, ambient=0.3, light_azimuth_deg=180.0, light_elevation_deg=0.0)
    frame = render(world, raster=raster, conditions=conditions)
    turned_id = next(i for i, info in enumerate(raster.objects) if info.name == "turned")
    row = box_pixel((2.5, 1.5, 0.2))[0]
    on_box = np.flatnonzero(frame.object_id[row] == turned_id)
    grey = frame.image_bgr[row, on_box, 1].astype(float)
    # two faces, at 30° and 60° to the light: two flat shades, not a staircase
    low, high = (
        180 * (0.3 + 0.7 * math.cos(math.radians(60))),
        180 * (0.3 + 0.7 * math.cos(math.radians(30))),
    )
    near_low = np.abs(grey - low) < 0.05 * 180
    near_high = np.abs(grey - high) < 0.05 * 180
    assert near_low.sum() > 5 and near_high.sum() > 5
    assert (near_low | near_high).mean() > 0.9


def test_bad_arguments_are_refused() -> None:
    world = room(4.0, 3.0)
    raster = rasterize_world(world, 0.01)
    rotation, position = camera_pose(PROFILE, *ROBOT)
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="R_world_cam"):
        render_view(raster, world, PROFILE, rotation[:2], position, None, rng)
    with pytest.raises(ValueError, match="max_range_m"):
        render_view(raster, world, PROFILE, rotation, position, None, rng, max_range_m=0.0)
    with pytest.raises(ValueError, match="ambient"):
        RenderConditions(ambient=1.5)
    with pytest.raises(ValueError, match="exposure"):
        RenderConditions(exposure=-1.0)


def test_other_image_sizes_and_a_pinhole() -> None:
    world = room(4.0, 3.0)
    small = CameraProfile(intrinsics=Intrinsics(width_px=97, height_px=61, fx=50.0, fy=50.0,
                                                cx=48.0, cy=30.0, dist=(0.0,) * 5))  # fmt: skip
    frame = render(world, profile=small)
    assert frame.image_bgr.shape == (61, 97, 3)
    assert frame.floor.shape == frame.distance_m.shape == frame.object_id.shape == (61, 97)
    columns, rows = wall_foot_rows(small, 0.0, 0.3, 2.7)
    assert np.abs(first_floor_row(frame.floor)[columns] - np.ceil(rows)).max() <= 1


def test_sim_camera_follows_the_servo() -> None:
    # 1.5 m from the camera, 60° to the left: out of view ahead, in view at LOOK left (55°)
    marker = Box("marker", (1.86, 2.82), (0.3, 0.3), 0.0, 0.0, 0.5, (30, 160, 30))
    world = room(4.0, 3.0, furniture=(marker,), start=Pose2D(1.0, 1.5, 0.0))
    sim = Simulator(SimSetup(world=world, seed=3))
    camera = SimCamera(sim, RenderConditions(noise_std=0.0), size_px=(160, 120))
    marker_id = next(i for i, info in enumerate(sim.raster.objects) if info.name == "marker")
    ahead = camera.grab()
    assert ahead.image_bgr.shape == (120, 160, 3)
    assert not (ahead.object_id == marker_id).any()

    robot = Robot(sim.open_port, sim.clock)
    robot.connect()
    robot.look("left")
    assert robot.wait_pan_settled(1.0)
    assert sim.camera_pan_rad == pytest.approx(math.radians(55.0), abs=0.02)
    left = camera.grab()
    rows, cols = np.nonzero(left.object_id == marker_id)
    assert rows.size > 100
    assert abs(cols.mean() - 80) < 20  # 5° left of the view's centre
    rotation, position = sim.camera_pose_world()
    expected = render_view(sim.raster, world, sim.setup.camera.scaled(160, 120), rotation,
                           position, RenderConditions(noise_std=0.0),
                           np.random.default_rng(0))  # fmt: skip
    assert np.array_equal(left.image_bgr, expected.image_bgr)
    assert np.array_equal(left.distance_m, expected.distance_m)
    robot.close()


# What real homes add: a glossy floor mirrors what stands on it, windows are bright panes
# on the walls, skirting boards line the walls' foot.


def test_a_glossy_floor_reflects_the_walls_and_windows_and_keeps_the_truth() -> None:
    world = replace(room(), floor=Floor("plain", (90, 90, 90)))
    matt = render(world, conditions=replace(FLAT, windows=True))
    walls = render(world, conditions=replace(FLAT, gloss=0.4))
    windows = render(world, conditions=replace(FLAT, windows=True, gloss=0.4))
    np.testing.assert_array_equal(windows.floor, matt.floor)  # the truth is the geometry
    floor = matt.floor

    def grey(frame: RenderedFrame) -> NDArray[np.float64]:
        return np.asarray(frame.image_bgr[floor].astype(float).mean(axis=1))

    # the white walls' reflection lightens the dark floor (0.4 × (235 − 90) ≈ 58 levels)
    assert np.median(grey(walls) - grey(matt)) > 40.0
    # the windows' reflection is brighter still, on a part of the floor only
    lift = grey(windows) - grey(walls)
    assert lift.max() > 20.0
    assert 0.01 < np.count_nonzero(lift > 5.0) / lift.size < 0.6


def test_windows_are_bright_panes_on_the_walls() -> None:
    plain = render(room())
    windows = render(room(), conditions=replace(FLAT, windows=True))
    wall = ~plain.floor & (plain.object_id != 1)
    changed = np.any(windows.image_bgr != plain.image_bgr, axis=2)
    assert not changed[plain.floor].any()
    assert changed[wall].any()
    assert windows.image_bgr[changed].min() >= 240  # daylight: clipped or nearly


def test_skirting_boards_line_the_walls_foot() -> None:
    conditions = replace(FLAT, skirting_m=0.07, skirting_bgr=(20.0, 20.0, 200.0))
    frame = render(room(), conditions=conditions)
    top = first_floor_row(frame.floor)
    cols = np.flatnonzero((top > 2) & (top < PROFILE.intrinsics.height_px))
    above = frame.image_bgr[top[cols] - 1, cols].astype(float)  # the row above the floor
    # the board's red (B, G, R = 20, 20, 200) right above the floor, in most columns
    red = (above[:, 2] > 150) & (above[:, 0] < 80)
    assert red.mean() > 0.8


def test_new_conditions_are_checked() -> None:
    for bad in ({"gloss": 1.5}, {"skirting_m": -0.1}, {"gloss_blur_px": -1.0}):
        try:
            RenderConditions(**bad)  # type: ignore[arg-type]
        except ValueError:
            continue
        raise AssertionError(f"{bad} accepted")
