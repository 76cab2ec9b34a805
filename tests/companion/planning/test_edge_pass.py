"""The edge pass: runs along the walls at the edge clearance, ramps, and the strip it cleans."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from planning_maps import RES, draw

from floorbot.geometry import Pose2D
from floorbot.planning.body import BodyModel
from floorbot.planning.coverage_grid import build_coverage_grid
from floorbot.planning.dijkstra_coverage import plan_coverage
from floorbot.planning.edge_pass import LINE_TOLERANCE_CELLS, ramp_template
from floorbot.planning.grid_frame import GridFrame
from floorbot.planning.metrics import swept_area

BODY = BodyModel()


def test_the_ramp_falls_to_the_line_at_shrinking_angles() -> None:
    grid = build_coverage_grid(draw(60, 60, []), GridFrame(RES), BODY)
    line = BODY.edge_clearance_m(RES) + LINE_TOLERANCE_CELLS * RES
    ramp = ramp_template(grid, line)
    assert ramp[-1] == pytest.approx([0.0, 0.0])
    assert ramp[0, 1] == pytest.approx(grid.turn_clearance_m + 0.5 * RES - line)
    d = np.diff(ramp, axis=0)
    slopes = np.degrees(np.arctan2(-d[:, 1], d[:, 0]))
    assert (d[:, 0] > 0).all() and (np.diff(slopes) < 0).all()
    assert slopes[0] < 25.0 and slopes[-1] < 3.0
    # the rectangle's front corner makes the ramp long: a few tenths of a metre
    assert 0.3 < -ramp[0, 0] < 0.7


def test_a_room_gets_a_run_along_each_wall(collisions: Callable[..., list[str]]) -> None:
    occ = draw(125, 175, [])  # 3.5 m x 2.5 m inside walls 0.04 m thick
    grid = build_coverage_grid(occ, GridFrame(RES), BODY)
    plan = plan_coverage(grid, Pose2D(1.75, 1.25, 0.0))
    edge = [leg for leg in plan.legs if leg.kind == "edge"]
    line = BODY.edge_clearance_m(RES) + LINE_TOLERANCE_CELLS * RES
    wall = 0.04
    sides = set()
    for leg in edge:
        (x0, y0), (x1, y1) = leg.start_xy, leg.end_xy
        distances = [x0 - wall, 3.5 - wall - x0, y0 - wall, 2.5 - wall - y0]
        near = int(np.argmin(distances))
        sides.add(near)
        # the run is parallel to its wall, on the line at the edge clearance
        assert min(distances) == pytest.approx(line, abs=RES)
        assert (x0 == pytest.approx(x1)) if near < 2 else (y0 == pytest.approx(y1))
    assert sides == {0, 1, 2, 3}
    assert collisions(grid, plan) == []
    # the ramps start and end where the robot may turn in place
    for leg in plan.legs:
        if leg.kind == "transit":
            uv = grid.frame.to_grid(np.array([leg.start_xy, leg.end_xy]))
            assert (grid.clearance_at(uv) >= grid.turn_clearance_m - 1e-6).all()


def test_the_edge_pass_cleans_the_strip_the_lanes_leave() -> None:
    occ = draw(125, 175, [])
    grid = build_coverage_grid(occ, GridFrame(RES), BODY)
    start = Pose2D(1.75, 1.25, 0.0)
    lanes = plan_coverage(grid, start, edge_pass=False)
    full = plan_coverage(grid, start)
    # the strip 0.05 .. 0.09 m from the walls: the lanes (0.178 - 0.08 = 0.098 m out) miss
    # it, the edge runs (0.121 - 0.08 = 0.041 m out) sweep it but near the corners
    rows, cols = occ.shape
    v, u = (np.mgrid[0:rows, 0:cols] + 0.5) * RES
    to_wall = np.minimum.reduce([u - 0.04, 3.5 - 0.04 - u, v - 0.04, 2.5 - 0.04 - v])
    strip = (to_wall > 0.05) & (to_wall < 0.09)
    without = swept_area(lanes, grid.frame, occ.shape, BODY.cleaning_width_m)[strip].mean()
    with_edge = swept_area(full, grid.frame, occ.shape, BODY.cleaning_width_m)[strip].mean()
    assert without < 0.05
    assert with_edge > 0.75


def test_a_freestanding_box_is_cleaned_round(collisions: Callable[..., list[str]]) -> None:
    occ = draw(125, 175, [(1.5, 1.0, 2.0, 1.5)])
    grid = build_coverage_grid(occ, GridFrame(RES), BODY)
    plan = plan_coverage(grid, Pose2D(0.6, 0.6, 0.0))
    assert collisions(grid, plan) == []
    edge_points = np.array([leg.start_xy for leg in plan.legs if leg.kind == "edge"])
    near_box = edge_points[
        (np.abs(edge_points[:, 0] - 1.75) < 0.5) & (np.abs(edge_points[:, 1] - 1.25) < 0.5)
    ]
    assert len(near_box) >= 2
    # a round robot has no ramps: it may turn anywhere at its own radius
    disc = build_coverage_grid(occ, GridFrame(RES), BodyModel.disc(0.15, 0.3))
    plan = plan_coverage(disc, Pose2D(0.6, 0.6, 0.0))
    assert collisions(disc, plan) == []
    assert not any(math.isnan(leg.length_m) for leg in plan.legs)
