"""Skid-steer drive physics: four motor port outputs in, a new pose out.

The inputs are exactly what the firmware drives the Adafruit Motor Shield ports M1..M4
with: integers -255..255, + = AFMotor ``FORWARD``. :class:`SimRobotHardware` is the
simulated robot's physical truth (which wheel each port really turns, whether it is wired
backwards, how strong each motor is), independent of the robot profile the companion
believes, so the simulator can test calibration and motor-test against a robot that is
not what the profile says.

Per wheel: a deadband (below it the wheel does not turn), then ground speed
``gain * speed_at_full * (|u| - deadband) / (255 - deadband)``, reached through a
first-order lag of time constant tau (exact discretisation: ``w += (target - w) *
(1 - exp(-dt / tau))``). A stuck port's wheel never turns. Each side's speed is the mean of
its two wheels, times ``1 + slip`` with slip ~ N(0, slip_noise_std) per side per step.
Body motion: ``v = (v_right + v_left) / 2``, ``omega = (v_right - v_left) /
(track_width * effective_track_factor)``; skid-steer wheels scrub sideways when turning,
which makes the robot turn slower than a differential drive of the same track, hence the
factor (about 1.4 for four-wheel skid steer). Within a step v and omega are the step means
of the lagged speeds, and the pose moves along the exact arc for constant v, omega.
World frame x, y [m], theta [rad] CCW; robot frame x forward, y left.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np

from floorbot.geometry import Pose2D, integrate_arc
from floorbot.link.codes import PortMapping
from floorbot.robot_profile import RobotProfile

Side = Literal["left", "right"]
PortTuple = tuple[int, int, int, int]
WheelSpeeds = tuple[float, float, float, float]
MAX_PWM = 255


@dataclass(frozen=True)
class SimRobotHardware:
    """The simulated robot's physical truth, per port M1..M4 where it applies.

    Attributes:
        port_side: which side's wheel each port turns.
        port_inverted: the motor is wired backwards (FORWARD rolls the wheel backwards).
        port_gain: speed factor per motor (1.05 = 5 % faster than nominal).
        stuck_ports: indices 0..3 of ports whose wheel does not turn (a fault).
        deadband_pwm: |PWM| below which a wheel does not turn [PWM units].
        speed_at_full_m_s: ground speed of a nominal wheel at PWM 255 [m/s].
        motor_time_constant_s: first-order lag of wheel speed [s].
        track_width_m: distance between the left and right wheel contact lines [m].
        effective_track_factor: skid-steer slip factor on the track for turning (>= 1).
        slip_noise_std: std of the per-side multiplicative speed noise per step [-].
    """

    port_side: tuple[Side, Side, Side, Side] = ("right", "right", "left", "left")
    port_inverted: tuple[bool, bool, bool, bool] = (False, False, False, False)
    port_gain: WheelSpeeds = (1.0, 1.0, 1.0, 1.0)
    stuck_ports: frozenset[int] = field(default_factory=frozenset)
    deadband_pwm: int = 30
    speed_at_full_m_s: float = 0.30
    motor_time_constant_s: float = 0.08
    track_width_m: float = 0.15
    effective_track_factor: float = 1.4
    slip_noise_std: float = 0.0

    def __post_init__(self) -> None:
        if not 0 <= self.deadband_pwm < MAX_PWM:
            raise ValueError("deadband_pwm must be in 0..254")
        if self.motor_time_constant_s < 0.0 or self.slip_noise_std < 0.0:
            raise ValueError("motor_time_constant_s and slip_noise_std must be >= 0")
        if self.track_width_m <= 0.0 or self.effective_track_factor <= 0.0:
            raise ValueError("track_width_m and effective_track_factor must be > 0")
        if not self.stuck_ports <= {0, 1, 2, 3}:
            raise ValueError("stuck_ports must be port indices 0..3")
        for side in ("left", "right"):
            if side not in self.port_side:
                raise ValueError(f"no port drives the {side} side")

    @classmethod
    def matching(cls, profile: RobotProfile, **overrides: Any) -> SimRobotHardware:
        """Hardware wired and sized as ``profile`` says (unused ports become right side,
        stuck, so they never move the robot); keyword overrides replace fields."""
        sides: list[Side] = []
        inverted: list[bool] = []
        stuck: set[int] = set()
        for port, mapping in enumerate(profile.motor_map):
            sides.append("left" if mapping.is_left else "right")
            inverted.append(mapping.inverted)
            if mapping is PortMapping.UNUSED:
                stuck.add(port)
        base = cls(
            port_side=(sides[0], sides[1], sides[2], sides[3]),
            port_inverted=(inverted[0], inverted[1], inverted[2], inverted[3]),
            stuck_ports=frozenset(stuck),
            speed_at_full_m_s=profile.wheel_speed_at_full_m_s,
            track_width_m=profile.track_width_m,
        )
        return replace(base, **overrides)


@dataclass(frozen=True)
class DriveState:
    """Explicit state of the drive: pose, lagged wheel ground speeds and the last twist.

    Attributes:
        pose: world pose of the axle centre.
        wheel_speed_m_s: ground speed of each port's wheel, + = rolling forward [m/s].
        v_m_s: mean forward speed over the last step [m/s].
        omega_rad_s: mean turn rate over the last step [rad/s], CCW +.
    """

    pose: Pose2D
    wheel_speed_m_s: WheelSpeeds = (0.0, 0.0, 0.0, 0.0)
    v_m_s: float = 0.0
    omega_rad_s: float = 0.0


def wheel_target_speed(hardware: SimRobotHardware, port: int, output: int) -> float:
    """Steady ground speed [m/s] of ``port``'s wheel driven with PWM ``output``."""
    if port in hardware.stuck_ports:
        return 0.0
    pwm = max(-MAX_PWM, min(MAX_PWM, output))
    if hardware.port_inverted[port]:
        pwm = -pwm
    magnitude = abs(pwm) - hardware.deadband_pwm
    if magnitude <= 0:
        return 0.0
    fraction = magnitude / (MAX_PWM - hardware.deadband_pwm)
    return math.copysign(hardware.port_gain[port] * hardware.speed_at_full_m_s * fraction, pwm)


