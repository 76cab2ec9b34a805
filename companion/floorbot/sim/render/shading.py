"""Light, surfaces and the sensor of the synthetic camera.

Radiance of a pixel [grey levels before exposure] = albedo × irradiance, with

- albedo: the floor's baked texture (render_floor.py), or the object's colour with a faint
  surface texture (±4 %) fixed to the object (along its face and up it);
- irradiance: ``light_level × (ambient + (1 − ambient) × max(0, n·l) × falloff)`` for the
  surface normal n and the direction l towards the key light (a directional light, or a
  ceiling lamp with a gentle falloff), times the ambient occlusion of contact shadows.

Walls are shaded by the raster cell face they are hit on; boxes and cylinders by their
true faces and radius (a rotated box is not shaded like a staircase). The sensor then
applies exposure, vignetting, lens blur, noise and 8-bit clipping. No cast shadows from the
key light, no colour cast.

What real homes add (issue 11), each off by default and switched on per
:class:`RenderConditions`: skirting boards along the walls' foot (with the dark gap line
above them), windows (bright panes on the walls, daylight that clips), and a glossy floor
that mirrors walls, furniture and windows (a blurred reflection, see
:func:`floorbot.sim.render.camera.render_view`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.sim.render.floor import FloorTexture, bake_floor
from floorbot.sim.render.floorview import FloorView
from floorbot.sim.render.geometry import BOTTOM, SIDE, ObjectHits
from floorbot.sim.render.materials import ValueNoise
from floorbot.sim.render.rays import PixelRays
from floorbot.sim.world.model import Box, Cylinder, World
from floorbot.sim.world.raster import WorldRaster

BACKGROUND_BGR = (40.0, 40.0, 40.0)
"""What a pixel shows where nothing is within range (or off the map) [grey levels]."""
SURFACE_TEXTURE = 0.04
"""Relative amplitude of the texture on walls and furniture."""
SURFACE_TEXTURE_M = 0.02
"""Its grain [m]."""
BASE_SHADE_M = 0.05
"""Faces are darkened near the floor (contact shadow) with this height scale [m]."""
_NOISE_MEAN, _NOISE_STD = 30.0, math.sqrt(4 * (16**2 - 1) / 12)
_LOW_NIBBLES = np.uint64(0x0F0F0F0F0F0F0F0F)
_LOW_BYTES = np.uint64(0x00FF00FF00FF00FF)
_SHAPE_CELL, _SHAPE_BOX, _SHAPE_CYLINDER = 0, 1, 2
_TEXTURE_SEED = 7
"""The objects' surface texture is a fixed function of the world: its lattice's seed."""


@dataclass(frozen=True)
class RenderConditions:
    """Light and sensor settings of a rendered frame (the defaults: a lit room, a decent
    USB camera with fixed exposure)."""

    light_level: float = 1.0
    """Global illumination scale (1 = the reference room light, 0.3 = dusk, 0 = dark)."""
    ambient: float = 0.55
    """Share of the light that reaches every surface whatever its orientation, 0..1."""
    light_azimuth_deg: float = 30.0
    """Where the key light comes from, world frame, CCW from +x [deg]."""
    light_elevation_deg: float = 60.0
    """The key light's height above the horizon [deg] (90 = straight down)."""
    lamp_xyz_m: tuple[float, float, float] | None = None
    """A ceiling lamp (point light) at this world position [m] replaces the directional
    key light; its direction and distance then vary over the scene."""
    lamp_falloff_m: float = 3.0
    """The lamp's light falls as 1 / (1 + (r / lamp_falloff_m)²) with distance r [m],
    normalised to 1 on the floor right under it: a gentle falloff."""
    exposure: float = 1.0
    """Camera gain, auto exposure off: pixel = albedo × light × exposure; above 1 bright
    surfaces clip at 255 (a white wall saturates from about 1.4, most of the frame above 2)."""
    noise_std: float = 2.0
    """Sensor read noise [grey levels], per pixel and channel, near-Gaussian (a sum of four
    uniform variates: exact mean and standard deviation, tails cut at 3.3 sigma)."""
    shot_noise: float = 0.0
    """Signal-dependent noise: variance added per grey level of signal [grey levels]
    (photon shot noise); 0 = off."""
    shadows: bool = True
    """Soft contact shadows: floor darkened within ~5-15 cm of obstacle bases and under
    raised objects (sofa, bed, table), object faces darkened near the floor."""
    shadow_strength: float = 0.6
    """How much light a fully occluded point loses, 0..1."""
    vignetting: float = 0.2
    """Brightness lost in the image corners: gain 1 − vignetting × (r / r_corner)²."""
    blur_px: float = 0.5
    """Lens blur, Gaussian sigma [px] (0 = none). Ground truth is not blurred."""
    gloss: float = 0.0
    """The floor's mirror reflectance, 0..1: a floor pixel is (1 − gloss) × its diffuse
    colour + gloss × what the mirrored ray sees (walls, furniture, windows), blurred by
    ``gloss_blur_px`` (a polished floor is not a perfect mirror). 0 = matt."""
    gloss_blur_px: float = 2.0
    """Blur of the reflection, Gaussian sigma [px]."""
    skirting_m: float = 0.0
    """Skirting boards this high [m] along every wall's foot, in ``skirting_bgr``, with a
    dark gap line 4 mm high on top; 0 = none."""
    skirting_bgr: tuple[float, float, float] = (238.0, 238.0, 236.0)
    """Colour of the skirting boards (B, G, R) [0..255]."""
    windows: bool = False
    """Windows on the walls: panes 1.1 m wide every 3 m along each wall face, from 0.9 m
    to 2.0 m high, lit by daylight (1.6 × white × light_level: they clip)."""

    def __post_init__(self) -> None:
        unit = ("ambient", "shadow_strength", "vignetting", "gloss")
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in unit and not 0.0 <= value <= 1.0:
                raise ValueError(f"RenderConditions.{f.name}: expected 0..1, found {value}")
            if isinstance(value, float) and not math.isfinite(value):
                raise ValueError(f"RenderConditions.{f.name}: expected a finite number")
        for name in ("light_level", "exposure", "noise_std", "shot_noise", "blur_px",
                     "gloss_blur_px", "skirting_m"):  # fmt: skip
            if getattr(self, name) < 0.0:
                raise ValueError(f"RenderConditions.{name}: expected >= 0")
        if self.lamp_falloff_m <= 0.0:
            raise ValueError("RenderConditions.lamp_falloff_m: expected > 0")
        if self.lamp_xyz_m is not None and len(self.lamp_xyz_m) != 3:
            raise ValueError("RenderConditions.lamp_xyz_m: expected (x, y, z) [m] or None")


