"""World files: shipped worlds, compound expansion, doors, round trip, the documented example."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest
from sim_worlds import WriteYaml

from floorbot.geometry import Pose2D
from floorbot.sim.world.file import world_to_dict
from floorbot.sim.world.model import (
    DEFAULT_WORLD,
    Box,
    Cylinder,
    Wall,
    World,
    list_worlds,
    rectangle_corners,
)

REPO = Path(__file__).resolve().parents[4]


def test_shipped_worlds() -> None:
    assert list_worlds() == ["apartment", "corridor", "empty_room", "table_legs"]
    assert DEFAULT_WORLD == "apartment"
    for name in list_worlds():
        world = World.named(name)
        assert world.name == name
        assert world.description


def test_unknown_shipped_world() -> None:
    with pytest.raises(KeyError, match="no shipped world 'moon'"):
        World.named("moon")


def test_apartment_is_furnished_as_promised() -> None:
    world = World.named("apartment")
    outer = next(w for w in world.walls if w.name == "outer")
    xs = [p[0] for p in outer.points]
    ys = [p[1] for p in outer.points]
    inner_area = (max(xs) - min(xs) - outer.thickness_m) * (max(ys) - min(ys) - outer.thickness_m)
    assert inner_area == pytest.approx(41.25)
    names = {item.group or item.name for item in world.furniture}
    for expected in ("sofa", "coffee table", "dining table", "bed", "wardrobe", "counter"):
        assert expected in names
    chair_legs = [
        item
        for item in world.furniture
        if isinstance(item, Cylinder) and item.group.startswith("chair") and ".leg" in item.name
    ]
    assert len(chair_legs) == 6 * 4
    assert all(leg.radius_m <= 0.015 for leg in chair_legs)
    bed = next(item for item in world.furniture if item.name == "bed")
    assert bed.z_min_m == 0.05
    top = next(item for item in world.furniture if item.name == "dining table.top")
    assert top.z_min_m == pytest.approx(0.70)
    assert len(world.doors) >= 4
    assert {d.state for d in world.doors} == {"open", "closed"}
    materials = {world.floor.material} | {r.material for r in world.floor.regions}
    assert {"wood", "tiles", "rug"} <= materials


def test_wall_geometry() -> None:
    wall = Wall("w", ((0.0, 0.0), (2.0, 0.0), (2.0, 1.0)), closed=True)
    assert wall.length_m == pytest.approx(3.0 + math.sqrt(5.0))
    assert wall.point_at(2.5) == ((2.0, 0.5), (0.0, 1.0))
    assert wall.point_at(0.0) == ((0.0, 0.0), (1.0, 0.0))
    with pytest.raises(ValueError):
        wall.point_at(10.0)


def test_rectangle_corners_turn_ccw() -> None:
    corners = rectangle_corners((1.0, 2.0), (2.0, 1.0), 90.0)
    expected = [(1.5, 1.0), (1.5, 3.0), (0.5, 3.0), (0.5, 1.0)]
    for (x, y), (ex, ey) in zip(corners, expected, strict=True):
        assert (x, y) == (pytest.approx(ex), pytest.approx(ey))


BASE_WALL = {"name": "w", "points": [[0, 0], [4, 0], [4, 3], [0, 3]], "closed": True}


def load(write_yaml: WriteYaml, **sections: object) -> World:
    data: dict[str, object] = {"format": "floorbot-world/1", "name": "t", "start": [1.0, 1.0, 90.0]}
    data["walls"] = [BASE_WALL]
    data.update(sections)
    return World.from_file(write_yaml(data))


def test_start_pose_is_read_in_degrees(write_yaml: WriteYaml) -> None:
    assert load(write_yaml).start == Pose2D(1.0, 1.0, math.pi / 2)


def test_table_expands_into_top_and_four_legs(write_yaml: WriteYaml) -> None:
    world = load(
        write_yaml,
        furniture=[{"type": "table", "name": "t1", "centre": [1.0, 2.0], "size": [1.0, 0.6]}],
    )
    top, *legs = world.furniture
    assert top.z_min_m == pytest.approx(0.70)
    assert top == Box("t1.top", (1.0, 2.0), (1.0, 0.6), 0.0, top.z_min_m, 0.03, (139, 99, 62), "t1")
    assert [leg.name for leg in legs] == [f"t1.leg[{i}]" for i in range(4)]
    centres = [(round(leg.centre[0], 9), round(leg.centre[1], 9)) for leg in legs]
    assert centres == [(0.55, 1.75), (1.45, 1.75), (1.45, 2.25), (0.55, 2.25)]
    for leg in legs:
        assert isinstance(leg, Cylinder)
        assert (leg.radius_m, leg.z_min_m, leg.group) == (0.02, 0.0, "t1")
        assert leg.height_m == pytest.approx(0.70)


def test_chair_expands_into_seat_legs_and_back(write_yaml: WriteYaml) -> None:
    world = load(
        write_yaml,
        furniture=[
            {"type": "chair", "name": "c", "centre": [2.0, 1.0], "yaw_deg": 90},
            {"type": "chair", "name": "s", "centre": [3.0, 2.0], "back_height_m": 0},
        ],
    )
    parts = {item.name: item for item in world.furniture}
    assert sorted(parts) == sorted(
        ["c.seat", "c.back", *(f"c.leg[{i}]" for i in range(4)), "s.seat"]
        + [f"s.leg[{i}]" for i in range(4)]
    )
    seat, back = parts["c.seat"], parts["c.back"]
    assert isinstance(seat, Box) and isinstance(back, Box)
    assert seat.z_min_m == pytest.approx(0.41)
    assert seat.z_max_m == pytest.approx(0.45)
    # the back is at the chair's rear: yaw 90 faces +y, so the back is towards -y
    assert back.centre == (pytest.approx(2.0), pytest.approx(1.0 - 0.195))
    assert (back.z_min_m, back.height_m) == (0.45, 0.45)
    leg = parts["c.leg[0]"]
    assert isinstance(leg, Cylinder)
    assert leg.radius_m == 0.015
    assert leg.height_m == pytest.approx(0.41)


def test_door_on_a_wall_is_placed_along_it(write_yaml: WriteYaml) -> None:
    world = load(
        write_yaml,
        doors=[
            {"name": "d", "wall": "w", "at_m": 5.0, "width_m": 0.8, "state": "closed"},
            {"segment": [[1.0, 3.0], [2.0, 3.0]]},
        ],
    )
    door, gap = world.doors
    # 5 m along the loop: 4 m along y = 0, then 1 m up the x = 4 side
    assert door.start == (pytest.approx(4.0), pytest.approx(0.6))
    assert door.end == (pytest.approx(4.0), pytest.approx(1.4))
    assert door.width_m == pytest.approx(0.8)
    assert door.depth_m == pytest.approx(0.12)
    assert door.panel_thickness_m == 0.1
    assert (door.state, door.wall, door.at_m) == ("closed", "w", 5.0)
    assert (gap.name, gap.state, gap.depth_m, gap.wall) == ("door[1]", "open", 0.3, "")


def test_round_trip_keeps_everything(write_yaml: WriteYaml, tmp_path: Path) -> None:
    world = World.named("apartment")
    copy_path = tmp_path / "copy.yaml"
    world.to_file(copy_path)
    copy = World.from_file(copy_path)
    original, again = world_to_dict(world), world_to_dict(copy)
    start_a, start_b = original.pop("start"), again.pop("start")
    assert start_a == pytest.approx(start_b)
    assert again == original
    assert copy.furniture == world.furniture
    assert copy.walls == world.walls


def test_floor_plan_path_is_relative_to_the_world_file(write_yaml: WriteYaml) -> None:
    write_yaml("P2\n2 1\n255\n0 255\n", "plans/tiny.pgm")
    world = World.from_file(
        write_yaml(
            {
                "format": "floorbot-world/1",
                "name": "plan",
                "start": [0.075, 0.025, 0],
                "floor_plan": {"image": "tiny.pgm", "resolution_m": 0.05, "origin": [0.0, 0.0]},
            },
            "plans/world.yaml",
        )
    )
    assert world.floor_plan is not None
    assert world.floor_plan.plan.occupancy.tolist() == [[100, 0]]
    assert world.walls == ()


def test_the_documented_example_loads(write_yaml: WriteYaml) -> None:
    text = (REPO / "docs" / "world-format.md").read_text(encoding="utf-8")
    example = re.search(r"## Example\s+```yaml\n(.*?)```", text, re.DOTALL)
    assert example is not None
    world = World.from_file(write_yaml(example.group(1)))
    assert world.name == "studio"
    assert [d.name for d in world.doors] == ["hall door"]
    assert {item.group or item.name for item in world.furniture} == {
        "sofa",
        "table",
        "chair 1",
        "lamp",
    }


def test_round_trip_with_a_floor_plan(write_yaml: WriteYaml, tmp_path: Path) -> None:
    write_yaml("P2\n2 1\n255\n0 255\n", "plans/tiny.pgm")
    doc = {
        "format": "floorbot-world/1",
        "name": "plan",
        "start": [0.075, 0.025, 0],
        "floor_plan": {"image": "tiny.pgm", "resolution_m": 0.05, "yaw_deg": 10.0},
    }
    world = World.from_file(write_yaml(doc, "plans/world.yaml"))
    (tmp_path / "elsewhere").mkdir()
    world.to_file(tmp_path / "elsewhere" / "copy.yaml")
    copy = World.from_file(tmp_path / "elsewhere" / "copy.yaml")
    assert copy.floor_plan == world.floor_plan
    assert copy.floor_plan is not None and world.floor_plan is not None
    assert copy.floor_plan.plan == world.floor_plan.plan
