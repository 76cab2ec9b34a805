"""Procedural floor materials for the synthetic camera, and the remap lookups they use.

Each material of world-format.md is a pattern in its region's own coordinates (u along
the region's x axis, v along its y axis [m], origin at its centre; world x, y for the base
floor), so the floor stays put as the robot moves:

- ``plain``: the colour with a faint blotchy variation (±3 %) and fine grain (±1.5 %).
- ``texture``: a fine speckle (carpet, terrazzo, vinyl): ±10 % at 3.5 mm, ±5 % at 2.5 cm.
- ``tiles``: 30 cm square tiles, each a little lighter or darker (±4 %), 4 mm grout lines
  of a darker shade of the colour.
- ``wood``: planks 14 cm wide and 1.2 m long along u, rows staggered, each plank its own
  tone (±9 %) and warmth, grain along the plank, dark seams 1.5 mm wide.
- ``rug``: a pile texture, a lattice of light diamonds every 24 cm and, on a region, a dark
  border 10 cm wide with a light line inside it.

Randomness (the noise lattices, each tile's and plank's tone) is a fixed function of the
coordinates: the same world always looks the same.
"""

from __future__ import annotations

from typing import TypeVar, cast

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.sim.world.model import FLOOR_MATERIALS, FloorMaterial

F32 = NDArray[np.float32]
_LATTICE = 256
"""Noise lattices are 256 x 256 cells and repeat with that period."""


class ValueNoise:
    """Smooth random noise in [-1, 1] at any coordinates: a random lattice (period
    :data:`_LATTICE` lattice cells), interpolated by cv2.remap (bicubic, or bilinear where
    speed matters)."""

    def __init__(self, rng: np.random.Generator) -> None:
        lattice = rng.uniform(-1.0, 1.0, size=(_LATTICE, _LATTICE)).astype(np.float32)
        self.lattice = lattice
        # one wrapped row and column more, so bilinear lookups in [0, 256) never wrap
        self._padded = np.pad(lattice, ((0, 1), (0, 1)), mode="wrap")

    def __call__(
        self, u: NDArray[np.floating], v: NDArray[np.floating], scale_u: float, scale_v: float
    ) -> NDArray[np.float32]:
        """Bicubic noise at (u / scale_u, v / scale_v) lattice cells; u and v broadcast
        together (to a 1-D or 2-D shape)."""
        mu = np.asarray(u, dtype=np.float32) * np.float32(1.0 / scale_u)
        mv = np.asarray(v, dtype=np.float32) * np.float32(1.0 / scale_v)
        shape = np.broadcast_shapes(mu.shape, mv.shape)
        maps = []
        for m in (mu, mv):
            # within one period: cv2.remap wraps only a little way past the border
            wrapped = np.broadcast_to(_wrap(m), shape)
            maps.append(np.ascontiguousarray(wrapped).reshape(shape[0], -1))
        out = remap_points(self.lattice, maps[0], maps[1], cv2.INTER_CUBIC, cv2.BORDER_WRAP)
        return out.reshape(shape)

    def linear(
        self, u: NDArray[np.float32], v: NDArray[np.float32], scale: float
    ) -> NDArray[np.float32]:
        """Bilinear noise at (u, v) / scale lattice cells, u and v of one shape (fast)."""
        mu, mv = _wrap(u * np.float32(1.0 / scale)), _wrap(v * np.float32(1.0 / scale))
        out = remap_block(self._padded, mu, mv, cv2.INTER_LINEAR, cv2.BORDER_REPLICATE)
        return np.asarray(out, dtype=np.float32).reshape(-1)[: u.size]


def _wrap(m: NDArray[np.float32]) -> NDArray[np.float32]:
    """m modulo the lattice period (np.mod is ten times slower)."""
    period = np.float32(_LATTICE)
    return np.asarray(m - np.floor(m * np.float32(1.0 / _LATTICE)) * period, dtype=np.float32)


_Texel = TypeVar("_Texel", np.uint8, np.float32)


