"""Rasterization: exact cells for hand-placed shapes, ids, heights, doors, the outside ring."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sim_worlds import room

from floorbot.geometry import Pose2D
from floorbot.sim.world.model import Box, Cylinder, Door, Floor, FloorRegion, Wall, World
from floorbot.sim.world.raster import FREE_ID, OUTSIDE_ID, WorldRaster, rasterize_world


def single(*items: Box | Cylinder, walls: tuple[Wall, ...] = ()) -> WorldRaster:
    world = World(name="t", start=Pose2D(0.0, 0.0, 0.0), walls=walls, furniture=items)
    return rasterize_world(world, resolution_m=0.01, margin_m=0.1)


def cells_of(raster: WorldRaster, object_id: int) -> set[tuple[int, int]]:
    return {(int(r), int(c)) for r, c in np.argwhere(raster.grid == object_id)}


def cell_range(
    raster: WorldRaster, x0: float, x1: float, y0: float, y1: float
) -> set[tuple[int, int]]:
    """Cells exactly covering [x0, x1) x [y0, y1) (edges on cell edges)."""
    r0, c0 = raster.world_to_cell(x0 + 1e-6, y0 + 1e-6)
    r1, c1 = raster.world_to_cell(x1 - 1e-6, y1 - 1e-6)
    return {(r, c) for r in range(int(r0), int(r1) + 1) for c in range(int(c0), int(c1) + 1)}


def test_grid_geometry_and_origin_alignment() -> None:
    raster = single(Box("b", (0.5, 0.5), (0.2, 0.2), height_m=1.0))
    # bounds 0.4..0.6 (and the start at 0), minus margin and ring, down to a 0.1 multiple
    assert (raster.origin_x_m, raster.origin_y_m) == (-0.2, -0.2)
    assert raster.resolution_m == 0.01
    row, col = raster.world_to_cell(0.005, -0.195)
    assert (int(row), int(col)) == (0, 20)
    x, y = raster.cell_centre(0, 20)
    assert (float(x), float(y)) == (pytest.approx(0.005), pytest.approx(-0.195))
    assert not raster.grid.flags.writeable


def test_axis_aligned_box_is_exact() -> None:
    raster = single(Box("b", (0.55, 0.45), (0.3, 0.2), height_m=0.5))
    assert raster.objects[2].name == "b"
    assert cells_of(raster, 2) == cell_range(raster, 0.4, 0.7, 0.35, 0.55)
    assert len(cells_of(raster, 2)) == 30 * 20


def test_wall_segment_has_flush_ends_and_its_thickness() -> None:
    raster = single(walls=(Wall("w", ((0.0, 0.0), (1.0, 0.0)), thickness_m=0.1),))
    assert cells_of(raster, 2) == cell_range(raster, 0.0, 1.0, -0.05, 0.05)


def test_closed_wall_corners_are_square() -> None:
    raster = rasterize_world(room(1.0, 1.0), resolution_m=0.01)
    wall = cells_of(raster, 2)
    assert wall == cell_range(raster, -0.1, 1.1, -0.1, 1.1) - cell_range(raster, 0, 1, 0, 1)


def test_rotated_box_covers_its_inside_and_nothing_far_outside() -> None:
    box = Box("b", (0.5, 0.5), (0.4, 0.1), yaw_deg=30.0, height_m=0.5)
    raster = single(box)
    marked = cells_of(raster, 2)
    rows, cols = np.indices(raster.shape)
    x, y = raster.cell_centre(rows, cols)
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    u = c * (x - 0.5) + s * (y - 0.5)
    v = -s * (x - 0.5) + c * (y - 0.5)
    inside = (np.abs(u) <= 0.2) & (np.abs(v) <= 0.05)
    near = (np.abs(u) <= 0.2 + 0.0071) & (np.abs(v) <= 0.05 + 0.0071)  # a half cell diagonal
    assert {(int(r), int(q)) for r, q in np.argwhere(inside)} <= marked
    assert marked <= {(int(r), int(q)) for r, q in np.argwhere(near)}


def test_thin_chair_leg_covers_every_cell_it_touches() -> None:
    leg = Cylinder("leg", (0.505, 0.505), 0.015, height_m=0.4)
    raster = single(leg)
    marked = cells_of(raster, 2)
    rows, cols = np.indices(raster.shape)
    x, y = raster.cell_centre(rows, cols)
    # distance from the leg's centre to the nearest point of each cell
    dx = np.maximum(np.abs(x - 0.505) - 0.005, 0.0)
    dy = np.maximum(np.abs(y - 0.505) - 0.005, 0.0)
    touching = np.hypot(dx, dy) < 0.015 - 1e-4
    within = np.hypot(dx, dy) <= 0.015 * 1.01
    assert {(int(r), int(c)) for r, c in np.argwhere(touching)} <= marked
    assert marked <= {(int(r), int(c)) for r, c in np.argwhere(within)}
    # a 3 cm leg centred on a cell: the 3 x 3 core plus the cell beyond each side, which the
    # circle just reaches (the drawn polygon circumscribes the circle)
    assert len(marked) == 13


def test_blocking_depends_on_the_robot_height() -> None:
    top = Box("table.top", (0.5, 0.5), (0.4, 0.4), z_min_m=0.70, height_m=0.03, group="table")
    leg = Cylinder("table.leg[0]", (0.35, 0.35), 0.02, height_m=0.70, group="table")
    sofa = Box("sofa", (1.5, 0.5), (0.4, 0.4), z_min_m=0.1, height_m=0.6)
    raster = single(top, leg, sofa)
    top_id, leg_id, sofa_id = 2, 3, 4
    assert [o.kind for o in raster.objects] == ["floor", "outside", "box", "cylinder", "box"]
    assert raster.objects[top_id].z_max_m == pytest.approx(0.73)
    # where the leg is under the top, the cell keeps the leg (the lowest object)
    assert raster.object_at(0.35, 0.35) == leg_id
    assert raster.object_at(0.5, 0.5) == top_id
    low = raster.blocking_mask(0.12)
    assert not low[raster.world_to_cell(0.5, 0.5)]
    assert low[raster.world_to_cell(0.35, 0.35)]
    assert low[raster.world_to_cell(1.5, 0.5)]
    assert not raster.blocking_mask(0.1)[raster.world_to_cell(1.5, 0.5)]  # sofa at 0.1 m
    assert raster.blocking_mask(0.8)[raster.world_to_cell(0.5, 0.5)]
    assert raster.blocking_ids(0.12).tolist() == [False, True, False, True, True]
    assert sofa_id == 4


def test_outside_ring_blocks_and_off_grid_is_outside() -> None:
    raster = rasterize_world(room(1.0, 1.0), resolution_m=0.01)
    grid = raster.grid
    for edge in (grid[0, :], grid[-1, :], grid[:, 0], grid[:, -1]):
        assert (edge == OUTSIDE_ID).all()
    assert raster.blocking_mask(0.12)[0, 0]
    assert raster.object_at(-50.0, 0.5) == OUTSIDE_ID
    assert raster.object_at(0.5, 0.5) == FREE_ID
    x0, x1, y0, y1 = raster.extent_m
    assert x0 < -0.1 and x1 > 1.1 and y0 < -0.1 and y1 > 1.1


def test_open_door_removes_the_wall_and_a_closed_one_blocks() -> None:
    # room() walls are centred 0.05 m outside the inner faces, so the doors sit on y = -0.05
    # and x = -0.05
    world = room(
        3.0,
        3.0,
        doors=(
            Door("gap", (1.0, -0.05), (1.8, -0.05), depth_m=0.12, panel_thickness_m=0.1),
            Door("shut", (-0.05, 1.0), (-0.05, 1.8), 0.12, 0.1, state="closed"),
        ),
    )
    raster = rasterize_world(world, resolution_m=0.01)
    wall_id = 2
    assert raster.object_at(1.4, -0.05) == FREE_ID
    assert raster.object_at(1.005, -0.05) == FREE_ID
    assert raster.object_at(0.995, -0.05) == wall_id
    assert raster.object_at(1.805, -0.05) == wall_id
    door_id = next(i for i, o in enumerate(raster.objects) if o.kind == "door")
    assert raster.objects[door_id].name == "shut"
    assert raster.object_at(-0.05, 1.4) == door_id
    assert raster.blocking_mask(0.12)[raster.world_to_cell(-0.05, 1.4)]


def test_floor_regions_are_rasterized_in_order() -> None:
    floor = Floor(
        material="wood",
        regions=(
            FloorRegion("tiles", (0.5, 0.5), (1.0, 1.0), 0.0, "tiles", (1, 1, 1)),
            FloorRegion("rug", (0.25, 0.25), (0.2, 0.2), 0.0, "rug", (2, 2, 2)),
        ),
    )
    world = World(name="f", start=Pose2D(0.5, 0.5, 0.0), walls=room(1.0, 1.0).walls, floor=floor)
    raster = rasterize_world(world, resolution_m=0.01)
    region = raster.floor_region
    assert region[raster.world_to_cell(0.8, 0.8)] == 1
    assert region[raster.world_to_cell(0.25, 0.25)] == 2
    assert region[raster.world_to_cell(1.2, 1.2)] == 0
    assert int(np.count_nonzero(region == 2)) == 400


def test_the_world_is_not_changed() -> None:
    world = World.named("table_legs")
    before = repr(world)
    rasterize_world(world)
    assert repr(world) == before


def test_bad_arguments() -> None:
    with pytest.raises(ValueError):
        rasterize_world(room(), resolution_m=0.0)
