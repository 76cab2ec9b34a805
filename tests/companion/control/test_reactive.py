"""The seed's reactive loop against the simulated robot: stop at 15 cm, back off, look
right and left, turn toward the side with more space."""

from __future__ import annotations

import math

from floorbot.control.reactive import ReactiveStrategy
from floorbot.link.robot import Robot
from floorbot.session import EventLog, run_session
from floorbot.sim.oracle import OracleRangeSensor
from floorbot.sim.pose import Pose2D
from floorbot.sim.simulator import SimSetup, Simulator
from floorbot.sim.world import Cylinder, Wall, World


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
