"""A strip the body crossed is floor: the camera's "obstacle" on it no longer stops the
robot, and the planning map holds it free; elsewhere nothing changes."""

from __future__ import annotations

import math
from typing import cast

import numpy as np

from floorbot.control.coverage import CoverageStrategy
from floorbot.control.navigation import Navigation
from floorbot.geometry import Pose2D
from floorbot.perception import VirtualScan
from floorbot.planning.coverage_grid import coverage_grid_from_plan
from floorbot.robot_profile import MotionConstants, RobotProfile
from floorbot.session import SessionContext

PROFILE = RobotProfile(measured_motion=MotionConstants(0.3, 0.3, 3.0, 3.0))


def line_ahead(at_m: float) -> VirtualScan:
    """Rays over ±20° that all stop on a line across the way, ``at_m`` ahead of the camera."""
    bearings = np.radians(np.linspace(-20.0, 20.0, 41))
    return VirtualScan((0.1, 0.0), bearings, at_m / np.cos(bearings),
                       np.ones(41, dtype=np.bool_), 2.5)  # fmt: skip


def strategy_facing_a_line() -> CoverageStrategy:
    nav = Navigation(PROFILE, start=Pose2D(1.0, 1.0, 0.0))
    strategy = CoverageStrategy(nav, PROFILE)
    strategy._last_scan = line_ahead(0.3)  # the line at x = 1.4 m
    return strategy


def test_the_line_stops_the_robot_until_the_strip_across_it_was_crossed() -> None:
    strategy = strategy_facing_a_line()
    before = strategy._front_gap_m()
    assert before < 0.3
    strategy._mark_crossed((1.2, 1.0), (1.8, 1.0))
    after = strategy._front_gap_m()
    assert after > before + 0.3  # the obstacle moved to where its ray leaves the strip


def test_a_strip_elsewhere_changes_nothing() -> None:
    strategy = strategy_facing_a_line()
    before = strategy._front_gap_m()
    strategy._mark_crossed((1.0, 2.0), (1.8, 2.0))
    assert math.isclose(strategy._front_gap_m(), before)


def test_the_planning_map_holds_the_crossed_strip_free() -> None:
    strategy = strategy_facing_a_line()
    grid = strategy.nav.map
    r, c = grid.cells_of(np.array([1.4]), np.array([1.0]))
    grid.log_odds[r[0], c[0]] = grid.params.clamp  # the line, firmly in the map
    assert strategy._planning_map().occupancy[r[0], c[0]] == 100
    strategy._mark_crossed((1.2, 1.0), (1.8, 1.0))
    assert strategy._planning_map().occupancy[r[0], c[0]] == 0
    assert grid.occupied()[r[0], c[0]]  # the evidence itself is kept


class _Clock:
    def __init__(self) -> None:
        self.t_s = 0.0

    def now(self) -> float:
        return self.t_s


class _Log:
    def __init__(self) -> None:
        self.clock = _Clock()
        self.lines: list[str] = []

    def log(self, kind: str, detail: str) -> None:
        self.lines.append(detail)


