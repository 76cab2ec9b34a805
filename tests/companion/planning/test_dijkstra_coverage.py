"""Dijkstra coverage: exact plans on hand-drawn grids, invariants on random maps, replanning."""

from __future__ import annotations

import math
from collections.abc import Callable

import cv2
import numpy as np
import pytest
from numpy.typing import NDArray
from planning_maps import RES, draw

from floorbot.geometry import Pose2D
from floorbot.planning.body import BodyModel
from floorbot.planning.coverage_grid import CoverageGrid, build_coverage_grid
from floorbot.planning.dijkstra_coverage import BOXED_IN_MIN_CELLS, plan_coverage, replan_coverage
from floorbot.planning.grid_frame import GridFrame
from floorbot.planning.metrics import rotation_profile
from floorbot.planning.plan import BOXED_IN, CoveragePlan

# a small round robot on 0.2 m cells: the cell centres of an open block are all turn-safe
SMALL = BodyModel.disc(0.05, 0.2)


def open_block(rows: int, cols: int) -> CoverageGrid:
    """``rows`` x ``cols`` coverage cells of 0.2 m, all free (the map edge is the wall)."""
    occ = np.zeros((10 * rows, 10 * cols), dtype=np.int8)
    return build_coverage_grid(occ, GridFrame(RES), SMALL)


def cells_visited(grid: CoverageGrid, plan: CoveragePlan) -> set[int]:
    cols = grid.shape[1]
    return {i * cols + j for i, j in plan.cells()}


def test_an_open_block_is_covered_in_long_lanes_exactly_once() -> None:
    grid = open_block(4, 6)
    assert grid.traversable.all()
    start = Pose2D(0.1, 0.1, 0.0)  # the centre of cell (0, 0), facing +x along the long side
    plan = plan_coverage(grid, start, edge_pass=False)
    # the optimum: 4 lanes of 6 cells, 23 steps of 0.2 m, a U-turn (two 90° turns) per lane
    assert plan.length_m == pytest.approx(23 * 0.2)
    assert len(plan.cells()) == 24 == len(set(plan.cells()))
    turns = rotation_profile(plan)
    assert len(turns) == 1 + 6 and turns[0] == 0.0
    assert turns[1:] == pytest.approx([math.pi / 2] * 6)
    assert [leg.kind for leg in plan.legs] == ["lane"] * 7
    assert plan.unreached == 0 and plan.purpose == "clean"


def test_a_one_cell_corridor_is_driven_end_to_end() -> None:
    # a U of cells 0.2 m wide: up the left column, along the top row, down the right column
    occ = np.full((50, 50), 100, dtype=np.int8)
    occ[0:50, 0:10] = 0
    occ[40:50, 0:50] = 0
    occ[0:50, 40:50] = 0
    grid = build_coverage_grid(occ, GridFrame(RES), SMALL)
    assert int(grid.traversable.sum()) == 13
    plan = plan_coverage(grid, Pose2D(0.1, 0.1, math.pi / 2), edge_pass=False)
    assert len(plan.cells()) == 13 == len(set(plan.cells()))
    assert plan.length_m == pytest.approx(12 * 0.2)
    assert rotation_profile(plan) == pytest.approx([0.0, math.pi / 2, math.pi / 2])


def test_a_ring_round_a_pillar_is_covered() -> None:
    occ = np.zeros((50, 50), dtype=np.int8)
    occ[22:28, 22:28] = 100
    grid = build_coverage_grid(occ, GridFrame(RES), SMALL)
    assert int(grid.traversable.sum()) == 24
    plan = plan_coverage(grid, Pose2D(0.1, 0.1, 0.0), edge_pass=False)
    assert cells_visited(grid, plan) == set(np.nonzero(grid.traversable.reshape(-1))[0].tolist())
    assert len(plan.cells()) == 24  # each cleaned once


def test_the_start_cell_is_reached_from_an_off_grid_pose() -> None:
    grid = open_block(3, 3)
    plan = plan_coverage(grid, Pose2D(0.13, 0.12, math.pi / 2), edge_pass=False)
    # the first leg drives from the pose to a nearby anchor (the one ahead: turning costs),
    # cleaning that cell and going on
    first = plan.legs[0]
    assert first.start_xy == pytest.approx((0.13, 0.12))
    assert first.cells[0] == (1, 0)
    assert first.heading_rad == pytest.approx(math.atan2(0.3 - 0.12, 0.1 - 0.13))
    assert len(set(plan.cells())) == 9


