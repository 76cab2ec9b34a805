"""Small holes in the robot's map: unknown patches ringed by free floor are free for the
planner; anything that touches an obstacle, or goes on, stays unknown."""

from __future__ import annotations

import dataclasses

import numpy as np

from floorbot.control.coverage import CoverageParams, CoverageStrategy
from floorbot.control.navigation import Navigation
from floorbot.geometry import Pose2D
from floorbot.mapping.map_file import FREE, OCCUPIED, UNKNOWN, fill_small_holes
from floorbot.planning.coverage_grid import coverage_grid_from_plan
from floorbot.robot_profile import MotionConstants, RobotProfile

PROFILE = RobotProfile(measured_motion=MotionConstants(0.3, 0.3, 3.0, 3.0))


def open_floor() -> np.ndarray:
    occupancy = np.full((20, 20), FREE, dtype=np.int8)
    occupancy[0, :] = UNKNOWN  # the edge of what was seen: unknown that goes on
    return occupancy


def test_a_patch_ringed_by_free_floor_is_free() -> None:
    occupancy = open_floor()
    occupancy[5:7, 5:8] = UNKNOWN  # 6 cells
    out = fill_small_holes(occupancy, 6)
    assert (out[5:7, 5:8] == FREE).all()
    assert (out[0, :] == UNKNOWN).all()  # 20 cells: not a hole
    assert (occupancy[5:7, 5:8] == UNKNOWN).all()  # the input is left as it was


def test_a_patch_bigger_than_the_limit_stays() -> None:
    occupancy = open_floor()
    occupancy[5:7, 5:9] = UNKNOWN  # 8 cells
    assert (fill_small_holes(occupancy, 6)[5:7, 5:9] == UNKNOWN).all()


def test_a_patch_beside_an_obstacle_stays() -> None:
    occupancy = open_floor()
    occupancy[10, 10] = OCCUPIED  # a leg the camera saw ...
    occupancy[10, 11] = UNKNOWN  # ... and the cell behind it
    occupancy[11, 12] = UNKNOWN  # diagonally on from that one: the same patch
    out = fill_small_holes(occupancy, 6)
    assert out[10, 11] == UNKNOWN and out[11, 12] == UNKNOWN
    assert out[10, 10] == OCCUPIED


def test_a_patch_diagonal_to_the_unknown_beyond_stays() -> None:
    occupancy = open_floor()
    occupancy[1, 3] = UNKNOWN  # touches row 0 diagonally: part of what goes on
    assert fill_small_holes(occupancy, 6)[1, 3] == UNKNOWN


def test_zero_turns_it_off() -> None:
    occupancy = open_floor()
    occupancy[5, 5] = UNKNOWN
    assert fill_small_holes(occupancy, 0)[5, 5] == UNKNOWN


def corridor_with_a_hole(hole_max_cells: int) -> tuple[int, int]:
    """A 0.6 m corridor the camera saw free but for a 3-cell hole in its middle: the
    coverage grid's components (their count) and target cells."""
    nav = Navigation(PROFILE, start=Pose2D(0.8, 1.0, 0.0))
    grid = nav.map
    rows, cols = grid.cells_of(np.array([0.3, 3.3]), np.array([0.7, 1.3]))
    grid.log_odds[rows[0] : rows[1], cols[0] : cols[1]] = -grid.params.clamp
    r, c = grid.cells_of(np.array([1.8]), np.array([1.0]))
    grid.log_odds[r[0], c[0] - 1 : c[0] + 2] = 0.0
    params = dataclasses.replace(CoverageParams(), hole_max_cells=hole_max_cells)
    strategy = CoverageStrategy(nav, PROFILE, params)
    cells = coverage_grid_from_plan(strategy._planning_map(), strategy.body)
    component = cells.component[cells.target.reshape(-1)]
    return len(np.unique(component)), int(cells.target.sum())


def test_the_planner_sees_one_corridor_where_the_map_has_a_hole() -> None:
    parts_with_hole, targets_with_hole = corridor_with_a_hole(0)
    parts, targets = corridor_with_a_hole(6)
    assert parts_with_hole == 2  # the hole, inflated by the body, cuts the corridor
    assert parts == 1
    assert targets > targets_with_hole
