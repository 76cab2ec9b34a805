"""``floorbot motor-test`` against the simulated robot: the answers come from the
simulator's truth, read the way a person watching the wheels reads them."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import pytest
from rich.console import Console

from floorbot.calibration.motor_test import MotorTestError, Question, Wheel
from floorbot.cli import motor_test as motor_test_cli
from floorbot.cli.main import main
from floorbot.cli.motor_test import motor_test_session, run_motor_test
from floorbot.fileformat import write_text_atomic
from floorbot.geometry import Pose2D
from floorbot.link.codes import Capability, PortMapping
from floorbot.link.firmware_settings import SEED_PORT_MAP, FirmwareSettings
from floorbot.link.protocol import HelloInfo
from floorbot.link.robot import Robot
from floorbot.robot_profile import RobotProfile
from floorbot.sim.physics.kinematics import SimRobotHardware
from floorbot.sim.simulator import Simulator

MakeSimRobot = Callable[..., tuple[Simulator, Robot]]

# A robot wired unlike seed 002, with two motors backwards.
MISWIRED = SimRobotHardware(
    port_side=("left", "right", "right", "left"),
    port_inverted=(True, False, False, True),
)
MISWIRED_MAP = (
    PortMapping.LEFT_INVERTED,
    PortMapping.RIGHT,
    PortMapping.RIGHT,
    PortMapping.LEFT_INVERTED,
)
# Where each port's motor sits on this test's chassis (its sides are MISWIRED's).
WHEEL_OF_PORT = {
    0: Wheel.FRONT_LEFT,
    1: Wheel.FRONT_RIGHT,
    2: Wheel.REAR_RIGHT,
    3: Wheel.REAR_LEFT,
}
ROLLED_M = 0.02  # [m] a wheel that rolled less than this between two questions stood still
LOOK_PERIOD_S = 0.005  # [s] how often the watcher looks at the wheels
THINK_S = 1.0  # [s] a person takes to answer; the link is idle meanwhile (watchdog trips)


class WheelWatcher:
    """A person watching the lifted wheels. Between two questions it adds up how far each
    wheel rolled [m, + = forward] from the simulator's true wheel speeds; the one that
    rolled farthest is the wheel that turned (a wheel still coasting from the previous spin
    rolls a few millimetres), and the sign of its roll says which way."""

    def __init__(self, sim: Simulator, wheel_of_port: dict[int, Wheel] | None = None) -> None:
        self.wheel_of_port = wheel_of_port or WHEEL_OF_PORT
        self.rolled_m = [0.0] * 4
        self.spins_seen = 0
        self.questions: list[Question] = []
        self._sim = sim
        self._roll_m = 0.0
        sim.every(LOOK_PERIOD_S, self._look)

    def _look(self, sim: Simulator) -> None:
        for wheel, speed_m_s in enumerate(sim.drive.wheel_speed_m_s):
            self.rolled_m[wheel] += speed_m_s * LOOK_PERIOD_S

    def ask(self, question: Question) -> str:
        self.questions.append(question)
        answer = self._answer(question)
        self._sim.clock.sleep(THINK_S)
        return answer

    def _answer(self, question: Question) -> str:
        if question.kind == "ready":
            return "yes"
        if question.kind == "roll":
            return "forward" if self._roll_m > 0 else "backward"
        self.spins_seen += 1
        farthest = max(range(4), key=lambda wheel: abs(self.rolled_m[wheel]))
        self._roll_m = self.rolled_m[farthest]
        self.rolled_m = [0.0] * 4
        if abs(self._roll_m) < ROLLED_M:
            return "none"
        return self.wheel_of_port[farthest].value


def _forward_travel(before: Pose2D, after: Pose2D) -> tuple[float, float]:
    """(along, across) [m]: the move from ``before`` to ``after`` in ``before``'s robot frame."""
    dx, dy = after.x_m - before.x_m, after.y_m - before.y_m
    c, s = math.cos(before.theta_rad), math.sin(before.theta_rad)
    return c * dx + s * dy, -s * dx + c * dy


