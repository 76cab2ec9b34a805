"""Malformed world files: every mistake names the file, the key and what was expected."""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Any

import pytest
from sim_worlds import WriteYaml

from floorbot.errors import FileFormatError
from floorbot.sim.world.model import World

Doc = dict[str, Any]


def base() -> Doc:
    """A valid world every case below breaks in one place."""
    return {
        "format": "floorbot-world/1",
        "name": "broken",
        "start": [1.0, 1.0, 0.0],
        "floor": {
            "material": "wood",
            "regions": [{"name": "rug", "centre": [2, 2], "size": [1, 1]}],
        },
        "walls": [{"name": "w", "points": [[0, 0], [4, 0], [4, 4], [0, 4]], "closed": True}],
        "doors": [{"name": "d", "wall": "w", "at_m": 1.0, "width_m": 0.8}],
        "furniture": [
            {"type": "box", "name": "b", "centre": [2, 2], "size": [0.4, 0.4], "height_m": 0.5},
            {"type": "cylinder", "name": "c", "centre": [3, 3], "radius_m": 0.1, "height_m": 1},
            {"type": "table", "name": "t", "centre": [1, 3], "size": [1.0, 0.6]},
            {"type": "chair", "name": "ch", "centre": [3, 1]},
        ],
    }


def change(path: str, value: object) -> Callable[[Doc], None]:
    """Set (or with value DELETE remove) one dotted/indexed key of the document."""

    def apply(doc: Doc) -> None:
        node: Any = doc
        parts = path.replace("]", "").replace("[", ".").split(".")
        for part in parts[:-1]:
            node = node[int(part)] if part.isdigit() else node[part]
        last = parts[-1]
        key: Any = int(last) if last.isdigit() else last
        if value is DELETE:
            del node[key]
        else:
            node[key] = value

    return apply


DELETE = object()

CASES: list[tuple[Callable[[Doc], None], str, str]] = [
    (change("format", "floorbot-world/2"), "format", "'floorbot-world/1'"),
    (change("name", DELETE), "name", "a non-empty string (the key is missing)"),
    (change("name", 7), "name", "a non-empty string"),
    (change("start", [1.0, 1.0]), "start", "a list of 3 numbers"),
    (change("start", "home"), "start", "a list of 3 numbers"),
    (change("start", [1.0, True, 0.0]), "start", "a list of 3 numbers"),
    (
        change("floor.material", "carpet"),
        "floor.material",
        "one of plain, texture, tiles, wood, rug",
    ),
    (change("floor.colour", [300, 0, 0]), "floor.colour", "an [r, g, b] colour of integers 0..255"),
    (change("floor.colour", [0.5, 0, 0]), "floor.colour", "an [r, g, b] colour of integers 0..255"),
    (
        change("floor.regions[0].size", DELETE),
        "floor.regions[0].size",
        "a list of 2 numbers > 0 (the key is missing)",
    ),
    (change("floor.regions", {"a": 1}), "floor.regions", "a list of mappings"),
    (change("walls[0].points", [[0, 0]]), "walls[0].points", "a list of at least 2 [x, y] points"),
    (change("walls[0].points[1]", [1, "a"]), "walls[0].points[1]", "an [x, y] point [m]"),
    (
        change("walls[0].points", [[1, 1], [1, 1]]),
        "walls[0].points",
        "points that are not all the same",
    ),
    (change("walls[0].thickness_m", 0), "walls[0].thickness_m", "a number > 0"),
    (change("walls[0].thickness_m", float("nan")), "walls[0].thickness_m", "a number > 0"),
    (change("walls[0].closed", "yes"), "walls[0].closed", "true or false"),
    (change("walls[0].thicknes_m", 0.1), "walls[0].thicknes_m", "a known key (one of: closed,"),
    (change("walls[0]", [0, 1]), "walls[0]", "a mapping"),
    (change("walls", []), "walls", "at least one wall, or a floor_plan"),
    (change("doors[0].wall", "x"), "doors[0].wall", "the name of a wall (w)"),
    (change("doors[0].at_m", 15.9), "doors[0].at_m", "a distance along wall 'w' in 0.4..15.6 [m]"),
    (change("doors[0].width_m", -1), "doors[0].width_m", "a number > 0"),
    (change("doors[0].state", "ajar"), "doors[0].state", "one of open, closed"),
    (
        change("doors[0].segment", [[0, 0], [1, 0]]),
        "doors[0]",
        "exactly one of wall (with at_m, width_m) or segment",
    ),
    (change("doors[0]", {"segment": [[1, 1], [1, 1]]}), "doors[0].segment", "two different points"),
    (
        change("furniture[0].type", "sofa"),
        "furniture[0].type",
        "one of box, cylinder, table, chair",
    ),
    (
        change("furniture[0].type", DELETE),
        "furniture[0].type",
        "one of box, cylinder, table, chair (the key is missing)",
    ),
    (change("furniture[0].size", [1.0, -0.5]), "furniture[0].size", "a list of 2 numbers > 0"),
    (
        change("furniture[0].height_m", DELETE),
        "furniture[0].height_m",
        "a number > 0 (the key is missing)",
    ),
    (change("furniture[0].z_min_m", -0.1), "furniture[0].z_min_m", "a number >= 0"),
    (change("furniture[0].radius_m", 0.1), "furniture[0].radius_m", "a known key (one of:"),
    (change("furniture[1].radius_m", "thin"), "furniture[1].radius_m", "a number > 0"),
    (
        change("furniture[1].name", "w"),
        "furniture[1].name",
        "a name no other wall, door or item uses (walls[0].name has it)",
    ),
    (
        change("furniture[2].top_thickness_m", 0.8),
        "furniture[2].top_thickness_m",
        "a number in 0..0.73",
    ),
    (
        change("furniture[2].top_thickness_m", 0.73),
        "furniture[2].top_thickness_m",
        "a number below height_m (0.73)",
    ),
    (change("furniture[2].leg_inset_m", 0.5), "furniture[2].leg_inset_m", "a number in 0.02..0.28"),
    (
        change("furniture[3].seat_thickness_m", 0.45),
        "furniture[3].seat_thickness_m",
        "a number below seat_height_m (0.45)",
    ),
    (change("furniture[3].back_height_m", -1), "furniture[3].back_height_m", "a number >= 0"),
    (change("furniture[3].legs", 3), "furniture[3].legs", "a known key (one of:"),
    (
        change("floor_plan", {"resolution_m": 0.05}),
        "floor_plan",
        "an image (with resolution_m) or a ros_map key",
    ),
    (
        change("floor_plan", {"image": "missing.png", "resolution_m": 0.05}),
        "floor_plan.image",
        "the name of an existing image file",
    ),
    (
        change("floor_plan", {"ros_map": "missing.yaml"}),
        "floor_plan.ros_map",
        "the name of an existing ROS map YAML file",
    ),
    (change("extra", 1), "extra", "a known key (one of:"),
]


