"""The coverage grid: anchors, inflation, unknown space, lane cells, frames."""

from __future__ import annotations

import math

import numpy as np
import pytest
from planning_maps import RES, draw

from floorbot.planning.body import BodyModel
from floorbot.planning.coverage_grid import build_coverage_grid, clearance_field
from floorbot.planning.grid_frame import GridFrame

BODY = BodyModel()


def test_clearances_of_the_seed_robot() -> None:
    # reach = hypot(0.13, 0.09) = 0.158; margins 0.02 (turn), 0.015 (edge) on a 0.02 m map
    assert BODY.reach_radius_m == pytest.approx(0.1581, abs=1e-4)
    assert BODY.turn_clearance_m(0.02) == pytest.approx(0.1781, abs=1e-4)
    assert BODY.edge_clearance_m(0.02) == pytest.approx(0.09 + 0.015 + 0.005)
    # a coarse map raises the turn margin to half a cell diagonal
    assert BODY.turn_clearance_m(0.05) == pytest.approx(0.1581 + 0.05 * math.sqrt(0.5), abs=1e-4)


def test_clearance_is_the_distance_to_the_nearest_blocked_edge() -> None:
    blocked = np.zeros((5, 9), dtype=bool)
    blocked[:, 0] = True
    clearance = clearance_field(blocked, 0.1)
    # cell centres at 0.05 m past each cell edge; the wall is column 0
    assert clearance[2, 1] == pytest.approx(0.05)
    assert clearance[2, 3] == pytest.approx(0.25)
    # off the map counts as blocked: the top and bottom rows are 0.05 m from it
    assert clearance[0, 5] == pytest.approx(0.05)


def test_a_room_has_centre_anchors_inside_and_snapped_ones_at_the_walls() -> None:
    occ = draw(100, 150, [])  # 3.0 m x 2.0 m, 0.04 m walls
    grid = build_coverage_grid(occ, GridFrame(RES), BODY)
    assert grid.shape == (13, 19)
    clear = grid.turn_clearance_m
    anchors = grid.anchor_uv
    turn = grid.turn_cell & grid.traversable
    # every turn cell's anchor has the turn clearance, and inside the room it is the centre
    values = grid.clearance_at(anchors[turn])
    assert values.min() >= clear
    centre = grid.cell_centre_uv(6, 9)
    assert tuple(anchors[6, 9]) == pytest.approx(tuple(centre))
    # the first column (u 0 .. 0.16, wall edge at 0.04) is too near the wall to drive in
    assert not grid.traversable[:, 0].any()
    assert not grid.traversable[-1].any()
    # with the wall edge at 0.10 m, the second column's centre (0.24 m) is 0.14 m from it:
    # its anchor snaps to the nearest turn-safe fine cell centre, 0.29 m (0.19 >= 0.178)
    occ = draw(100, 150, [(0.0, 0.0, 0.10, 2.0)])
    grid = build_coverage_grid(occ, GridFrame(RES), BODY)
    assert grid.turn_cell[6, 1]
    assert tuple(grid.anchor_uv[6, 1]) == pytest.approx((0.29, float(grid.cell_centre_uv(6, 1)[1])))


def test_unknown_is_not_free() -> None:
    occ = draw(100, 150, [])
    occ[:, 100:] = -1  # the right third unknown
    grid = build_coverage_grid(occ, GridFrame(RES), BODY)
    anchors = grid.anchor_uv[grid.traversable]
    # no anchor closer to the unknown part than the lane clearance (it may be a wall)
    assert anchors[:, 0].max() <= 100 * RES - grid.lane_clearance_m + 1e-9
    free = build_coverage_grid(draw(100, 150, []), GridFrame(RES), BODY)
    assert grid.traversable.sum() < free.traversable.sum()