def test_the_measured_map_is_the_wiring_and_drives_the_robot_forward(
    make_sim_robot: MakeSimRobot, console: Console, tmp_path: Path
) -> None:
    sim, robot = make_sim_robot(hardware=MISWIRED)
    robot.connect()
    watcher = WheelWatcher(sim)
    path = tmp_path / "calibration" / "robot.yaml"  # neither the file nor its folder exist
    updated = motor_test_session(robot, RobotProfile(), path, watcher.ask, console)
    assert updated.motor_map == MISWIRED_MAP
    assert RobotProfile.from_file(path) == updated
    assert watcher.spins_seen == 4
    assert sim.firmware.outputs().motors == (0, 0, 0, 0)
    text = console.export_text()
    assert "Lift the robot so that no wheel touches the ground" in text
    assert "left-inverted (changed)" in text
    assert f"created {path} with the motor map" in text

    # The motor test spun the robot on the simulated floor (it has no "wheels in the air"),
    # so forward is judged in the robot's frame at the start of the drive.
    robot.configure(updated.firmware_settings())
    start = sim.pose
    robot.drive(0.5, 0.5)
    robot.wait(2.0)
    robot.stop()
    along_m, across_m = _forward_travel(start, sim.pose)
    assert along_m > 0.2  # 0.13 m/s at half duty past the deadband, for 2 s
    assert abs(across_m) < 0.01
    assert abs(sim.pose.theta_rad - start.theta_rad) < 0.02


def test_the_measured_map_moves_a_fresh_robot_along_plus_x(
    make_sim_robot: MakeSimRobot, console: Console, tmp_path: Path
) -> None:
    sim, robot = make_sim_robot(hardware=MISWIRED)
    robot.connect()
    profile = motor_test_session(
        robot, RobotProfile(), tmp_path / "robot.yaml", WheelWatcher(sim).ask, console
    )
    fresh, fresh_robot = make_sim_robot(hardware=MISWIRED, firmware=profile.firmware_settings())
    fresh_robot.connect()
    start = fresh.pose
    assert start.theta_rad == 0.0  # empty_room's robot starts facing +x
    fresh_robot.drive(0.5, 0.5)
    fresh_robot.wait(2.0)
    assert fresh.pose.x_m - start.x_m > 0.2
    assert abs(fresh.pose.y_m - start.y_m) < 0.01


def test_the_seed_map_would_not_drive_this_robot_straight(make_sim_robot: MakeSimRobot) -> None:
    # The contrast that makes the test above mean something: with seed 002's map this
    # wiring spins in place instead.
    sim, robot = make_sim_robot(hardware=MISWIRED, firmware=FirmwareSettings())
    assert robot.firmware_settings.port_map == SEED_PORT_MAP
    robot.connect()
    start = sim.pose
    robot.drive(0.5, 0.5)
    robot.wait(2.0)
    along_m, _ = _forward_travel(start, sim.pose)
    assert abs(along_m) < 0.05
    assert abs(sim.pose.theta_rad - start.theta_rad) > 1.0


def test_a_dead_port_becomes_unused_and_the_robot_still_drives(
    make_sim_robot: MakeSimRobot, console: Console, tmp_path: Path
) -> None:
    hardware = SimRobotHardware(
        port_side=("right", "right", "left", "left"),
        port_inverted=(False, True, False, False),
        stuck_ports=frozenset({2}),
    )
    sim, robot = make_sim_robot(hardware=hardware)
    robot.connect()
    wheels = {0: Wheel.FRONT_RIGHT, 1: Wheel.REAR_RIGHT, 2: Wheel.FRONT_LEFT, 3: Wheel.REAR_LEFT}
    profile = motor_test_session(
        robot, RobotProfile(), tmp_path / "robot.yaml", WheelWatcher(sim, wheels).ask, console
    )
    expected = (PortMapping.RIGHT, PortMapping.RIGHT_INVERTED, PortMapping.UNUSED, PortMapping.LEFT)
    assert profile.motor_map == expected
    assert "no wheel" in console.export_text()


