"""The synthetic camera's floor, baked once per world: materials and contact shadows.

The floor's colour is a function of the floor point (x, y) [m] (the procedural materials
of render_materials.py), so it stays put as the robot moves. The patterns are evaluated
at the texel centres of one texture covering the raster (:data:`TEXEL_TARGET_M` texels)
and kept as a small mip pyramid, so far floor is filtered rather than aliased. The fourth
channel holds the floor's ambient occlusion (0..1 as 0..255): the soft contact shadow
within a few centimetres of everything that stands on the floor (walls, legs, boxes), and
the shade under raised objects (a sofa on feet, a bed, a table top), darker the lower and
wider the object is above that point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.sim.render.materials import ValueNoise, material_pattern, remap_block
from floorbot.sim.world.model import Colour, FloorRegion, World
from floorbot.sim.world.raster import FREE_ID, WorldRaster

TEXEL_TARGET_M = 0.003
"""Wanted floor texel size [m]; the texel is the raster cell divided by a whole number."""
MIP_LEVELS = 4
MAX_TEXELS = 16_000_000
"""At most this many level-0 texels (64 MB): a large world gets coarser texels."""
MAX_SIDE_TEXELS = 20_000
"""cv2.remap reads images under 32767 texels a side; the atlas is 1.5 levels wide."""
BASE_CONTACT_M = 0.02
"""Objects starting at most this high [m] stand on the floor (contact shadow at their base)."""
CONTACT_OCCLUSION = 0.5
"""Occlusion right at an object's base, fading with distance over :data:`CONTACT_RANGE_M`."""
CONTACT_RANGE_M = 0.05
UNDER_BLUR_M = 0.03
"""Penumbra of the shade under raised objects (Gaussian sigma) [m]."""
_SEED = 20240604
"""Textures are a fixed function of the world: their random lattices come from this seed."""


@dataclass(frozen=True, eq=False)
class FloorTexture:
    """The baked floor, a mip pyramid: level k texel (row, col) = (B, G, R, occlusion ×
    255), uint8, row = y, ``texel_m × 2**k`` wide; texel (0, 0) of level 0 starts at
    (``origin_x_m``, ``origin_y_m``). The levels sit side by side in one ``atlas`` (level k
    from column ``offset_u[k]``, row ``offset_v[k]``), so one cv2.remap reads any level."""

    atlas: NDArray[np.uint8]
    offset_u: NDArray[np.float32]
    offset_v: NDArray[np.float32]
    shapes: tuple[tuple[int, int], ...]
    origin_x_m: float
    origin_y_m: float
    texel_m: float

    @classmethod
    def from_levels(
        cls, levels: list[NDArray[np.uint8]], origin_x_m: float, origin_y_m: float, texel_m: float
    ) -> FloorTexture:
        """Pack a pyramid: level 0 on the left, the others stacked on its right, each with
        a replicated border of :data:`_ATLAS_PAD` texels."""
        pad = _ATLAS_PAD
        padded = [cv2.copyMakeBorder(lv, pad, pad, pad, pad, cv2.BORDER_REPLICATE) for lv in levels]
        right = max((p.shape[1] for p in padded[1:]), default=0)
        height = max(padded[0].shape[0], sum(p.shape[0] for p in padded[1:]))
        atlas = np.zeros((height, padded[0].shape[1] + right, 4), dtype=np.uint8)
        offsets_u, offsets_v = [], []
        row = 0
        for k, block in enumerate(padded):
            u0, v0 = (0, 0) if k == 0 else (padded[0].shape[1], row)
            atlas[v0 : v0 + block.shape[0], u0 : u0 + block.shape[1]] = block
            offsets_u.append(u0 + pad)
            offsets_v.append(v0 + pad)
            row += block.shape[0] if k > 0 else 0
        shapes = tuple((int(lv.shape[0]), int(lv.shape[1])) for lv in levels)
        return cls(atlas, np.array(offsets_u, np.float32), np.array(offsets_v, np.float32),
                   shapes, origin_x_m, origin_y_m, texel_m)  # fmt: skip

    @property
    def level_count(self) -> int:
        """Levels of the pyramid."""
        return int(self.offset_u.size)

    def level(self, k: int) -> NDArray[np.uint8]:
        """Level k of the pyramid (a view into the atlas, without its border)."""
        rows, cols = self.shapes[k]
        u, v = int(self.offset_u[k]), int(self.offset_v[k])
        return self.atlas[v : v + rows, u : u + cols]

    def sample(
        self, x_m: NDArray[np.float32], y_m: NDArray[np.float32], footprint_m: NDArray[np.float32]
    ) -> list[NDArray[np.uint8]]:
        """B, G, R [0..255] and occlusion [0..255] planes (n,) at floor points (n,) [m],
        filtered for a pixel covering ``footprint_m`` [m] of floor (trilinear)."""
        inv_texel = np.float32(1.0 / self.texel_m)
        u0 = (x_m - np.float32(self.origin_x_m)) * inv_texel - np.float32(0.5)
        v0 = (y_m - np.float32(self.origin_y_m)) * inv_texel - np.float32(0.5)
        level = np.log2(np.maximum(footprint_m * inv_texel, np.float32(1.0)))
        level = np.minimum(level, np.float32(self.level_count - 1))
        k0 = np.floor(level)
        near = self._lookup(k0.astype(np.int32), u0, v0)
        far = self._lookup(np.minimum(k0 + 1, self.level_count - 1).astype(np.int32), u0, v0)
        w_far = np.zeros(near.shape[:2], dtype=np.float32)
        w_far.reshape(-1)[: x_m.size] = level - k0
        blended = cv2.blendLinear(near, far, np.float32(1.0) - w_far, w_far)
        return [np.asarray(p, dtype=np.uint8).reshape(-1)[: x_m.size] for p in cv2.split(blended)]

    def _lookup(
        self, k: NDArray[np.int32], u0: NDArray[np.float32], v0: NDArray[np.float32]
    ) -> NDArray[np.uint8]:
        # level k texel i is centred on level-0 texel 2**k * i (cv2.pyrDown)
        scale = np.take(LEVEL_SCALE, k)
        mu = u0 * scale + np.take(self.offset_u, k)
        mv = v0 * scale + np.take(self.offset_v, k)
        out = remap_block(self.atlas, mu, mv, cv2.INTER_LINEAR, cv2.BORDER_REPLICATE)
        return np.asarray(out, dtype=np.uint8)


