"""The simulated world: floor, walls, doors, furniture and an optional floor plan.

World frame: x, y [m], z up from the floor [m], headings CCW. The file format
``floorbot-world/1`` is described in docs/world-format.md and read by
:mod:`floorbot.sim.world.file`; this module holds the plain data it produces.
Compound items (``table``, ``chair``) are expanded into boxes and cylinders on load, so a
World only ever holds :class:`Box` and :class:`Cylinder` furniture.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Literal

from floorbot.geometry import Pose2D
from floorbot.mapping.map_file import OccupancyPlan

Colour = tuple[int, int, int]
"""An sRGB colour, each channel 0..255."""
Point = tuple[float, float]
"""A world-frame point [m]."""

FLOOR_MATERIALS = ("plain", "texture", "tiles", "wood", "rug")
FloorMaterial = Literal["plain", "texture", "tiles", "wood", "rug"]
DoorState = Literal["open", "closed"]


@dataclass(frozen=True)
class FloorRegion:
    """A rectangle of floor with its own material (a rug, a tiled kitchen).

    ``centre`` [m] and ``size`` [m] (extent along the region's own x and y before the
    rotation ``yaw_deg`` [deg], CCW).
    """

    name: str
    centre: Point
    size: Point
    yaw_deg: float
    material: FloorMaterial
    colour: Colour

    def corners(self) -> tuple[Point, Point, Point, Point]:
        """World-frame corners [m], counter-clockwise."""
        return rectangle_corners(self.centre, self.size, self.yaw_deg)


@dataclass(frozen=True)
class Floor:
    """The floor's base material and colour, and the regions drawn over it in order."""

    material: FloorMaterial = "plain"
    colour: Colour = (200, 200, 200)
    regions: tuple[FloorRegion, ...] = ()


@dataclass(frozen=True)
class Wall:
    """A wall along a polyline of centre-line points [m], ``thickness_m`` wide.

    ``closed`` joins the last point back to the first. ``height_m`` [m] is the top of the
    wall above the floor.
    """

    name: str
    points: tuple[Point, ...]
    closed: bool = False
    thickness_m: float = 0.1
    height_m: float = 2.5
    colour: Colour = (235, 235, 230)

    def segments(self) -> list[tuple[Point, Point]]:
        """The straight pieces, in order along the polyline."""
        pts = list(self.points)
        if self.closed:
            pts.append(pts[0])
        return list(itertools.pairwise(pts))

    @property
    def length_m(self) -> float:
        """Length of the centre line [m]."""
        return sum(math.dist(a, b) for a, b in self.segments())

    def point_at(self, distance_m: float) -> tuple[Point, Point]:
        """The centre-line point ``distance_m`` along the wall and the unit direction there.

        Raises ValueError when the distance is outside 0..length.
        """
        if distance_m < 0.0 or distance_m > self.length_m + 1e-9:
            raise ValueError(distance_m)
        remaining = distance_m
        for a, b in self.segments():
            piece = math.dist(a, b)
            if piece == 0.0:
                continue
            if remaining <= piece + 1e-12:
                ux, uy = (b[0] - a[0]) / piece, (b[1] - a[1]) / piece
                return (a[0] + ux * remaining, a[1] + uy * remaining), (ux, uy)
            remaining -= piece
        raise ValueError(distance_m)


@dataclass(frozen=True)
class Door:
    """An opening in the walls from ``start`` to ``end`` [m].

    Walls (and floor-plan walls) within ``depth_m`` / 2 either side of the segment are
    removed. A closed door fills the opening with a panel ``panel_thickness_m`` thick and
    ``height_m`` high. ``wall``, ``at_m`` and ``width_m`` record how the file placed it (""
    and 0.0 for a free segment, whose width is the segment's length).
    """

    name: str
    start: Point
    end: Point
    depth_m: float
    panel_thickness_m: float
    state: DoorState = "open"
    height_m: float = 2.0
    colour: Colour = (150, 110, 70)
    wall: str = ""
    at_m: float = 0.0
    width_m: float = 0.0