def test_other_profile_fields_are_kept(
    make_sim_robot: MakeSimRobot, console: Console, tmp_path: Path
) -> None:
    path = tmp_path / "robot.yaml"
    before = RobotProfile(name="bench-bot", trim_left_pct=90, track_width_m=0.17)
    before.to_file(path)
    sim, robot = make_sim_robot(hardware=MISWIRED)
    robot.connect()
    motor_test_session(robot, before, path, WheelWatcher(sim).ask, console)
    after = RobotProfile.from_file(path)
    assert after.motor_map == MISWIRED_MAP
    assert (after.name, after.trim_left_pct, after.track_width_m) == ("bench-bot", 90, 0.17)


def test_too_low_a_duty_turns_no_wheel_and_writes_nothing(
    make_sim_robot: MakeSimRobot, console: Console, tmp_path: Path
) -> None:
    sim, robot = make_sim_robot(hardware=MISWIRED)
    robot.connect()
    path = tmp_path / "robot.yaml"
    watcher = WheelWatcher(sim)
    with pytest.raises(MotorTestError, match="no port turns a left wheel") as excinfo:
        # 0.1 → PWM 26, inside the simulated motors' 30-unit deadband
        motor_test_session(robot, RobotProfile(), path, watcher.ask, console, duty=0.1)
    assert "higher --duty" in str(excinfo.value)
    assert watcher.spins_seen == 4
    assert not path.exists()
    assert sim.firmware.outputs().motors == (0, 0, 0, 0)


def test_a_wheel_given_twice_is_refused_and_the_port_spun_again(
    make_sim_robot: MakeSimRobot, console: Console
) -> None:
    sim, robot = make_sim_robot(hardware=MISWIRED)
    robot.connect()
    watcher = WheelWatcher(sim)
    mistakes = iter(["front-left", "forward"])  # M2 first mistaken for M1's wheel

    def ask(question: Question) -> str:
        if question.port == 1:
            answer = next(mistakes, None)
            if answer is not None:
                watcher.ask(question)  # the person did see the spin
                return answer
        return watcher.ask(question)

    observations = run_motor_test(robot, ask, console)
    assert [seen.mapping for seen in observations] == list(MISWIRED_MAP)
    assert watcher.spins_seen == 5  # M2 twice
    assert "The front-left wheel was already given for M1" in console.export_text()


def test_again_spins_the_same_port_once_more(
    make_sim_robot: MakeSimRobot, console: Console
) -> None:
    sim, robot = make_sim_robot(hardware=MISWIRED)
    robot.connect()
    watcher = WheelWatcher(sim)
    replies = iter(["again", "not-a-wheel"])

    def ask(question: Question) -> str:
        if question.port == 0 and question.kind == "wheel":
            answer = next(replies, None)
            if answer == "again":
                watcher.ask(question)  # the person saw that spin, and wants another
                return answer
            if answer is not None:
                watcher.questions.append(question)  # a typo: nothing was watched
                return answer
        return watcher.ask(question)

    observations = run_motor_test(robot, ask, console)
    assert observations[0].mapping is PortMapping.LEFT_INVERTED
    # "again" spun M1 once more; the invalid answer was asked again without a spin
    assert [q.port for q in watcher.questions if q.kind == "wheel"] == [0, 0, 0, 1, 2, 3]
    assert "please answer one of: front-left, rear-left" in console.export_text()


def test_not_ready_spins_nothing(make_sim_robot: MakeSimRobot, console: Console) -> None:
    sim, robot = make_sim_robot(hardware=MISWIRED)
    robot.connect()
    watcher = WheelWatcher(sim)
    with pytest.raises(MotorTestError, match="cancelled: no motor was spun"):
        run_motor_test(robot, lambda question: "no", console)
    robot.wait(0.5)
    assert watcher.rolled_m == [0.0] * 4


