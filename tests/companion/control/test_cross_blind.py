"""A crossing whose camera can follow nothing stops, failed, after ``cross_blind_s``; with
the visual gyro's angles it goes on until the stall rule (the body, in this test double,
never moves). One that gets across looks around before anything else. One that stalls
leaves the virtual bumper's mark ahead of the body's front (``CoverageParams.
contact_depth_m``): occupied for the planner, until the body is believed to stand on it."""

from __future__ import annotations

import dataclasses
from typing import Any, cast

import numpy as np
import pytest

from floorbot.control import coverage
from floorbot.control.coverage import CONTACT, CoverageStrategy
from floorbot.control.navigation import Navigation
from floorbot.geometry import Pose2D
from floorbot.perception import VirtualScan
from floorbot.planning.crossing import Crossing
from floorbot.robot_profile import MotionConstants, RobotProfile
from floorbot.session import SessionContext

PROFILE = RobotProfile(measured_motion=MotionConstants(0.3, 0.3, 3.0, 3.0))
BEARINGS = np.radians(np.linspace(-20.0, 20.0, 41))
OPEN = VirtualScan((0.1, 0.0), BEARINGS, np.full(41, 2.5), np.ones(41, dtype=np.bool_), 2.5)


class _Robot:
    def __init__(self) -> None:
        self.drives = 0

    def drive(self, left: float, right: float) -> None:
        self.drives += 1

    def stop(self) -> None:
        pass


class _Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def now(self) -> float:
        return self.t


class _Session:
    """What ``_cross`` uses of a session: a clock that ``wait`` moves on, a new camera scan
    every 0.08 s (the gyro's angle in the first; after it, ``yaw`` or none), the log, and a
    robot whose body never moves (no telemetry: dead reckoning stands still)."""

    def __init__(self, yaw: float | None) -> None:
        self.clock = _Clock()
        self.robot = _Robot()
        self.yaw = yaw
        self.lines: list[str] = []
        self._scan = dataclasses.replace(OPEN, view_yaw_rad=0.0)
        self._scan_at = 0.0

    def done(self) -> bool:
        return False

    def wait(self, s: float) -> None:
        self.clock.t += s

    def scan(self) -> VirtualScan:
        if self.clock.t - self._scan_at >= 0.08:
            self._scan = dataclasses.replace(OPEN, view_yaw_rad=self.yaw)
            self._scan_at = self.clock.t
        return self._scan

    def log(self, kind: str, detail: str) -> None:
        self.lines.append(f"{self.clock.t:.2f} {kind}: {detail}")


def cross(yaw: float | None) -> tuple[CoverageStrategy, _Session]:
    strategy = CoverageStrategy(Navigation(PROFILE, start=Pose2D(1.0, 1.0, 0.0)), PROFILE)
    session = _Session(yaw)
    crossing = Crossing(0, (), (1.0, 1.0), (1.6, 1.0), 0.0, 10)
    strategy._cross(cast(SessionContext, session), crossing)
    return strategy, session


def test_a_blind_camera_stops_the_crossing_after_a_second() -> None:
    strategy, session = cross(yaw=None)
    assert strategy.stats.crossings_failed == 1 and strategy.stats.crossings == 0
    stop = next(line for line in session.lines if "could follow nothing" in line)
    assert 1.0 <= float(stop.split()[0]) < 1.3


def test_with_the_gyros_angles_the_stall_rule_decides() -> None:
    strategy, session = cross(yaw=0.0)
    assert strategy.stats.crossings_failed == 1
    assert not any("could follow nothing" in line for line in session.lines)
    stop = next(line for line in session.lines if "did not change" in line)
    assert float(stop.split()[0]) >= 2.0


class _Arrived:
    """A follower already at the crossing's far end (the body got across)."""

    def __init__(self, *args: Any) -> None:
        pass

    def command(self, *args: Any) -> Any:
        return type("Command", (), {"state": "arrived", "left_duty": 0.0, "right_duty": 0.0})


@pytest.mark.parametrize("look", [True, False])
def test_a_crossing_that_gets_across_looks_around_first(
    monkeypatch: pytest.MonkeyPatch, look: bool
) -> None:
    monkeypatch.setattr(coverage, "PathFollower", _Arrived)
    strategy = CoverageStrategy(Navigation(PROFILE, start=Pose2D(1.0, 1.0, 0.0)), PROFILE)
    strategy.params = dataclasses.replace(strategy.params, look_after_crossing=look)
    turns: list[float] = []
    monkeypatch.setattr(strategy, "_turn_in_place", lambda ctx, angle: turns.append(angle))
    session = _Session(0.0)
    strategy._cross(cast(SessionContext, session), Crossing(0, (), (1.0, 1.0), (1.6, 1.0), 0.0, 10))
    assert strategy.stats.crossings == 1
    assert turns == ([2 * np.pi] if look else [])


START = Pose2D(1.0, 1.0, 0.0)


def stalled_crossing(depth_m: float) -> tuple[CoverageStrategy, _Session]:
    """A crossing east from START whose body never moves: the stall rule stops it."""
    strategy = CoverageStrategy(Navigation(PROFILE, start=START), PROFILE)
    strategy.params = dataclasses.replace(strategy.params, contact_depth_m=depth_m)
    session = _Session(0.0)
    strategy._cross(cast(SessionContext, session), Crossing(0, (), (1.0, 1.0), (1.6, 1.0), 0.0, 10))
    return strategy, session


def occupied_at(strategy: CoverageStrategy, x_m: float, y_m: float) -> bool:
    plan = strategy._planning_map()
    grid = strategy.nav.map
    rows, cols = grid.cells_of(np.array([x_m]), np.array([y_m]))
    return bool(plan.occupancy[rows[0], cols[0]] == 100)


def test_a_stall_marks_the_strip_ahead_of_the_front() -> None:
    strategy, session = stalled_crossing(0.04)
    assert strategy.stats.crossings_failed == 1
    assert any("did not see: an obstacle in the map" in line for line in session.lines)
    front = 0.5 * PROFILE.footprint.length_m  # 0.13 m ahead of the axle
    # the body crept back 10 cm after the stall; the mark stays where its front was
    assert occupied_at(strategy, 1.0 + front + 0.02, 1.0)
    assert occupied_at(strategy, 1.0 + front + 0.02, 1.0 + 0.08)  # across the body's width
    assert not occupied_at(strategy, 1.0 + front + 0.02, 1.0 + 0.15)
    assert not occupied_at(strategy, 1.0 + front + 0.10, 1.0)


def test_off_it_marks_nothing() -> None:
    strategy, _ = stalled_crossing(0.0)
    assert strategy.stats.crossings_failed == 1
    layer = strategy.nav.map.layers.get(CONTACT)
    assert layer is None or not layer.any()


def test_what_the_body_stands_on_is_no_contact() -> None:
    strategy, _ = stalled_crossing(0.04)
    layer = strategy.nav.map.layers[CONTACT]
    assert layer.any()
    # the body believed 15 cm further east: its footprint covers the marked strip
    strategy.nav.localizer.tracker.filter.set(Pose2D(1.15, 1.0, 0.0), np.diag([1e-6] * 3))  # type: ignore[attr-defined]
    strategy._clear_contacts_under_body()
    assert not strategy.nav.map.layers[CONTACT].any()
