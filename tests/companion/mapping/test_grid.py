"""The occupancy grid's inverse sensor model (floorbot.mapping.grid)."""

import numpy as np
import pytest

from floorbot.geometry import Pose2D
from floorbot.mapping.grid import GridParams, OccupancyGrid
from floorbot.perception import VirtualScan

AT_ORIGIN = Pose2D(0.0, 0.0, 0.0)


def ray(range_m: float, known: bool = True) -> VirtualScan:
    """One ray along +x from the robot's centre, max range 2.5 m."""
    return VirtualScan((0.0, 0.0), np.zeros(1), np.array([range_m]), np.array([known]), 2.5)


def evidence_at(grid: OccupancyGrid, x_m: float) -> float:
    rows, cols = grid.cells_of(np.array([x_m]), np.array([0.0]))
    return float(grid.log_odds[rows[0], cols[0]])


def test_a_ray_clears_to_its_hit_and_marks_the_hit() -> None:
    grid = OccupancyGrid()
    grid.update(ray(1.0), AT_ORIGIN)
    assert evidence_at(grid, 0.5) == pytest.approx(GridParams().l_free)
    assert evidence_at(grid, 1.01) == pytest.approx(GridParams().l_hit)
    assert evidence_at(grid, 1.2) == 0.0  # behind the hit: nothing known


def test_one_phantom_hit_is_not_an_obstacle_two_are() -> None:
    grid = OccupancyGrid()
    grid.update(ray(1.0), AT_ORIGIN)
    assert not grid.occupied().any()
    grid.update(ray(1.0), AT_ORIGIN)
    assert grid.occupied().sum() == 1


def test_an_unknown_ray_clears_to_where_the_floor_was_seen_and_marks_nothing() -> None:
    grid = OccupancyGrid()
    grid.update(ray(0.8, known=False), AT_ORIGIN)
    assert evidence_at(grid, 0.5) < 0
    assert not (grid.log_odds > 0).any()


def test_a_clear_ray_clears_no_farther_than_free_range() -> None:
    grid = OccupancyGrid()
    grid.update(ray(2.5), AT_ORIGIN)  # nothing seen up to the max range
    assert evidence_at(grid, 1.5) < 0
    assert evidence_at(grid, 1.7) == 0.0
    assert not (grid.log_odds > 0).any()