@dataclass(frozen=True, eq=False)
class SceneTables:
    """What the renderer needs of a world, per raster id and for the floor (built once).

    Attributes:
        z_min, z_max: per id [m]. colour_bgr: per id (n, 3) [0..255].
        shape: per id, 0 shade by raster cell faces, 1 a box, 2 a cylinder; centre_x,
            centre_y [m], cos_yaw, sin_yaw, half_x, half_y [m] (a cylinder's radius).
        floor: the baked floor. texture: the lattice of the objects' surface texture.
    """

    z_min: NDArray[np.float64]
    z_max: NDArray[np.float64]
    colour_bgr: NDArray[np.float32]
    shape: NDArray[np.int8]
    centre_x: NDArray[np.float32]
    centre_y: NDArray[np.float32]
    cos_yaw: NDArray[np.float32]
    sin_yaw: NDArray[np.float32]
    half_x: NDArray[np.float32]
    half_y: NDArray[np.float32]
    floor: FloorTexture
    texture: ValueNoise
    is_wall: NDArray[np.bool_] | None = None

    @property
    def colour_planes(self) -> NDArray[np.float32]:
        """(3, n) the colours as B, G, R rows."""
        return self.colour_bgr.T


def scene_tables(raster: WorldRaster, world: World) -> SceneTables:
    """Tables for ``world`` drawn into ``raster`` (furniture matched to ids by name)."""
    n = len(raster.objects)
    colour = np.array([info.colour[::-1] for info in raster.objects], dtype=np.float32)
    shape = np.zeros(n, dtype=np.int8)
    geometry = np.zeros((6, n), dtype=np.float32)  # centre x, y, cos, sin, half x, half y
    items = {item.name: item for item in world.furniture}
    for index, info in enumerate(raster.objects):
        item = items.get(info.name) if info.kind in ("box", "cylinder") else None
        if isinstance(item, Box):
            yaw = math.radians(item.yaw_deg)
            shape[index] = _SHAPE_BOX
            geometry[:, index] = (*item.centre, math.cos(yaw), math.sin(yaw),
                                  0.5 * item.size[0], 0.5 * item.size[1])  # fmt: skip
        elif isinstance(item, Cylinder):
            shape[index] = _SHAPE_CYLINDER
            geometry[:, index] = (*item.centre, 1.0, 0.0, item.radius_m, item.radius_m)
    cx, cy, cos_yaw, sin_yaw, half_x, half_y = geometry
    return SceneTables(
        raster.z_min_table(),
        raster.z_max_table(),
        colour,
        shape,
        cx,
        cy,
        cos_yaw,
        sin_yaw,
        half_x,
        half_y,
        floor=bake_floor(world, raster),
        texture=ValueNoise(np.random.default_rng(_TEXTURE_SEED)),
        is_wall=np.array([info.kind in ("wall", "plan") for info in raster.objects]),
    )


