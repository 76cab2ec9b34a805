"""Transit legs drawn straight where the map allows: Dijkstra's 45° staircase becomes one
leg, a wall in the way keeps a corner, a start by a wall keeps its first leg, and lanes
are left as planned."""

from __future__ import annotations

import numpy as np
from planning_maps import RES, draw, plan_collisions

from floorbot.geometry import Pose2D
from floorbot.planning.body import BodyModel
from floorbot.planning.coverage_grid import CoverageGrid, build_coverage_grid
from floorbot.planning.dijkstra_coverage import plan_coverage
from floorbot.planning.graph import GraphLists, enter_grid, nearest_by_path
from floorbot.planning.grid_frame import GridFrame
from floorbot.planning.plan import CoveragePlan, PlanLeg, straighten_transits, transit_legs

BODY = BodyModel()


def staircase(grid: CoverageGrid, grid_start: Pose2D, goal_xy: tuple[float, float]) -> CoveragePlan:
    """The transit legs of ``grid``'s shortest path from ``grid_start`` to the cell holding
    ``goal_xy``, as the explore plans make them."""
    entry = enter_grid(grid, grid_start)
    assert entry is not None
    goal = np.zeros(grid.traversable.size, dtype=np.bool_)
    i, j = grid.cell_of_uv(grid.frame.to_grid(np.array(goal_xy)))
    goal[int(i) * grid.shape[1] + int(j)] = True
    turn_cells = grid.turn_cell.reshape(-1) & grid.traversable.reshape(-1)
    path = nearest_by_path(GraphLists.of(grid), entry.cell, goal, turn_cells)
    assert path
    return CoveragePlan(grid_start, transit_legs(grid, entry.start_uv, [entry.cell, *path]),
                        "explore")  # fmt: skip


def test_a_staircase_across_an_open_room_becomes_one_straight_leg() -> None:
    occ = draw(150, 200, [])  # 3 m x 4 m, walls round the edge
    grid = build_coverage_grid(occ, GridFrame(RES), BODY)
    start = Pose2D(0.6, 0.6, 0.0)
    plan = staircase(grid, start, (3.3, 2.0))  # an angle no heading of the grid's has
    assert len(plan.legs) >= 3  # the staircase: corners where the robot turns in place
    legs = straighten_transits(grid, plan.legs)
    assert len(legs) < len(plan.legs)
    assert len(legs) <= 2  # at most the leg onto the grid, then straight to the goal
    assert np.allclose(legs[0].start_xy, plan.legs[0].start_xy)
    assert np.allclose(legs[-1].end_xy, plan.legs[-1].end_xy)
    assert all(leg.kind == "transit" and not leg.cells for leg in legs)
    straight = CoveragePlan(start, legs, "explore")
    assert plan_collisions(grid, straight) == []
    assert straight.length_m < plan.length_m


def test_a_wall_between_keeps_a_corner_and_no_leg_touches_it() -> None:
    # a wall from the bottom up to 2 m, between the start (left) and the goal (right)
    occ = draw(150, 200, [(1.9, 0.0, 2.1, 2.0)])
    grid = build_coverage_grid(occ, GridFrame(RES), BODY)
    start = Pose2D(0.6, 0.6, 0.0)
    plan = staircase(grid, start, (3.3, 0.6))
    legs = straighten_transits(grid, plan.legs)
    assert 2 <= len(legs) < len(plan.legs)  # round the wall's end: a corner at least
    assert plan_collisions(grid, CoveragePlan(start, legs, "explore")) == []
    # every leg is turn-safe all along, or one of the planner's own
    own = {(leg.start_xy, leg.end_xy) for leg in plan.legs}
    for leg in legs:
        a, b = grid.frame.to_grid(np.array([leg.start_xy, leg.end_xy]))
        assert grid.segments_turn_safe(a[None], b[None])[0] or (leg.start_xy, leg.end_xy) in own


def test_a_leg_from_a_place_that_is_not_turn_safe_is_kept() -> None:
    occ = draw(150, 200, [])
    grid = build_coverage_grid(occ, GridFrame(RES), BODY)
    # from beside the left wall (12 cm from it: the body fits, but cannot turn there)
    by_wall = (0.15, 1.0)
    assert not grid.segments_turn_safe(grid.frame.to_grid(np.array([by_wall]))[:1],
                                       grid.frame.to_grid(np.array([by_wall]))[:1])[0]  # fmt: skip
    legs = (
        PlanLeg(by_wall, (0.6, 1.0), "transit"),
        PlanLeg((0.6, 1.0), (0.9, 1.3), "transit"),
        PlanLeg((0.9, 1.3), (1.2, 1.3), "transit"),
    )
    out = straighten_transits(grid, legs)
    assert out[0] == legs[0]
    assert len(out) == 2 and np.allclose(out[1].end_xy, (1.2, 1.3))


def test_lanes_and_reverse_legs_stay_as_planned() -> None:
    occ = draw(100, 150, [])
    grid = build_coverage_grid(occ, GridFrame(RES), BODY)
    plan = plan_coverage(grid, Pose2D(0.6, 0.6, 0.0))
    assert any(leg.kind == "lane" for leg in plan.legs)
    legs = straighten_transits(grid, plan.legs)
    kept = [leg for leg in legs if leg.kind != "transit"]
    assert kept == [leg for leg in plan.legs if leg.kind != "transit"]
    assert sum(len(leg.cells) for leg in legs) == sum(len(leg.cells) for leg in plan.legs)
    reverse = (PlanLeg((1.0, 1.0), (0.8, 1.0), "transit", reverse=True),
               PlanLeg((0.8, 1.0), (0.8, 0.8), "transit"))  # fmt: skip
    assert straighten_transits(grid, reverse) == reverse
    assert straighten_transits(grid, ()) == ()
