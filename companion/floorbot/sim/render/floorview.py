"""The floor as one view of the synthetic camera sees it, precomputed per view and height.

On the flat floor a pixel whose ray points down meets the floor at a fixed horizontal
distance ``d = h / -slope`` from the camera at height h, in a fixed direction relative to
the camera's yaw (render_rays.py), however the robot moves: between frames of one servo
pan only the camera's position and yaw change. So per view (camera and pan) and height
everything about the floor but where it lies is computed once (:class:`FloorView`): which
pixels see the floor within range when nothing stands in the way, their distances, the
ground-truth templates, the mip level each pixel's floor footprint asks for, and each
pixel's texture lookup as a linear function of the camera's position and yaw. A frame's
floor then costs two cv2.transform, two cv2.remap and one blend over the image.

Frames and pixel order as in render_rays.py; texture coordinates as in render_floor.py.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.sim.render.floor import LEVEL_SCALE, FloorTexture
from floorbot.sim.render.rays import ViewGeometry
from floorbot.sim.world.raster import OUTSIDE_ID

BLOCK = 256
"""Pixels per row of the lookup maps (cv2.remap takes fewer than 32767 rows)."""
_KEPT_PER_VIEW = 2
"""Floor views kept per view geometry (heights, ranges or textures in use at once)."""


@dataclass(frozen=True)
class _Group:
    """Ground pixels of one mip level pair, rows ``[row_lo, row_hi)`` of the lookup
    layout: levels ``near`` and ``far`` (None: the near level alone, weight 1)."""

    row_lo: int
    row_hi: int
    near: int
    far: int | None


@dataclass(frozen=True, eq=False)
class FloorView:
    """The floor of one view at one camera height (see the module doc), all (N,) per pixel,
    row-major, unless said otherwise.

    Attributes:
        height_m: [m] the camera's height above the floor.
        max_range_m: [m] farther floor is not drawn.
        texture: the baked floor the lookups read.
        ground: the ray meets the floor within range (if nothing stands in the way).
        distance_m: float32 horizontal distance to that floor point [m], inf elsewhere.
        object_id: uint16 0 on ground pixels, the raster's outside id elsewhere.
        offset_x_m, offset_y_m: float32 the floor point relative to the camera, in the
            camera's yaw frame [m] (0 off the ground).
        lookup: (rows, BLOCK, 2) float32 the ground pixels grouped by mip level (each group
            padded to whole rows): the offset in the near level's texels,
            ``2^-k (X, Y) / texel`` (see :meth:`texels`).
        weight_far: (rows, BLOCK) float32 the far level's trilinear weight.
        slot: (N,) int64 each pixel's place in the lookup layout (a padding place, which
            reads 0, off the ground).
    """

    height_m: float
    max_range_m: float
    texture: FloorTexture
    ground: NDArray[np.bool_]
    distance_m: NDArray[np.float32]
    object_id: NDArray[np.uint16]
    offset_x_m: NDArray[np.float32]
    offset_y_m: NDArray[np.float32]
    lookup: NDArray[np.float32]
    weight_far: NDArray[np.float32]
    slot: NDArray[np.int64]
    groups: tuple[_Group, ...]

    def texels(self, yaw_rad: float, x_m: float, y_m: float) -> NDArray[np.uint8]:
        """(N, 4) B, G, R, occlusion [0..255] of the floor each pixel sees from a camera at
        (x_m, y_m) [m] turned by ``yaw_rad``, filtered for the pixel's footprint
        (trilinear, as :meth:`FloorTexture.sample`); 0 off the ground.

        Level k's texel coordinate of a floor point (x, y) is ``((x - x0) / texel - 0.5) ×
        2^-k + offset_k`` (render_floor.py); with ``x = x_m + cos(yaw) X - sin(yaw) Y`` for
        the pixel's offset (X, Y) that is an affine map of ``2^-k (X, Y) / texel``, the same
        for every pixel of a level: one cv2.transform per level, one cv2.remap.
        """
        t = self.texture
        inv_texel = 1.0 / t.texel_m
        c, s = math.cos(yaw_rad), math.sin(yaw_rad)
        a = (x_m - t.origin_x_m) * inv_texel - 0.5
        b = (y_m - t.origin_y_m) * inv_texel - 0.5
        out = np.zeros((self.lookup.shape[0], BLOCK, 4), dtype=np.uint8)
        for group in self.groups:
            rows = slice(group.row_lo, group.row_hi)
            offsets = self.lookup[rows]
            near = self._level(offsets, group.near, group.near, c, s, a, b)
            if group.far is None:
                out[rows] = near
                continue
            far = self._level(offsets, group.near, group.far, c, s, a, b)
            weight = self.weight_far[rows]
            out[rows] = cv2.blendLinear(near, far, np.float32(1.0) - weight, weight)
        texels = np.take(out.reshape(-1).view(np.uint32), self.slot)
        return texels.view(np.uint8).reshape(-1, 4)

    def _level(
        self, offsets: NDArray[np.float32], base: int, k: int, c: float, s: float, a: float,
        b: float,
    ) -> NDArray[np.uint8]:  # fmt: skip
        """Level ``k``'s texels at ``offsets`` (in level ``base``'s texels)."""
        t = self.texture
        scale = float(LEVEL_SCALE[k])
        r = scale / float(LEVEL_SCALE[base])
        affine = np.array([
            [c * r, -s * r, a * scale + float(t.offset_u[k])],
            [s * r, c * r, b * scale + float(t.offset_v[k])],
        ])  # fmt: skip
        texel_map = cv2.transform(offsets, affine)
        return np.asarray(
            cv2.remap(t.atlas, texel_map, None, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE),
            dtype=np.uint8,
        )

    def points(self, yaw_rad: float, x_m: float, y_m: float) -> tuple[
        NDArray[np.float32], NDArray[np.float32]
    ]:  # fmt: skip
        """World x, y [m] of the floor point each pixel sees (the camera's position off
        the ground)."""
        c, s = np.float32(math.cos(yaw_rad)), np.float32(math.sin(yaw_rad))
        dx, dy = self.offset_x_m, self.offset_y_m
        return c * dx - s * dy + np.float32(x_m), s * dx + c * dy + np.float32(y_m)


_CACHE: weakref.WeakKeyDictionary[ViewGeometry, list[FloorView]] = weakref.WeakKeyDictionary()


def floor_view(
    view: ViewGeometry, texture: FloorTexture, height_m: float, max_range_m: float, fx_px: float
) -> FloorView:
    """The floor view of ``view`` at ``height_m`` [m] (cached per view: the last few)."""
    kept = _CACHE.setdefault(view, [])
    for found in kept:
        if (found.texture is texture and found.height_m == height_m
                and found.max_range_m == max_range_m):  # fmt: skip
            return found
    made = _build(view, texture, height_m, max_range_m, fx_px)
    kept.insert(0, made)
    del kept[_KEPT_PER_VIEW:]
    return made


def _build(
    view: ViewGeometry, texture: FloorTexture, height_m: float, max_range_m: float, fx_px: float
) -> FloorView:
    slope = view.slope32
    n = slope.size
    h = np.float32(height_m)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        floor_d = h / -slope
    ground = (slope < 0.0) & (floor_d <= np.float32(max_range_m))
    distance = np.where(ground, floor_d, np.float32(np.inf)).astype(np.float32)
    reach = np.where(ground, floor_d, np.float32(0.0)).astype(np.float32)
    offset_x = (view.cos_az * reach).astype(np.float32)
    offset_y = (view.sin_az * reach).astype(np.float32)
    # the pixel's floor footprint [m] and its mip level, as FloorTexture.sample has them
    d3 = reach * view.stretch
    footprint = d3 * np.float32(1.0 / fx_px) * np.sqrt(d3 * np.float32(1.0 / max(height_m, 1e-3)))
    inv_texel = np.float32(1.0 / texture.texel_m)
    top = texture.level_count - 1
    level = np.log2(np.maximum(footprint * inv_texel, np.float32(1.0)))
    level = np.minimum(level, np.float32(top))
    k0 = np.floor(level)
    # groups of one level pair; a whole level (level 0 up close, the top one far away)
    # needs no second lookup
    kind = np.where(level == k0, 2 * k0, 2 * k0 + 1).astype(np.int64)
    kind[~ground] = -1
    order = np.argsort(kind, kind="stable")
    order = order[kind[order] >= 0]
    groups: list[_Group] = []
    row = 0
    slot = np.full(n, -1, dtype=np.int64)
    lookup_x: list[NDArray[np.float32]] = []
    lookup_y: list[NDArray[np.float32]] = []
    weights: list[NDArray[np.float32]] = []
    bounds = np.searchsorted(kind[order], np.arange(2 * top + 2))
    for value in range(2 * top + 1):
        members = order[bounds[value] : bounds[value + 1]]
        if members.size == 0:
            continue
        rows = -(-members.size // BLOCK)
        near = value // 2
        padded = rows * BLOCK
        slot[members] = row * BLOCK + np.arange(members.size)
        scale = np.float32(LEVEL_SCALE[near])
        for parts, values in ((lookup_x, offset_x), (lookup_y, offset_y)):
            part = np.zeros(padded, dtype=np.float32)
            part[: members.size] = values[members] * inv_texel * scale
            parts.append(part)
        weight = np.zeros(padded, dtype=np.float32)
        weight[: members.size] = level[members] - k0[members]
        weights.append(weight)
        groups.append(_Group(row, row + rows, near, near + 1 if value % 2 else None))
        row += rows
    # one zero row more: where the pixels off the ground read
    zeros = np.zeros(BLOCK, dtype=np.float32)
    slot[slot < 0] = row * BLOCK
    lookup = np.stack([np.concatenate([*lookup_x, zeros]), np.concatenate([*lookup_y, zeros])],
                      axis=1).reshape(-1, BLOCK, 2)  # fmt: skip
    weight_far = np.concatenate([*weights, zeros]).reshape(-1, BLOCK)
    object_id = np.where(ground, np.uint16(0), np.uint16(OUTSIDE_ID)).astype(np.uint16)
    return FloorView(height_m, max_range_m, texture, ground, distance, object_id, offset_x,
                     offset_y, lookup, weight_far, slot, tuple(groups))  # fmt: skip