def radiance(
    floor: FloorView,
    on_floor: NDArray[np.bool_],
    hits: ObjectHits,
    scene: SceneTables,
    conditions: RenderConditions,
    yaw_rad: float,
    position_m: NDArray[np.float64],
    gain: NDArray[np.float32] | None,
) -> NDArray[np.float32]:
    """The (3, N) B, G, R planes of every pixel's radiance [grey levels at exposure 1],
    times the sensor's per-pixel ``gain`` (exposure and vignetting) when given.

    ``on_floor`` marks the pixels that see the floor of ``floor`` (the view's floor
    seen from ``position_m`` [m] turned by ``yaw_rad``), ``hits`` those that see objects;
    the rest show the background. The floor, most of a frame, is computed densely over
    all pixels (in numpy cheaper than gathering and scattering), then the objects' pixels
    are overwritten.
    """
    n = on_floor.size
    x, y = float(position_m[0]), float(position_m[1])
    level = np.float32(conditions.light_level)
    out = np.empty((3, n), dtype=np.float32)
    if on_floor.any():
        texel = cv2.split(floor.texels(yaw_rad, x, y).reshape(n, 1, 4))
        if conditions.lamp_xyz_m is None:
            light: NDArray[np.float32] | np.float32 = _irradiance(conditions, *_UP)[0]
        else:
            fx, fy = floor.points(yaw_rad, x, y)
            zero = np.zeros(n, dtype=np.float32)
            light = _irradiance(conditions, fx, fy, zero, zero, zero, zero + 1.0)
        if conditions.shadows:
            strength = np.float32(conditions.shadow_strength / 255.0)
            light = (np.float32(1.0) - strength * texel[3].reshape(n)) * light
        value = np.where(on_floor, light, level)
        if gain is not None:
            value *= gain
        for channel in range(3):
            # colour planes (B, G, R), each (n,): numpy is slow on a trailing axis of 3
            plane = np.where(on_floor, texel[channel].reshape(n), np.uint8(BACKGROUND_BGR[channel]))
            np.multiply(plane, value, out=out[channel])
    else:
        value = np.full(n, level, dtype=np.float32) if gain is None else level * gain
        for channel in range(3):
            np.multiply(value, np.float32(BACKGROUND_BGR[channel]), out=out[channel])
    if hits.pixels.size:
        shaded = _objects(hits, scene, conditions)
        if gain is not None:
            shaded *= gain[hits.pixels]
        for channel in range(3):
            out[channel][hits.pixels] = shaded[channel]
    return out


_UP = tuple(np.array([v], dtype=np.float32) for v in (0.0, 0.0, 0.0, 0.0, 0.0, 1.0))
"""A floor point's (x, y, z, nx, ny, nz), for a light that is the same everywhere."""


def _objects(hits: ObjectHits, scene: SceneTables, cond: RenderConditions) -> NDArray[np.float32]:
    """(3, n) B, G, R radiance of the pixels that see objects."""
    ids, surface = hits.object_id, hits.surface
    x, y, z = hits.x_m, hits.y_m, hits.z_m
    side = surface == SIDE
    nx, ny = _true_normals(ids, x, y, hits.normal_x, hits.normal_y, side, scene)
    nz = np.take(_NZ_BY_SURFACE, surface)
    along = nx * y - ny * x  # texture coordinates: along a face and up it, or x and y
    cylinder = np.flatnonzero(side & (np.take(scene.shape, ids) == _SHAPE_CYLINDER))
    if cylinder.size:
        radius = np.take(scene.half_x, ids[cylinder])
        along[cylinder] = np.arctan2(ny[cylinder], nx[cylinder]) * radius
    tu = np.where(side, along, x)
    tv = np.where(side, z, y) + np.float32(0.37) * ids
    grain = scene.texture.linear(tu, tv, SURFACE_TEXTURE_M)
    grain *= np.float32(SURFACE_TEXTURE)
    grain += np.float32(1.0)
    light = _irradiance(cond, x, y, z, nx, ny, nz)
    if cond.shadows:
        occlusion = np.exp(np.maximum(z, np.float32(0.0)) * np.float32(-1.0 / BASE_SHADE_M))
        occlusion *= np.float32(0.5)
        occlusion = np.where(side, occlusion, np.where(surface == BOTTOM, np.float32(0.5), 0.0))
        light *= np.float32(1.0) - np.float32(cond.shadow_strength) * occlusion
    light *= grain
    colour = np.take(scene.colour_planes, ids, axis=1)
    colour *= light
    if (cond.skirting_m > 0.0 or cond.windows) and scene.is_wall is not None:
        _wall_features(colour, side & np.take(scene.is_wall, ids), along, z, light, cond)
    return colour