@dataclass(frozen=True)
class _Wheels:
    """What step_drive needs of a hardware, per port: stuck, inverted, ``gain × speed at
    full`` [m/s]; the ports of each side (worked out once per hardware)."""

    stuck: tuple[bool, bool, bool, bool]
    inverted: tuple[bool, bool, bool, bool]
    full_m_s: WheelSpeeds
    left: tuple[int, ...]
    right: tuple[int, ...]


@functools.lru_cache(maxsize=64)
def _wheels(hardware: SimRobotHardware) -> _Wheels:
    ports = range(4)
    return _Wheels(
        stuck=tuple(p in hardware.stuck_ports for p in ports),  # type: ignore[arg-type]
        inverted=hardware.port_inverted,
        full_m_s=tuple(hardware.port_gain[p] * hardware.speed_at_full_m_s for p in ports),  # type: ignore[arg-type]
        left=tuple(p for p in ports if hardware.port_side[p] == "left"),
        right=tuple(p for p in ports if hardware.port_side[p] == "right"),
    )


def step_drive(
    hardware: SimRobotHardware,
    state: DriveState,
    port_outputs: PortTuple,
    dt_s: float,
    rng: np.random.Generator | None = None,
    *,
    slip: tuple[float, float] | None = None,
) -> DriveState:
    """Advance the drive by ``dt_s`` [s] with the ports driven at ``port_outputs``.

    ``rng`` supplies the slip noise; it is required when ``hardware.slip_noise_std`` > 0 and
    is not drawn from otherwise. A caller drawing the noise in batches gives this step's
    (left, right) draws of N(0, slip_noise_std) as ``slip`` instead (the same numbers as
    ``rng.normal(0, slip_noise_std, size=2)`` step by step). Heading is not wrapped (it
    accumulates turns).
    """
    if dt_s < 0.0:
        raise ValueError("dt_s must be >= 0")
    tau = hardware.motor_time_constant_s
    # blend towards the target and the mean of the lagged speed over the step
    if tau == 0.0:
        blend, mean_blend = 1.0, 1.0
    elif dt_s == 0.0:
        blend, mean_blend = 0.0, 0.0
    else:
        blend = -math.expm1(-dt_s / tau)
        mean_blend = 1.0 - tau / dt_s * blend
    wheels = _wheels(hardware)
    deadband = hardware.deadband_pwm
    span = MAX_PWM - deadband
    new_speeds = [0.0, 0.0, 0.0, 0.0]
    mean_speeds = [0.0, 0.0, 0.0, 0.0]
    for port in range(4):
        # wheel_target_speed, inline: this runs every physics step
        target = 0.0
        old = state.wheel_speed_m_s[port]
        if wheels.stuck[port]:
            old = 0.0  # a stuck wheel stops dead, whatever it was doing
        else:
            pwm = max(-MAX_PWM, min(MAX_PWM, port_outputs[port]))
            if wheels.inverted[port]:
                pwm = -pwm
            magnitude = abs(pwm) - deadband
            if magnitude > 0:
                target = math.copysign(wheels.full_m_s[port] * (magnitude / span), pwm)
        new_speeds[port] = old + (target - old) * blend
        mean_speeds[port] = old + (target - old) * mean_blend
    left = sum([mean_speeds[p] for p in wheels.left]) / len(wheels.left)
    right = sum([mean_speeds[p] for p in wheels.right]) / len(wheels.right)
    if hardware.slip_noise_std > 0.0:
        if slip is None:
            if rng is None:
                raise ValueError("slip noise needs an rng")
            draws = rng.normal(0.0, hardware.slip_noise_std, size=2)
            slip = (float(draws[0]), float(draws[1]))
        left *= 1.0 + slip[0]
        right *= 1.0 + slip[1]
    v = 0.5 * (right + left)
    omega = (right - left) / (hardware.track_width_m * hardware.effective_track_factor)
    pose = integrate_arc(state.pose, v, omega, dt_s)
    speeds: WheelSpeeds = (new_speeds[0], new_speeds[1], new_speeds[2], new_speeds[3])
    return DriveState(pose=pose, wheel_speed_m_s=speeds, v_m_s=v, omega_rad_s=omega)
