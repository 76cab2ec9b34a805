"""The comparison planners (boustrophedon, wavefront, Spiral-STC) on hand-drawn grids."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from planning_maps import RES, draw

from floorbot.geometry import Pose2D
from floorbot.planning.body import BodyModel
from floorbot.planning.boustrophedon import plan_boustrophedon
from floorbot.planning.coverage_grid import CoverageGrid, build_coverage_grid
from floorbot.planning.grid_frame import GridFrame
from floorbot.planning.metrics import rotation_profile
from floorbot.planning.plan import CoveragePlan
from floorbot.planning.spiral_stc import plan_spiral_stc
from floorbot.planning.wavefront import plan_wavefront

SMALL = BodyModel.disc(0.05, 0.2)
PLANNERS = [plan_boustrophedon, plan_wavefront, plan_spiral_stc]


def open_block(rows: int, cols: int) -> CoverageGrid:
    return build_coverage_grid(
        np.zeros((10 * rows, 10 * cols), dtype=np.int8), GridFrame(RES), SMALL
    )


def visited(plan: CoveragePlan) -> set[tuple[int, int]]:
    return set(plan.cells())


def test_boustrophedon_sweeps_a_block_in_parallel_lanes() -> None:
    grid = open_block(4, 6)
    plan = plan_boustrophedon(grid, Pose2D(0.1, 0.1, 0.0))
    assert len(plan.cells()) == 24 == len(visited(plan))
    assert plan.length_m == pytest.approx(23 * 0.2)
    # lanes along the short side (4 cells) are one option, along the long side the other:
    # both are 23 steps, so the shorter plan is either, with 2 turns per lane change
    turns = rotation_profile(plan)
    assert sum(t > math.radians(30) for t in turns) in (2 * 3, 2 * 5 + 1)


def test_spiral_stc_goes_round_its_spanning_tree_once() -> None:
    grid = open_block(4, 4)  # 2 x 2 mega cells
    plan = plan_spiral_stc(grid, Pose2D(0.1, 0.1, 0.0))
    assert len(plan.cells()) == 16 == len(visited(plan))
    assert plan.length_m == pytest.approx(15 * 0.2)


def test_wavefront_ends_at_its_goal_far_from_the_start() -> None:
    grid = open_block(3, 5)
    plan = plan_wavefront(grid, Pose2D(0.1, 0.1, 0.0))
    assert len(visited(plan)) == 15
    # the goal is a cell farthest from the start (4 steps away, diagonals counting one)
    assert plan.legs[-1].end_xy[0] == pytest.approx(0.9)


@pytest.mark.parametrize("planner", PLANNERS)
def test_every_turn_cell_is_covered_and_nothing_hit(
    planner: Callable[[CoverageGrid, Pose2D], CoveragePlan], collisions: Callable[..., list[str]]
) -> None:
    occ = draw(100, 150, [(0.8, 0.5, 1.2, 1.1), (2.0, 1.2, 2.3, 2.0)])
    grid = build_coverage_grid(occ, GridFrame(RES), BodyModel())
    plan = planner(grid, Pose2D(0.4, 0.4, 0.0))
    turn_cells = {tuple(c) for c in np.argwhere(grid.turn_cell & grid.traversable & grid.target)}
    assert turn_cells <= visited(plan)
    assert collisions(grid, plan) == []