def test_ctrl_c_during_a_spin_stops_the_motors(
    make_sim_robot: MakeSimRobot, console: Console
) -> None:
    sim, robot = make_sim_robot(hardware=MISWIRED)
    robot.connect()
    interrupted: list[float] = []

    def press_ctrl_c(sim: Simulator) -> None:
        if not interrupted and any(sim.firmware.outputs().motors):
            interrupted.append(sim.now_s)
            raise KeyboardInterrupt

    sim.every(0.2, press_ctrl_c)
    with pytest.raises(KeyboardInterrupt):
        run_motor_test(robot, WheelWatcher(sim).ask, console)
    assert interrupted
    assert sim.firmware.outputs().motors == (0, 0, 0, 0)  # STOP: at once, no ramp
    assert not robot.status().motor_test_active


def test_a_firmware_without_motor_test_is_refused(
    make_sim_robot: MakeSimRobot, console: Console, monkeypatch: pytest.MonkeyPatch
) -> None:
    _, robot = make_sim_robot()
    robot.connect()
    old = HelloInfo(1, 0, 0, 9, int(Capability.SIMULATED), 0, 48)
    monkeypatch.setattr(Robot, "hello", property(lambda self: old))
    with pytest.raises(MotorTestError, match=r"firmware 0\.0\.9 lacks the MOTOR_TEST capability"):
        run_motor_test(robot, lambda question: "yes", console)


# --- the command line -------------------------------------------------------------------


def _use_simulator(
    monkeypatch: pytest.MonkeyPatch, make_sim_robot: MakeSimRobot
) -> list[FirmwareSettings | None]:
    """``--port X`` opens a simulated MISWIRED robot answered by a WheelWatcher."""
    sent: list[FirmwareSettings | None] = []

    def open_robot(port: str, firmware: FirmwareSettings | None = None) -> Robot:
        sent.append(firmware)
        sim, robot = make_sim_robot(hardware=MISWIRED, firmware=firmware)
        watcher = WheelWatcher(sim)
        monkeypatch.setattr(motor_test_cli, "prompt_ask", lambda console: watcher.ask)
        return robot

    monkeypatch.setattr(motor_test_cli, "open_robot", open_robot)
    return sent


def test_the_command_writes_the_profile(
    monkeypatch: pytest.MonkeyPatch,
    make_sim_robot: MakeSimRobot,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    path = tmp_path / "robot.yaml"
    RobotProfile(trim_right_pct=110).to_file(path)
    sent = _use_simulator(monkeypatch, make_sim_robot)
    code = main(["motor-test", "--port", "sim0", "--profile", str(path), "--seconds", "1"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert sent == [RobotProfile(trim_right_pct=110).firmware_settings()]
    assert RobotProfile.from_file(path) == RobotProfile(trim_right_pct=110, motor_map=MISWIRED_MAP)
    assert "connected to firmware 0.1.0 on sim0" in out
    assert f"wrote the motor map into {path}" in out


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--duty", "0"], "--duty must be in (0, 1]"),
        (["--duty", "1.5"], "--duty must be in (0, 1]"),
        (["--seconds", "0"], "--seconds must be in (0, 10] s"),
        (["--seconds", "60"], "--seconds must be in (0, 10] s"),
    ],
)
def test_the_command_refuses_bad_spins(
    args: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["motor-test", "--port", "sim0", *args]) == 2
    assert message in capsys.readouterr().err


def test_a_bad_profile_is_refused_before_any_motor_turns(
    monkeypatch: pytest.MonkeyPatch,
    make_sim_robot: MakeSimRobot,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    path = tmp_path / "robot.yaml"
    write_text_atomic(path, "format: floorbot-robot/1\nmotor_map: {M1: sideways}\n")
    sent = _use_simulator(monkeypatch, make_sim_robot)
    assert main(["motor-test", "--port", "sim0", "--profile", str(path)]) == 2
    assert "motor_map.M1: expected one of left, right" in capsys.readouterr().err
    assert sent == []  # the robot was never opened