@dataclass(frozen=True)
class Box:
    """A furniture box: ``centre`` [m], ``size`` (sx, sy) [m] before the rotation
    ``yaw_deg`` [deg]; occupies heights ``z_min_m`` .. ``z_min_m + height_m`` [m].

    ``group`` names the compound item (a table) the box came from, "" if none.
    """

    name: str
    centre: Point
    size: Point
    yaw_deg: float = 0.0
    z_min_m: float = 0.0
    height_m: float = 0.5
    colour: Colour = (120, 100, 80)
    group: str = ""

    @property
    def z_max_m(self) -> float:
        """Top of the box above the floor [m]."""
        return self.z_min_m + self.height_m

    def corners(self) -> tuple[Point, Point, Point, Point]:
        """World-frame corners of the footprint [m], counter-clockwise."""
        return rectangle_corners(self.centre, self.size, self.yaw_deg)


@dataclass(frozen=True)
class Cylinder:
    """A vertical cylinder (a chair leg, a lamp base): ``centre`` [m], ``radius_m``;
    occupies heights ``z_min_m`` .. ``z_min_m + height_m`` [m]."""

    name: str
    centre: Point
    radius_m: float
    z_min_m: float = 0.0
    height_m: float = 0.5
    colour: Colour = (120, 100, 80)
    group: str = ""

    @property
    def z_max_m(self) -> float:
        """Top of the cylinder above the floor [m]."""
        return self.z_min_m + self.height_m


Furniture = Box | Cylinder


@dataclass(frozen=True)
class FloorPlanLayer:
    """Walls taken from an occupancy image; ``spec`` is what the file said, for writing."""

    plan: OccupancyPlan
    height_m: float = 2.5
    colour: Colour = (90, 90, 90)
    spec: dict[str, object] = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class World:
    """A whole world, as loaded from a ``floorbot-world/1`` file.

    Attributes:
        name: the world's name.
        start: the robot's start pose (axle centre) in the world frame.
        floor: base floor and regions.
        walls, doors, furniture: the geometry, in file order (compounds expanded).
        floor_plan: walls from an image or ROS map, or None.
        description: free text.
        source: the file it was read from, or None.
    """

    name: str
    start: Pose2D
    floor: Floor = field(default_factory=Floor)
    walls: tuple[Wall, ...] = ()
    doors: tuple[Door, ...] = ()
    furniture: tuple[Furniture, ...] = ()
    floor_plan: FloorPlanLayer | None = None
    description: str = ""
    source: Path | None = field(default=None, compare=False)

    @classmethod
    def from_file(cls, path: str | Path) -> World:
        """Load and validate a world file; raises FileFormatError."""
        from floorbot.sim.world.file import read_world

        return read_world(Path(path))

    @classmethod
    def named(cls, name: str) -> World:
        """One of the worlds shipped with floorbot (see :func:`list_worlds`).

        Raises KeyError for an unknown name.
        """
        if name not in list_worlds():
            raise KeyError(f"no shipped world {name!r}; shipped: {', '.join(list_worlds())}")
        return cls.from_file(_worlds_folder() / f"{name}.yaml")

    def to_file(self, path: str | Path) -> None:
        """Write the world (compounds already expanded) atomically."""
        from floorbot.sim.world.file import write_world

        write_world(self, Path(path))


DEFAULT_WORLD = "apartment"


def _worlds_folder() -> Path:
    return Path(str(resources.files("floorbot.sim").joinpath("worlds")))


def list_worlds() -> list[str]:
    """Names of the shipped worlds, sorted."""
    return sorted(p.stem for p in _worlds_folder().glob("*.yaml"))


def rectangle_corners(
    centre: Point, size: Point, yaw_deg: float
) -> tuple[Point, Point, Point, Point]:
    """Corners [m] of a ``size`` rectangle centred at ``centre``, turned ``yaw_deg`` CCW."""
    c, s = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
    hx, hy = 0.5 * size[0], 0.5 * size[1]
    local = ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))
    a, b, cc, d = ((centre[0] + c * u - s * v, centre[1] + s * u + c * v) for u, v in local)
    return (a, b, cc, d)
