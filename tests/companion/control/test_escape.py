"""Escape moves chosen from the robot's map: off a pocket the way it is open, never into
what the map holds, nothing when every move touches something."""

from __future__ import annotations

import math
from pathlib import Path
from typing import cast

import numpy as np
import pytest
from planning_maps import RES, draw

from floorbot.control.coverage import CoverageStrategy, mapped_escape
from floorbot.control.navigation import Navigation
from floorbot.geometry import Pose2D
from floorbot.localization.localizer import PoseEstimate
from floorbot.mapping.map_file import OccupancyPlan
from floorbot.planning.body import BodyModel
from floorbot.planning.coverage_grid import CoverageGrid, coverage_grid_from_plan
from floorbot.robot_profile import MotionConstants, RobotProfile
from floorbot.session import SessionContext

BODY = BodyModel()  # the seed robot: 0.26 m x 0.18 m


def grid_of(boxes: list[tuple[float, float, float, float]]) -> CoverageGrid:
    plan = OccupancyPlan(draw(100, 150, boxes), RES, 0.0, 0.0, 0.0, Path("room.png"))
    return coverage_grid_from_plan(plan, BODY)


# the robot at (1.0, 1.0) facing +x, its nose 2 cm from a box, a box 2-3 cm off either
# side along its body: it can neither go on nor turn, only back out
AHEAD = (1.15, 0.6, 1.4, 1.4)
SIDES = [(0.88, 0.7, 1.15, 0.88), (0.88, 1.12, 1.15, 1.3)]
POSE = Pose2D(1.0, 1.0, 0.0)


def test_a_pocket_is_left_backwards() -> None:
    move = mapped_escape(grid_of([AHEAD, *SIDES]), POSE, ahead_clear=True)
    assert move is not None
    kind, amount = move
    assert kind == "creep" and amount < 0


def test_nothing_is_chosen_when_every_move_touches_the_map() -> None:
    behind = (0.6, 0.6, 0.84, 1.4)  # the pocket closed: 3 cm behind the robot's back
    assert mapped_escape(grid_of([AHEAD, *SIDES, behind]), POSE, ahead_clear=True) is None


def test_forward_only_where_the_camera_sees_it_clear() -> None:
    wall_behind = (0.6, 0.6, 0.85, 1.4)  # the robot's back 2 cm from a box
    grid = grid_of([wall_behind])
    assert mapped_escape(grid, POSE, ahead_clear=True) == ("creep", 0.1)
    # the camera sees something ahead the map does not hold: no forward move; a turn in
    # place would swing the body's rear corners into the box
    move = mapped_escape(grid, POSE, ahead_clear=False)
    assert move is None or move[0] == "turn"


def test_a_turn_opens_a_way_back() -> None:
    # a box 7 cm beyond the nose and a post 6 cm behind the back: neither way straight,
    # but the turn in place is clear, and backing away after it
    grid = grid_of([(1.2, 0.6, 1.4, 1.4), (0.6, 0.95, 0.81, 1.05)])
    move = mapped_escape(grid, POSE, ahead_clear=False)
    assert move is not None
    kind, angle = move
    assert kind == "turn" and 0 < abs(angle) <= math.radians(90.0)


class _Log:
    """The session context as ``_escape`` uses it once its moves are recorded: the log."""

    def __init__(self) -> None:
        self.lines: list[str] = []

    def log(self, kind: str, detail: str) -> None:
        self.lines.append(detail)


BOX_AHEAD = (1.2, 0.6, 1.4, 1.4)  # a box 7 cm beyond the nose: back off from it


def escaping(
    monkeypatch: pytest.MonkeyPatch, boxes: list[tuple[float, float, float, float]]
) -> tuple[CoverageStrategy, list[tuple[str, float]], _Log, SessionContext]:
    """A strategy at ``POSE`` whose map holds ``boxes``, the camera seeing nothing clear
    ahead, its moves recorded (not driven): (strategy, moves, log, context)."""
    profile = RobotProfile(measured_motion=MotionConstants(0.3, 0.3, 3.0, 3.0))
    strategy = CoverageStrategy(Navigation(profile, start=POSE), profile)
    strategy._grid = grid_of(boxes)
    moves: list[tuple[str, float]] = []
    monkeypatch.setattr(strategy, "_creep", lambda ctx, d: moves.append(("creep", d)))
    monkeypatch.setattr(strategy, "_turn_in_place", lambda ctx, a: moves.append(("turn", a)))
    monkeypatch.setattr(strategy, "_front_gap_m", lambda: 0.0)
    log = _Log()
    return strategy, moves, log, cast(SessionContext, log)


def estimate_at(pose: Pose2D) -> PoseEstimate:
    """A confident estimate of the last scan at ``pose``."""
    return PoseEstimate(0.0, pose, np.eye(3) * 1e-4, True, "tracking", 0.5)


def test_a_mapped_escape_that_left_the_body_where_it_was_is_not_repeated(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # the pocket: the map says back out
    strategy, moves, log, ctx = escaping(monkeypatch, [AHEAD, *SIDES])
    strategy._escape(ctx)
    strategy._escape(ctx)  # the body pinned: the pose did not change
    assert "clear in the map" in log.lines[0] and moves[0][0] == "creep" and moves[0][1] < 0
    assert "clear in the map" not in log.lines[1]  # the blind cycle's next move instead
    strategy._escape(ctx)
    assert "clear in the map" not in log.lines[2]  # still pinned: still blind
    # once the body has moved, the map's move again
    monkeypatch.setattr(strategy.nav, "pose_now", lambda: Pose2D(0.95, 1.0, 0.0))
    strategy._escape(ctx)
    assert "clear in the map" in log.lines[3]


def test_the_wheels_turn_since_the_last_scan_is_not_the_body_moving(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # wedged, the escape follows a turn in place: the pose now carries the wheels' few
    # degrees since the last scan, the scan's estimate (held by the tracker) does not
    strategy, _, log, ctx = escaping(monkeypatch, [BOX_AHEAD])
    strategy.nav.last_estimate = estimate_at(POSE)
    for k in range(4):
        turned = math.radians(3.0 if k % 2 else -3.0)  # part of a frame of a turn
        monkeypatch.setattr(strategy.nav, "pose_now", lambda t=turned: Pose2D(1.0, 1.0, t))
        strategy._escape(ctx)
    assert "clear in the map" in log.lines[0]
    assert not any("clear in the map" in line for line in log.lines[1:])


def test_an_estimate_moved_by_a_fix_alone_is_not_the_body_moving(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # the last scan's estimate turned 3° (a heading fix), the pose now did not: a mapped
    # escape is not made again until both say the body moved
    strategy, _, log, ctx = escaping(monkeypatch, [BOX_AHEAD])
    monkeypatch.setattr(strategy.nav, "pose_now", lambda: POSE)
    for k in range(3):
        strategy.nav.last_estimate = estimate_at(Pose2D(1.0, 1.0, math.radians(3.0 * k)))
        strategy._escape(ctx)
    assert "clear in the map" in log.lines[0]
    assert not any("clear in the map" in line for line in log.lines[1:])
    # both moved: the map's move again
    monkeypatch.setattr(strategy.nav, "pose_now", lambda: Pose2D(0.95, 1.0, 0.0))
    strategy.nav.last_estimate = estimate_at(Pose2D(0.95, 1.0, 0.0))
    strategy._escape(ctx)
    assert "clear in the map" in log.lines[3]
