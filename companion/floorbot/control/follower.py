"""Following a planned path: pure pursuit for a skid-steer robot that turns in place.

Pure pursuit (Coulter 1992): the robot steers along the arc through a point a look-ahead
distance ahead on the path; the arc's curvature is ``2 sin(α) / L`` for a target at
bearing α and distance L. A skid-steer robot turns in place, so where the path turns
sharply (the end of a lane) it stops on the corner, turns in place towards the next leg
(when |α| exceeds ``turn_in_place_rad``), and goes on: the cleaning strip keeps its
corners, and the camera, which sees only ahead, faces the way the robot will go before it
drives.

Speed: at most ``max_duty`` of full duty on straight lanes; slower on curves, near the
end of the path, and near obstacles (within ``slow_within_m`` of the robot's front, the
speed falls linearly to ``min_fraction`` of the lane speed).

Obstacles: the caller gives the gap between the robot's front and the nearest obstacle in
the corridor ahead (the camera's virtual scan). The robot is **blocked** when that gap is
no more than what is left of the current leg plus ``stop_margin_m``: driving on, it would
touch the obstacle before the leg's end. An obstacle beyond the leg's end (the wall a lane
ends at, which the plan already keeps clear of) does not stop it; seed 002 stops at a fixed
15 cm, which would stop a robot at the end of every lane planned closer than that.

The firmware ramps every change (its ramp is part of the robot profile), so the commands
need no smoothing of their own.

Reverse segments (the planner backs the robot away from a wall after an edge run into a
corner, over floor it has just driven along) are followed the same way by a virtual robot
facing backwards: the twist it computes is driven with v negated (ω is the same physical
rotation). The camera sees only ahead, so no obstacle check applies to them.

Commands: the body twist (v [m/s], ω [rad/s]) is turned into side duties by inverting the
motion constants (:class:`floorbot.robot_profile.MotionConstants`): effective duties
``e_r = v / speed + ω / spin``, ``e_l = v / speed - ω / spin``, then the dead band added
back. Frames: map frame for the path and the pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from floorbot.geometry import Pose2D
from floorbot.robot_profile import MotionConstants


@dataclass(frozen=True)
class FollowerParams:
    """Attributes:
    lookahead_m: [m] pure pursuit's look-ahead distance.
    max_duty: the lanes' duty (the seed's MAX_SPEED is 190/255; lanes go a little faster).
    turn_duty: the duty of a turn in place. Faster turns lose the pose: with 0.8 (the
        robot turns ~1.9 rad/s instead of ~1.2), five apartment cleans (seeds 0-4, stopped
        at ~720 s) had the localization's aligned RMS over their first 600 s at 20 / 11 /
        21 / 69 / 93 cm against 7 / 6 / 13 / 13 / 13 cm with 0.55 (``bench/heading_events.
        py``), turned in place as long (30-38 % of the time against 30-34 %), and had
        cleaned less by 600 s in all five (15.1 % in the mean against 17.8 %,
        ``bench/run_table.py --at 600``).
    turn_in_place_rad: [rad] a target further off than this is turned to in place. The
        look-ahead stops at every corner of the path, however shallow, and the robot
        slows down on the way into it. Looking on past the corners the robot drives
        through (turns under this) was tried: driven through at lane speed, five
        apartment cleans (seeds 0-4, stopped at ~950 s) had cleaned 13.5 / 26.9 / 21.3 /
        16.9 / 24.9 % by 850 s (mean 20.7 %) against 26.5 / 22.3 / 24.8 / 25.7 / 20.4 %
        (mean 24.0 %), with the localization's aligned RMS over the first 600 s at 31-117
        cm against 6-13 cm (``bench/run_table.py --at 850``, ``bench/heading_events.py``).
    turn_done_rad: [rad] a turn in place ends within this of the target bearing.
    arrive_m: [m] the path is done within this of its last point.
    slow_within_m: [m] closer than this to an obstacle ahead (from the robot's front),
        slow down.
    stop_margin_m: [m] blocked when the gap to the obstacle is within what is left of
        the leg plus this (module docstring).
    min_fraction: the slowest speed near obstacles, as a fraction of the lane speed.
    """

    lookahead_m: float = 0.25
    max_duty: float = 0.85
    turn_duty: float = 0.55
    turn_in_place_rad: float = math.radians(35.0)
    turn_done_rad: float = math.radians(8.0)
    arrive_m: float = 0.05
    slow_within_m: float = 0.4
    stop_margin_m: float = 0.04
    min_fraction: float = 0.35


@dataclass(frozen=True)
class Command:
    """What to drive: side duties [-1, 1], the twist they mean, and what the follower is
    doing ("drive", "turn", "arrived", "blocked")."""

    left_duty: float
    right_duty: float
    v_m_s: float
    omega_rad_s: float
    state: str


def duty_for_effective(effective: float, motion: MotionConstants) -> float:
    """The side duty that rolls at ``effective`` of full speed (the dead band added back)."""
    if abs(effective) < 1e-6:
        return 0.0
    db = motion.deadband_duty
    return math.copysign(min(1.0, db + abs(effective) * (1.0 - db)), effective)


def duties_for_twist(
    v_m_s: float, omega_rad_s: float, motion: MotionConstants
) -> tuple[float, float]:
    """(left, right) duty for a body twist, by the motion constants (module docstring);
    scaled down together when a side would exceed full duty."""
    speed = motion.forward_m_s_at_full if v_m_s >= 0 else motion.backward_m_s_at_full
    spin = motion.spin_left_rad_s_at_full if omega_rad_s >= 0 else motion.spin_right_rad_s_at_full
    omega = omega_rad_s - motion.straight_curvature_rad_per_m * v_m_s
    e_r = v_m_s / speed + omega / spin
    e_l = v_m_s / speed - omega / spin
    peak = max(abs(e_r), abs(e_l), 1.0)
    return duty_for_effective(e_l / peak, motion), duty_for_effective(e_r / peak, motion)


class PathFollower:
    """Pure pursuit along one path (module docstring).

    Args:
        path: (N, 2) waypoints [m], map frame, in driving order (N ≥ 1).
        motion: the motion constants (for turning twists into duties).
        params: see :class:`FollowerParams`.
        reverse: (N - 1,) which segments are driven backwards (default: none).
    """

    def __init__(
        self,
        path: NDArray[np.float64],
        motion: MotionConstants,
        params: FollowerParams | None = None,
        reverse: NDArray[np.bool_] | None = None,
    ) -> None:
        pts = np.asarray(path, dtype=np.float64).reshape(-1, 2)
        if len(pts) == 0:
            raise ValueError("a path needs at least one waypoint")
        self.path = pts
        segments = max(len(pts) - 1, 0)
        self.reverse = (
            np.zeros(segments, dtype=np.bool_)
            if reverse is None
            else np.asarray(reverse, dtype=np.bool_).reshape(segments)
        )
        self.motion = motion
        self.params = params or FollowerParams()
        self._segment = 0  # the path segment the robot is on (progress only grows)
        self._turning = False

    @property
    def segment(self) -> int:
        """Index of the path segment (the plan's leg) the robot is on; ``len(path) - 1``
        once all are done."""
        return self._segment

    @property
    def progress(self) -> int:
        """Index of the waypoint the robot drives towards next."""
        return min(self._segment + 1, len(self.path) - 1)

    def remaining_m(self, pose: Pose2D) -> float:
        """[m] path length left from the robot."""
        nxt = self.progress
        first = math.hypot(self.path[nxt, 0] - pose.x_m, self.path[nxt, 1] - pose.y_m)
        rest = (
            np.hypot(*np.diff(self.path[nxt:], axis=0).T).sum() if nxt < len(self.path) - 1 else 0.0
        )
        return first + float(rest)

    def _advance(self, pose: Pose2D) -> None:
        """Move the progress past waypoints the robot has reached or passed."""
        p = self.params
        while self._segment < len(self.path) - 1:
            a, b = self.path[self._segment], self.path[self._segment + 1]
            ab = b - a
            length2 = float(ab @ ab)
            to_b = math.hypot(b[0] - pose.x_m, b[1] - pose.y_m)
            t = (
                1.0
                if length2 < 1e-12
                else float((np.array([pose.x_m, pose.y_m]) - a) @ ab) / length2
            )
            if to_b <= p.arrive_m or t >= 1.0:
                self._segment += 1
            else:
                break

    def _target(self, pose: Pose2D) -> tuple[float, float, bool]:
        """The look-ahead point, and whether it is the path's corner (turn there)."""
        p = self.params
        here = np.array([pose.x_m, pose.y_m])
        nxt = self.progress
        corner = self.path[nxt]
        # look ahead along the current segment only: a corner is driven to, then turned at
        if nxt < len(self.path) - 1:
            a = self.path[nxt - 1] if nxt > 0 else here
            ab = corner - a
            length = float(np.hypot(*ab))
            if length > 1e-9:
                u = ab / length
                s = float((here - a) @ u) + p.lookahead_m
                if s < length:
                    point = a + u * s
                    return float(point[0]), float(point[1]), False
        return float(corner[0]), float(corner[1]), True

    def leg_remaining_m(self, pose: Pose2D) -> float:
        """[m] how far the robot is from the end of its current leg."""
        corner = self.path[self.progress]
        return math.hypot(corner[0] - pose.x_m, corner[1] - pose.y_m)

    def command(self, pose: Pose2D, front_gap_m: float = math.inf) -> Command:
        """What to drive now at ``pose``, with the nearest obstacle ahead ``front_gap_m``
        [m] from the robot's front (inf: none)."""
        p = self.params
        self._advance(pose)
        last = self.path[-1]
        if self._segment >= len(self.path) - 1 or (
            self.progress == len(self.path) - 1
            and math.hypot(last[0] - pose.x_m, last[1] - pose.y_m) <= p.arrive_m
        ):
            return Command(0.0, 0.0, 0.0, 0.0, "arrived")
        backwards = (
            bool(self.reverse[min(self._segment, len(self.reverse) - 1)])
            if len(self.reverse)
            else False
        )
        if backwards:  # a virtual robot facing backwards (module docstring)
            pose = Pose2D(pose.x_m, pose.y_m, pose.theta_rad + math.pi)
            front_gap_m = math.inf
        tx, ty, at_corner = self._target(pose)
        bearing = math.atan2(ty - pose.y_m, tx - pose.x_m)
        alpha = math.remainder(bearing - pose.theta_rad, math.tau)
        distance = math.hypot(tx - pose.x_m, ty - pose.y_m)
        if self._turning or abs(alpha) > p.turn_in_place_rad:
            self._turning = abs(alpha) > p.turn_done_rad
            if self._turning:
                spin = (
                    self.motion.spin_left_rad_s_at_full
                    if alpha > 0
                    else self.motion.spin_right_rad_s_at_full
                )
                # slow down over the last 20° so the ramp does not overshoot
                fraction = p.turn_duty * min(1.0, 0.4 + abs(alpha) / math.radians(30.0))
                omega = math.copysign(spin * max(0.05, fraction - self.motion.deadband_duty), alpha)
                left, right = duties_for_twist(0.0, omega, self.motion)
                return Command(left, right, 0.0, omega, "turn")
        if front_gap_m <= self.leg_remaining_m(pose) + p.stop_margin_m:
            return Command(0.0, 0.0, 0.0, 0.0, "blocked")
        lane = (p.max_duty - self.motion.deadband_duty) / (1.0 - self.motion.deadband_duty)
        v = max(lane, 0.05) * self.motion.forward_m_s_at_full
        if front_gap_m < p.slow_within_m:
            near = max(front_gap_m, 0.0) / p.slow_within_m
            v *= p.min_fraction + (1.0 - p.min_fraction) * near
        if at_corner:
            v *= min(1.0, 0.3 + distance / 0.3)  # arrive at the corner slowly
        v *= max(0.3, math.cos(alpha))
        look = max(distance, 1e-3)
        omega = v * 2.0 * math.sin(alpha) / look
        if backwards:
            v = -min(v, 0.5 * self.motion.backward_m_s_at_full)
        left, right = duties_for_twist(v, omega, self.motion)
        return Command(left, right, v, omega, "reverse" if backwards else "drive")