@pytest.mark.parametrize(("mutate", "key", "expected"), CASES, ids=[c[1] for c in CASES])
def test_malformed_world(
    write_yaml: WriteYaml, mutate: Callable[[Doc], None], key: str, expected: str
) -> None:
    doc = base()
    mutate(doc)
    path = write_yaml(doc)
    with pytest.raises(FileFormatError) as info:
        World.from_file(path)
    err = info.value
    assert (err.path, err.key) == (str(path), key)
    assert err.expected.startswith(expected), err.expected
    assert str(err).startswith(f"{path}: {key}: expected {expected}")


def test_the_base_document_is_valid(write_yaml: WriteYaml) -> None:
    doc = base()
    before = copy.deepcopy(doc)
    world = World.from_file(write_yaml(doc))
    assert world.name == "broken"
    assert doc == before


def test_a_whole_message(write_yaml: WriteYaml) -> None:
    doc = base()
    doc["furniture"][2]["size"] = [1.0, -0.5]
    path = write_yaml(doc)
    with pytest.raises(FileFormatError) as info:
        World.from_file(path)
    assert str(info.value) == (
        f"{path}: furniture[2].size: expected a list of 2 numbers > 0, found [1.0, -0.5]"
    )


@pytest.mark.parametrize(
    ("text", "expected"),
    [("- 1\n- 2\n", "a YAML mapping at the top level"), ("name: [x\n", "valid YAML")],
)
def test_whole_file_problems(write_yaml: WriteYaml, text: str, expected: str) -> None:
    path = write_yaml(text)
    with pytest.raises(FileFormatError) as info:
        World.from_file(path)
    assert (info.value.key, info.value.expected) == ("", expected)


def test_ros_map_errors_name_the_ros_yaml(write_yaml: WriteYaml) -> None:
    write_yaml("P2\n1 1\n255\n255\n", "map.pgm")
    ros = write_yaml({"image": "map.pgm", "resolution": -0.05, "origin": [0, 0, 0]}, "map.yaml")
    doc = base()
    doc["floor_plan"] = {"ros_map": "map.yaml"}
    with pytest.raises(FileFormatError) as info:
        World.from_file(write_yaml(doc))
    assert (info.value.path, info.value.key, info.value.expected) == (
        str(ros),
        "resolution",
        "a number > 0",
    )
