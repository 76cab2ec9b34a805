"""Crossings: floor mapped beyond a thin line is found and reached; a deep obstacle, a
small patch and a line already tried are not crossings."""

from __future__ import annotations

import math

import numpy as np
from planning_maps import RES, draw

from floorbot.geometry import Pose2D
from floorbot.planning.body import BodyModel
from floorbot.planning.coverage_grid import build_coverage_grid
from floorbot.planning.crossing import corridor_mask, find_crossing
from floorbot.planning.grid_frame import GridFrame

BODY = BodyModel()
ROOM = (100, 200)  # rows, cols at RES: 2 m x 4 m
START = Pose2D(0.6, 1.0, 0.0)


def room_with_line(x0: float, thickness_m: float) -> np.ndarray:
    """The room, cut in two by a wall-to-wall line at x0 [m] of ``thickness_m`` [m]."""
    return draw(*ROOM, [(x0, 0.0, x0 + thickness_m, 2.0)])


def test_a_one_cell_line_across_the_room_is_a_crossing_from_the_near_side() -> None:
    occ = room_with_line(2.0, RES)
    grid = build_coverage_grid(occ, GridFrame(RES), BODY)
    crossing = find_crossing(grid, START)
    assert crossing is not None
    sx, ex = crossing.start_xy[0], crossing.end_xy[0]
    assert sx < 2.0 < ex  # from this side of the line to the other
    assert abs(math.remainder(crossing.heading_rad, math.tau)) < math.radians(30)
    assert crossing.beyond > 6
    # the approach is reached over the grid: its last cell is where the drive starts
    anchors = grid.anchors_flat()
    last = crossing.path[-1] if crossing.path else crossing.entry_cell
    assert np.allclose(grid.frame.to_map(anchors[last]), crossing.start_xy)


def test_a_deep_obstacle_is_not_a_crossing() -> None:
    occ = room_with_line(1.8, 0.5)  # a half-metre deep block from wall to wall
    grid = build_coverage_grid(occ, GridFrame(RES), BODY)
    assert find_crossing(grid, START) is None


def test_a_line_tried_before_is_not_tried_again() -> None:
    occ = room_with_line(2.0, RES)
    grid = build_coverage_grid(occ, GridFrame(RES), BODY)
    first = find_crossing(grid, START)
    assert first is not None
    again = find_crossing(grid, START, tried=[first.middle_xy])
    assert again is None or math.dist(again.middle_xy, first.middle_xy) >= 0.4


def test_a_small_patch_beyond_is_not_worth_a_crossing() -> None:
    occ = room_with_line(3.55, RES)  # 0.4 m of floor beyond: hardly a cell to clean
    grid = build_coverage_grid(occ, GridFrame(RES), BODY)
    assert find_crossing(grid, START) is None


def test_nothing_beyond_when_the_room_is_whole() -> None:
    grid = build_coverage_grid(draw(*ROOM, []), GridFrame(RES), BODY)
    assert find_crossing(grid, START) is None


def test_corridor_mask_covers_the_strip_and_nothing_else() -> None:
    def cells_of(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.floor(y / RES).astype(np.int64), np.floor(x / RES).astype(np.int64)

    mask = corridor_mask((100, 100), cells_of, (0.5, 1.0), (1.5, 1.0), 0.1, RES)
    rows, cols = np.nonzero(mask)
    assert rows.min() * RES >= 0.88 and (rows.max() + 1) * RES <= 1.12
    assert cols.min() * RES >= 0.48 and (cols.max() + 1) * RES <= 1.52
    # the whole strip: every cell whose centre lies inside it
    assert mask[round(0.95 / RES), round(1.0 / RES)] and mask[round(1.05 / RES), round(1.45 / RES)]