def test_nothing_to_reach_from_inside_an_obstacle() -> None:
    grid = open_block(3, 3)
    occ = np.zeros((30, 30), dtype=np.int8)
    occ[10:20, 10:20] = 100
    grid = build_coverage_grid(occ, GridFrame(RES), SMALL)
    plan = plan_coverage(grid, Pose2D(0.3, 0.3, 0.0))
    assert plan.purpose == "stuck" and not plan.legs


def _random_map(seed: int) -> NDArray[np.int8]:
    rng = np.random.default_rng(seed)
    boxes = []
    for _ in range(rng.integers(3, 7)):
        x, y = rng.uniform(0.2, 2.6), rng.uniform(0.2, 1.6)
        w, h = rng.uniform(0.05, 0.6), rng.uniform(0.05, 0.6)
        boxes.append((x, y, x + w, y + h))
    return draw(100, 150, boxes)


def _inflated(occ: np.ndarray, radius_m: float) -> np.ndarray:
    """Fine cells whose centre is nearer than ``radius_m`` to a blocked cell's edge, by
    OpenCV's exact distance transform (not the planner's scipy one)."""
    free = (occ == 0).astype(np.uint8)
    free = cv2.copyMakeBorder(free, 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=0)
    distance = np.asarray(cv2.distanceTransform(free, cv2.DIST_L2, cv2.DIST_MASK_PRECISE))
    inflated: np.ndarray = (distance[1:-1, 1:-1] - 0.5) * RES < radius_m - 1e-6
    return inflated


