"""Floor plans: map_server pixel rules, the row flip, ROS YAML, the real LSE arena."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np
import pytest

from floorbot.errors import FileFormatError
from floorbot.mapping.map_file import OCCUPIED, UNKNOWN, plan_from_image, plan_from_ros_map
from floorbot.sim.world.model import World
from floorbot.sim.world.raster import OUTSIDE_ID, rasterize_world

LSE = Path("/work/shared/data/maps/willow_garage/roomba_stage_maps_lse_arena.yaml")


def write_image(path: Path, pixels: list[list[int]] | np.ndarray) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    assert cv2.imwrite(str(path), np.asarray(pixels, dtype=np.uint8))
    return path


def test_first_image_row_is_the_highest_y(tmp_path: Path) -> None:
    # image rows top to bottom: the top row is occupied on the left
    image = write_image(tmp_path / "p.png", [[0, 255, 255], [255, 255, 255]])
    plan = plan_from_image(image, resolution_m=0.5, origin_x_m=1.0, origin_y_m=2.0)
    assert plan.occupancy.tolist() == [[0, 0, 0], [100, 0, 0]]
    assert plan.corners() == [(1.0, 2.0), (2.5, 2.0), (2.5, 3.0), (1.0, 3.0)]
    assert not plan.occupancy.flags.writeable


def test_map_server_thresholds(tmp_path: Path) -> None:
    # occ = (255 - v) / 255: 239 -> 0.063 free, 200 -> 0.216 unknown, 89 -> 0.651 occupied
    image = write_image(tmp_path / "p.pgm", [[255, 239, 200, 90, 89, 0]])
    plan = plan_from_image(image, resolution_m=0.05)
    assert plan.occupancy.tolist() == [[0, 0, UNKNOWN, UNKNOWN, OCCUPIED, OCCUPIED]]
    negated = plan_from_image(image, resolution_m=0.05, negate=True)
    # negate: occ = v / 255, so 200 -> 0.784 occupied, 90 -> 0.353 unknown
    assert negated.occupancy.tolist() == [[100, 100, 100, UNKNOWN, UNKNOWN, 0]]


def test_scale_mode_and_alpha(tmp_path: Path) -> None:
    # BGRA: white opaque, white transparent, grey opaque, dark grey transparent
    pixels = np.array(
        [[[255, 255, 255, 255], [255, 255, 255, 0], [128, 128, 128, 255], [100, 100, 100, 0]]],
        dtype=np.uint8,
    )
    image = write_image(tmp_path / "a.png", pixels)
    trinary = plan_from_image(image, resolution_m=0.05)
    # trinary averages alpha in: (255 * 3 + 0) / 4 = 191.25 -> occ 0.25 -> unknown;
    # (128 * 3 + 255) / 4 -> occ 0.37 unknown; (100 * 3 + 0) / 4 = 75 -> occ 0.71 occupied
    assert trinary.occupancy.tolist() == [[0, UNKNOWN, UNKNOWN, 100]]
    scale = plan_from_image(image, resolution_m=0.05, mode="scale")
    # scale leaves alpha out: grey 128 -> occ 0.498 -> 1 + 98 * 0.665 = 66; dark grey 100 ->
    # occ 0.61, between the thresholds and fully transparent -> unknown
    assert scale.occupancy.tolist() == [[0, 0, 66, UNKNOWN]]


def test_ros_map_yaml_resolves_its_image_next_to_it(
    tmp_path: Path, write_yaml: Callable[..., Path], monkeypatch: pytest.MonkeyPatch
) -> None:
    write_image(tmp_path / "maps" / "m.pgm", [[0, 255], [255, 255]])
    yaml_path = write_yaml(
        "image: m.pgm\nresolution: 0.1\norigin: [-1.0, 2.0, 0.5]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n",
        "maps/m.yaml",
    )
    monkeypatch.chdir(tmp_path)  # the image must not be looked up in the working folder
    plan = plan_from_ros_map(yaml_path)
    assert plan.occupancy.tolist() == [[0, 0], [100, 0]]
    assert (plan.resolution_m, plan.origin_x_m, plan.origin_y_m, plan.origin_yaw_rad) == (
        0.1,
        -1.0,
        2.0,
        0.5,
    )


@pytest.mark.parametrize(
    ("body", "key", "expected"),
    [
        ("resolution: 0.1\norigin: [0, 0, 0]", "image", "a non-empty string (the key is missing)"),
        (
            "image: nope.pgm\nresolution: 0.1\norigin: [0, 0, 0]",
            "image",
            "the name of an existing image file",
        ),
        ("image: m.pgm\nresolution: 0.1\norigin: [0, 0]", "origin", "a list of 3 numbers"),
        (
            "image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 2",
            "negate",
            "an integer in 0..1",
        ),
        (
            "image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nfree_thresh: 0.7",
            "free_thresh",
            "a number below occupied_thresh (0.65)",
        ),
        (
            "image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nmode: raw",
            "mode",
            "one of trinary, scale",
        ),
    ],
)
def test_ros_map_errors(
    tmp_path: Path, write_yaml: Callable[..., Path], body: str, key: str, expected: str
) -> None:
    write_image(tmp_path / "m.pgm", [[255]])
    path = write_yaml(body + "\n", "m.yaml")
    with pytest.raises(FileFormatError) as info:
        plan_from_ros_map(path)
    assert (info.value.path, info.value.key) == (str(path), key)
    assert info.value.expected == expected


def test_unreadable_image(tmp_path: Path) -> None:
    path = tmp_path / "x.png"
    path.write_bytes(b"not an image")
    with pytest.raises(FileFormatError) as info:
        plan_from_image(path, resolution_m=0.05)
    assert info.value.expected == "a readable PNG or PGM image"


def test_plan_in_the_raster(tmp_path: Path, write_yaml: Callable[..., Path]) -> None:
    # 3 x 2 plan at 0.1 m, origin (0, 0): only the top-left pixel is occupied,
    # so world x 0..0.1, y 0.1..0.2 is wall
    write_image(tmp_path / "p.png", [[0, 255, 255], [255, 255, 255]])
    world = World.from_file(
        write_yaml(
            {
                "format": "floorbot-world/1",
                "name": "plan",
                "start": [0.25, 0.05, 0],
                "floor_plan": {"image": "p.png", "resolution_m": 0.1},
            }
        )
    )
    raster = rasterize_world(world, resolution_m=0.01, margin_m=0.0)
    plan_id = next(i for i, o in enumerate(raster.objects) if o.kind == "plan")
    occupied = np.argwhere(raster.grid == plan_id)
    xs, ys = raster.cell_centre(occupied[:, 0], occupied[:, 1])
    assert len(occupied) == 100
    assert (xs.min(), xs.max()) == (pytest.approx(0.005), pytest.approx(0.095))
    assert (ys.min(), ys.max()) == (pytest.approx(0.105), pytest.approx(0.195))


def test_rotated_plan(tmp_path: Path, write_yaml: Callable[..., Path]) -> None:
    # a 1 x 2 plan (occupied, free) along its x, turned 90 deg: its x runs along world +y
    write_image(tmp_path / "p.png", [[0, 255]])
    world = World.from_file(
        write_yaml(
            {
                "format": "floorbot-world/1",
                "name": "plan",
                "start": [-0.05, 0.15, 0],
                "floor_plan": {"image": "p.png", "resolution_m": 0.1, "yaw_deg": 90},
            }
        )
    )
    raster = rasterize_world(world, resolution_m=0.01, margin_m=0.0)
    plan_id = next(i for i, o in enumerate(raster.objects) if o.kind == "plan")
    assert raster.object_at(-0.05, 0.05) == plan_id
    assert raster.object_at(-0.05, 0.15) == 0
    assert math.isclose(world.floor_plan.plan.origin_yaw_rad, math.pi / 2)  # type: ignore[union-attr]


@pytest.mark.skipif(not LSE.is_file(), reason="the shared LSE arena map is not available")
def test_the_lse_arena_loads(write_yaml: Callable[..., Path]) -> None:
    # its YAML names lse_arena.pgm, stored here with a prefix: the image override finds it
    world = World.from_file(
        write_yaml(
            {
                "format": "floorbot-world/1",
                "name": "lse",
                "start": [1.0, 1.0, 0.0],
                "floor_plan": {
                    "ros_map": str(LSE),
                    "image": str(LSE.with_name("roomba_stage_maps_lse_arena.pgm")),
                },
            }
        )
    )
    plan = world.floor_plan.plan  # type: ignore[union-attr]
    assert plan.occupancy.shape == (60, 80)
    assert plan.resolution_m == 0.05
    raster = rasterize_world(world)
    mask = raster.blocking_mask(0.12)
    assert raster.object_at(1.0, 1.0) == 0
    assert raster.object_at(0.01, 1.0) != 0  # the arena's border wall
    assert int(raster.grid[0, 0]) == OUTSIDE_ID
    assert 0.05 < mask.mean() < 0.5


def test_plain_images_treat_light_grey_as_an_obstacle(
    tmp_path: Path, write_yaml: Callable[..., Path]
) -> None:
    # IPA-style plans draw furniture in light grey: free only above 250 unless told otherwise
    write_image(tmp_path / "p.png", [[255, 251, 250, 211]])
    doc = {
        "format": "floorbot-world/1",
        "name": "plan",
        "start": [0.05, 0.05, 0],
        "floor_plan": {"image": "p.png", "resolution_m": 0.1},
    }
    plan = World.from_file(write_yaml(doc)).floor_plan.plan  # type: ignore[union-attr]
    assert plan.occupancy.tolist() == [[0, 0, UNKNOWN, UNKNOWN]]
    doc["floor_plan"]["free_thresh"] = 0.196  # type: ignore[index]
    plan = World.from_file(write_yaml(doc)).floor_plan.plan  # type: ignore[union-attr]
    assert plan.occupancy.tolist() == [[0, 0, 0, 0]]