def remap_block(
    source: NDArray[_Texel],
    map_x: NDArray[np.float32],
    map_y: NDArray[np.float32],
    interpolation: int,
    border: int,
) -> NDArray[_Texel]:
    """cv2.remap at points given as 1-D maps (n,): the result as a block of rows of
    :data:`_BLOCK` points (padded when n is not a multiple), source's dtype and channels."""
    n = map_x.size
    rows = -(-n // _BLOCK)
    if rows * _BLOCK != n:
        mx = np.zeros(rows * _BLOCK, dtype=np.float32)
        my = np.zeros(rows * _BLOCK, dtype=np.float32)
        mx[:n], my[:n] = map_x, map_y
        map_x, map_y = mx, my
    out = cv2.remap(source, map_x.reshape(rows, _BLOCK), map_y.reshape(rows, _BLOCK),
                    interpolation, borderMode=border)  # fmt: skip
    return cast(NDArray[_Texel], np.asarray(out, dtype=source.dtype))


_BLOCK = 256


def remap_points(
    source: NDArray[np.uint8] | NDArray[np.float32],
    map_x: NDArray[np.float32],
    map_y: NDArray[np.float32],
    interpolation: int,
    border: int,
) -> NDArray[np.float32]:
    """cv2.remap at any number of points (maps of any shape; remap itself takes fewer than
    32767 rows): float32, the maps' shape (+ the source's channels)."""
    channels = source.shape[2:] if source.ndim == 3 else ()
    rows = map_x.shape[0] if map_x.ndim == 2 else 1
    if map_x.ndim == 2 and rows < 32000 and map_x.shape[1] < 32000:
        out = cv2.remap(source, map_x, map_y, interpolation, borderMode=border)
        return np.asarray(out, dtype=np.float32).reshape(*map_x.shape, *channels)
    n = map_x.size
    width = 1024
    padded = -(-n // width) * width
    mx = np.zeros(padded, dtype=np.float32)
    my = np.zeros(padded, dtype=np.float32)
    mx[:n], my[:n] = map_x.reshape(-1), map_y.reshape(-1)
    out = cv2.remap(source, mx.reshape(-1, width), my.reshape(-1, width), interpolation,
                    borderMode=border)  # fmt: skip
    flat = np.asarray(out, dtype=np.float32).reshape(padded, *channels)[:n]
    return flat.reshape(*map_x.shape, *channels)


def _cell_random(
    i: NDArray[np.floating], j: NDArray[np.floating], salt: int
) -> NDArray[np.float32]:
    """A repeatable random number in [0, 1) per integer cell (i, j) (whole-valued floats,
    broadcast together), hashed once per distinct cell and looked up."""
    i0, j0 = int(np.min(i)), int(np.min(j))
    ni, nj = int(np.max(i)) - i0 + 1, int(np.max(j)) - j0 + 1
    ti, tj = np.meshgrid(np.arange(i0, i0 + ni), np.arange(j0, j0 + nj), indexing="ij")
    table = _hash01(ti, tj, np.full(ti.shape, salt, dtype=np.int64)).ravel()
    row = (np.asarray(i, dtype=np.float32) - np.float32(i0)).astype(np.int32) * np.int32(nj)
    index = row + (np.asarray(j, dtype=np.float32) - np.float32(j0)).astype(np.int32)
    return np.take(table, index)


def _hash01(*keys: NDArray[np.int64]) -> NDArray[np.float32]:
    """A repeatable pseudo-random number in [0, 1) per integer key tuple."""
    h = np.full(keys[0].shape, 2166136261, dtype=np.uint32)
    for key in keys:
        h ^= key.astype(np.uint32)
        h *= np.uint32(16777619)
        h ^= h >> np.uint32(15)
        h *= np.uint32(2246822519)
        h ^= h >> np.uint32(13)
    return (h >> np.uint32(8)).astype(np.float32) * np.float32(1.0 / (1 << 24))


def _edge_alpha(distance_m: F32, half_width_m: float, texel_m: float) -> F32:
    """1 on a line ``2 × half_width_m`` wide, 0 off it, a one-texel ramp between."""
    scale = np.float32(1.0 / texel_m)
    offset = np.float32((half_width_m + 0.5 * texel_m) / texel_m)
    alpha = offset - distance_m * scale
    return np.asarray(np.clip(alpha, np.float32(0.0), np.float32(1.0)), dtype=np.float32)


def material_pattern(
    material: FloorMaterial,
    colour_bgr: NDArray[np.float32],
    u: NDArray[np.float32],
    v: NDArray[np.float32],
    size_m: tuple[float, float] | None,
    noise: ValueNoise,
    texel_m: float,
) -> NDArray[np.float32]:
    """(h, w, 3) BGR [0..255] of ``material`` at local coordinates u, v [m] (float32,
    broadcast together to (h, w): a (1, w) row of u and an (h, 1) column of v is cheap)."""
    if material == "plain":
        shade = 0.03 * noise(u, v, 0.3, 0.3) + 0.015 * noise(u, v, 0.006, 0.006)
        return _colourise(colour_bgr, shade + np.float32(1.0))
    if material == "texture":
        shade = 0.10 * noise(u, v, 0.0035, 0.0035)
        shade += 0.05 * noise(u + np.float32(7.0), v, 0.025, 0.025)
        shade += 0.03 * noise(u, v + np.float32(3.0), 0.3, 0.3)
        return _colourise(colour_bgr, 1.0 + shade)
    if material == "tiles":
        return _tiles(colour_bgr, u, v, noise, texel_m)
    if material == "wood":
        return _wood(colour_bgr, u, v, noise, texel_m)
    if material == "rug":
        return _rug(colour_bgr, u, v, size_m, noise, texel_m)
    raise ValueError(f"unknown floor material {material!r}, expected one of {FLOOR_MATERIALS}")


def _colourise(
    colour_bgr: NDArray[np.float32],
    shade: NDArray[np.float32],
    warm: NDArray[np.float32] | None = None,
) -> NDArray[np.float32]:
    """(h, w, 3): the colour times a per-texel shade; ``warm`` tilts red up, blue down."""
    if warm is None:
        return shade[..., None] * colour_bgr
    tint = np.stack([1.0 - warm, np.ones_like(warm), 1.0 + warm], axis=-1)
    tint *= colour_bgr
    tint *= shade[..., None]
    return tint


def _tiles(c: F32, u: F32, v: F32, noise: ValueNoise, texel_m: float) -> F32:
    tile_m, grout_m = 0.30, 0.004
    iu, iv = np.floor(u / np.float32(tile_m)), np.floor(v / np.float32(tile_m))
    fu, fv = u / np.float32(tile_m) - iu, v / np.float32(tile_m) - iv
    edge = np.minimum(np.minimum(fu, 1.0 - fu), np.minimum(fv, 1.0 - fv)) * np.float32(tile_m)
    shade = 0.08 * (_cell_random(iu, iv, 1) - np.float32(0.5)) + np.float32(1.0)
    shade += 0.02 * noise(u, v, 0.05, 0.05)
    shade += 0.01 * noise(u, v, 0.004, 0.004)
    alpha = _edge_alpha(edge, 0.5 * grout_m, texel_m)
    tile = _colourise(c, shade * (1.0 - alpha))
    return tile + _colourise(0.6 * c + 25.0, alpha)


def _wood(c: F32, u: F32, v: F32, noise: ValueNoise, texel_m: float) -> F32:
    width_m, length_m, seam_m = 0.14, 1.2, 0.0015
    row = np.floor(v / np.float32(width_m))
    along = u + _cell_random(row, np.zeros_like(row), 7) * np.float32(length_m)
    plank = np.floor(along / np.float32(length_m))
    shade = 0.18 * (_cell_random(row, plank, 1) - np.float32(0.5)) + np.float32(1.0)
    warm = 0.08 * (_cell_random(row, plank, 3) - np.float32(0.5))
    shade += 0.07 * noise(along, v + np.float32(13.0) * row, 0.35, 0.0025)
    shade += 0.035 * noise(along, v, 0.06, 0.0012)
    fv = v / np.float32(width_m) - row
    fu = along / np.float32(length_m) - plank
    seam = np.minimum(
        np.minimum(fv, 1.0 - fv) * np.float32(width_m),
        np.minimum(fu, 1.0 - fu) * np.float32(length_m),
    )
    shade *= 1.0 - 0.45 * _edge_alpha(seam, 0.5 * seam_m, texel_m)
    return _colourise(c, shade, warm)


def _rug(
    c: F32,
    u: F32,
    v: F32,
    size_m: tuple[float, float] | None,
    noise: ValueNoise,
    texel_m: float,
) -> F32:
    pile = 0.06 * noise(u, v, 0.003, 0.003) + np.float32(1.0)
    pile += 0.03 * noise(u, v, 0.02, 0.02)
    cream = np.array([200.0, 215.0, 230.0], dtype=np.float32)
    motif = 0.45 * c + 0.55 * cream
    period = np.float32(0.24)
    pu = u - period * np.round(u / period)
    pv = v - period * np.round(v / period)
    light = _edge_alpha(np.abs(pu) + np.abs(pv), 0.06, texel_m)  # the lattice of diamonds
    dark = np.zeros_like(light)
    if size_m is not None:
        inset = np.minimum(np.float32(0.5 * size_m[0]) - np.abs(u),
                           np.float32(0.5 * size_m[1]) - np.abs(v))  # fmt: skip
        border = _edge_alpha(inset, 0.10, texel_m)  # within 10 cm of the edge
        line = _edge_alpha(np.abs(inset - np.float32(0.12)), 0.01, texel_m)
        light = light * (1.0 - border) * (1.0 - line) + line
        dark = border * (1.0 - line)
    field = (1.0 - light) * (1.0 - 0.45 * dark)
    return (_colourise(c, field) + _colourise(motif, light)) * pile[..., None]