@pytest.mark.parametrize("seed", range(6))
def test_random_maps_every_reachable_cell_visited_nothing_hit(
    seed: int, collisions: Callable[..., list[str]]
) -> None:
    occ = _random_map(seed)
    body = BodyModel()
    grid = build_coverage_grid(occ, GridFrame(RES), body)
    free_cells = np.argwhere(grid.turn_cell & grid.traversable)
    i, j = free_cells[len(free_cells) // 2]
    u, v = grid.anchor_uv[i, j]
    plan = plan_coverage(grid, Pose2D(float(u), float(v), 0.0))
    visited = cells_visited(grid, plan)
    start_cell = int(i) * grid.shape[1] + int(j)
    component = grid.component == grid.component[start_cell]
    turn_targets = set(
        np.nonzero(component & grid.turn_cell.reshape(-1) & grid.target.reshape(-1))[0].tolist()
    )
    assert turn_targets <= visited
    # nobleo's check: flood fill the turn-safe space from the start (4-connected, its own
    # labelling); the cells it reaches are cleaned, bar a few whose anchors cannot be joined
    _, labels = cv2.connectedComponents(grid.turn_safe.astype(np.uint8), connectivity=4)
    row, col = grid.frame.fine_cell(np.array([u, v]))
    flood = labels == labels[int(row), int(col)]
    ci, cj = grid.cell_of_uv(grid.frame.fine_centre(*np.nonzero(flood)))
    touched = set((ci * grid.shape[1] + cj).tolist())
    assert len(touched & visited) >= 0.95 * len(touched)
    # no lane or transit point inside the obstacles inflated by the lane clearance, no edge
    # point inside those inflated by the edge clearance, and the body never on a blocked cell
    lane_inflated = _inflated(occ, grid.lane_clearance_m - RES * math.sqrt(0.5))
    edge_inflated = _inflated(occ, body.edge_clearance_m(RES) - RES)
    for leg in plan.legs:
        a, b = np.array(leg.start_xy), np.array(leg.end_xy)
        n = max(2, int(leg.length_m / (RES / 3)) + 1)
        pts = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
        r, c = grid.frame.fine_cell(pts)
        inflated = edge_inflated if leg.kind in ("edge", "approach") else lane_inflated
        assert not inflated[r, c].any(), f"{leg.kind} leg {leg.start_xy} -> {leg.end_xy}"
    assert collisions(grid, plan) == []


def test_replanning_round_a_new_obstacle(collisions: Callable[..., list[str]]) -> None:
    occ = draw(100, 150, [])
    grid = build_coverage_grid(occ, GridFrame(RES), BodyModel())
    plan = plan_coverage(grid, Pose2D(0.4, 0.4, 0.0), edge_pass=False)
    cells = plan.cells()
    done = cells[: len(cells) // 3]
    covered = np.zeros(grid.shape, dtype=bool)
    for i, j in done:
        covered[i, j] = True
    # a box turns up in the part not cleaned yet
    occ2 = occ.copy()
    occ2[60:80, 70:100] = 100
    grid2 = build_coverage_grid(occ2, GridFrame(RES), BodyModel())
    u, v = grid.anchor_uv[done[-1]]
    pose = Pose2D(float(u), float(v), 0.0)
    replan = replan_coverage(grid2, pose, covered, edge_pass=False)
    again = {c for c in replan.cells()}
    left = {tuple(c) for c in np.argwhere(grid2.target & ~covered)}
    cols = grid2.shape[1]
    start = grid2.component[int(grid2.cell_of_uv(np.array([u, v]))[0]) * cols]
    assert left - again <= {c for c in left if grid2.component[c[0] * cols + c[1]] != start}
    assert not (again & {tuple(c) for c in done})
    assert collisions(grid2, replan) == []
    # the cells under the box are not visited
    box_cells = {
        (i, j)
        for i, j in again
        if 1.2 <= (i + 0.5) * 0.16 <= 1.6 and 1.4 <= (j + 0.5) * 0.16 <= 2.0
    }
    assert not box_cells


def test_cells_found_unreachable_are_left_out() -> None:
    grid = build_coverage_grid(draw(100, 150, []), GridFrame(RES), BodyModel())
    gone = np.zeros(grid.shape, dtype=bool)
    gone[5:8, 8:11] = True
    plan = plan_coverage(grid.without_cells(gone), Pose2D(0.4, 0.4, 0.0), edge_pass=False)
    assert not ({tuple(c) for c in np.argwhere(gone)} & set(plan.cells()))


def _two_rooms(right_room_cols: int) -> CoverageGrid:
    """A 6x6-cell room on the left, a wall, a room ``right_room_cols`` cells wide on the
    right (no door: the robot's map drew the wall across it)."""
    occ = np.zeros((60, 80 + 10 * right_room_cols), dtype=np.int8)
    occ[:, 60:80] = 100
    return build_coverage_grid(occ, GridFrame(RES), SMALL)


def _left_room_covered(grid: CoverageGrid) -> NDArray[np.bool_]:
    covered = np.zeros(grid.shape, dtype=bool)
    covered[:, :6] = True  # the left room's cells (the 0.2 m cells left of the wall)
    return covered & grid.target


def test_nothing_left_is_done_without_legs() -> None:
    grid = open_block(3, 4)
    plan = plan_coverage(grid, Pose2D(0.1, 0.1, 0.0), covered=grid.target.copy(), edge_pass=False)
    # a plan of the way onto the grid alone would be "arrived" at once and made again for ever
    assert plan.purpose == "done" and not plan.legs


def test_floor_left_only_where_no_path_goes_is_boxed_in() -> None:
    grid = _two_rooms(right_room_cols=4)
    covered = _left_room_covered(grid)
    left_cells = int((grid.target & ~covered).sum())
    assert left_cells >= BOXED_IN_MIN_CELLS
    plan = plan_coverage(grid, Pose2D(0.3, 0.3, 0.0), covered=covered, edge_pass=False)
    assert plan.purpose == "stuck" and BOXED_IN in plan.notes and not plan.legs
    assert plan.unreached == left_cells


def test_a_speck_left_beyond_reach_is_done() -> None:
    grid = _two_rooms(right_room_cols=4)
    covered = _left_room_covered(grid)
    speck = grid.target & ~covered
    keep = np.argwhere(speck)[: BOXED_IN_MIN_CELLS - 1]
    covered |= speck
    covered[keep[:, 0], keep[:, 1]] = False
    plan = plan_coverage(grid, Pose2D(0.3, 0.3, 0.0), covered=covered, edge_pass=False)
    assert plan.purpose == "done" and not plan.legs
