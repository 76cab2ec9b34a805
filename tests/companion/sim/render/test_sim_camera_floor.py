"""The synthetic camera's floor: materials are stationary functions of the floor point,
the contact shadows sit where the furniture stands."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from numpy.typing import NDArray
from sim_worlds import room

from floorbot.sim.render.floor import FloorTexture, bake_floor, floor_occlusion
from floorbot.sim.world.model import Box, Floor, FloorMaterial, FloorRegion, World
from floorbot.sim.world.raster import rasterize_world


def baked(world: World) -> FloorTexture:
    return bake_floor(world, rasterize_world(world, 0.01))


def patch(
    texture: FloorTexture, x_m: float, y_m: float, size_m: float = 0.5
) -> NDArray[np.float64]:
    """Level-0 grey values of a square of floor centred on (x, y) [m]."""
    level = texture.level(0).astype(float)
    col = round((x_m - texture.origin_x_m) / texture.texel_m)
    row = round((y_m - texture.origin_y_m) / texture.texel_m)
    half = round(0.5 * size_m / texture.texel_m)
    square = level[row - half : row + half, col - half : col + half, :3]
    return np.asarray(square.mean(axis=2), dtype=np.float64)


def gradients(grey: NDArray[np.float64]) -> tuple[float, float]:
    """Mean |d/dx| and |d/dy| (columns are x, rows y)."""
    return float(np.abs(np.diff(grey, axis=1)).mean()), float(np.abs(np.diff(grey, axis=0)).mean())


@pytest.mark.parametrize("material", ["plain", "texture", "tiles", "rug"])
def test_isotropic_materials_look_the_same_everywhere(material: FloorMaterial) -> None:
    world = replace(room(12.0, 3.0), floor=Floor(material=material, colour=(160, 150, 140)))
    texture = baked(world)
    near, far = patch(texture, 1.3, 1.3), patch(texture, 10.7, 1.3)
    for grey in (near, far):
        gx, gy = gradients(grey)
        assert 0.7 < gx / gy < 1.4, material  # no streaks in either direction
    # the same fine texture (mean gradient) and the same colour
    assert sum(gradients(far)) == pytest.approx(sum(gradients(near)), rel=0.3), material
    assert far.mean() == pytest.approx(near.mean(), rel=0.05), material


def test_wood_grain_runs_along_the_planks_everywhere() -> None:
    world = replace(room(12.0, 3.0), floor=Floor(material="wood", colour=(176, 132, 88)))
    texture = baked(world)
    for x in (1.3, 10.7):
        gx, gy = gradients(patch(texture, x, 1.3))
        assert gy > 2.0 * gx  # planks and grain along x


def test_a_region_is_drawn_over_its_rectangle_in_its_material() -> None:
    rug = FloorRegion("rug", (2.0, 1.5), (1.0, 0.6), 0.0, "rug", (150, 45, 50))
    world = replace(room(4.0, 3.0), floor=Floor("plain", (200, 200, 200), (rug,)))
    level = baked(world).level(0)
    texture = baked(world)

    def colour_at(x: float, y: float) -> NDArray[np.float64]:
        col = int((x - texture.origin_x_m) / texture.texel_m)
        row = int((y - texture.origin_y_m) / texture.texel_m)
        return level[row, col, :3].astype(float)

    inside, outside = colour_at(2.12, 1.5), colour_at(2.0, 1.85)  # off the diamond motifs
    assert inside[2] > 1.5 * inside[1]  # red (BGR)
    assert np.abs(outside - 200).max() < 20
    assert colour_at(2.0, 1.75)[2] > 1.5 * colour_at(2.0, 1.75)[1]  # the border, 5 cm in


def test_contact_shadows_hug_bases_and_fill_the_space_under_raised_things() -> None:
    sofa = Box("sofa", (1.0, 1.5), (0.8, 1.6), 0.0, 0.08, 0.7, (70, 90, 120))
    top = Box("top", (3.0, 1.5), (0.8, 0.8), 0.0, 0.70, 0.03, (120, 80, 40))
    world = room(4.0, 3.0, furniture=(sofa, top))
    raster = rasterize_world(world, 0.01)
    occlusion = floor_occlusion(raster)

    def at(x: float, y: float) -> float:
        row, col = raster.world_to_cell(x, y)
        return float(occlusion[int(row), int(col)])

    assert at(1.0, 1.5) > 0.9  # under the middle of a sofa on 8 cm feet
    assert 0.1 < at(3.0, 1.5) < 0.45  # under a table top at 0.70 m
    assert at(2.0, 0.005) > 0.4  # at a wall's foot
    assert at(2.0, 0.005) > at(2.0, 0.05) > at(2.0, 0.1)
    assert at(2.0, 0.3) < 0.01  # open floor
    assert at(1.0, 1.5) > at(1.45, 1.5) > at(1.6, 1.5)  # fading out past the sofa's edge
