"""Ray casting on a hand-drawn raster: exact ranges, ids, clipping, the height filter."""

from __future__ import annotations

import math

import numpy as np
import pytest

from floorbot.sim.world.model import World
from floorbot.sim.world.raster import OUTSIDE_ID, ObjectInfo, WorldRaster, rasterize_world
from floorbot.sim.world.raycast import cast_rays, scan_angles

WALL, TOP, LEG, LOW_BOX = 2, 3, 4, 5


def drawn_raster() -> WorldRaster:
    """3 m x 2 m at 0.01 m, origin (0, 0), ring around it; see the comments per object."""
    grid = np.zeros((200, 300), dtype=np.uint16)
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = OUTSIDE_ID
    grid[:, 150:160] = WALL  # x 1.50 .. 1.60, every y
    grid[120:140, 100:120] = TOP  # x 1.0 .. 1.2, y 1.2 .. 1.4, a table top at 0.70 .. 0.73
    grid[120:123, 100:103] = LEG  # x 1.0 .. 1.03, y 1.2 .. 1.23, under the top
    grid[20:40, 100:110] = LOW_BOX  # x 1.0 .. 1.1, y 0.2 .. 0.4, 0 .. 0.3 m high
    grid.setflags(write=False)
    objects = (
        ObjectInfo("floor", "floor", 0.0, 0.0, (0, 0, 0)),
        ObjectInfo("outside", "outside", 0.0, math.inf, (0, 0, 0)),
        ObjectInfo("wall", "wall", 0.0, 2.5, (0, 0, 0)),
        ObjectInfo("box", "top", 0.70, 0.73, (0, 0, 0)),
        ObjectInfo("cylinder", "leg", 0.0, 0.70, (0, 0, 0)),
        ObjectInfo("box", "low", 0.0, 0.3, (0, 0, 0)),
    )
    return WorldRaster(grid, objects, 0.0, 0.0, 0.01, np.zeros(grid.shape, dtype=np.uint8))


def one(
    origin: tuple[float, float],
    angle: float,
    max_range: float = 5.0,
    height_m: float | None = None,
    elevation_rad: float = 0.0,
) -> tuple[float, int, bool]:
    hits = cast_rays(
        drawn_raster(), origin, [angle], max_range, height_m=height_m, elevation_rad=elevation_rad
    )
    return float(hits.range_m[0]), int(hits.object_id[0]), bool(hits.hit[0])


def test_ray_along_x_to_a_wall_at_one_metre() -> None:
    assert one((0.5, 1.0), 0.0) == (pytest.approx(1.0, abs=1e-12), WALL, True)


def test_ray_backwards_meets_the_ring() -> None:
    # the ring's cell covers x 0 .. 0.01: the ray enters it at x = 0.01
    assert one((0.5, 1.0), math.pi) == (pytest.approx(0.49, abs=1e-12), OUTSIDE_ID, True)


def test_diagonal_ray_is_exact_at_the_face() -> None:
    assert one((1.0, 0.5), math.pi / 4) == (
        pytest.approx(0.5 * math.sqrt(2), abs=1e-12),
        WALL,
        True,
    )


def test_max_range_clips() -> None:
    assert one((0.5, 1.0), 0.0, max_range=0.6) == (0.6, 0, False)
    assert one((0.5, 1.0), 0.0, max_range=1.0) == (pytest.approx(1.0), WALL, True)


def test_origin_inside_an_object() -> None:
    assert one((1.55, 1.0), 0.0) == (0.0, WALL, True)


def test_many_rays_with_their_own_origins() -> None:
    origins = np.array([[0.5, 1.0], [0.5, 1.0], [1.2, 1.0], [0.2, 0.3]])
    angles = np.array([0.0, math.pi / 2, 0.0, 0.0])
    hits = cast_rays(drawn_raster(), origins, angles, 5.0)
    # up from (0.5, 1.0): the ring row covers y 1.99 .. 2.0
    assert hits.range_m.tolist() == pytest.approx([1.0, 0.99, 0.3, 0.8])
    assert hits.object_id.tolist() == [WALL, OUTSIDE_ID, WALL, LOW_BOX]


def test_height_filter_passes_under_a_table_top() -> None:
    assert one((0.5, 1.3), 0.0) == (pytest.approx(0.5), TOP, True)
    assert one((0.5, 1.3), 0.0, height_m=0.1) == (pytest.approx(1.0), WALL, True)
    assert one((0.5, 1.3), 0.0, height_m=0.72) == (pytest.approx(0.5), TOP, True)


def test_height_filter_and_legs() -> None:
    assert one((0.5, 1.21), 0.0, height_m=0.1) == (pytest.approx(0.5), LEG, True)
    # at 0.72 m the leg is not seen; its cells hide the top above it, so the top is met
    # only where the leg ends (the one-object-per-cell limit, at most a leg wide)
    assert one((0.5, 1.21), 0.0, height_m=0.72) == (pytest.approx(0.53), TOP, True)


def test_elevation_over_a_low_box_and_down_to_the_floor() -> None:
    assert one((0.5, 0.3), 0.0, height_m=0.1) == (pytest.approx(0.5), LOW_BOX, True)
    # rising 0.75 m per metre: 0.475 m high over the box, 0.85 m at the wall
    assert one((0.5, 0.3), 0.0, height_m=0.1, elevation_rad=math.atan(0.75)) == (
        pytest.approx(1.0),
        WALL,
        True,
    )
    # falling 0.4 m per metre from 0.1 m: the floor at 0.25 m
    assert one((0.5, 0.3), 0.0, height_m=0.1, elevation_rad=-math.atan(0.4)) == (
        pytest.approx(0.25),
        0,
        True,
    )


def test_inputs_are_not_changed_and_empty_is_fine() -> None:
    origins = np.array([[0.5, 1.0]])
    angles = np.array([0.0])
    cast_rays(drawn_raster(), origins, angles, 5.0)
    assert origins.tolist() == [[0.5, 1.0]] and angles.tolist() == [0.0]
    empty = cast_rays(drawn_raster(), (0.5, 1.0), [], 5.0)
    assert empty.range_m.shape == (0,)


def test_scan_angles() -> None:
    assert scan_angles(4).tolist() == pytest.approx([0.0, math.pi / 2, math.pi, 1.5 * math.pi])


def test_rasterized_room_ranges_are_exact() -> None:
    raster = rasterize_world(World.named("empty_room"))
    hits = cast_rays(raster, (2.0, 1.5), scan_angles(4), 10.0)
    assert hits.range_m.tolist() == pytest.approx([2.0, 1.5, 2.0, 1.5], abs=1e-9)
    assert set(hits.object_id.tolist()) == {2}
