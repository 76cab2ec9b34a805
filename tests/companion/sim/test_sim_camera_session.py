"""Sessions on the synthetic camera: camera perception is the default, and a camera that
cannot see or stops delivering leaves the robot stopped, never driving blind."""

from __future__ import annotations

import math

from floorbot.session.recorder import FrameTap
from floorbot.sim.render.camera import RenderConditions, SimCamera, SimCameraSource
from floorbot.sim.run import SimRunConfig, simulate
from floorbot.sim.simulator import SimSetup, Simulator
from floorbot.sim.world.model import World


def test_the_default_session_sees_through_the_camera() -> None:
    run = simulate(
        SimRunConfig(World.named("empty_room"), seed=1, duration_s=20.0, strategy="reactive")
    )
    assert run.perception.name == "camera"
    assert run.outcome.completed
    assert run.sim.coverage.report().path_length_m > 0.5


def test_a_camera_that_stops_delivering_ends_the_session_with_the_robot_stopped() -> None:
    run = simulate(SimRunConfig(World.named("empty_room"), seed=2, duration_s=60.0,
                                strategy="reactive", camera_fails_at_s=8.0))  # fmt: skip
    assert not run.outcome.completed
    assert "stopped delivering frames" in run.outcome.reason
    assert run.sim.firmware.outputs().motors == (0, 0, 0, 0)
    assert run.sim.now_s < 20.0  # it did not go on for the whole minute
    assert any(e.kind == "fault" for e in run.log.events)


def test_in_the_dark_the_robot_stops_and_does_not_drive_blind() -> None:
    dark = RenderConditions(light_level=0.0, noise_std=1.0)
    run = simulate(SimRunConfig(World.named("empty_room"), seed=3, duration_s=30.0,
                                strategy="reactive", conditions=dark))  # fmt: skip
    assert not run.outcome.completed
    assert "unusable frames" in run.outcome.reason
    assert run.log.count("blind") >= 1
    assert run.sim.coverage.report().path_length_m < 0.01
    assert run.sim.collisions == 0


def test_the_camera_delivers_at_its_frame_rate() -> None:
    sim = Simulator(SimSetup(world=World.named("empty_room")))
    source = SimCameraSource(SimCamera(sim), frame_rate_hz=10.0)
    first = source.grab()
    sim.advance(50_000)  # half a frame period later: the same frame
    assert source.grab() is first and source.frame_count == 1
    sim.advance(60_000)
    assert source.grab() is not first and source.frame_count == 2
    assert math.isclose(source.frame_period_s, 0.1)


def test_the_frame_shape_is_known_without_rendering_a_frame() -> None:
    # the session learns the size before the link is up; a rendered frame would draw
    # sensor noise, and the session's frames would differ from those of the same seed
    sim = Simulator(SimSetup(world=World.named("empty_room")))
    source = SimCameraSource(SimCamera(sim, size_px=(160, 120)))
    tap = FrameTap(source)
    assert tap.frame_shape() == (120, 160) and source.frame_count == 0
    assert source.grab().shape == (120, 160, 3)


def test_perception_reads_the_calibration_not_the_simulators_truth() -> None:
    """A calibration that puts the camera 6 cm too high makes every range too long: the
    scan comes from the profile it is given, never from the simulated camera itself."""
    import dataclasses

    from floorbot.calibration.camera import CameraProfile
    from floorbot.geometry import Pose2D
    from floorbot.link.robot import Robot
    from floorbot.sim.run import build_perception, build_simulator

    world = World.named("empty_room")
    world = dataclasses.replace(world, start=Pose2D(2.8, 1.5, 0.0))  # the x = 4 wall 1.2 m ahead
    truth = CameraProfile()
    wrong = dataclasses.replace(truth, mount=dataclasses.replace(truth.mount, height_m=0.20))
    ranges = {}
    for name, calibration in (("right", truth), ("wrong", wrong)):
        # seed 002's moments alone: the fused segmenter's boundary step ends the floor at
        # the start of the wall's contact shadow, ~9 cm before its foot at this range
        config = SimRunConfig(world, seed=4, calibration=calibration, segmenter="moments")
        sim = build_simulator(config)
        robot = Robot(sim.open_port, sim.clock)
        robot.connect()
        ranges[name] = build_perception(config, sim, robot).scan().nearest_m(0.0, 0.11)
    assert abs(ranges["right"] - (4.0 - 2.92)) < 0.08  # camera 0.12 m ahead of the axle
    assert ranges["wrong"] > ranges["right"] * 1.2
