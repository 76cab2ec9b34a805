"""The simulator's camera: what the robot's wide-angle camera sees, rendered from the world.

:func:`render_view` is pure compute: a world (its raster and its description), a camera
profile (intrinsics, distortion), the camera's pose in the world, light and sensor
conditions and a random generator in; a distorted 8-bit BGR frame, as cv2.VideoCapture
delivers it, with per-pixel ground truth out. :class:`SimCamera` is the simulator's camera
device: it renders at the simulator's true camera pose, through the servo's true angle.

How (details in the render_* modules): a 2.5-D ray caster, exact for the pinhole and the
lens distortion. Each distorted pixel's undistorted ray is cached per camera
(render_rays.py); rays are grouped by azimuth, marched through the world raster once per
cell, and each pixel takes the first object whose height range its ray passes through,
or the floor (render_geometry.py). The floor is textured by material
(render_materials.py) and shaded by contact shadows (render_floor.py); objects by their
colour, orientation and a key light; then exposure, vignetting, blur and noise
(render_shading.py). Everything that depends only on the camera or the world is computed
once and cached; pixels are processed in chunks that stay in the processor's cache.

Frames: world x, y [m], z up from the floor [m]; camera OpenCV axes (x right, y down,
z forward); images ``[row, col]``, row = v down.
"""

from __future__ import annotations

import dataclasses
import math
import weakref
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile
from floorbot.errors import HardwareFaultError
from floorbot.sim.render.floorview import FloorView, floor_view
from floorbot.sim.render.geometry import prepare, trace
from floorbot.sim.render.rays import ViewGeometry, pixel_rays, split_yaw, view_geometry
from floorbot.sim.render.shading import (
    RenderConditions,
    SceneTables,
    expose,
    radiance,
    scene_tables,
    sensor_gain,
)
from floorbot.sim.simulator import Simulator
from floorbot.sim.world.model import World
from floorbot.sim.world.raster import OUTSIDE_ID, WorldRaster

__all__ = ["RenderConditions", "RenderedFrame", "SimCamera", "SimCameraSource", "render_view"]

DEFAULT_MAX_RANGE_M = 6.0
NOTHING_ID = OUTSIDE_ID
"""``object_id`` of pixels that see nothing within range (or look off the map)."""


@dataclass(frozen=True)
class RenderedFrame:
    """A synthetic camera frame and its ground truth, all ``[row, col]`` of the image.

    Attributes:
        image_bgr: H×W×3 uint8 BGR, distorted by the lens as the real camera delivers it.
        floor: H×W bool, the pixel shows the floor (under tables too).
        distance_m: H×W float32, horizontal distance from the camera's optical centre to
            the 3-D point the pixel sees (a floor point or an obstacle's surface) [m]; inf
            where nothing is within range.
        object_id: H×W uint16, raster id of what the pixel sees (``raster.objects[id]``):
            0 the floor, :data:`NOTHING_ID` (the raster's outside id) nothing within range.
    """

    image_bgr: NDArray[np.uint8]
    floor: NDArray[np.bool_]
    distance_m: NDArray[np.float32]
    object_id: NDArray[np.uint16]


_SCENES: weakref.WeakKeyDictionary[WorldRaster, tuple[World, SceneTables]] = (
    weakref.WeakKeyDictionary()
)


def scene_for(raster: WorldRaster, world: World) -> SceneTables:
    """The renderer's tables for ``world`` in ``raster`` (baked once per raster and world,
    kept while the raster lives)."""
    cached = _SCENES.get(raster)
    if cached is not None and cached[0] is world:
        return cached[1]
    tables = scene_tables(raster, world)
    _SCENES[raster] = (world, tables)
    return tables


