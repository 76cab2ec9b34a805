"""Coverage: exact cleanable area, swept strip, path length and turns on hand-made cases."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sim_worlds import room

from floorbot.geometry import Pose2D
from floorbot.robot_profile import RobotProfile
from floorbot.sim.eval.coverage import (
    CleanableArea,
    CoverageTracker,
    cleanable_area,
    downsample_blocked,
)
from floorbot.sim.world.model import Box, Cylinder
from floorbot.sim.world.raster import rasterize_world

PROFILE = RobotProfile()  # inscribed radius 0.09 m, cleaning width 0.16 m
CELL = 0.02


def room_area(width_m: float = 4.0, depth_m: float = 3.0, **kw: object) -> CleanableArea:
    world = room(width_m, depth_m, **kw)  # type: ignore[arg-type]
    return cleanable_area(rasterize_world(world, resolution_m=0.01), PROFILE, world.start)


def centres(area: CleanableArea) -> tuple[np.ndarray, np.ndarray]:
    rows, cols = np.indices(area.shape)
    return (
        area.origin_x_m + (cols + 0.5) * area.resolution_m,
        area.origin_y_m + (rows + 0.5) * area.resolution_m,
    )


def test_downsample_is_a_block_or() -> None:
    mask = np.zeros((5, 4), dtype=np.bool_)
    mask[0, 1] = True
    mask[3, 3] = True
    assert downsample_blocked(mask, 2).tolist() == [
        [True, False],
        [False, True],
        [True, True],  # the half-filled last row of blocks counts as blocked
    ]


def test_empty_room_reachable_and_cleanable_are_exact() -> None:
    area = room_area()
    x, y = centres(area)
    inside = (x > 0) & (x < 4) & (y > 0) & (y < 3)
    # the 0.26 x 0.18 m rectangle stands with its side on a wall (axle 0.09 m off it), but
    # its length keeps the axle 0.13 m from the wall ahead or behind: in a corner, the
    # axle stays out of the 0.13 m square
    near_x = np.minimum(x, 4.0 - x)
    near_y = np.minimum(y, 3.0 - y)
    corner = (near_x < 0.13 - 1e-6) & (near_y < 0.13 - 1e-6)
    expected_reachable = inside & (near_x >= 0.09 - 1e-6) & (near_y >= 0.09 - 1e-6) & ~corner
    assert np.array_equal(area.reachable, expected_reachable)
    # cleanable: the strip, across the heading, reaches the wall beside the robot
    # (0.09 - 0.08 = 0.01 m: the first row of cells) but never the corner square
    expected_cleanable = inside & ~corner
    assert np.array_equal(area.cleanable, expected_cleanable)
    # the whole 12 m^2 but for a 6 x 6 square of cells (0.12 m) in each corner
    assert area.cleanable_area_m2 == pytest.approx(12.0 - 4 * 36 * CELL * CELL)


def test_straight_one_metre_pass_covers_the_cleaning_width() -> None:
    area = room_area()
    tracker = CoverageTracker(area, PROFILE.cleaning_width_m)
    for i in range(101):
        tracker.update(Pose2D(1.0 + 0.01 * i, 1.5, 0.0))
    covered = tracker.covered
    rows = np.flatnonzero(covered.any(axis=1))
    cols = np.flatnonzero(covered.any(axis=0))
    x, y = centres(area)
    # across: exactly the 8 rows whose centres lie in y 1.42 .. 1.58
    assert y[rows, 0].tolist() == pytest.approx([1.43 + CELL * k for k in range(8)])
    # along: x 1.0 .. 2.0 is 50 columns; the inclusive fill adds the one touching x = 2.0
    assert x[0, cols].tolist() == pytest.approx([1.01 + CELL * k for k in range(51)])
    assert int(covered.sum()) == 8 * 51
    report = tracker.report()
    assert report.covered_area_m2 == pytest.approx(0.16 * 1.0 + 8 * CELL * CELL)
    assert report.path_length_m == pytest.approx(1.0)
    assert report.turns == 0
    assert report.fraction == pytest.approx(report.covered_area_m2 / report.cleanable_area_m2)


def test_first_update_only_sets_the_start_and_standing_still_cleans_nothing() -> None:
    tracker = CoverageTracker(room_area(), PROFILE.cleaning_width_m)
    for _ in range(5):
        tracker.update(Pose2D(1.0, 1.0, 0.3))
    assert tracker.report().covered_area_m2 == 0.0
    assert tracker.report().path_length_m == 0.0


def test_spinning_in_place_sweeps_a_disc() -> None:
    area = room_area()
    tracker = CoverageTracker(area, PROFILE.cleaning_width_m)
    for i in range(73):
        tracker.update(Pose2D(2.0, 1.5, math.radians(5 * i)))
    x, y = centres(area)
    r = np.hypot(x - 2.0, y - 1.5)
    covered = tracker.covered
    assert covered[r <= 0.07].all()
    assert not covered[r > 0.08 + CELL].any()
    report = tracker.report()
    assert report.turns == 1
    assert report.path_length_m == 0.0


def path_turns(poses: list[Pose2D]) -> int:
    tracker = CoverageTracker(room_area(6.0, 6.0), PROFILE.cleaning_width_m)
    for pose in poses:
        tracker.update(pose)
    return tracker.report().turns


def rotate(x: float, y: float, start_deg: float, end_deg: float) -> list[Pose2D]:
    count = max(2, int(abs(end_deg - start_deg) / 2) + 1)
    return [Pose2D(x, y, math.radians(a)) for a in np.linspace(start_deg, end_deg, count)]


def line(x0: float, y0: float, x1: float, y1: float, heading_deg: float) -> list[Pose2D]:
    return [
        Pose2D(x0 + (x1 - x0) * t, y0 + (y1 - y0) * t, math.radians(heading_deg))
        for t in np.linspace(0.0, 1.0, 51)
    ]


def arc(cx: float, cy: float, radius: float, start_deg: float, end_deg: float) -> list[Pose2D]:
    # driving CCW around (cx, cy): heading = polar angle + 90 deg
    return [
        Pose2D(cx + radius * math.cos(a), cy + radius * math.sin(a), a + math.pi / 2)
        for a in np.radians(np.linspace(start_deg, end_deg, 91))
    ]


def test_turns_square_path_with_in_place_corners() -> None:
    poses = (
        line(1, 1, 4, 1, 0)
        + rotate(4, 1, 0, 90)
        + line(4, 1, 4, 4, 90)
        + rotate(4, 4, 90, 180)
        + line(4, 4, 1, 4, 180)
        + rotate(1, 4, 180, 270)
        + line(1, 4, 1, 1, 270)
    )
    assert path_turns(poses) == 3


def test_turns_u_turn_on_a_tight_arc_is_one() -> None:
    assert path_turns(line(1, 1, 3, 1, 0) + arc(3, 1.2, 0.2, -90, 90)) == 1


def test_turns_gentle_curve_wiggles_and_small_rotations_are_none() -> None:
    assert path_turns(arc(3, 3, 1.0, -90, 0)) == 0  # 90 deg on a 1 m radius
    assert path_turns(rotate(3, 3, 0, 40)) == 0
    assert path_turns(rotate(3, 3, 0, 30) + rotate(3, 3, 30, 0) + rotate(3, 3, 0, 30)) == 0


def test_turns_back_and_forth_each_count() -> None:
    assert path_turns(rotate(3, 3, 0, 90) + rotate(3, 3, 90, 0) + rotate(3, 3, 0, 90)) == 3


def test_a_pause_inside_a_turn_does_not_split_it() -> None:
    poses = rotate(3, 3, 0, 30) + [Pose2D(3, 3, math.radians(30))] * 5 + rotate(3, 3, 30, 60)
    assert path_turns(poses) == 1


def test_table_top_is_cleanable_under_but_a_narrow_gap_is_not_passable() -> None:
    top = Box("t.top", (1.0, 1.0), (0.6, 0.6), z_min_m=0.70, height_m=0.03)
    leg = Cylinder("t.leg", (0.75, 0.75), 0.02, height_m=0.70)
    # a wall across the room with a 0.15 m gap: the 0.18 m robot cannot reach the far side
    wall_a = Box("wall a", (2.5, 0.5), (0.1, 1.0), height_m=1.0)
    wall_b = Box("wall b", (2.5, 2.075), (0.1, 1.85), height_m=1.0)
    area = room_area(4.0, 3.0, furniture=(top, leg, wall_a, wall_b), start=Pose2D(1.5, 2.0, 0.0))
    row, col = area.world_to_cell(1.0, 1.0)
    assert area.reachable[row, col] and area.cleanable[row, col]
    row, col = area.world_to_cell(0.75, 0.75)
    assert area.blocked[row, col] and not area.cleanable[row, col]
    row, col = area.world_to_cell(3.5, 1.5)
    assert not area.blocked[row, col] and not area.cleanable[row, col]


def test_start_next_to_a_wall_snaps_and_a_start_in_a_wall_fails() -> None:
    world = room(4.0, 3.0)
    raster = rasterize_world(world, resolution_m=0.01)
    near = cleanable_area(raster, PROFILE, Pose2D(0.05, 1.5, 0.0))
    assert near.cleanable_area_m2 == pytest.approx(room_area().cleanable_area_m2)
    with pytest.raises(ValueError, match="not in free space"):
        cleanable_area(raster, PROFILE, Pose2D(-2.0, 1.5, 0.0))


def test_coverage_resolution_must_tile_the_raster() -> None:
    raster = rasterize_world(room(), resolution_m=0.01)
    with pytest.raises(ValueError, match="whole multiple"):
        cleanable_area(raster, PROFILE, Pose2D(2.0, 1.5, 0.0), resolution_m=0.025)
