"""Explore and clean: frontiers, the next target, and the loop that covers an unknown home."""

from __future__ import annotations

import math

import numpy as np
from planning_maps import RES, draw

from floorbot.geometry import Pose2D
from floorbot.planning.body import BodyModel
from floorbot.planning.coverage_grid import build_coverage_grid
from floorbot.planning.explore import frontier_cells, frontiers, next_target
from floorbot.planning.grid_frame import GridFrame

BODY = BodyModel()


def test_frontier_cells_are_known_free_next_to_unknown() -> None:
    occ = np.array(
        [
            [0, 0, -1, -1],
            [0, 0, 0, -1],
            [100, 0, 0, 0],
            [-1, 100, 0, 0],
        ],
        dtype=np.int8,
    )
    assert frontier_cells(occ).astype(int).tolist() == [
        [0, 1, 0, 0],
        [0, 0, 1, 0],
        [0, 0, 0, 1],
        [0, 0, 0, 0],
    ]


def test_next_target_cleans_first_then_explores_then_is_done() -> None:
    occ = draw(100, 150, [])
    occ[:, 80:] = -1  # the right part not seen yet
    occ[:, 80:82] = -1
    grid = build_coverage_grid(occ, GridFrame(RES), BODY)
    pose = Pose2D(0.5, 1.0, 0.0)
    first = next_target(grid, occ, pose)
    assert first.purpose == "clean" and first.legs
    covered = grid.target.copy()
    look = next_target(grid, occ, pose, covered)
    assert look.purpose == "explore"
    end = look.legs[-1].end_xy
    # it stands within the view distance of the frontier (x = 1.6 m), facing it
    assert 1.6 - end[0] <= 0.8 + 1e-9
    assert look.final_heading_rad is not None and abs(look.final_heading_rad) < math.radians(30)
    # the map complete and clean: nothing left
    whole = draw(100, 150, [])
    grid = build_coverage_grid(whole, GridFrame(RES), BODY)
    assert next_target(grid, whole, pose, grid.target.copy()).purpose == "done"
    assert frontiers(grid, whole) == []


def test_exploring_and_cleaning_an_unknown_home_covers_it() -> None:
    # the true home: two rooms joined by a door; the robot starts knowing a disc round it
    truth = draw(100, 200, [(1.9, 0.0, 2.1, 0.8), (1.9, 1.3, 2.1, 2.0), (0.6, 1.2, 1.0, 1.5)])
    rows, cols = truth.shape
    v, u = (np.mgrid[0:rows, 0:cols] + 0.5) * RES
    known = np.zeros(truth.shape, dtype=bool)

    def look(x: float, y: float) -> None:
        known[(u - x) ** 2 + (v - y) ** 2 <= 1.0**2] = True

    pose = Pose2D(0.5, 0.5, 0.0)
    look(pose.x_m, pose.y_m)
    covered_points: list[tuple[float, float]] = []
    for _ in range(60):
        occ = np.where(known, truth, -1).astype(np.int8)
        grid = build_coverage_grid(occ, GridFrame(RES), BODY)
        covered = np.zeros(grid.shape, dtype=bool)
        for x, y in covered_points:
            i, j = grid.cell_of_uv(np.array([x, y]))
            covered[i, j] = True
        plan = next_target(grid, occ, pose, covered)
        if plan.purpose in ("done", "stuck"):
            break
        for leg in plan.legs:
            for t in np.linspace(0.0, 1.0, max(2, int(leg.length_m / 0.1) + 1)):
                x = leg.start_xy[0] + t * (leg.end_xy[0] - leg.start_xy[0])
                y = leg.start_xy[1] + t * (leg.end_xy[1] - leg.start_xy[1])
                look(x, y)
            for cell in leg.cells:
                covered_points.append(tuple(grid.frame.to_map(grid.cell_centre_uv(*cell))))
        end = plan.legs[-1]
        pose = Pose2D(end.end_xy[0], end.end_xy[1], end.body_heading_rad)
    assert plan.purpose == "done"
    full = build_coverage_grid(truth, GridFrame(RES), BODY)
    cells = full.cell_of_uv(np.array(covered_points))
    cleaned = set(zip(cells[0].tolist(), cells[1].tolist(), strict=True))
    start_cell = full.cell_of_uv(np.array([0.5, 0.5]))
    component = full.component.reshape(full.shape) == full.component.reshape(full.shape)[start_cell]
    reachable = {tuple(c) for c in np.argwhere(full.target & component)}
    assert len(reachable & cleaned) >= 0.97 * len(reachable)