#: Windows: pane width, pitch along a wall face, sill and top heights [m].
WINDOW_WIDTH_M, WINDOW_PITCH_M, WINDOW_SILL_M, WINDOW_TOP_M = 1.1, 3.0, 0.9, 2.0
#: Daylight through a window, as a multiple of white at the light level.
WINDOW_GAIN = 1.6
#: Height [m] and shade of the gap line on top of a skirting board.
SKIRTING_GAP_M, SKIRTING_GAP_SHADE = 0.004, 0.45


def _wall_features(
    colour: NDArray[np.float32],
    wall: NDArray[np.bool_],
    along: NDArray[np.float32],
    z: NDArray[np.float32],
    light: NDArray[np.float32],
    cond: RenderConditions,
) -> None:
    """Skirting boards and windows on the wall pixels ``wall`` of ``colour`` (3, n), in
    place."""
    if cond.skirting_m > 0.0:
        board = np.flatnonzero(wall & (z < np.float32(cond.skirting_m)))
        gap = np.flatnonzero(
            wall & (z >= np.float32(cond.skirting_m))
            & (z < np.float32(cond.skirting_m + SKIRTING_GAP_M))
        )  # fmt: skip
        skirting = np.array(cond.skirting_bgr, dtype=np.float32)[:, None]
        colour[:, board] = skirting * light[board]
        colour[:, gap] *= np.float32(SKIRTING_GAP_SHADE)
    if cond.windows:
        phase = np.mod(along, np.float32(WINDOW_PITCH_M))
        pane = np.flatnonzero(
            wall & (phase < np.float32(WINDOW_WIDTH_M))
            & (z > np.float32(WINDOW_SILL_M)) & (z < np.float32(WINDOW_TOP_M))
        )  # fmt: skip
        sky = np.array((255.0, 246.0, 236.0)) * (WINDOW_GAIN * cond.light_level)
        colour[:, pane] = sky.astype(np.float32)[:, None]


_NZ_BY_SURFACE = np.array([0.0, 1.0, 0.0, 1.0, -1.0], dtype=np.float32)
"""The normal's z per surface kind (NOTHING, FLOOR, SIDE, TOP, BOTTOM)."""


def _true_normals(
    ids: NDArray[np.uint16],
    x: NDArray[np.float32],
    y: NDArray[np.float32],
    cell_nx: NDArray[np.float32],
    cell_ny: NDArray[np.float32],
    side: NDArray[np.bool_],
    scene: SceneTables,
) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """Horizontal normals of side faces: a box's true face (the one whose plane the point
    is nearest, in the box's frame), a cylinder's radius, else the raster cell face."""
    nx, ny = cell_nx.copy(), cell_ny.copy()
    shape = np.take(scene.shape, ids)
    box = np.flatnonzero(side & (shape == _SHAPE_BOX))
    if box.size:
        i = ids[box]
        c, s = np.take(scene.cos_yaw, i), np.take(scene.sin_yaw, i)
        dx = x[box] - np.take(scene.centre_x, i)
        dy = y[box] - np.take(scene.centre_y, i)
        lx, ly = c * dx + s * dy, c * dy - s * dx
        on_x = np.abs(lx) * np.take(scene.half_y, i) >= np.abs(ly) * np.take(scene.half_x, i)
        sx, sy = np.sign(lx), np.sign(ly)
        nx[box] = np.where(on_x, sx * c, -sy * s)
        ny[box] = np.where(on_x, sx * s, sy * c)
    cylinder = np.flatnonzero(side & (shape == _SHAPE_CYLINDER))
    if cylinder.size:
        i = ids[cylinder]
        dx = x[cylinder] - np.take(scene.centre_x, i)
        dy = y[cylinder] - np.take(scene.centre_y, i)
        norm = np.maximum(np.hypot(dx, dy), np.float32(1e-6))
        nx[cylinder], ny[cylinder] = dx / norm, dy / norm
    return nx, ny


