"""Zones: the floorbot-zones/1 loader and what the plan makes of them."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from planning_maps import RES, draw

from floorbot.errors import FileFormatError
from floorbot.geometry import Pose2D
from floorbot.mapping.map_file import OccupancyPlan
from floorbot.planning.body import BodyModel
from floorbot.planning.coverage_grid import coverage_grid_from_plan
from floorbot.planning.dijkstra_coverage import plan_coverage
from floorbot.planning.zones import Zone, ZoneSet

ZONES = {
    "format": "floorbot-zones/1",
    "no_go": [{"name": "bowls", "rectangle": {"min": [1.0, 0.6], "max": [1.6, 1.4]}}],
    "clean": [{"name": "left", "polygon": [[0.1, 0.1], [1.9, 0.1], [1.9, 1.9], [0.1, 1.9]]}],
}


def room_plan() -> OccupancyPlan:
    occupancy = draw(100, 150, [])
    occupancy.setflags(write=False)
    return OccupancyPlan(occupancy, RES, 0.0, 0.0, 0.0, Path("room.png"))


def test_a_zones_file_loads_and_round_trips(
    write_yaml: Callable[..., Path], tmp_path: Path
) -> None:
    zones = ZoneSet.from_file(write_yaml(ZONES, "zones.yaml"))
    assert [z.name for z in zones.no_go] == ["bowls"]
    assert zones.no_go[0].polygon == ((1.0, 0.6), (1.6, 0.6), (1.6, 1.4), (1.0, 1.4))
    assert zones.clean[0].polygon[2] == (1.9, 1.9)
    zones.to_file(tmp_path / "again.yaml")
    again = ZoneSet.from_file(tmp_path / "again.yaml")
    assert again.no_go[0].polygon == zones.no_go[0].polygon
    assert again.clean[0].polygon == zones.clean[0].polygon
    assert ZoneSet.from_file(write_yaml({"format": "floorbot-zones/1"}, "empty.yaml")).zones() == ()


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"format": "floorbot-zone/1"}, "format: expected 'floorbot-zones/1'"),
        ({"no_go": [{"name": "x"}]}, "no_go[0]: expected exactly one of rectangle"),
        (
            {
                "no_go": [
                    {
                        "rectangle": {"min": [0, 0], "max": [1, 1]},
                        "polygon": [[0, 0], [1, 0], [1, 1]],
                    }
                ]
            },
            "no_go[0]: expected exactly one of",
        ),
        (
            {"no_go": [{"rectangle": {"min": [1, 1], "max": [0.5, 2]}}]},
            "no_go[0].rectangle.max: expected a corner above and right",
        ),
        (
            {"no_go": [{"rectangle": {"min": [1, 1]}}]},
            "no_go[0].rectangle.max: expected a list of 2 numbers",
        ),
        (
            {"clean": [{"polygon": [[0, 0], [1, 0]]}]},
            "clean[0].polygon: expected a list of at least 3",
        ),
        (
            {"clean": [{"polygon": [[0, 0], [1, 0], [2, 0]]}]},
            "clean[0].polygon: expected a polygon enclosing",
        ),
        (
            {"clean": [{"polygon": [[0, 0], [1, "a"], [2, 0]]}]},
            "clean[0].polygon[1]: expected an [x, y] point",
        ),
        (
            {"no_go": [{"rectangle": {"min": [0, 0], "max": [1, 1]}, "colour": 3}]},
            "no_go[0].colour: expected a known key",
        ),
        ({"keep_out": []}, "keep_out: expected a known key"),
    ],
)
def test_bad_zone_files_name_the_file_the_key_and_the_expectation(
    write_yaml: Callable[..., Path], change: dict[str, object], message: str
) -> None:
    path = write_yaml({**ZONES, **change}, "zones.yaml")
    with pytest.raises(FileFormatError) as err:
        ZoneSet.from_file(path)
    assert str(err.value).startswith(f"{path}: ")
    assert message in str(err.value)


def test_a_zone_outside_the_map_is_a_clear_error(write_yaml: Callable[..., Path]) -> None:
    data = {**ZONES, "clean": [{"name": "far", "polygon": [[0.5, 0.5], [4.0, 0.5], [0.5, 1.5]]}]}
    path = write_yaml(data, "zones.yaml")
    zones = ZoneSet.from_file(path)
    with pytest.raises(FileFormatError) as err:
        zones.check_inside(room_plan().corners())
    assert str(err.value) == (
        f"{path}: clean[0].polygon[1]: expected a zone inside the map (x 0..3 m, y 0..2 m), "
        "found [4.0, 0.5]"
    )
    ZoneSet.from_file(write_yaml(ZONES, "ok.yaml")).check_inside(room_plan().corners())


def test_the_plan_stays_out_of_no_go_zones_and_cleans_only_clean_zones() -> None:
    plan_map = room_plan()
    zones = ZoneSet(
        no_go=(Zone.box("no_go", "bowls", (1.0, 0.6), (1.6, 1.4)),),
        clean=(Zone.box("clean", "left", (0.1, 0.1), (1.9, 1.9)),),
    )
    grid = coverage_grid_from_plan(plan_map, BodyModel(), zones=zones)
    plan = plan_coverage(grid, Pose2D(0.5, 0.5, 0.0))
    assert plan.legs
    points = []
    for leg in plan.legs:
        a, b = np.array(leg.start_xy), np.array(leg.end_xy)
        points.append(a + np.linspace(0, 1, max(2, int(leg.length_m / 0.005)))[:, None] * (b - a))
    pts = np.vstack(points)
    no_go = zones.no_go[0]
    assert not no_go.contains(pts).any()
    # the robot's body keeps out too: no point within half its width of the zone
    x, y = pts[:, 0], pts[:, 1]
    gap = np.maximum.reduce([1.0 - x, x - 1.6, 0.6 - y, y - 1.4])
    assert gap.min() >= 0.09
    # cleaned cells all in the clean zone
    cells = np.array(plan.cells())
    centres = grid.frame.to_map(grid.cell_centre_uv(cells[:, 0], cells[:, 1]))
    lanes = np.array([c for leg in plan.legs if leg.kind == "lane" for c in leg.cells])
    lane_centres = grid.frame.to_map(grid.cell_centre_uv(lanes[:, 0], lanes[:, 1]))
    assert zones.clean_contains(lane_centres).all()
    assert centres[:, 0].max() < 2.1
    # and every target in the zone is cleaned
    targets = {tuple(c) for c in np.argwhere(grid.target)}
    assert targets <= set(plan.cells())
