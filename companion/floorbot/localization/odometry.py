"""Dead reckoning from what the firmware reports it actually drove the motors with.

The firmware ramps every change of target, so what the wheels get is not what the
companion commanded: its TELEMETRY frames carry the four ports' outputs after mapping, trim
and ramp (docs/protocol.md §3). Dead reckoning integrates those, through the robot
profile's motion constants (:class:`floorbot.robot_profile.MotionConstants`, measured by
``floorbot calibrate motion``; seed 002's robot has no wheel encoders):

1. side duty: the mean of the side's ports, sign-corrected for inverted motors, by the
   profile's motor map;
2. effective duty (dead band removed), then the wheels' lag behind the output, a first-
   order response of time constant ``response_s`` (exact discretisation over a sample
   interval);
3. body twist (v, omega) from the effective duties, integrated along the exact arc.

Each sample's outputs are held until the next sample (the firmware's ramps make them
change slowly); the interval comes from the firmware's own uptime, so batching on the
companion side does not distort it. Timing: a sample is decoded a few milliseconds after
the firmware sent it, and the newest one is up to a telemetry period old when a camera
frame arrives; on a robot turning at a radian per second that is a degree of heading. So
each sample is placed at its firmware time on the session clock (the uptime plus the
smallest decode-minus-uptime offset seen, the link's latency floor), and a pose asked for
after the newest sample is extrapolated with the outputs it holds. An interval longer
than ``MAX_GAP_S`` (telemetry lost) integrates only ``MAX_GAP_S`` of it: the firmware's
link watchdog stops the motors within 0.25 s of silence.

Frames: the odometry frame is fixed at the pose the integration started from; poses are
the axle centre's, x, y [m], theta [rad] CCW (not wrapped).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

from floorbot.geometry import Pose2D, integrate_arc, interpolate_pose
from floorbot.link.status import TelemetrySample
from floorbot.robot_profile import MotionConstants, MotorMap

ORIGIN = Pose2D(0.0, 0.0, 0.0)
MAX_GAP_S = 0.5  # [s] longest telemetry gap integrated with the last outputs held


def side_duties(
    port_duty: tuple[float, float, float, float], motor_map: MotorMap
) -> tuple[float, float]:
    """(left, right) duty [-1, 1] the ports M1..M4 drive their sides with (+ = forward)."""
    sums = {True: 0.0, False: 0.0}
    counts = {True: 0, False: 0}
    for duty, mapping in zip(port_duty, motor_map, strict=True):
        if mapping.name == "UNUSED":
            continue
        sums[mapping.is_left] += -duty if mapping.inverted else duty
        counts[mapping.is_left] += 1
    left = sums[True] / counts[True] if counts[True] else 0.0
    right = sums[False] / counts[False] if counts[False] else 0.0
    return left, right


@dataclass(frozen=True)
class OdometryPose:
    """The dead-reckoned pose at a time [s] of the session clock."""

    t_s: float
    pose: Pose2D


@dataclass(frozen=True)
class OdometryState:
    """What :class:`DeadReckoning` carries, to save and restore it (a resumed session).
    The history, the firmware's uptime and its offset to the session clock are not kept:
    the next telemetry sample starts the integration and the offset afresh (the firmware
    of a new session has rebooted), from this pose, with the wheels at rest.

    Attributes:
        pose: the pose at the last sample (odometry frame).
        distance_m, rotation_rad: [m], [rad] driven and turned so far (absolute).
        samples, gaps: counts so far.
        wheels: the wheels' effective duties (left, right) at the last sample: how it was
            moving when the state was taken.
    """

    pose: Pose2D
    distance_m: float
    rotation_rad: float
    samples: int
    gaps: int
    wheels: tuple[float, float]


class DeadReckoning:
    """Integrates TELEMETRY samples into a pose in the odometry frame.

    Args:
        motion: the motion constants.
        motor_map: which side each port M1..M4 drives (the robot profile's).
        start: the pose the odometry frame starts at.
        history_s: [s] how far back :meth:`pose_at` can look.
    """

    def __init__(
        self,
        motion: MotionConstants,
        motor_map: MotorMap,
        start: Pose2D = ORIGIN,
        history_s: float = 20.0,
    ) -> None:
        self.motion = motion
        self.motor_map = motor_map
        self.history_s = history_s
        self._pose = start
        self._history: list[OdometryPose] = []
        self._times: list[float] = []  # the history's times, for bisection
        self._last_uptime_s: float | None = None
        self._clock_offset_s = math.inf  # session time minus firmware uptime, its minimum
        self._held = (0.0, 0.0)  # effective duties (left, right) the wheels are driven at
        self._wheels = (0.0, 0.0)  # the wheels' lagged effective duties
        self.distance_m = 0.0  # [m] path length driven (absolute)
        self.rotation_rad = 0.0  # [rad] rotation (absolute)
        self.samples = 0
        self.gaps = 0  # intervals longer than MAX_GAP_S

    @property
    def pose(self) -> Pose2D:
        """The pose at the last sample."""
        return self._pose

    @property
    def moving(self) -> bool:
        """True while the wheels are driven or still rolling (effective duty above 1 %)."""
        return max(abs(v) for v in (*self._held, *self._wheels)) > 0.01

    def add(self, sample: TelemetrySample) -> None:
        """Integrate up to ``sample`` (its outputs are held from now on)."""
        status = sample.status
        uptime = status.uptime_s
        if self._last_uptime_s is not None and uptime >= self._last_uptime_s:
            dt = uptime - self._last_uptime_s
            if dt > MAX_GAP_S:
                self.gaps += 1
                dt = MAX_GAP_S
            self._integrate(dt)
        else:  # first sample, or the firmware rebooted (its motors are off after a boot)
            self._wheels = (0.0, 0.0) if self._last_uptime_s is not None else self._wheels
            self._clock_offset_s = math.inf
        self._last_uptime_s = uptime
        self._clock_offset_s = min(self._clock_offset_s, sample.time_s - uptime)
        sample_t = uptime + self._clock_offset_s
        left, right = side_duties(status.port_duty, self.motor_map)
        self._held = (self.motion.effective_duty(left), self.motion.effective_duty(right))
        self.samples += 1
        if self._times and sample_t <= self._times[-1]:
            sample_t = self._times[-1] + 1e-6  # keep the history ordered
        self._history.append(OdometryPose(sample_t, self._pose))
        self._times.append(sample_t)
        if self._times[0] < sample_t - 2.0 * self.history_s:  # trim now and then
            cut = bisect.bisect_left(self._times, sample_t - self.history_s)
            del self._history[:cut]
            del self._times[:cut]

    def to_state(self) -> OdometryState:
        """What dead reckoning carries (see :class:`OdometryState`)."""
        return OdometryState(
            self._pose, self.distance_m, self.rotation_rad, self.samples, self.gaps, self._wheels
        )

    def restore(self, state: OdometryState) -> None:
        """Carry ``state`` again: the next sample starts from its pose, wheels at rest."""
        self._pose = Pose2D(*state.pose)
        self.distance_m, self.rotation_rad = state.distance_m, state.rotation_rad
        self.samples, self.gaps = state.samples, state.gaps
        self._history.clear()
        self._times.clear()
        self._last_uptime_s = None
        self._held = self._wheels = (0.0, 0.0)

    def _extrapolated(self, dt: float) -> Pose2D:
        """The pose ``dt`` [s] after the newest sample, its outputs held (no state change)."""
        if dt <= 0.0:
            return self._pose
        pose, wheels = self._pose, self._wheels
        distance, rotation = self.distance_m, self.rotation_rad
        self._integrate(dt)
        out = self._pose
        self._pose, self._wheels = pose, wheels
        self.distance_m, self.rotation_rad = distance, rotation
        return out

    def _integrate(self, dt: float) -> None:
        tau = self.motion.response_s
        # exact first-order lag over dt, and the mean lagged value over the interval
        if tau <= 0.0 or dt <= 0.0:
            blend = mean_blend = 1.0 if dt > 0.0 else 0.0
        else:
            blend = -math.expm1(-dt / tau)
            mean_blend = 1.0 - tau / dt * blend
        old, target = self._wheels, self._held
        mean = tuple(o + (g - o) * mean_blend for o, g in zip(old, target, strict=True))
        self._wheels = (
            old[0] + (target[0] - old[0]) * blend,
            old[1] + (target[1] - old[1]) * blend,
        )
        v, omega = self.motion.twist_of_effective(mean[0], mean[1])
        self._pose = integrate_arc(self._pose, v, omega, dt)
        self.distance_m += abs(v) * dt
        self.rotation_rad += abs(omega) * dt

    def pose_at(self, t_s: float) -> Pose2D:
        """The dead-reckoned pose at session time ``t_s`` [s], interpolated between samples
        (the first kept sample's before it; after the newest, extrapolated with the
        outputs it holds)."""
        history = self._history
        if not history:
            return self._pose
        if t_s >= history[-1].t_s:
            return self._extrapolated(min(t_s - history[-1].t_s, MAX_GAP_S))
        if t_s <= history[0].t_s:
            return history[0].pose
        i = bisect.bisect_right(self._times, t_s)
        a, b = history[i - 1], history[i]
        span = b.t_s - a.t_s
        return interpolate_pose(a.pose, b.pose, 0.0 if span <= 0 else (t_s - a.t_s) / span)
