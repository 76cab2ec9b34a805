"""The oracle range sensor sees what a camera on the pan servo would, from ground truth."""

from __future__ import annotations

import math

import pytest
from sim_worlds import room

from floorbot.geometry import Pose2D
from floorbot.sim.oracle import OracleRangeSensor
from floorbot.sim.simulator import SimSetup, Simulator
from floorbot.sim.world.model import Box, World


def _sim(world: World) -> Simulator:
    return Simulator(SimSetup(world=world, seed=1))


def test_sees_the_wall_ahead_at_its_distance() -> None:
    sim = _sim(room(4.0, 3.0, start=Pose2D(2.0, 1.5, 0.0)))
    scan = OracleRangeSensor(sim).scan()
    # the camera sits 0.12 m ahead of the axle at x = 2.12; the wall face is at x = 4
    assert scan.nearest_m(0.0, 0.11) == pytest.approx(4.0 - 2.12, abs=0.011)
    assert scan.known.all()


def test_nothing_beyond_its_range() -> None:
    sim = _sim(room(6.0, 3.0, start=Pose2D(1.0, 1.5, 0.0)))  # the wall is 4.88 m away
    assert OracleRangeSensor(sim).scan().nearest_m(0.0, 0.11) == 2.5


def test_follows_the_heading_and_the_servo() -> None:
    sim = _sim(room(4.0, 3.0, start=Pose2D(2.0, 1.0, math.pi / 2)))  # facing +y
    sensor = OracleRangeSensor(sim)
    assert sensor.scan().nearest_m(0.0, 0.11) == pytest.approx(3.0 - 1.12, abs=0.011)
    # 60° field of view: the x = 4 wall, 2 m to the right, is out of sight
    assert sensor.scan().nearest_m(-math.pi / 2, 0.11) == 2.5
    assert sim.camera_pan_rad == 0.0  # the firmware boots with the servo centred


def test_a_table_top_is_not_an_obstacle_but_its_legs_are() -> None:
    top = Box("top", (3.0, 1.5), (1.0, 1.0), 0.0, 0.70, 0.03, (120, 80, 40))
    sim = _sim(room(6.0, 3.0, furniture=(top,), start=Pose2D(2.0, 1.5, 0.0)))
    assert OracleRangeSensor(sim).scan().nearest_m(0.0, 0.11) == 2.5  # wall 3.88 m away
    leg = Box("leg", (3.0, 1.5), (0.04, 0.04), 0.0, 0.0, 0.70, (120, 80, 40))
    sim = _sim(room(6.0, 3.0, furniture=(leg,), start=Pose2D(2.0, 1.5, 0.0)))
    assert OracleRangeSensor(sim).scan().nearest_m(0.0, 0.11) == pytest.approx(
        2.98 - 2.12, abs=0.011
    )
