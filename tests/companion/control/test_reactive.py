"""The seed's reactive loop against the simulated robot: stop at 15 cm, back off, look
right and left, turn toward the side with more space."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from floorbot.control.reactive import ReactiveStrategy
from floorbot.geometry import Pose2D
from floorbot.link.robot import Robot
from floorbot.perception import VirtualScan
from floorbot.session import EventLog, run_session
from floorbot.sim.oracle import OracleRangeSensor
from floorbot.sim.simulator import SimSetup, Simulator
from floorbot.sim.world.model import Cylinder, Wall, World


def room_with(furniture: Cylinder, start: Pose2D) -> World:
    """A 4 m x 3 m room (inner wall faces at x = 0, 4 and y = 0, 3)."""
    walls = Wall("room", ((-0.05, -0.05), (4.05, -0.05), (4.05, 3.05), (-0.05, 3.05)),
                 closed=True, thickness_m=0.1)  # fmt: skip
    return World(name="room", start=start, walls=(walls,), furniture=(furniture,))


def _run(world: World, seconds: float) -> tuple[Simulator, EventLog]:
    sim = Simulator(SimSetup(world=world, seed=7))
    log = EventLog(sim.clock)
    outcome = run_session(Robot(sim.open_port, sim.clock), OracleRangeSensor(sim),
                          ReactiveStrategy(0.09), sim.clock, seconds, log)  # fmt: skip
    assert outcome.completed
    return sim, log


def test_stops_before_an_obstacle_then_turns_toward_the_open_side() -> None:
    # Driving along the y = 0 wall towards a pillar: the wall is close on the right, the
    # room is open on the left.
    pillar = Cylinder("pillar", (2.0, 0.35), 0.10, height_m=1.0)
    sim, log = _run(room_with(pillar, Pose2D(1.0, 0.35, 0.0)), 12.0)
    first = next(e for e in log.events if e.kind == "obstacle")
    assert int(first.detail.split()[0]) <= 15  # "IF distance <= 15"
    turn = next(e for e in log.events if e.kind == "turn")
    assert turn.detail.startswith("left")  # more space on the left
    assert sim.collisions == 0
    # the robot did turn left (counter-clockwise) at the first obstacle
    assert max(s.pose.theta_rad for s in sim.trajectory) > math.radians(10)


class _ViewChange:
    """The oracle's scans with a camera's view change attached: a fixed value."""

    name = "oracle+view"

    def __init__(self, sim: Simulator, levels: float) -> None:
        self.oracle = OracleRangeSensor(sim)
        self.levels = levels

    def scan(self) -> VirtualScan:
        return dataclasses.replace(self.oracle.scan(), view_change_levels=self.levels)


def _run_with_view(levels: float, seconds: float) -> EventLog:
    pillar = Cylinder("pillar", (3.5, 2.5), 0.10, height_m=1.0)  # far off the path
    sim = Simulator(SimSetup(world=room_with(pillar, Pose2D(0.5, 1.5, 0.0)), seed=7))
    log = EventLog(sim.clock)
    outcome = run_session(Robot(sim.open_port, sim.clock), _ViewChange(sim, levels),
                          ReactiveStrategy(0.09), sim.clock, seconds, log)  # fmt: skip
    assert outcome.completed
    return log


def test_a_view_that_stays_still_while_driving_forward_means_stuck() -> None:
    log = _run_with_view(0.1, 4.0)  # the open room ahead: no obstacle within 3 m
    assert log.count("obstacle") == 0
    stuck = next(e for e in log.events if e.kind == "stuck")
    assert 1.5 <= stuck.t_s <= 2.5  # stall_s after the first forward command
    # and it does what it does in front of an obstacle: back off, look, turn
    assert any(e.kind == "turn" and e.t_s > stuck.t_s for e in log.events)


def test_a_changing_view_is_not_stuck() -> None:
    log = _run_with_view(5.0, 4.0)
    assert log.count("stuck") == 0
    assert log.count("turn") == 0


class _Blind:
    """Scans that know nothing (a view the floor model cannot take), over the oracle's
    geometry."""

    name = "blind"

    def __init__(self, sim: Simulator) -> None:
        self.oracle = OracleRangeSensor(sim)

    def scan(self) -> VirtualScan:
        s = self.oracle.scan()
        return dataclasses.replace(
            s, ranges_m=np.zeros_like(s.ranges_m), known=np.zeros_like(s.known)
        )


def test_a_robot_that_sees_nothing_stops_then_spins_in_place_for_another_view() -> None:
    pillar = Cylinder("pillar", (3.5, 2.5), 0.10, height_m=1.0)
    start = Pose2D(1.5, 1.5, 0.0)
    sim = Simulator(SimSetup(world=room_with(pillar, start), seed=7))
    log = EventLog(sim.clock)
    outcome = run_session(Robot(sim.open_port, sim.clock), _Blind(sim),
                          ReactiveStrategy(0.09), sim.clock, 8.0, log)  # fmt: skip
    assert outcome.completed
    assert log.count("blind") == 1
    turns = [e for e in log.events if e.kind == "turn"]
    assert turns and all(e.detail == "left: still no usable view" for e in turns)
    assert 3.0 <= turns[0].t_s <= 3.5  # blind_turn_s after the first blind scan
    # it never drove: it spun where it stood
    assert all(math.hypot(s.pose.x_m - 1.5, s.pose.y_m - 1.5) < 0.03 for s in sim.trajectory)
    assert max(abs(s.pose.theta_rad) for s in sim.trajectory) > math.radians(20)


class _Wedged:
    """The same view whatever the robot does: an obstacle 10 cm ahead, more space on the
    right (1.3 m) than on the left (0.5 m), as for a robot wedged where no turn moves it."""

    name = "wedged"

    def scan(self) -> VirtualScan:
        bearings = np.radians(np.arange(-90.0, 90.5, 1.0))
        ranges = np.where(np.abs(bearings) < np.radians(15), 0.10,
                          np.where(bearings < 0, 1.3, 0.5))  # fmt: skip
        return VirtualScan((0.12, 0.0), bearings, ranges, np.ones_like(ranges, bool), 2.5)


def test_a_turn_that_did_not_change_the_view_is_followed_by_one_the_other_way() -> None:
    sim = Simulator(SimSetup(world=room_with(Cylinder("p", (3.5, 2.5), 0.1), Pose2D(1.5, 1.5, 0.0)),
                             seed=7))  # fmt: skip
    log = EventLog(sim.clock)
    outcome = run_session(Robot(sim.open_port, sim.clock), _Wedged(), ReactiveStrategy(0.09),
                          sim.clock, 12.0, log)  # fmt: skip
    assert outcome.completed
    turns = [e.detail for e in log.events if e.kind == "turn"]
    assert len(turns) >= 3
    assert turns[0] == "right: right 130 cm, left 50 cm"  # the seed's choice
    # then the same looks right after each turn: the other way each time
    assert turns[1] == "left: right 130 cm, left 50 cm; the turn right did not move the robot"
    assert turns[2] == "right: right 130 cm, left 50 cm; the turn left did not move the robot"