def test_the_strategy_leaves_a_pocket_the_way_the_body_drove_in() -> None:
    """A row of legs 16 cm apart across the robot's map, the robot on one side: no line to
    cross; with the cleaning strip of a lane through a gap in the map, the way out is a
    crossing (the session hands the strategy's swept floor to the search)."""
    nav = Navigation(PROFILE, start=Pose2D(1.0, 1.0, 0.0))
    strategy = CoverageStrategy(nav, PROFILE)
    grid = nav.map
    grid.ensure_contains(0.0, 3.0, 0.0, 2.0)
    xs, ys = np.meshgrid(np.arange(0.0, 3.0, 0.01), np.arange(0.0, 2.0, 0.01))
    free = grid.cells_of(xs.ravel(), ys.ravel())
    grid.log_odds[free] = -grid.params.clamp
    on_edge = (xs < 0.05) | (xs > 2.95) | (ys < 0.05) | (ys > 1.95)
    legs = (xs >= 2.0) & (xs < 2.04) & (np.remainder(ys, 0.2) < 0.04)
    solid = grid.cells_of(xs[on_edge | legs], ys[on_edge | legs])
    grid.log_odds[solid] = grid.params.clamp
    plan = strategy._planning_map()
    cover = coverage_grid_from_plan(plan, strategy.body)
    ctx = cast(SessionContext, _Log())
    assert strategy._crossing_plan(ctx, cover, plan, Pose2D(1.0, 1.0, 0.0)) is None
    lane = (ys >= 1.04) & (ys < 1.2)
    nav.swept[grid.cells_of(xs[lane], ys[lane])] = True
    found = strategy._crossing_plan(ctx, cover, plan, Pose2D(1.0, 1.0, 0.0))
    assert found is not None
    _, crossing = found
    assert crossing.driven and crossing.start_xy[0] < 2.0 < crossing.end_xy[0]


def test_a_place_that_stopped_the_body_once_is_tried_again_later_twice_never() -> None:
    """The place of a failed crossing is where the robot believed it was, which may be
    wrong (CoverageParams.cross_retry_s): it waits, then is tried once more."""
    nav = Navigation(PROFILE, start=Pose2D(1.0, 1.0, 0.0))
    strategy = CoverageStrategy(nav, PROFILE)
    grid = nav.map
    grid.ensure_contains(0.0, 3.0, 0.0, 2.0)
    xs, ys = np.meshgrid(np.arange(0.0, 3.0, 0.01), np.arange(0.0, 2.0, 0.01))
    grid.log_odds[grid.cells_of(xs.ravel(), ys.ravel())] = -grid.params.clamp
    on_edge = (xs < 0.05) | (xs > 2.95) | (ys < 0.05) | (ys > 1.95)
    line = (xs >= 2.0) & (xs < 2.04)  # a marking across the room: a crossing
    solid = grid.cells_of(xs[on_edge | line], ys[on_edge | line])
    grid.log_odds[solid] = grid.params.clamp
    plan = strategy._planning_map()
    cover = coverage_grid_from_plan(plan, strategy.body)
    log = _Log()
    ctx = cast(SessionContext, log)
    at = Pose2D(1.0, 1.0, 0.0)
    found = strategy._crossing_plan(ctx, cover, plan, at)
    assert found is not None
    _, first = found
    strategy._crossing_failed(ctx, first)
    assert "trying there once more" in log.lines[-1] and strategy.stats.crossings_failed == 1
    # a resumed session (another clock) waits afresh from its first plan
    resumed = CoverageStrategy(nav, PROFILE)
    resumed.restore(strategy.to_state())
    log.clock.t_s = 5_000.0
    found = resumed._crossing_plan(ctx, cover, plan, at)
    assert found is None or math.dist(found[1].middle_xy, first.middle_xy) >= 0.4
    log.clock.t_s = 5_200.0
    found = resumed._crossing_plan(ctx, cover, plan, at)
    assert found is not None and math.dist(found[1].middle_xy, first.middle_xy) < 0.4
    log.clock.t_s = 60.0  # waiting: none near it
    found = strategy._crossing_plan(ctx, cover, plan, at)
    assert found is None or math.dist(found[1].middle_xy, first.middle_xy) >= 0.4
    log.clock.t_s = 200.0  # tried again
    found = strategy._crossing_plan(ctx, cover, plan, at)
    assert found is not None and math.dist(found[1].middle_xy, first.middle_xy) < 0.4
    strategy._crossing_failed(ctx, found[1])
    assert "not trying there again" in log.lines[-1]
    # for good, and so after a resumed session too
    restored = CoverageStrategy(nav, PROFILE)
    restored.restore(strategy.to_state())
    log.clock.t_s = 10_000.0
    found = restored._crossing_plan(ctx, cover, plan, at)
    assert found is None or math.dist(found[1].middle_xy, first.middle_xy) >= 0.4
