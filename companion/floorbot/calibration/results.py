"""From the calibration steps' results to the profiles: the camera profile (intrinsics,
mount, servo scale) and the robot profile's motion constants, and the checks that say
when a measurement disagrees with what the profile said.

Pure: results and the old profiles in, new profiles and lines of text out.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

from floorbot.calibration.camera import CalibrationRecord, CameraProfile, Mount, ServoScale
from floorbot.calibration.floor import FloorCalibration
from floorbot.calibration.intrinsics import IntrinsicsCalibration
from floorbot.calibration.motion import MotionFit
from floorbot.calibration.robot_frame import FloorToRobot
from floorbot.calibration.servo import PresetYaw, pan_axis, servo_line
from floorbot.robot_profile import RobotProfile

HEIGHT_TOLERANCE_M = 0.01
ANGLE_TOLERANCE_RAD = math.radians(2.0)


@dataclass
class Results:
    """What the steps of one run measured (None: the step did not run)."""

    intrinsics: IntrinsicsCalibration | None = None
    floor: FloorCalibration | None = None
    mount: FloorToRobot | None = None
    presets: list[PresetYaw] | None = None
    motion: MotionFit | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def steps(self) -> list[str]:
        """The names of the steps that ran, in order."""
        names = [
            ("intrinsics", self.intrinsics),
            ("floor", self.floor),
            ("mount", self.mount),
            ("servo", self.presets),
            ("motion", self.motion),
        ]
        return [n for n, r in names if r is not None]


def mount_disagreements(believed: Mount, floor: FloorCalibration) -> list[str]:
    """One line per mount figure that phase 1 measured differently from the profile
    (height beyond 1 cm, tilt or roll beyond 2°)."""
    c = floor.camera
    out = []
    if abs(c.height_m - believed.height_m) > HEIGHT_TOLERANCE_M:
        out.append(
            f"the camera is {100 * c.height_m:.1f} cm above the floor, the profile said "
            f"{100 * believed.height_m:.1f} cm: measure it with a ruler; if the ruler "
            "agrees with the profile, recalibrate the intrinsics"
        )
    for name, measured, said in (
        ("tilt", c.tilt_rad, believed.tilt_rad),
        ("roll", c.roll_rad, believed.roll_rad),
    ):
        if abs(measured - said) > ANGLE_TOLERANCE_RAD:
            out.append(
                f"the camera's {name} is {math.degrees(measured):.1f}°, the profile said "
                f"{math.degrees(said):.1f}°: is the camera bracket loose or bent?"
            )
    return out


def updated_camera_profile(
    base: CameraProfile, robot: RobotProfile, results: Results, name: str | None = None
) -> CameraProfile:
    """``base`` with what ``results`` measured (module docstring of each step).

    The mount's yaw and foot point at the centre preset come from phase 2; the presets
    then give the pan axis, the optical centre's offset and the servo's scale. Without
    the servo step the measured yaw at the centre preset moves the servo's centre (the
    scale's gain and sign are kept) and the axis is placed behind the foot point by the
    profile's offset.
    """
    profile = base
    if results.intrinsics is not None:
        profile = replace(profile, intrinsics=results.intrinsics.intrinsics)
    m = profile.mount
    if results.floor is not None:
        c = results.floor.camera
        m = replace(m, height_m=c.height_m, tilt_rad=c.tilt_rad, roll_rad=c.roll_rad)
    servo = profile.servo
    centre_deg = robot.servo.centre_deg
    if results.presets is not None and len(results.presets) >= 2:
        axis_x, axis_y, offset = pan_axis(results.presets)
        line_centre, sign, gain = servo_line(results.presets)
        table = tuple(sorted((float(p.servo_deg), p.yaw_rad) for p in results.presets))
        servo = ServoScale(centre_deg=line_centre, sign=sign, gain=gain, presets=table)
        m = replace(m, pan_axis_x_m=axis_x, pan_axis_y_m=axis_y, forward_offset_m=offset)
    elif results.mount is not None:
        t = results.mount
        shift = t.yaw_rad - servo.pan_rad(centre_deg)
        table = tuple((d, p + shift) for d, p in servo.presets)
        servo = replace(
            servo,
            centre_deg=servo.centre_deg - servo.sign * math.degrees(shift) / servo.gain,
            presets=table,
        )
        m = replace(
            m,
            pan_axis_x_m=t.x_m - m.forward_offset_m * math.cos(t.yaw_rad),
            pan_axis_y_m=t.y_m - m.forward_offset_m * math.sin(t.yaw_rad),
        )
    record = _record(profile.record, results)
    return replace(profile, name=name or profile.name, mount=m, servo=servo, record=record)


def _record(old: CalibrationRecord | None, results: Results) -> CalibrationRecord:
    r = old or CalibrationRecord()
    steps = sorted(
        set(r.steps.split()) | set(results.steps),
        key=["intrinsics", "floor", "mount", "servo", "motion"].index,
    )
    r = replace(r, steps=" ".join(steps), made_at=time.strftime("%Y-%m-%dT%H:%M:%S"))
    if results.intrinsics is not None:
        i = results.intrinsics
        r = replace(
            r,
            intrinsics_rms_px=i.rms_px,
            intrinsics_views=len(i.views),
            camera_matrix_std=(i.std["fx"], i.std["fy"], i.std["cx"], i.std["cy"]),
        )
    if results.floor is not None:
        r = replace(
            r, floor_rms_px=results.floor.rms_px, floor_placements=len(results.floor.placements)
        )
    if results.mount is not None:
        r = replace(r, mount_residual_mm=results.mount.residual_mm)
    return r


def updated_robot_profile(base: RobotProfile, results: Results) -> RobotProfile:
    """``base`` with the measured motion constants (unchanged without the motion step)."""
    if results.motion is None:
        return base
    return replace(base, measured_motion=results.motion.constants)


def floor_to_robot_of(profile: CameraProfile, robot: RobotProfile) -> FloorToRobot:
    """T at the centre preset as the profile believes it (phase 2's start)."""
    yaw = profile.servo.pan_rad(robot.servo.centre_deg)
    m = profile.mount
    return FloorToRobot(
        yaw,
        m.pan_axis_x_m + m.forward_offset_m * math.cos(yaw),
        m.pan_axis_y_m + m.forward_offset_m * math.sin(yaw),
    )