def render_view(
    raster: WorldRaster,
    world: World,
    camera: CameraProfile,
    R_world_cam: NDArray[np.float64],  # noqa: N803 (the rotation's conventional name)
    t_world_cam: NDArray[np.float64],
    conditions: RenderConditions | None,
    rng: np.random.Generator,
    max_range_m: float = DEFAULT_MAX_RANGE_M,
) -> RenderedFrame:
    """Render what ``camera`` at pose (R, t) sees in ``world``.

    Args:
        raster: ``world`` rasterised (:func:`floorbot.sim.world.raster.rasterize_world`).
        world: the world (floor materials, furniture shapes).
        camera: intrinsics and distortion at the wanted image size (``.scaled(w, h)``);
            its mount is not used (the pose says where the camera is).
        R_world_cam, t_world_cam: a camera-frame point p is at ``R @ p + t`` in the world
            [m] (:meth:`Simulator.camera_pose_world`).
        conditions: light and sensor; None for the defaults.
        rng: the only source of randomness (sensor noise).
        max_range_m: [m] nothing farther is drawn (``distance_m`` inf there).
    """
    rotation = np.asarray(R_world_cam, dtype=np.float64)
    position = np.asarray(t_world_cam, dtype=np.float64).reshape(-1)
    if rotation.shape != (3, 3) or position.shape != (3,):
        raise ValueError("render_view: expected R_world_cam 3x3 and t_world_cam of 3 [m]")
    if not (np.all(np.isfinite(rotation)) and np.all(np.isfinite(position))):
        raise ValueError("render_view: the camera pose is not finite")
    if not max_range_m > 0.0:
        raise ValueError(f"render_view: max_range_m must be > 0, found {max_range_m}")
    conditions = conditions or RenderConditions()
    scene = scene_for(raster, world)
    intrinsics = camera.intrinsics
    rays = pixel_rays(intrinsics)
    yaw, rest = split_yaw(rotation)
    view = view_geometry(rays, intrinsics.fx, rest)
    ground = floor_view(view, scene.floor, float(position[2]), max_range_m, intrinsics.fx)
    hits = trace(view, prepare(raster, scene.z_min, scene.z_max, view, yaw, position, max_range_m))
    # what the floor view says, where no object is in the way
    floor = ground.ground.copy()
    distance = ground.distance_m.copy()
    object_id = ground.object_id.copy()
    floor[hits.blocked] = False
    distance[hits.blocked] = np.inf
    object_id[hits.blocked] = NOTHING_ID
    floor[hits.pixels] = False
    distance[hits.pixels] = hits.distance_m
    object_id[hits.pixels] = hits.object_id
    gain = sensor_gain(rays, conditions)
    image = radiance(ground, floor, hits, scene, conditions, yaw, position, gain)
    shape = (rays.height_px, rays.width_px)
    if conditions.gloss > 0.0:
        _reflect(image, floor, gain, raster, scene, view, ground, yaw, position, max_range_m,
                 conditions, shape)  # fmt: skip
    return RenderedFrame(
        image_bgr=expose(image, rays, conditions, rng),
        floor=floor.reshape(shape),
        distance_m=distance.reshape(shape),
        object_id=object_id.reshape(shape),
    )


_MIRRORS: weakref.WeakKeyDictionary[ViewGeometry, ViewGeometry] = weakref.WeakKeyDictionary()


def _mirrored(view: ViewGeometry) -> ViewGeometry:
    """``view`` mirrored in the floor plane: every slope negated (cached per view)."""
    mirror = _MIRRORS.get(view)
    if mirror is None:
        mirror = dataclasses.replace(
            view,
            slope=-view.slope,
            slope32=-view.slope32,
            bin_slope_min=-view.bin_slope_max,
            bin_slope_max=-view.bin_slope_min,
            _tables={},
        )
        _MIRRORS[view] = mirror
    return mirror


def _reflect(
    image: NDArray[np.float32],
    floor: NDArray[np.bool_],
    gain: NDArray[np.float32],
    raster: WorldRaster,
    scene: SceneTables,
    view: ViewGeometry,
    ground: FloorView,
    yaw: float,
    position: NDArray[np.float64],
    max_range_m: float,
    conditions: RenderConditions,
    shape: tuple[int, int],
) -> None:
    """A glossy floor (``conditions.gloss``), in place on the (3, N) radiance ``image``
    (with the sensor's ``gain``): each floor pixel mixes in what its ray sees mirrored in
    the floor plane. The mirrored ray is the ray of the same pixel from the camera
    mirrored below the floor (height −h, every slope negated): it rises through z = 0
    exactly at the floor point and meets what stands beyond it, with the same march and
    shading as the direct view; mirrored rays that meet no object (those that go down
    again meet the floor below the mirrored camera) reflect the background. The
    reflection is blurred (``gloss_blur_px``): a polished floor, not a mirror."""
    mirror = _mirrored(view)
    below = position * np.array([1.0, 1.0, -1.0])
    frame = prepare(raster, scene.z_min, scene.z_max, mirror, yaw, below, max_range_m)
    hits = trace(mirror, frame)
    nowhere = np.zeros(floor.size, dtype=np.bool_)
    mirrored = radiance(ground, nowhere, hits, scene, conditions, yaw, below, None)
    gloss = np.float32(conditions.gloss)
    on = np.flatnonzero(floor)
    gloss_gain = gloss * gain[on]
    for channel in range(3):
        reflection = mirrored[channel].reshape(shape)
        if conditions.gloss_blur_px > 0.0:
            reflection = cv2.GaussianBlur(reflection, (0, 0), conditions.gloss_blur_px)
        plane = image[channel]
        plane[on] = (np.float32(1.0) - gloss) * plane[on] + gloss_gain * reflection.reshape(-1)[on]


