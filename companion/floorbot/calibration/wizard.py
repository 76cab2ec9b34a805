"""The calibration steps in order, each one's result feeding the next.

``intrinsics`` (K, distortion) -> ``floor`` (phase 1: height, tilt, roll) -> ``mount``
(phase 2: the camera's yaw and foot point) -> ``motion`` (the motion constants; then the
mount is solved again with the measured spin centre) -> ``servo`` (the presets' yaw, the
pan axis and the servo's scale). A step that is not run takes its input from the profile.
"""

from __future__ import annotations

import contextlib
from collections.abc import Sequence

from floorbot.calibration.floor import calibrate_floor
from floorbot.calibration.motion import fit_motion
from floorbot.calibration.pinhole import CameraOnFloor
from floorbot.calibration.results import (
    Results,
    floor_to_robot_of,
    mount_disagreements,
    updated_camera_profile,
    updated_robot_profile,
)
from floorbot.calibration.robot_frame import solve_floor_to_robot, spin_centre_y_m
from floorbot.calibration.robot_steps import (
    Bench,
    collect_floor,
    collect_motion,
    collect_mount,
    collect_servo,
)

ROBOT_STEPS = ("floor", "mount", "servo", "motion")


def run_robot_steps(bench: Bench, steps: Sequence[str], results: Results) -> Results:
    """Run the robot steps asked for (in the order of the module docstring), updating
    ``bench.camera`` and ``bench.robot_profile`` as each result comes; returns
    ``results`` with theirs. The robot is stopped whatever happens."""
    robot_profile = bench.robot_profile
    try:
        if "floor" in steps:
            bench.say("floor: the square on the floor, the robot still")
            placements = collect_floor(bench)
            results.floor = calibrate_floor(placements, bench.camera.intrinsics.K)
            results.notes.extend(mount_disagreements(bench.camera.mount, results.floor))
            bench.camera = updated_camera_profile(
                bench.camera, robot_profile, Results(floor=results.floor)
            )
        m = bench.camera.mount
        floor = CameraOnFloor(m.height_m, m.tilt_rad, m.roll_rad)
        motions = []
        if "mount" in steps:
            bench.say("mount: short spins and runs with the squares fixed on the floor")
            guess = floor_to_robot_of(bench.camera, robot_profile)
            motions = collect_mount(bench, floor, guess)
            spin_y = spin_centre_y_m(robot_profile.motion) if robot_profile.measured_motion else 0.0
            results.mount = solve_floor_to_robot(motions, guess, spin_y)
            bench.camera = updated_camera_profile(
                bench.camera, robot_profile, Results(mount=results.mount)
            )
        if "motion" in steps:
            bench.say("motion: timed runs at several duties, forward, backward, spinning")
            t = floor_to_robot_of(bench.camera, robot_profile)
            runs, tracked = collect_motion(bench, floor, t)
            results.motion = fit_motion(
                runs, robot_profile.ramp_time_s, tracked, guess=robot_profile.motion
            )
            bench.robot_profile = updated_robot_profile(robot_profile, results)
            if motions and results.mount is not None:
                # the spin centre is known now: solve the mount again from the same motions
                spin_y = spin_centre_y_m(results.motion.constants)
                results.mount = solve_floor_to_robot(motions, results.mount, spin_y)
                bench.camera = updated_camera_profile(
                    bench.camera, robot_profile, Results(mount=results.mount)
                )
        if "servo" in steps:
            bench.say("servo: the squares seen from the centre, left and right presets")
            t = floor_to_robot_of(bench.camera, robot_profile)
            results.presets = collect_servo(bench, floor, t)
            bench.camera = updated_camera_profile(
                bench.camera, robot_profile, Results(presets=results.presets)
            )
    finally:
        # best effort: the error that got us here is the one to report
        with contextlib.suppress(Exception):
            bench.robot.stop()
    return results