def test_a_gap_too_narrow_to_turn_in_has_lane_cells_along_it_only() -> None:
    # two blocks leave a gap 0.28 m wide (y 0.86 .. 1.14): 2 x 0.11 lane clearance fits,
    # 2 x 0.178 turn clearance does not
    occ = draw(100, 150, [(1.3, 0.04, 1.7, 0.86), (1.3, 1.14, 1.7, 1.96)])
    grid = build_coverage_grid(occ, GridFrame(RES), BODY)
    i, j = grid.cell_of_uv(np.array([1.5, 1.0]))
    cell = int(i) * grid.shape[1] + int(j)
    assert grid.traversable[i, j] and not grid.turn_cell[i, j]
    headings = np.nonzero(grid.state_ok[cell])[0].tolist()
    assert headings == [0, 4]  # along the gap only, never across it nor turning there
    assert not grid.rotate_ok[cell].any()
    # the two sides are one component through the gap
    left = grid.cell_of_uv(np.array([0.5, 1.0]))
    right = grid.cell_of_uv(np.array([2.5, 1.0]))
    cols = grid.shape[1]
    assert (
        grid.component[int(left[0]) * cols + int(left[1])]
        == grid.component[int(right[0]) * cols + int(right[1])]
    )


def test_a_dead_end_too_narrow_to_turn_in_is_dropped() -> None:
    # a 0.28 m wide pocket, closed at its end: the robot could drive in but not out
    occ = draw(100, 150, [(1.3, 0.04, 2.96, 0.86), (1.3, 1.14, 2.96, 1.96)])
    grid = build_coverage_grid(occ, GridFrame(RES), BODY)
    i, j = grid.cell_of_uv(np.array([2.2, 1.0]))
    assert not grid.traversable[i, j]


def test_without_cells_cuts_them_out() -> None:
    grid = build_coverage_grid(draw(100, 150, []), GridFrame(RES), BODY)
    gone = np.zeros(grid.shape, dtype=bool)
    gone[6, 9] = True
    cut = grid.without_cells(gone)
    cell = 6 * grid.shape[1] + 9
    assert not cut.traversable[6, 9]
    assert cell not in set(cut.neighbours.reshape(-1).tolist())
    assert grid.traversable[6, 9]  # the original is untouched


def test_frame_round_trip_with_a_rotated_origin() -> None:
    frame = GridFrame(0.05, 1.0, -2.0, math.radians(30))
    uv = np.array([[0.0, 0.0], [1.0, 0.0], [0.3, 0.7]])
    xy = frame.to_map(uv)
    assert xy[0] == pytest.approx([1.0, -2.0])
    assert xy[1] == pytest.approx(
        [1.0 + math.cos(math.radians(30)), -2.0 + math.sin(math.radians(30))]
    )
    assert frame.to_grid(xy) == pytest.approx(uv)
    assert frame.heading_to_grid(frame.heading_to_map(0.4)) == pytest.approx(0.4)
    row, col = frame.fine_cell(np.array([0.07, 0.12]))
    assert (int(row), int(col)) == (2, 1)


def test_cells_stay_put_when_the_map_grows() -> None:
    from floorbot.planning.plan import transfer_cells

    occ = draw(100, 150, [])
    grid = build_coverage_grid(occ, GridFrame(RES, 0.0, 0.0), BODY)
    # the same room in a map grown by 0.3 m to the left and 0.1 m below (origin moved)
    grown = np.full((105, 165), -1, dtype=np.int8)
    grown[5:, 15:] = occ
    bigger = build_coverage_grid(grown, GridFrame(RES, -0.3, -0.1), BODY)
    # cell edges on multiples of the cell size in the map frame: (-0.32, -0.16)
    assert bigger.cell_origin_uv == pytest.approx((-0.02, -0.06))
    centre = grid.frame.to_map(grid.cell_centre_uv(6, 9))
    i, j = bigger.cell_of_uv(bigger.frame.to_grid(centre))
    assert bigger.frame.to_map(bigger.cell_centre_uv(i, j)) == pytest.approx(centre)
    covered = np.zeros(grid.shape, dtype=bool)
    covered[6, 9] = covered[2, 3] = True
    moved = transfer_cells(covered, grid, bigger)
    assert moved.sum() == 2 and moved[i, j]


def test_overlapping_lanes_make_cells_narrower_than_the_strip() -> None:
    occ = draw(100, 150, [])
    exact = build_coverage_grid(occ, GridFrame(RES), BodyModel())
    overlapping = build_coverage_grid(occ, GridFrame(RES), BodyModel(lane_overlap_m=0.03))
    assert exact.cell_m == pytest.approx(0.16)
    assert overlapping.cell_m == pytest.approx(0.13)
    # more lanes across the same room: 3.0 m wide, minus the walls
    assert overlapping.shape[1] > exact.shape[1]
    with pytest.raises(ValueError, match="lane_overlap_m"):
        BodyModel(lane_overlap_m=0.09)