class SimCamera:
    """The simulator's camera device, a frame source: :meth:`grab` renders what the true
    camera sees now, at the servo's true angle (``sim.camera_pose_world()``), through the
    simulator's true camera profile scaled to ``size_px``.

    ``conditions`` may be changed between grabs (lights switched, exposure changed). The
    noise comes from ``rng``, by default a generator seeded from the simulation's seed.
    """

    def __init__(
        self,
        sim: Simulator,
        conditions: RenderConditions | None = None,
        size_px: tuple[int, int] = (320, 240),
        rng: np.random.Generator | None = None,
        max_range_m: float = DEFAULT_MAX_RANGE_M,
    ) -> None:
        width, height = size_px
        if width < 8 or height < 8:
            raise ValueError(f"SimCamera: size_px must be at least 8 x 8, found {size_px}")
        self.sim = sim
        self.conditions = conditions or RenderConditions()
        self.camera = sim.setup.camera.scaled(width, height)
        self.max_range_m = max_range_m
        self._rng = rng or np.random.default_rng([sim.setup.seed, 0xCA])

    @property
    def size_px(self) -> tuple[int, int]:
        """(width, height) of the frames [px]."""
        return self.camera.intrinsics.width_px, self.camera.intrinsics.height_px

    def grab(self) -> RenderedFrame:
        """The frame the camera sees at this simulated instant."""
        rotation, position = self.sim.camera_pose_world()
        return render_view(
            self.sim.raster,
            self.sim.setup.world,
            self.camera,
            rotation,
            position,
            self.conditions,
            self._rng,
            self.max_range_m,
        )


class SimCameraSource:
    """:class:`SimCamera` as a frame source (:class:`floorbot.vision.camera_source.
    FrameSource`): it hands out the image only, as a real camera would, and keeps the last
    frame's ground truth for evaluation.

    Like a USB camera it delivers ``frame_rate_hz`` frames per second: a grab sooner than
    one frame period after the last new frame returns that frame again (the newest the
    camera has). ``fails_at_s`` injects a camera fault: from that simulated time on, the
    camera stops delivering frames (HardwareFaultError, as the real source raises after
    its retries).
    """

    def __init__(
        self, camera: SimCamera, frame_rate_hz: float = 15.0, fails_at_s: float | None = None
    ) -> None:
        if not frame_rate_hz > 0:
            raise ValueError(f"SimCameraSource: frame_rate_hz must be > 0, found {frame_rate_hz}")
        self.camera = camera
        self.frame_period_s = 1.0 / frame_rate_hz
        self.fails_at_s = fails_at_s
        self.last: RenderedFrame | None = None
        self.frame_count = 0  # new frames delivered (FrameSource's optional attribute)
        self._last_at_s = -math.inf

    def grab(self) -> NDArray[np.uint8]:
        """The newest image the camera has delivered by now."""
        now = self.camera.sim.now_s
        if self.fails_at_s is not None and now >= self.fails_at_s:
            raise HardwareFaultError(
                "camera 'sim' stopped delivering frames (fault injected at "
                f"{self.fails_at_s:g} s): stopping rather than driving blind"
            )
        if self.last is None or now - self._last_at_s >= self.frame_period_s:
            self.last = self.camera.grab()
            self._last_at_s = now
            self.frame_count += 1
        return self.last.image_bgr

    @property
    def frame_shape(self) -> tuple[int, int]:
        """(rows, cols) [px] of every frame, known without rendering one (a grab would
        draw the sensor noise of a frame nobody sees)."""
        width, height = self.camera.size_px
        return height, width

    def close(self) -> None:
        """Nothing to release."""