def _irradiance(
    cond: RenderConditions,
    x: NDArray[np.float32],
    y: NDArray[np.float32],
    z: NDArray[np.float32],
    nx: NDArray[np.float32],
    ny: NDArray[np.float32],
    nz: NDArray[np.float32],
) -> NDArray[np.float32]:
    """Irradiance factor (light_level × ...) at points with unit normals (all (n,))."""
    ambient = np.float32(cond.ambient)
    if cond.lamp_xyz_m is None:
        az, el = math.radians(cond.light_azimuth_deg), math.radians(cond.light_elevation_deg)
        lx, ly, lz = math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)
        facing = np.maximum(nx * np.float32(lx) + ny * np.float32(ly) + nz * np.float32(lz), 0.0)
    else:
        px, py, pz = (np.float32(v) for v in cond.lamp_xyz_m)
        dx, dy, dz = px - x, py - y, pz - z
        r2 = dx * dx + dy * dy + dz * dz
        r = np.sqrt(np.maximum(r2, np.float32(1e-12)))
        facing = np.maximum((nx * dx + ny * dy + nz * dz) / r, 0.0)
        falloff_m2 = np.float32(cond.lamp_falloff_m**2)
        facing *= (1.0 + pz * pz / falloff_m2) / (1.0 + r2 / falloff_m2)
    light = ambient + (np.float32(1.0) - ambient) * facing
    return np.asarray(light * np.float32(cond.light_level), dtype=np.float32)


def sensor_gain(rays: PixelRays, conditions: RenderConditions) -> NDArray[np.float32]:
    """(N,) exposure times vignetting per pixel: ``exposure × (1 − vignetting × r²)``
    (cached on ``rays``: read only)."""
    key = (conditions.exposure, conditions.vignetting)
    gain = rays.gains.get(key)
    if gain is None:
        exposure, vignetting = np.float32(key[0]), np.float32(key[1])
        radius = rays.radius
        gain = exposure - exposure * vignetting * radius * radius
        gain.setflags(write=False)
        if len(rays.gains) >= 8:
            rays.gains.clear()
        rays.gains[key] = gain
    return gain


def expose(
    image: NDArray[np.float32],
    rays: PixelRays,
    conditions: RenderConditions,
    rng: np.random.Generator,
) -> NDArray[np.uint8]:
    """The 8-bit H×W×3 frame of the (3, N) radiance planes ``image`` (exposure and
    vignetting applied, :func:`sensor_gain`): lens blur, noise, clipping. ``rng`` is drawn
    from only when there is noise."""
    shape = (rays.height_px, rays.width_px, 3)
    frame = np.asarray(cv2.merge([plane.reshape(shape[:2]) for plane in image]), np.float32)
    if conditions.blur_px > 0.0:
        frame = np.asarray(cv2.GaussianBlur(frame, (0, 0), conditions.blur_px), np.float32)
    values = frame.reshape(-1)
    if conditions.noise_std > 0.0 or conditions.shot_noise > 0.0:
        noise = _unit_noise(rng, values.size)
        if conditions.shot_noise > 0.0:
            variance = np.maximum(values, 0.0) * np.float32(conditions.shot_noise)
            noise *= np.sqrt(variance + np.float32(conditions.noise_std**2))
        else:
            noise *= np.float32(conditions.noise_std)
        noise += values
        values = noise
    values += np.float32(0.5)
    np.clip(values, 0.0, 255.0, out=values)
    return values.astype(np.uint8).reshape(shape)


def _unit_noise(rng: np.random.Generator, n: int) -> NDArray[np.float32]:
    """``n`` near-Gaussian samples, mean 0, std 1: each the sum of four uniform 4-bit
    numbers (Irwin-Hall of 4 terms, in steps of 0.11 sigma), summed sixteen nibbles at a
    time in 64-bit words; four times faster than ``standard_normal``, which would cost as
    much as the rest of the frame."""
    words = rng.integers(0, np.iinfo(np.uint64).max, size=(n + 3) // 4, dtype=np.uint64,
                         endpoint=True)  # fmt: skip
    pairs = (words & _LOW_NIBBLES) + ((words >> np.uint64(4)) & _LOW_NIBBLES)
    quads = (pairs & _LOW_BYTES) + ((pairs >> np.uint64(8)) & _LOW_BYTES)
    sums = quads.view(np.uint16)[:n].astype(np.float32)
    sums -= np.float32(_NOISE_MEAN)
    sums *= np.float32(1.0 / _NOISE_STD)
    return sums
