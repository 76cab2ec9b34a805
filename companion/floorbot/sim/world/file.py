"""Reading and writing ``floorbot-world/1`` files (format: docs/world-format.md).

Every mistake raises :class:`~floorbot.errors.FileFormatError` naming the file, the dotted
key ("furniture[2].size") and what was expected. Relative image and map paths are resolved
against the world file's folder.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import cast

from floorbot.fileformat import Fields, dump_yaml, open_document, write_text_atomic
from floorbot.geometry import Pose2D
from floorbot.mapping.map_file import plan_from_image, plan_from_ros_map
from floorbot.sim.world.compounds import expand_chair, expand_table
from floorbot.sim.world.model import (
    FLOOR_MATERIALS,
    Box,
    Colour,
    Cylinder,
    Door,
    DoorState,
    Floor,
    FloorMaterial,
    FloorPlanLayer,
    FloorRegion,
    Furniture,
    Wall,
    World,
)

FORMAT = "floorbot-world/1"
DOOR_MARGIN_M = 0.01
"""How far an opening in a wall reaches past each wall face [m], so no sliver is left."""
FURNITURE_COLOUR: Colour = (120, 100, 80)
PLAN_IMAGE_FREE_THRESH = 0.0196
"""Default ``free_thresh`` of a plain floor-plan image: only pixels above 250 are free (the
IPA floor plans draw furniture in light grey, 200..250, which map_server's 0.196 would
call free). ROS maps keep the thresholds their YAML gives."""


def read_world(path: Path) -> World:
    """Load and validate one world file."""
    doc = open_document(path, FORMAT)
    name = doc.str_("name")
    description = doc.str_("description", "")
    x, y, yaw_deg = doc.vector("start", 3)
    floor = _read_floor(doc.mapping("floor"))
    walls = tuple(_read_wall(item, index) for index, item in enumerate(doc.mappings("walls")))
    plan = _read_floor_plan(doc.mapping("floor_plan"), path) if doc.has("floor_plan") else None
    if not walls and plan is None:
        raise doc.error("walls", "at least one wall, or a floor_plan", "neither")
    doors = tuple(
        _read_door(item, index, walls) for index, item in enumerate(doc.mappings("doors"))
    )
    furniture: list[Furniture] = []
    names: dict[str, str] = {}
    for wall_index, wall in enumerate(walls):
        _claim(names, wall.name, doc, f"walls[{wall_index}].name")
    for door_index, door in enumerate(doors):
        _claim(names, door.name, doc, f"doors[{door_index}].name")
    for index, item in enumerate(doc.mappings("furniture")):
        item_name, parts = _read_furniture(item, index)
        _claim(names, item_name, doc, f"furniture[{index}].name")
        furniture += parts
    doc.finish()
    return World(
        name=name,
        start=Pose2D.from_degrees(x, y, yaw_deg),
        floor=floor,
        walls=walls,
        doors=doors,
        furniture=tuple(furniture),
        floor_plan=plan,
        description=description,
        source=path,
    )


def _claim(names: dict[str, str], name: str, doc: Fields, key: str) -> None:
    if name in names:
        raise doc.error(
            key, f"a name no other wall, door or item uses ({names[name]} has it)", name
        )
    names[name] = key


def _material(fields: Fields, default: str) -> FloorMaterial:
    return cast(FloorMaterial, fields.str_("material", default, choices=FLOOR_MATERIALS))


def _read_floor(fields: Fields) -> Floor:
    material = _material(fields, "plain")
    colour = fields.colour("colour", (200, 200, 200))
    regions = []
    for index, item in enumerate(fields.mappings("regions")):
        regions.append(
            FloorRegion(
                name=item.str_("name", f"region[{index}]"),
                centre=_pair(item.vector("centre", 2)),
                size=_pair(item.positive_vector("size", 2)),
                yaw_deg=item.float_("yaw_deg", 0.0),
                material=_material(item, "rug"),
                colour=item.colour("colour", colour),
            )
        )
        item.finish()
    fields.finish()
    return Floor(material=material, colour=colour, regions=tuple(regions))


def _pair(values: tuple[float, ...]) -> tuple[float, float]:
    return (values[0], values[1])


def _read_wall(fields: Fields, index: int) -> Wall:
    wall = Wall(
        name=fields.str_("name", f"wall[{index}]"),
        points=fields.points("points", 2),
        closed=fields.bool_("closed", False),
        thickness_m=fields.float_("thickness_m", 0.1, lo=0.0, lo_open=True),
        height_m=fields.float_("height_m", 2.5, lo=0.0, lo_open=True),
        colour=fields.colour("colour", (235, 235, 230)),
    )
    if wall.length_m == 0.0:
        raise fields.error("points", "points that are not all the same", list(wall.points))
    fields.finish()
    return wall


def _read_door(fields: Fields, index: int, walls: tuple[Wall, ...]) -> Door:
    name = fields.str_("name", f"door[{index}]")
    state = fields.str_("state", "open", choices=("open", "closed"))
    height = fields.float_("height_m", 2.0, lo=0.0, lo_open=True)
    colour = fields.colour("colour", (150, 110, 70))
    if fields.has("wall") == fields.has("segment"):
        raise fields.error("", "exactly one of wall (with at_m, width_m) or segment")
    if fields.has("segment"):
        start, end = fields.points("segment", 2)[:2]
        if math.dist(start, end) == 0.0:
            raise fields.error("segment", "two different points", [list(start), list(end)])
        depth = fields.float_("depth_m", 0.3, lo=0.0, lo_open=True)
        panel = fields.float_("panel_thickness_m", 0.04, lo=0.0, lo_open=True)
        fields.finish()
        return Door(
            name,
            start,
            end,
            depth,
            panel,
            cast(DoorState, state),
            height,
            colour,
            width_m=math.dist(start, end),
        )
    wall = _find_wall(fields, walls)
    width = fields.float_("width_m", lo=0.0, lo_open=True)
    lo, hi = 0.5 * width, wall.length_m - 0.5 * width
    expected = f"a distance along wall {wall.name!r} in {lo:g}..{hi:g} [m]"
    at_m = fields.float_("at_m")
    if not lo <= at_m <= hi:
        raise fields.error("at_m", expected, at_m)
    fields.finish()
    (cx, cy), (ux, uy) = wall.point_at(at_m)
    start = (cx - 0.5 * width * ux, cy - 0.5 * width * uy)
    end = (cx + 0.5 * width * ux, cy + 0.5 * width * uy)
    return Door(
        name,
        start,
        end,
        depth_m=wall.thickness_m + 2.0 * DOOR_MARGIN_M,
        panel_thickness_m=wall.thickness_m,
        state=cast(DoorState, state),
        height_m=height,
        colour=colour,
        wall=wall.name,
        at_m=at_m,
        width_m=width,
    )


def _find_wall(fields: Fields, walls: tuple[Wall, ...]) -> Wall:
    names = [wall.name for wall in walls]
    expected = f"the name of a wall ({', '.join(names) or 'none defined'})"
    name = fields.str_("wall")
    if name not in names:
        raise fields.error("wall", expected, name)
    return walls[names.index(name)]


def _read_box(fields: Fields, name: str) -> list[Furniture]:
    return [
        Box(
            name=name,
            centre=_pair(fields.vector("centre", 2)),
            size=_pair(fields.positive_vector("size", 2)),
            yaw_deg=fields.float_("yaw_deg", 0.0),
            z_min_m=fields.float_("z_min_m", 0.0, lo=0.0),
            height_m=fields.float_("height_m", lo=0.0, lo_open=True),
            colour=fields.colour("colour", FURNITURE_COLOUR),
            group=fields.str_("group", ""),
        )
    ]


def _read_cylinder(fields: Fields, name: str) -> list[Furniture]:
    return [
        Cylinder(
            name=name,
            centre=_pair(fields.vector("centre", 2)),
            radius_m=fields.float_("radius_m", lo=0.0, lo_open=True),
            z_min_m=fields.float_("z_min_m", 0.0, lo=0.0),
            height_m=fields.float_("height_m", lo=0.0, lo_open=True),
            colour=fields.colour("colour", FURNITURE_COLOUR),
            group=fields.str_("group", ""),
        )
    ]


_FURNITURE_READERS: dict[str, Callable[[Fields, str], list[Furniture]]] = {
    "box": _read_box,
    "cylinder": _read_cylinder,
    "table": expand_table,
    "chair": expand_chair,
}


def _read_furniture(fields: Fields, index: int) -> tuple[str, list[Furniture]]:
    kind = fields.str_("type", choices=tuple(_FURNITURE_READERS))
    name = fields.str_("name", f"{kind}[{index}]")
    parts = _FURNITURE_READERS[kind](fields, name)
    fields.finish()
    return name, parts


def _read_floor_plan(fields: Fields, world_path: Path) -> FloorPlanLayer:
    folder = world_path.parent
    height = fields.float_("height_m", 2.5, lo=0.0, lo_open=True)
    colour = fields.colour("colour", (90, 90, 90))
    spec: dict[str, object] = {}
    if fields.has("ros_map"):
        ros_map = folder / fields.str_("ros_map")
        override = folder / fields.str_("image") if fields.has("image") else None
        if not ros_map.is_file():
            raise fields.error("ros_map", "the name of an existing ROS map YAML file", str(ros_map))
        plan = plan_from_ros_map(ros_map, override)
        spec = {"ros_map": str(ros_map.resolve())}
        if override is not None:
            spec["image"] = str(override.resolve())
    elif fields.has("image"):
        image = folder / fields.str_("image")
        if not image.is_file():
            raise fields.error("image", "the name of an existing image file", str(image))
        resolution = fields.float_("resolution_m", lo=0.0, lo_open=True)
        x, y = fields.vector("origin", 2, (0.0, 0.0))
        yaw_deg = fields.float_("yaw_deg", 0.0)
        occupied = fields.float_("occupied_thresh", 0.65, lo=0.0, hi=1.0)
        free = fields.float_("free_thresh", PLAN_IMAGE_FREE_THRESH, lo=0.0, hi=1.0)
        if free >= occupied:
            raise fields.error(
                "free_thresh", f"a number below occupied_thresh ({occupied:g})", free
            )
        negate = fields.bool_("negate", False)
        plan = plan_from_image(
            image,
            resolution_m=resolution,
            origin_x_m=x,
            origin_y_m=y,
            origin_yaw_rad=math.radians(yaw_deg),
            negate=negate,
            occupied_thresh=occupied,
            free_thresh=free,
        )
        spec = {
            "image": str(image.resolve()),
            "resolution_m": resolution,
            "origin": [x, y],
            "yaw_deg": yaw_deg,
            "negate": negate,
            "occupied_thresh": occupied,
            "free_thresh": free,
        }
    else:
        raise fields.error("", "an image (with resolution_m) or a ros_map key")
    fields.finish()
    return FloorPlanLayer(plan=plan, height_m=height, colour=colour, spec=spec)


# -- writing ------------------------------------------------------------------------------


def world_to_dict(world: World) -> dict[str, object]:
    """The data tree :func:`write_world` writes (compounds expanded)."""
    data: dict[str, object] = {"format": FORMAT, "name": world.name}
    if world.description:
        data["description"] = world.description
    data["start"] = [world.start.x_m, world.start.y_m, math.degrees(world.start.theta_rad)]
    data["floor"] = {
        "material": world.floor.material,
        "colour": list(world.floor.colour),
        "regions": [
            {
                "name": r.name,
                "centre": list(r.centre),
                "size": list(r.size),
                "yaw_deg": r.yaw_deg,
                "material": r.material,
                "colour": list(r.colour),
            }
            for r in world.floor.regions
        ],
    }
    data["walls"] = [
        {
            "name": w.name,
            "points": [list(p) for p in w.points],
            "closed": w.closed,
            "thickness_m": w.thickness_m,
            "height_m": w.height_m,
            "colour": list(w.colour),
        }
        for w in world.walls
    ]
    if world.floor_plan is not None:
        layer = world.floor_plan
        data["floor_plan"] = {
            **layer.spec,
            "height_m": layer.height_m,
            "colour": list(layer.colour),
        }
    data["doors"] = [_door_to_dict(door) for door in world.doors]
    data["furniture"] = [_furniture_to_dict(item) for item in world.furniture]
    return data


def _door_to_dict(door: Door) -> dict[str, object]:
    data: dict[str, object] = {"name": door.name}
    if door.wall:
        data |= {"wall": door.wall, "at_m": door.at_m, "width_m": door.width_m}
    else:
        data |= {
            "segment": [list(door.start), list(door.end)],
            "depth_m": door.depth_m,
            "panel_thickness_m": door.panel_thickness_m,
        }
    return data | {"state": door.state, "height_m": door.height_m, "colour": list(door.colour)}


def _furniture_to_dict(item: Furniture) -> dict[str, object]:
    data: dict[str, object]
    if isinstance(item, Box):
        data = {
            "type": "box",
            "name": item.name,
            "centre": list(item.centre),
            "size": list(item.size),
            "yaw_deg": item.yaw_deg,
        }
    else:
        data = {
            "type": "cylinder",
            "name": item.name,
            "centre": list(item.centre),
            "radius_m": item.radius_m,
        }
    data |= {"z_min_m": item.z_min_m, "height_m": item.height_m, "colour": list(item.colour)}
    if item.group:
        data["group"] = item.group
    return data


def write_world(world: World, path: Path) -> None:
    """Write ``world`` atomically as a ``floorbot-world/1`` file."""
    write_text_atomic(path, dump_yaml(world_to_dict(world)))
