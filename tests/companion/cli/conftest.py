"""Fixtures of the CLI tests: a Robot on the simulated robot (virtual time, no port)."""

from __future__ import annotations

from collections.abc import Callable
from io import StringIO

import pytest
from rich.console import Console

from floorbot.link.channel import LinkSettings
from floorbot.link.firmware_settings import FirmwareSettings
from floorbot.link.robot import Robot
from floorbot.sim.physics.kinematics import SimRobotHardware
from floorbot.sim.simulator import SimSetup, Simulator
from floorbot.sim.world.model import World

SimRobot = tuple[Simulator, Robot]
MakeSimRobot = Callable[..., SimRobot]


@pytest.fixture
def make_sim_robot() -> MakeSimRobot:
    """``make(hardware=None, firmware=None)``: a simulator in the empty room and a Robot
    (not yet connected) on its serial port, timed by its virtual clock."""

    def make(
        hardware: SimRobotHardware | None = None, firmware: FirmwareSettings | None = None
    ) -> SimRobot:
        sim = Simulator(SimSetup(world=World.named("empty_room"), hardware=hardware))
        robot = Robot(sim.open_port, sim.clock, LinkSettings(), firmware=firmware)
        return sim, robot

    return make


@pytest.fixture
def console() -> Console:
    """A wide, colourless console that records what is printed (``console.export_text()``)."""
    return Console(file=StringIO(), width=140, color_system=None, record=True)