_ATLAS_PAD = 2
LEVEL_SCALE = np.array([1.0 / (1 << k) for k in range(16)], dtype=np.float32)
"""Level k's texel size over level 0's, inverted: 2^-k."""


def bake_floor(world: World, raster: WorldRaster) -> FloorTexture:
    """Bake ``world``'s floor over ``raster``'s extent (see the module doc)."""
    upsample = max(1, round(raster.resolution_m / TEXEL_TARGET_M))
    rows, cols = raster.shape
    while upsample > 1 and (
        rows * cols * upsample**2 > MAX_TEXELS or max(rows, cols) * upsample > MAX_SIDE_TEXELS
    ):
        upsample -= 1
    texel = raster.resolution_m / upsample
    rows, cols = raster.shape[0] * upsample, raster.shape[1] * upsample
    noise = ValueNoise(np.random.default_rng(_SEED))
    xs = (raster.origin_x_m + (np.arange(cols, dtype=np.float64) + 0.5) * texel).astype(np.float32)
    ys = (raster.origin_y_m + (np.arange(rows, dtype=np.float64) + 0.5) * texel).astype(np.float32)
    regions = [
        _RegionMask.draw(region, raster, texel, rows, cols) for region in world.floor.regions
    ]
    baked = np.empty((rows, cols, 4), dtype=np.uint8)
    floor = world.floor
    # in strips of rows, so the many temporaries stay small
    for r0 in range(0, rows, _STRIP_ROWS):
        r1 = min(rows, r0 + _STRIP_ROWS)
        colour = material_pattern(
            floor.material, _bgr(floor.colour), xs[None, :], ys[r0:r1, None], None, noise, texel
        )
        for mask in regions:
            if mask is not None:
                mask.paint(colour, r0, r1, xs, ys, noise, texel)
        colour += 0.5
        np.clip(colour, 0.0, 255.0, out=colour)
        baked[r0:r1, :, :3] = colour
    occlusion = floor_occlusion(raster)
    occlusion_texels = cv2.resize(occlusion, (cols, rows), interpolation=cv2.INTER_LINEAR)
    baked[..., 3] = np.clip(occlusion_texels * 255.0 + 0.5, 0.0, 255.0)
    levels = [baked]
    for _ in range(MIP_LEVELS - 1):
        levels.append(np.asarray(cv2.pyrDown(levels[-1]), dtype=np.uint8))
    return FloorTexture.from_levels(levels, raster.origin_x_m, raster.origin_y_m, texel)


_STRIP_ROWS = 96


