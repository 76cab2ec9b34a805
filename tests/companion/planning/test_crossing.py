"""Crossings: floor mapped beyond a thin line is found and reached; a deep obstacle, a
small patch and a line already tried are not crossings."""

from __future__ import annotations

import math

import numpy as np
from planning_maps import RES, draw

from floorbot.geometry import Pose2D
from floorbot.planning.body import BodyModel
from floorbot.planning.coverage_grid import build_coverage_grid
from floorbot.planning.crossing import CrossingParams, corridor_mask, edge_through, find_crossing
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
    crossing = find_crossing(grid, occ >= 100, START)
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
    assert find_crossing(grid, occ >= 100, START) is None


def test_a_line_tried_before_is_not_tried_again() -> None:
    occ = room_with_line(2.0, RES)
    grid = build_coverage_grid(occ, GridFrame(RES), BODY)
    first = find_crossing(grid, occ >= 100, START)
    assert first is not None
    again = find_crossing(grid, occ >= 100, START, tried=[first.middle_xy])
    assert again is None or math.dist(again.middle_xy, first.middle_xy) >= 0.4


def test_a_small_patch_beyond_is_not_worth_a_crossing() -> None:
    occ = room_with_line(3.55, RES)  # 0.4 m of floor beyond: hardly a cell to clean
    grid = build_coverage_grid(occ, GridFrame(RES), BODY)
    assert find_crossing(grid, occ >= 100, START) is None


def test_nothing_beyond_when_the_room_is_whole() -> None:
    occ = draw(*ROOM, [])
    grid = build_coverage_grid(occ, GridFrame(RES), BODY)
    assert find_crossing(grid, occ >= 100, START) is None


def legs_across(x0: float, pitch_m: float, leg_m: float = 0.04) -> np.ndarray:
    """The room, cut at x0 [m] by a row of square legs ``leg_m`` wide every ``pitch_m``
    [m] from wall to wall: furniture the body does not fit between."""
    legs = [(x0, y, x0 + leg_m, y + leg_m) for y in np.arange(0.0, 2.0, pitch_m)]
    return draw(*ROOM, legs)


def test_a_row_of_legs_too_close_for_the_body_is_not_a_crossing() -> None:
    occ = legs_across(2.0, 0.2)  # 16 cm between legs
    grid = build_coverage_grid(occ, GridFrame(RES), BODY)
    assert len(np.unique(grid.component[grid.component >= 0])) == 2  # the legs cut the room
    assert find_crossing(grid, occ >= 100, START) is None


def test_a_way_the_body_drove_between_the_legs_is_a_crossing() -> None:
    occ = legs_across(2.0, 0.2)
    grid = build_coverage_grid(occ, GridFrame(RES), BODY)
    driven = np.zeros(occ.shape, dtype=np.bool_)
    driven[round(1.0 / RES) : round(1.3 / RES), :] = True  # a lane the axle drove, 30 cm
    crossing = find_crossing(grid, occ >= 100, START, driven=driven)
    assert crossing is not None and crossing.driven
    assert crossing.start_xy[0] < 2.0 < crossing.end_xy[0]
    assert all(1.0 <= y <= 1.3 for y in (crossing.start_xy[1], crossing.end_xy[1]))
    elsewhere = np.zeros_like(driven)
    elsewhere[round(1.0 / RES) : round(1.3 / RES), : round(1.9 / RES)] = True  # not past it
    assert find_crossing(grid, occ >= 100, START, driven=elsewhere) is None


def test_a_marking_with_holes_is_still_a_line() -> None:
    occ = room_with_line(2.0, RES)
    occ[np.arange(occ.shape[0]) % 5 == 0, round(2.0 / RES)] = 0  # a hole every 10 cm
    grid = build_coverage_grid(occ, GridFrame(RES), BODY)
    assert find_crossing(grid, occ >= 100, START) is not None


def test_edge_through_tells_a_line_from_a_leg_and_a_gap() -> None:
    frame, params = GridFrame(RES), CrossingParams()
    occ = np.zeros((100, 100), dtype=np.bool_)
    occ[10:90, 50] = True  # a 1.6 m line at x = 1.0 m
    occ[45:48, 20:23] = True  # a 6 cm leg at (0.43, 0.93)
    across_line = (np.array([0.7, 1.0]), np.array([1.3, 1.1]))
    along_line = (np.array([1.01, 0.3]), np.array([1.01, 1.5]))
    over_leg = (np.array([0.2, 0.93]), np.array([0.7, 0.93]))
    beside_leg = (np.array([0.2, 1.2]), np.array([0.7, 1.2]))
    assert edge_through(occ, frame, *across_line, params)
    assert not edge_through(occ, frame, *along_line, params)  # along it is not across
    assert not edge_through(occ, frame, *over_leg, params)
    assert not edge_through(occ, frame, *beside_leg, params)  # nothing met
    short = np.zeros_like(occ)
    short[40:55, 50] = True  # 0.3 m: shorter than edge_min_m
    assert not edge_through(short, frame, *across_line, params)
    at_end = (np.array([0.7, 1.78]), np.array([1.3, 1.78]))  # its last cell, row 89
    assert not edge_through(occ, frame, *at_end, params)  # the corner of a face
    near_end = (np.array([0.7, 1.5]), np.array([1.3, 1.5]))  # 0.3 m from its end
    assert edge_through(occ, frame, *near_end, params)


def test_corridor_mask_covers_the_strip_and_nothing_else() -> None:
    def cells_of(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.floor(y / RES).astype(np.int64), np.floor(x / RES).astype(np.int64)

    mask = corridor_mask((100, 100), cells_of, (0.5, 1.0), (1.5, 1.0), 0.1, RES)
    rows, cols = np.nonzero(mask)
    assert rows.min() * RES >= 0.88 and (rows.max() + 1) * RES <= 1.12
    assert cols.min() * RES >= 0.48 and (cols.max() + 1) * RES <= 1.52
    # the whole strip: every cell whose centre lies inside it
    assert mask[round(0.95 / RES), round(1.0 / RES)] and mask[round(1.05 / RES), round(1.45 / RES)]
