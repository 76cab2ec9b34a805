"""The robot steps on the simulated bench: the simulated robot's TRUE camera differs from
the profile believed, and the steps find the truth through the frames and the link alone."""

from __future__ import annotations

import math

import pytest

from floorbot.calibration.camera import CameraProfile, Mount, ServoScale
from floorbot.calibration.floor import CalibrationError
from floorbot.calibration.motion import fit_motion
from floorbot.calibration.pinhole import CameraOnFloor
from floorbot.calibration.results import Results, floor_to_robot_of, updated_camera_profile
from floorbot.calibration.robot_steps import collect_motion
from floorbot.calibration.sim_rig import open_sim_bench, true_motion_constants
from floorbot.calibration.wizard import run_robot_steps
from floorbot.robot_profile import RobotProfile

TRUE = CameraProfile(
    mount=Mount(
        pan_axis_x_m=0.097,
        pan_axis_y_m=0.004,
        forward_offset_m=0.022,
        height_m=0.1437,
        tilt_rad=math.radians(26.2),
        roll_rad=math.radians(0.8),
    ),
    servo=ServoScale(centre_deg=113.5, gain=0.96),
)
PROFILE = RobotProfile()


def test_floor_mount_and_servo_find_the_true_camera() -> None:
    sim_bench = open_sim_bench(TRUE, PROFILE, seed=3)
    believed = CameraProfile()  # the shipped profile: 2 cm lower, 1.2° less tilt, ...
    try:
        bench = sim_bench.bench(believed, PROFILE)
        results = run_robot_steps(bench, ["floor", "mount", "servo"], Results())
    finally:
        sim_bench.close()
    assert results.floor is not None and len(results.floor.placements) >= 5
    assert abs(results.floor.camera.height_m - TRUE.mount.height_m) < 1e-3
    assert abs(results.floor.camera.tilt_rad - TRUE.mount.tilt_rad) < math.radians(0.1)
    assert results.notes == []  # 3.7 mm and 1.2° off: within what the profile may be off
    estimate = updated_camera_profile(believed, PROFILE, results)
    t_true, t_est = floor_to_robot_of(TRUE, PROFILE), floor_to_robot_of(estimate, PROFILE)
    assert abs(t_est.yaw_rad - t_true.yaw_rad) < math.radians(0.3)
    assert math.hypot(t_est.x_m - t_true.x_m, t_est.y_m - t_true.y_m) < 0.004
    for deg in (50, 115, 170):
        assert abs(estimate.servo.pan_rad(deg) - TRUE.servo.pan_rad(deg)) < math.radians(0.4)
    assert estimate.record is not None and estimate.record.steps == "floor mount servo"


def test_motion_runs_measure_the_simulated_drive() -> None:
    sim_bench = open_sim_bench(CameraProfile(), PROFILE, seed=5)
    camera = CameraProfile()
    m = camera.mount
    try:
        bench = sim_bench.bench(camera, PROFILE)
        runs, tracked = collect_motion(
            bench,
            CameraOnFloor(m.height_m, m.tilt_rad, m.roll_rad),
            floor_to_robot_of(camera, PROFILE),
            duties=(0.3, 1.0),
        )
    finally:
        sim_bench.close()
    fit = fit_motion(runs, PROFILE.ramp_time_s, tracked, guess=PROFILE.motion)
    truth = true_motion_constants(sim_bench.sim.hardware)
    got = fit.constants
    for name in (
        "forward_m_s_at_full",
        "backward_m_s_at_full",
        "spin_left_rad_s_at_full",
        "spin_right_rad_s_at_full",
        "deadband_duty",
    ):
        assert getattr(got, name) == pytest.approx(getattr(truth, name), rel=0.02), name
    assert got.response_s == pytest.approx(truth.response_s, rel=0.15)
    assert tracked, "the full-duty straight runs were followed frame by frame"


def test_no_square_in_view_is_said() -> None:
    sim_bench = open_sim_bench(CameraProfile(), PROFILE, seed=0)
    try:
        bench = sim_bench.bench(CameraProfile(), PROFILE)
        sim_bench.robot.drive(-0.6, 0.6)  # turn away from the squares
        sim_bench.robot.wait(1.1)
        sim_bench.robot.stop()
        with pytest.raises(CalibrationError, match="square"):
            run_robot_steps(bench, ["mount"], Results())
    finally:
        sim_bench.close()