@dataclass(frozen=True)
class _RegionMask:
    """A floor region drawn at texel resolution over its bounding box [r_lo:r_hi, c_lo:c_hi]:
    ``coverage`` is the fraction of each texel inside the region (0..1), so a region's
    edge lies where it is on the floor, not on the nearest texel boundary (a printed
    calibration square must measure its true size in the picture)."""

    region: FloorRegion
    coverage: NDArray[np.float32]
    r_lo: int
    c_lo: int

    @classmethod
    def draw(
        cls, region: FloorRegion, raster: WorldRaster, texel: float, rows: int, cols: int
    ) -> _RegionMask | None:
        corners = np.asarray(region.corners(), dtype=np.float64)
        c_lo = max(0, math.floor((corners[:, 0].min() - raster.origin_x_m) / texel))
        c_hi = min(cols, math.ceil((corners[:, 0].max() - raster.origin_x_m) / texel) + 1)
        r_lo = max(0, math.floor((corners[:, 1].min() - raster.origin_y_m) / texel))
        r_hi = min(rows, math.ceil((corners[:, 1].max() - raster.origin_y_m) / texel) + 1)
        if c_lo >= c_hi or r_lo >= r_hi:
            return None
        # coverage from the signed distance of each texel centre to the outline (inside
        # > 0, the nearest edge of the convex polygon): exact for an edge along the
        # texels, symmetric about the edge for any other (so the edge stays where it is)
        xs = raster.origin_x_m + (np.arange(c_lo, c_hi) + 0.5) * texel
        ys = raster.origin_y_m + (np.arange(r_lo, r_hi) + 0.5) * texel
        distance = np.full((r_hi - r_lo, c_hi - c_lo), np.inf)
        ccw = 1.0 if _signed_area(corners) > 0 else -1.0
        for k in range(len(corners)):
            a, b = corners[k], corners[(k + 1) % len(corners)]
            edge = (b - a) / np.linalg.norm(b - a)
            # left of a counter-clockwise edge is inside
            inside = ccw * ((xs[None, :] - a[0]) * -edge[1] + (ys[:, None] - a[1]) * edge[0])
            distance = np.minimum(distance, inside)
        coverage = np.clip(0.5 + distance / texel, 0.0, 1.0)
        return cls(region, np.asarray(coverage, dtype=np.float32), r_lo, c_lo)

    def paint(
        self,
        colour: NDArray[np.float32],
        r0: int,
        r1: int,
        xs: NDArray[np.float32],
        ys: NDArray[np.float32],
        noise: ValueNoise,
        texel: float,
    ) -> None:
        """Draw the region's material over rows r0..r1 of ``colour`` (a strip), blended by
        its coverage of each texel."""
        lo, hi = max(r0, self.r_lo), min(r1, self.r_lo + self.coverage.shape[0])
        if lo >= hi:
            return
        region = self.region
        c_lo, c_hi = self.c_lo, self.c_lo + self.coverage.shape[1]
        dx = xs[None, c_lo:c_hi] - np.float32(region.centre[0])
        dy = ys[lo:hi, None] - np.float32(region.centre[1])
        if region.yaw_deg % 180.0 == 0.0:  # axis-aligned: u stays a row and v a column
            sign = np.float32(1.0 if region.yaw_deg % 360.0 == 0.0 else -1.0)
            u, v = sign * dx, sign * dy
        else:
            cy, sy = math.cos(math.radians(region.yaw_deg)), math.sin(math.radians(region.yaw_deg))
            u = (np.float32(cy) * dx + np.float32(sy) * dy).astype(np.float32)
            v = (np.float32(-sy) * dx + np.float32(cy) * dy).astype(np.float32)
        pattern = material_pattern(
            region.material, _bgr(region.colour), u, v, region.size, noise, texel
        )
        alpha = self.coverage[lo - self.r_lo : hi - self.r_lo]
        inside = alpha > 0.0
        target = colour[lo - r0 : hi - r0, c_lo:c_hi]
        a = alpha[inside][:, None]
        target[inside] = target[inside] * (1.0 - a) + pattern[inside] * a


def _signed_area(corners: NDArray[np.float64]) -> float:
    x, y = corners[:, 0], corners[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def floor_occlusion(raster: WorldRaster) -> NDArray[np.float32]:
    """``occlusion[row, col]`` in 0..1 per raster cell (see the module doc)."""
    res = raster.resolution_m
    z_min = raster.z_min_table()[raster.grid]
    solid = raster.grid != FREE_ID
    base = solid & (z_min <= BASE_CONTACT_M)
    raised = solid & ~base
    # distance from a cell's centre to the nearest base cell's edge (centres are a cell apart)
    to_base = np.maximum(cv2.distanceTransform((~base).astype(np.uint8), cv2.DIST_L2, 5) - 0.5, 0)
    to_base *= res
    contact = CONTACT_OCCLUSION * np.exp(-to_base / CONTACT_RANGE_M)
    # a flat object of half width w at height h hides w² / (w² + h²) of the sky of the
    # point under its middle (cosine-weighted); w is the distance to its edge here
    width = cv2.distanceTransform(raised.astype(np.uint8), cv2.DIST_L2, 5) * res + 0.5 * res
    height = np.maximum(z_min, BASE_CONTACT_M)
    under = np.where(raised, width * width / (width * width + height * height), 0.0)
    under = cv2.GaussianBlur(under.astype(np.float32), (0, 0), UNDER_BLUR_M / res)
    return np.asarray(1.0 - (1.0 - contact) * (1.0 - under), dtype=np.float32)


def _bgr(colour: Colour) -> NDArray[np.float32]:
    return np.array([colour[2], colour[1], colour[0]], dtype=np.float32)
