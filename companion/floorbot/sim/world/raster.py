"""Rasterize a World into a grid of object ids.

``grid[row, col]`` holds the id of the object over cell (row, col); row increases with y
(row 0 = lowest y), col with x. Cell (row, col) covers world x in
``[origin_x_m + col * resolution_m, origin_x_m + (col + 1) * resolution_m)`` and likewise y.
Id 0 is free floor, id 1 (:data:`OUTSIDE_ID`) the one-cell ring around the grid, so
anything leaving the map meets a wall; every wall, door panel, furniture part and
floor-plan layer has its own id, described by ``objects[id]``.

A cell is marked when a shape covers any part of it (beyond 1/100 of a cell), so thin
things (a 1.5 cm chair leg) never vanish and obstacles are at most one cell too big.
Where shapes overlap, a cell keeps the one that starts lowest (smallest ``z_min_m``), the
one that matters for collisions; walls, door panels and the floor plan win over furniture.
Open doors remove walls (and floor-plan walls) within their opening.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from floorbot.mapping.map_file import OccupancyPlan
from floorbot.sim.world.model import Box, Colour, Cylinder, Door, Point, World

FREE_ID = 0
OUTSIDE_ID = 1
SHIFT = 8
"""Fractional bits of the fixed-point vertices handed to OpenCV."""
_SCALE = float(1 << SHIFT)
_SHRINK_PX = 0.01
"""Shapes are shrunk by this much [cells] so one that ends on a cell edge leaves the next
cell free (OpenCV fills every cell a vertex rounds into)."""
CIRCLE_SIDES = 24
MAX_ID = int(np.iinfo(np.uint16).max)
ALIGN_M = 0.1
"""The grid origin is a multiple of this [m] whenever the resolution divides it."""

ObjectKind = Literal["floor", "outside", "plan", "unknown", "wall", "door", "box", "cylinder"]


@dataclass(frozen=True)
class ObjectInfo:
    """What one raster id stands for: its kind, name, vertical extent [m] and colour."""

    kind: ObjectKind
    name: str
    z_min_m: float
    z_max_m: float
    colour: Colour
    group: str = ""


@dataclass(frozen=True, eq=False)
class WorldRaster:
    """A World as a grid of object ids (see the module doc for the cell convention).

    Attributes:
        grid: ``grid[row, col]`` object id (uint16), read-only.
        objects: ``objects[id]`` describes id; 0 the floor, 1 the outside ring.
        origin_x_m, origin_y_m: world position of the lower-left corner of cell [0, 0] [m].
        resolution_m: cell size [m].
        floor_region: ``floor_region[row, col]``: 0 the base floor, k the world's floor
            region k - 1 (the last one drawn wins), read-only.
    """

    grid: NDArray[np.uint16]
    objects: tuple[ObjectInfo, ...]
    origin_x_m: float
    origin_y_m: float
    resolution_m: float
    floor_region: NDArray[np.uint8]

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols)."""
        rows, cols = self.grid.shape
        return rows, cols

    @property
    def extent_m(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the whole grid [m]."""
        rows, cols = self.shape
        return (
            self.origin_x_m,
            self.origin_x_m + cols * self.resolution_m,
            self.origin_y_m,
            self.origin_y_m + rows * self.resolution_m,
        )

    def world_to_cell(self, x_m: ArrayLike, y_m: ArrayLike) -> tuple[NDArray[np.int64], ...]:
        """(row, col) of the cells holding world points [m]; may lie outside the grid."""
        col = np.floor((np.asarray(x_m, dtype=np.float64) - self.origin_x_m) / self.resolution_m)
        row = np.floor((np.asarray(y_m, dtype=np.float64) - self.origin_y_m) / self.resolution_m)
        return row.astype(np.int64), col.astype(np.int64)

    def cell_centre(self, row: ArrayLike, col: ArrayLike) -> tuple[NDArray[np.float64], ...]:
        """World (x, y) [m] of cell centres."""
        x = self.origin_x_m + (np.asarray(col, dtype=np.float64) + 0.5) * self.resolution_m
        y = self.origin_y_m + (np.asarray(row, dtype=np.float64) + 0.5) * self.resolution_m
        return x, y

    def object_at(self, x_m: float, y_m: float) -> int:
        """Id of the object at a world point [m]; :data:`OUTSIDE_ID` off the grid."""
        row, col = self.world_to_cell(x_m, y_m)
        r, c = int(row), int(col)
        rows, cols = self.shape
        if not (0 <= r < rows and 0 <= c < cols):
            return OUTSIDE_ID
        return int(self.grid[r, c])

    def z_min_table(self) -> NDArray[np.float64]:
        """``z_min_m`` of every id [m], indexable by the grid."""
        return np.array([info.z_min_m for info in self.objects], dtype=np.float64)

    def z_max_table(self) -> NDArray[np.float64]:
        """``z_max_m`` of every id [m] (the outside ring is infinitely tall)."""
        return np.array([info.z_max_m for info in self.objects], dtype=np.float64)

    def blocking_ids(self, robot_height_m: float) -> NDArray[np.bool_]:
        """Per id: would a robot ``robot_height_m`` tall hit it (``z_min_m`` below its top)?"""
        table = self.z_min_table() < robot_height_m
        table[FREE_ID] = False
        table[OUTSIDE_ID] = True
        return table

    def blocking_mask(self, robot_height_m: float) -> NDArray[np.bool_]:
        """``mask[row, col]``: the cell holds something a robot of that height [m] hits.

        A table top at 0.70 m does not block a 0.12 m robot; its legs do. The outside ring
        always blocks.
        """
        return self.blocking_ids(robot_height_m)[self.grid]


class _Canvas:
    """World-to-pixel conversion and filled shapes on uint layers, OpenCV underneath."""

    def __init__(self, origin_x_m: float, origin_y_m: float, resolution_m: float) -> None:
        self.origin_x_m = origin_x_m
        self.origin_y_m = origin_y_m
        self.resolution_m = resolution_m
        self.shrink_m = _SHRINK_PX * resolution_m

    def pixels(self, points: list[Point]) -> NDArray[np.int32]:
        """Fixed-point pixel coordinates (OpenCV: pixel (col, row) centred on integers)."""
        xy = np.asarray(points, dtype=np.float64)
        u = (xy[:, 0] - self.origin_x_m) / self.resolution_m - 0.5
        v = (xy[:, 1] - self.origin_y_m) / self.resolution_m - 0.5
        return np.round(np.stack([u, v], axis=1) * _SCALE).astype(np.int32)

    def fill(self, layer: NDArray[np.integer[Any]], points: list[Point], value: int) -> None:
        """Fill a convex polygon of world points [m]."""
        cv2.fillConvexPoly(layer, self.pixels(points), value, cv2.LINE_8, SHIFT)

    def rectangle(self, centre: Point, size: Point, yaw_rad: float) -> list[Point]:
        """Corners of a rectangle [m], shrunk by a hair so edges on cell edges stay put."""
        hx = max(0.5 * size[0] - self.shrink_m, 0.0)
        hy = max(0.5 * size[1] - self.shrink_m, 0.0)
        c, s = math.cos(yaw_rad), math.sin(yaw_rad)
        return [
            (centre[0] + c * u - s * v, centre[1] + s * u + c * v)
            for u, v in ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))
        ]

    def band(
        self, a: Point, b: Point, width_m: float, extend_a: float, extend_b: float
    ) -> list[Point]:
        """A rectangle ``width_m`` wide along segment a-b, lengthened at each end [m]."""
        length = math.dist(a, b)
        ux, uy = (b[0] - a[0]) / length, (b[1] - a[1]) / length
        start, end = -extend_a, length + extend_b
        centre_along = 0.5 * (start + end)
        centre = (a[0] + ux * centre_along, a[1] + uy * centre_along)
        return self.rectangle(centre, (end - start, width_m), math.atan2(uy, ux))

    def disc(self, centre: Point, radius_m: float) -> list[Point]:
        """A polygon just containing the circle (vertices at r / cos(pi / n))."""
        vertex_r = max(radius_m / math.cos(math.pi / CIRCLE_SIDES) - self.shrink_m, 0.0)
        return [
            (
                centre[0] + vertex_r * math.cos(k * math.tau / CIRCLE_SIDES),
                centre[1] + vertex_r * math.sin(k * math.tau / CIRCLE_SIDES),
            )
            for k in range(CIRCLE_SIDES)
        ]


def world_bounds(world: World) -> tuple[float, float, float, float]:
    """(x_min, x_max, y_min, y_max) [m] of everything in the world and its start pose."""
    xs: list[float] = [world.start.x_m]
    ys: list[float] = [world.start.y_m]

    def add(points: list[Point] | tuple[Point, ...], pad: float = 0.0) -> None:
        for x, y in points:
            xs.extend((x - pad, x + pad))
            ys.extend((y - pad, y + pad))

    for wall in world.walls:
        add(wall.points, 0.5 * wall.thickness_m)
    for door in world.doors:
        add([door.start, door.end], 0.5 * door.depth_m)
    for item in world.furniture:
        if isinstance(item, Box):
            add(item.corners())
        else:
            add([item.centre], item.radius_m)
    for region in world.floor.regions:
        add(region.corners())
    if world.floor_plan is not None:
        add(world.floor_plan.plan.corners())
    return min(xs), max(xs), min(ys), max(ys)


def rasterize_world(world: World, resolution_m: float = 0.01, margin_m: float = 0.1) -> WorldRaster:
    """Draw ``world`` into a :class:`WorldRaster` of ``resolution_m`` cells [m].

    The grid spans the world's bounds plus ``margin_m`` [m] on each side plus the outside
    ring; its origin is a multiple of :data:`ALIGN_M` (or of the resolution), so geometry
    placed on round coordinates lands on cell edges.
    """
    if resolution_m <= 0.0 or margin_m < 0.0:
        raise ValueError("resolution_m must be > 0 and margin_m >= 0")
    canvas, shape = _grid_geometry(world, resolution_m, margin_m)
    objects: list[ObjectInfo] = [
        ObjectInfo("floor", "floor", 0.0, 0.0, world.floor.colour),
        ObjectInfo("outside", "outside", 0.0, math.inf, (0, 0, 0)),
    ]
    structure = _draw_structure(world, canvas, shape, objects)
    furniture = _draw_furniture(world, canvas, shape, objects)
    # walls, door panels and the plan start at the floor: they win over any furniture
    grid = np.where(structure != 0, structure, furniture).astype(np.uint16)
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = OUTSIDE_ID
    grid.setflags(write=False)

    floor_region = np.zeros(shape, dtype=np.uint8)
    for index, region in enumerate(world.floor.regions[:255]):
        polygon = canvas.rectangle(region.centre, region.size, math.radians(region.yaw_deg))
        canvas.fill(floor_region, polygon, index + 1)
    floor_region.setflags(write=False)
    return WorldRaster(
        grid, tuple(objects), canvas.origin_x_m, canvas.origin_y_m, resolution_m, floor_region
    )


def _grid_geometry(
    world: World, resolution_m: float, margin_m: float
) -> tuple[_Canvas, tuple[int, int]]:
    x_min, x_max, y_min, y_max = world_bounds(world)
    # origin on a multiple of ALIGN_M when the cells tile it, so coarser grids built on this
    # one (coverage at 0.02 m) also have cell edges on round world coordinates
    cells_per_align = ALIGN_M / resolution_m
    align = ALIGN_M if abs(cells_per_align - round(cells_per_align)) < 1e-6 else resolution_m
    origin_x = round(math.floor((x_min - margin_m - resolution_m) / align + 1e-9) * align, 9)
    origin_y = round(math.floor((y_min - margin_m - resolution_m) / align + 1e-9) * align, 9)
    cols = math.ceil((x_max + margin_m - origin_x) / resolution_m - 1e-9) + 1
    rows = math.ceil((y_max + margin_m - origin_y) / resolution_m - 1e-9) + 1
    return _Canvas(origin_x, origin_y, resolution_m), (rows, cols)


def _draw_structure(
    world: World, canvas: _Canvas, shape: tuple[int, int], objects: list[ObjectInfo]
) -> NDArray[np.uint16]:
    """Floor plan, then walls, then door openings and panels; appends their ObjectInfos."""
    structure = np.zeros(shape, dtype=np.uint16)
    if world.floor_plan is not None:
        layer = world.floor_plan
        occupied = len(objects)
        objects.append(ObjectInfo("plan", "floor plan", 0.0, layer.height_m, layer.colour))
        objects.append(
            ObjectInfo("unknown", "floor plan unknown", 0.0, layer.height_m, layer.colour)
        )
        _draw_plan(structure, canvas, layer.plan, occupied, occupied + 1)
    for wall in world.walls:
        wall_id = _new_id(objects, ObjectInfo("wall", wall.name, 0.0, wall.height_m, wall.colour))
        segments = wall.segments()
        half = 0.5 * wall.thickness_m
        for index, (a, b) in enumerate(segments):
            if a == b:
                continue
            # joints are squared off by extending both pieces; free ends are flush
            extend_a = half if wall.closed or index > 0 else 0.0
            extend_b = half if wall.closed or index < len(segments) - 1 else 0.0
            canvas.fill(structure, canvas.band(a, b, wall.thickness_m, extend_a, extend_b), wall_id)
    for door in world.doors:
        _draw_door(structure, canvas, door, objects)
    return structure


def _draw_furniture(
    world: World, canvas: _Canvas, shape: tuple[int, int], objects: list[ObjectInfo]
) -> NDArray[np.uint16]:
    """Boxes and cylinders, highest underside first so the lowest one keeps a shared cell."""
    furniture = np.zeros(shape, dtype=np.uint16)
    ids = []
    for item in world.furniture:
        kind: ObjectKind = "box" if isinstance(item, Box) else "cylinder"
        info = ObjectInfo(kind, item.name, item.z_min_m, item.z_max_m, item.colour, item.group)
        ids.append(_new_id(objects, info))
    order = sorted(range(len(world.furniture)), key=lambda k: -world.furniture[k].z_min_m)
    for index in order:
        item = world.furniture[index]
        if isinstance(item, Box):
            polygon = canvas.rectangle(item.centre, item.size, math.radians(item.yaw_deg))
        else:
            assert isinstance(item, Cylinder)
            polygon = canvas.disc(item.centre, item.radius_m)
        canvas.fill(furniture, polygon, ids[index])
    return furniture


def _new_id(objects: list[ObjectInfo], info: ObjectInfo) -> int:
    if len(objects) > MAX_ID:
        raise ValueError(f"too many objects for a uint16 raster (more than {MAX_ID})")
    objects.append(info)
    return len(objects) - 1


def _draw_door(
    structure: NDArray[np.uint16], canvas: _Canvas, door: Door, objects: list[ObjectInfo]
) -> None:
    opening = np.zeros(structure.shape, dtype=np.uint8)
    canvas.fill(opening, canvas.band(door.start, door.end, door.depth_m, 0.0, 0.0), 1)
    structure[opening != 0] = FREE_ID
    if door.state == "closed":
        door_id = _new_id(objects, ObjectInfo("door", door.name, 0.0, door.height_m, door.colour))
        panel = canvas.band(door.start, door.end, door.panel_thickness_m, 0.0, 0.0)
        canvas.fill(structure, panel, door_id)


def _draw_plan(
    structure: NDArray[np.uint16],
    canvas: _Canvas,
    plan: OccupancyPlan,
    occupied_id: int,
    unknown_id: int,
) -> None:
    """Sample the plan at every raster cell centre (nearest plan cell)."""
    rows, cols = structure.shape
    res = canvas.resolution_m
    xs = canvas.origin_x_m + (np.arange(cols) + 0.5) * res - plan.origin_x_m
    ys = canvas.origin_y_m + (np.arange(rows) + 0.5) * res - plan.origin_y_m
    plan_rows, plan_cols = plan.occupancy.shape
    if plan.origin_yaw_rad == 0.0:
        pc = np.floor(xs / plan.resolution_m).astype(np.int64)
        pr = np.floor(ys / plan.resolution_m).astype(np.int64)
        col_ok, row_ok = (pc >= 0) & (pc < plan_cols), (pr >= 0) & (pr < plan_rows)
        values = plan.occupancy[
            np.ix_(np.clip(pr, 0, plan_rows - 1), np.clip(pc, 0, plan_cols - 1))
        ]
        inside = row_ok[:, None] & col_ok[None, :]
    else:
        c, s = math.cos(plan.origin_yaw_rad), math.sin(plan.origin_yaw_rad)
        gx, gy = np.meshgrid(xs, ys)
        pc = np.floor((c * gx + s * gy) / plan.resolution_m).astype(np.int64)
        pr = np.floor((-s * gx + c * gy) / plan.resolution_m).astype(np.int64)
        inside = (pc >= 0) & (pc < plan_cols) & (pr >= 0) & (pr < plan_rows)
        values = plan.occupancy[np.clip(pr, 0, plan_rows - 1), np.clip(pc, 0, plan_cols - 1)]
    structure[inside & (values > 0)] = occupied_id
    structure[inside & (values < 0)] = unknown_id
