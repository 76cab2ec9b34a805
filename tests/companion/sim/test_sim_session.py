"""Whole simulated sessions: the companion's Robot and the seed's reactive strategy
driving the simulated robot through the firmware core, in virtual time."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from floorbot.geometry import Pose2D
from floorbot.link.codes import MsgType
from floorbot.link.framing import FrameDecoder, Packet
from floorbot.link.protocol import Drive
from floorbot.link.robot import Robot
from floorbot.link.transport import Transport
from floorbot.sim.board.serial_link import LinkFaults, SimSerialPort
from floorbot.sim.run import PerceptionName, SimRunConfig, SimulatedRun, simulate
from floorbot.sim.simulator import SimSetup, Simulator
from floorbot.sim.world.model import Wall, World


@pytest.mark.parametrize("perception", ["oracle", "camera"])
def test_a_short_session_cleans_and_never_passes_through_walls(perception: PerceptionName) -> None:
    config = SimRunConfig(
        World.named("apartment"),
        seed=3,
        duration_s=90.0,
        perception=perception,
        strategy="reactive",
    )
    run = simulate(config)
    assert run.outcome.completed
    report = run.sim.coverage.report()
    assert report.fraction > 0.005
    assert report.path_length_m > 1.0
    # zero pass-through: no recorded true pose has the footprint inside an obstacle
    assert not any(run.sim.collision.collides(s.pose) for s in run.sim.trajectory)
    assert run.log.count("obstacle") >= 1


def test_the_firmware_watchdog_stops_the_robot_when_the_companion_goes_silent() -> None:
    sim = Simulator(SimSetup(world=World.named("empty_room"), seed=2))
    robot = Robot(sim.open_port, sim.clock)
    robot.connect()
    robot.drive(0.8, 0.8)
    robot.wait(0.6)
    assert sim.drive.v_m_s > 0.1
    sim.advance(300_000)  # the companion says nothing for 0.3 s: the watchdog trips at 0.25
    assert sim.firmware.outputs().motors == (0, 0, 0, 0)
    sim.advance(700_000)  # the wheels spin down (their first-order lag)
    parked = sim.pose
    sim.advance(500_000)
    assert abs(sim.pose.x_m - parked.x_m) + abs(sim.pose.y_m - parked.y_m) < 1e-4
    robot.close()


class _Recording:
    """A transport that remembers every DRIVE the companion sent."""

    def __init__(self, port: SimSerialPort, sent: set[tuple[int, int]]) -> None:
        self._port = port
        self._sent = sent
        self._decoder = FrameDecoder()

    def write(self, data: bytes) -> None:
        for item in self._decoder.feed(data):
            if isinstance(item, Packet) and item.type == MsgType.DRIVE:
                message = item.message()
                assert isinstance(message, Drive)
                self._sent.add((message.left, message.right))
        self._port.write(data)

    def read_available(self) -> bytes:
        return self._port.read_available()

    def close(self) -> None:
        self._port.close()


def _session(sim: Simulator, factory: Callable[[], Transport], seconds: float) -> SimulatedRun:
    from floorbot.control.reactive import ReactiveStrategy
    from floorbot.session import EventLog, run_session
    from floorbot.sim.oracle import OracleRangeSensor

    robot = Robot(factory, sim.clock)
    log = EventLog(sim.clock)
    perception = OracleRangeSensor(sim)
    outcome = run_session(robot, perception, ReactiveStrategy(0.09), sim.clock, seconds, log)
    config = SimRunConfig(
        sim.setup.world,
        seed=sim.setup.seed,
        duration_s=seconds,
        faults=sim.setup.faults,
        perception="oracle",
        strategy="reactive",
    )
    return SimulatedRun(config, sim, robot, log, outcome, 0.0, "reactive", perception)


def test_with_one_percent_corruption_no_corrupted_command_moves_a_motor() -> None:
    faults = LinkFaults(byte_corrupt_rate=0.01)
    sim = Simulator(SimSetup(world=World.named("apartment"), seed=4, faults=faults))
    sent: set[tuple[int, int]] = {(0, 0)}
    held: set[tuple[int, int]] = set()
    sim.every(0.001, lambda s: held.add(s.firmware.targets()))  # sampled every physics step
    run = _session(sim, lambda: _Recording(sim.open_port(), sent), 60.0)
    assert run.outcome.completed
    assert sim.link.to_firmware.counters.corrupted > 20  # the faults really happened
    status = run.outcome.final_status
    assert status is not None and status.crc_errors + status.framing_errors > 0
    assert run.robot.counters.retries > 0
    # every target the firmware ever held is one the companion really sent
    assert held <= sent
    assert run.sim.coverage.report().fraction > 0.01


def test_after_an_unplug_the_companion_reconnects_and_the_session_goes_on() -> None:
    faults = LinkFaults(unplug_at_s=20.0, unplug_for_s=3.0)
    sim = Simulator(SimSetup(world=World.named("apartment"), seed=5, faults=faults))
    path_at: dict[str, float] = {}

    def before_unplug(s: Simulator) -> None:
        path_at.setdefault("unplug", s.coverage.report().path_length_m)

    sim.every(19.0, before_unplug)
    run = _session(sim, sim.open_port, 60.0)
    assert run.outcome.completed
    assert run.robot.counters.reconnects >= 1
    assert sim.link.opens >= 2
    kinds = [(e.kind, e.detail.split(":")[0]) for e in run.log.events]
    assert ("link", "lost") in kinds
    assert run.sim.coverage.report().path_length_m > path_at["unplug"] + 1.0


@pytest.mark.parametrize("stuck", ["M3"])
def test_a_stuck_wheel_still_ends_cleanly(stuck: str) -> None:
    run = simulate(
        SimRunConfig(
            World.named("empty_room"),
            seed=6,
            duration_s=30.0,
            stuck_wheel=stuck,
            strategy="reactive",
        )
    )
    assert run.outcome.completed
    assert 2 in run.sim.hardware.stuck_ports


def test_a_body_against_a_wall_slides_back_along_it_instead_of_wedging() -> None:
    # The robot's right side 1 cm above a wall's face (y = 0), heading along it; backing
    # off on a counter-clockwise arc swings its rear-right corner into the wall within a
    # few degrees. The blocked motion keeps its free part, the translation back along
    # the wall: the robot ends well behind where it touched, never in the wall.
    wall = Wall("wall", ((-1.0, -0.05), (3.0, -0.05)), thickness_m=0.1)
    start = Pose2D(1.5, 0.1, 0.0)  # half-width 0.09 m: the right side at y = 0.01
    sim = Simulator(SimSetup(world=World(name="wall", start=start, walls=(wall,)), seed=2))
    robot = Robot(sim.open_port, sim.clock)
    robot.connect()
    for _ in range(20):  # 2 s of a backward arc, the left side faster
        robot.drive(-0.8, -0.4)
        robot.wait(0.1)
    robot.stop()
    robot.close()
    assert sim.collisions >= 1  # it did touch the wall
    assert sim.pose.x_m < 1.5 - 0.25  # and went on backwards along it
    assert not any(sim.collision.collides(s.pose) for s in sim.trajectory)
