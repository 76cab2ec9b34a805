"""``--strategy reactive``: seed 002's obstacle-avoiding loop, faithfully.

The seed's pseudo-code (FUNCTION loop), step by step::

    WAIT 40ms
    distance = processCameraImage()
    IF distance <= 15 cm:
        moveStop(); WAIT 100ms
        moveBackward(); WAIT 300ms
        moveStop(); WAIT 200ms
        distanceR = lookRight(); WAIT 200ms
        distanceL = lookLeft(); WAIT 200ms
        IF distanceR >= distanceL: turnRight(); moveStop()
        ELSE: turnLeft(); moveStop()
    ELSE:
        moveForward()

lookRight/lookLeft: servo to 50°/170°, WAIT 500ms (here: until the firmware's
PAN_SETTLED, which it sends after its 500 ms settle time), processCameraImage(),
WAIT 100ms, servo back to 115°. turnRight/turnLeft: spin for 500 ms.

Where the seed is wrong or vague, and what is done instead:
- Its ``turnRight`` drives motor1/motor2 (the right side) forward and motor3/motor4 (the
  left side) backward, which turns the robot LEFT (and ``turnLeft`` turns right). Here
  turning right drives the left side forward and the right side backward; which port is
  which side is the robot profile's motor map, measured by ``floorbot motor-test``.
- "processCameraImage: distance to the nearest obstacle" does not say in which
  direction. Looking ahead, it is the distance from the camera to the nearest obstacle
  in a corridor as wide as the robot (so a wall beside the robot is not "ahead"); for
  lookRight/lookLeft, which only compare how open two sides are, it is the nearest
  obstacle within a ±10° beam around the camera's axis (the beam of the ultrasonic
  sensor the seed's sketch descends from): a corridor there would mostly measure the
  wall the robot just backed away from.
- MAX_SPEED has no value in the seed; the Arduino sketch it comes from uses 190 of 255.
- The seed's moves ramp up ("GRADUALLY INCREASE speed") but its turns start at full
  speed for 500 ms. The firmware ramps every change (no command makes a wheel jump), which
  alone would shrink each turn to about a third and leave the robot dithering left-right
  in front of obstacles; so the spin lasts 500 ms plus half the ramp-up time, which covers
  the angle of the seed's full-speed turn.
- The seed's robot has no bumper and no wheel encoders: driving into something the camera
  cannot see (beside the chassis, below the view) it would push forever (in the
  simulated apartment a robot scraping along the sofa did, for 295 s of a 300 s run).
  Here a robot told to drive forward whose view has not changed for ``stall_s`` (the
  perception's ``view_change_levels`` below ``stall_change_levels``) is stuck, and does
  what it does in front of an obstacle. A perception without a view (the oracle) gives
  no such evidence and the check does nothing.
- The seed always turns toward the side that looks more open. Wedged (between a wall
  and a chair), that turn can be blocked and the robot would try it forever, seeing the
  same two sides each time; here, back in front of an obstacle within 5 s of a turn with
  the same looks (or stuck), it turns the other way.
- The seed has no answer for a frame that shows nothing usable. Here the robot stops
  (never drives on what it cannot see); a dead or covered camera ends the session as a
  hardware fault (the perception's), and a view that stays unusable for
  ``blind_turn_s`` (the floor model cannot take the patterned floor ahead) is left by
  spinning in place toward another view.
- moveForward's ``goesForward`` flag avoids re-ramping an already moving robot; the
  firmware ramps on its own, so DRIVE is simply sent again each loop (idempotent), which
  also revives a robot the link watchdog stopped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from floorbot.link.codes import LookPreset
from floorbot.session import SessionContext


@dataclass(frozen=True)
class ReactiveParams:
    """The seed's constants (names after its pseudo-code).

    Attributes:
        loop_wait_s: "WAIT 40ms" at the top of the loop [s].
        stop_distance_m: "IF distance <= 15" (cm) [m].
        max_duty: MAX_SPEED as a duty fraction (190/255).
        stop_wait_s: after moveStop, before backing off [s].
        backward_s: moveBackward duration [s].
        after_backward_s: after the second moveStop [s].
        between_looks_s: after each look [s].
        settle_timeout_s: the longest wait for PAN_SETTLED [s] (the seed waits 500 ms).
        look_hold_s: "WAIT 100ms" after the look's image, before the servo returns [s].
        turn_s: turnRight/turnLeft "WAIT 500ms" [s].
        corridor_margin_m: added to half the footprint width for the corridor [m].
        look_beam_half_angle_rad: half the beam used by the side looks [rad].
        blind_turn_s: how long the robot waits, stopped, for a usable view before it spins
            in place for another one [s]: longer than the camera fault needs (25 unusable
            images: 1.7 s at 15 frames/s, 2.5 s at 10), so a dead camera is never turned
            with.
        stall_s: how long the view may stay still while driving forward before the robot
            counts as stuck [s] (module docstring); longer than the firmware's ramp-up.
        stall_retry_s: back in front of an obstacle (or stuck) within this long after an
            avoidance turn [s], with looks that see what they saw then (within
            ``same_look_m``) or stuck: that turn did not move the robot, so it turns the
            other way (wedged between a wall and a chair, one side's turn scrapes into
            the wall, the other's swings clear).
        same_look_m: looks this close to the last turn's are "the same view" [m].
        stall_change_levels: a view change below this is "still" [grey levels]:
            ``bench/view_change.py`` measures a still robot's view at 0.28 median (the
            sensor noise), a driving one at ≥ 0.81 in 99 % of scans even on the plain
            floor of ``empty_room`` (≥ 2.7 in the apartment); a noisier real camera only
            makes the check trigger later or never, not falsely.
    """

    loop_wait_s: float = 0.040
    stop_distance_m: float = 0.15
    max_duty: float = 190 / 255
    stop_wait_s: float = 0.100
    backward_s: float = 0.300
    after_backward_s: float = 0.200
    between_looks_s: float = 0.200
    settle_timeout_s: float = 1.0
    look_hold_s: float = 0.100
    turn_s: float = 0.500
    corridor_margin_m: float = 0.02
    look_beam_half_angle_rad: float = math.radians(10.0)
    blind_turn_s: float = 3.0
    stall_s: float = 1.5
    stall_retry_s: float = 5.0
    same_look_m: float = 0.03
    stall_change_levels: float = 0.5


@dataclass(frozen=True)
class _Turn:
    """An avoidance turn: when it ended [s], its side and the looks it chose by [m]."""

    t_s: float
    side: Literal["right", "left"]
    right_m: float
    left_m: float


class ReactiveStrategy:
    """The seed's reactive loop (see the module docstring).

    Args:
        half_width_m: half the robot's width [m] (the profile's footprint).
        params: the seed's constants.
    """

    name = "reactive"

    def __init__(self, half_width_m: float, params: ReactiveParams | None = None) -> None:
        self.params = params or ReactiveParams()
        self.corridor_half_width_m = half_width_m + self.params.corridor_margin_m

    def run(self, ctx: SessionContext) -> None:
        """Run the loop until the session ends."""
        p = self.params
        robot = ctx.robot
        robot.look("centre")
        robot.wait_pan_settled(p.settle_timeout_s)
        blind_since: float | None = None  # nothing seen since
        still_since: float | None = None  # driving forward with a still view since
        last: _Turn | None = None  # the last avoidance turn
        while not ctx.done():
            ctx.wait(p.loop_wait_s)
            scan = ctx.scan()
            if not scan.known.any():
                # Nothing seen at all: stop and look again; backing off would be driving
                # blind. A dead or covered camera is a hardware fault the perception
                # raises well within blind_turn_s; a view that stays unusable after it
                # (a patterned floor the floor model cannot take) is left by spinning in
                # place, the footprint's own circle, toward another view.
                now = ctx.clock.now()
                if blind_since is None:
                    ctx.log("blind", "no usable view: stopped")
                    blind_since = now
                robot.stop()
                if now - blind_since >= p.blind_turn_s:
                    ctx.log("turn", "left: still no usable view")
                    self._turn(ctx, "left")
                    robot.stop()
                    blind_since = ctx.clock.now()
                continue
            blind_since = None
            distance = scan.nearest_m(0.0, self.corridor_half_width_m)
            change = scan.view_change_levels
            if change is None or change >= p.stall_change_levels:
                still_since = None
            elif still_since is None:
                still_since = ctx.clock.now()
            stuck = still_since is not None and ctx.clock.now() - still_since >= p.stall_s
            if distance > p.stop_distance_m and not stuck:
                robot.drive(p.max_duty, p.max_duty)  # moveForward
                continue
            if stuck:
                ctx.log("stuck", f"view still for {p.stall_s:.1f} s while driving forward")
            else:
                ctx.log("obstacle", f"{distance * 100:.0f} cm ahead")
            still_since = None
            robot.stop()  # moveStop
            ctx.wait(p.stop_wait_s)
            robot.drive(-p.max_duty, -p.max_duty)  # moveBackward
            ctx.wait(p.backward_s)
            robot.stop()
            ctx.wait(p.after_backward_s)
            right = self._look(ctx, "right")
            ctx.wait(p.between_looks_s)
            left = self._look(ctx, "left")
            ctx.wait(p.between_looks_s)
            side: Literal["right", "left"] = "right" if right >= left else "left"
            looks = f"right {right * 100:.0f} cm, left {left * 100:.0f} cm"
            detail = f"{side}: {looks}"
            if last is not None and ctx.clock.now() - last.t_s < p.stall_retry_s:
                same_view = (
                    abs(right - last.right_m) <= p.same_look_m
                    and abs(left - last.left_m) <= p.same_look_m
                )
                if stuck or same_view:
                    # back here soon after the last turn (stuck again, or the looks see
                    # what they saw then): that way did not move the robot
                    side = "left" if last.side == "right" else "right"
                    detail = f"{side}: {looks}; the turn {last.side} did not move the robot"
            ctx.log("turn", detail)
            self._turn(ctx, side)
            robot.stop()
            last = _Turn(ctx.clock.now(), side, right, left)

    def _look(self, ctx: SessionContext, side: Literal["right", "left"]) -> float:
        """lookRight()/lookLeft(): pan, wait until settled, measure, pan back."""
        p = self.params
        robot = ctx.robot
        robot.look(side)
        robot.wait_pan_settled(p.settle_timeout_s)
        settings = robot.firmware_settings
        preset = LookPreset.RIGHT if side == "right" else LookPreset.LEFT
        axis = settings.pan_rad_for_servo(settings.preset_deg(preset))
        distance = ctx.scan().nearest_in_cone_m(axis, p.look_beam_half_angle_rad)
        ctx.wait(p.look_hold_s)
        robot.look("centre")
        return distance

    def _turn(self, ctx: SessionContext, side: Literal["right", "left"]) -> None:
        """Spin in place: right = left side forward, right side backward; for turn_s
        plus half the firmware's ramp-up time to max_duty (module docstring)."""
        duty = self.params.max_duty
        if side == "right":
            ctx.robot.drive(duty, -duty)
        else:
            ctx.robot.drive(-duty, duty)
        ramp_up_s = duty / ctx.robot.firmware_settings.ramp_rate_per_s
        ctx.wait(self.params.turn_s + 0.5 * ramp_up_s)
