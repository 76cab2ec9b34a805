"""The calibration steps that need the robot: what to drive and what to look at.

Each step drives the robot through the :class:`~floorbot.link.robot.Robot` API and looks
through a frame source, on the robot or on the simulator alike, and returns the
measurements for the pure solvers (:mod:`~floorbot.calibration.floor`,
:mod:`~floorbot.calibration.robot_frame`, :mod:`~floorbot.calibration.servo`,
:mod:`~floorbot.calibration.motion`):

- floor: the robot still, the square(s) seen at the centre preset, view after view;
- mount: short spins and straight runs with the squares fixed, seen from standstill;
- servo: the squares seen at the centre, left and right presets;
- motion: timed runs at several duties, forward, backward and spinning both ways, seen
  from standstill before and after, and the full-duty straight runs frame by frame.

Every run is planned from the motion constants believed so far, short enough to keep the
squares in view; the robot is stopped after every run and whenever a step fails.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile
from floorbot.calibration.floor import CalibrationError
from floorbot.calibration.motion import RunKind, TimedRun, TrackedRun, run_distance
from floorbot.calibration.pinhole import CameraOnFloor
from floorbot.calibration.rigid2d import compose, fit_rigid, inverse
from floorbot.calibration.robot_frame import FloorToRobot, ObservedMotion
from floorbot.calibration.servo import PresetView, PresetYaw, preset_yaw
from floorbot.calibration.square import find_squares
from floorbot.calibration.tracking import FloorView, SquareMap, corners_of, squares_on_floor
from floorbot.clock import Clock
from floorbot.geometry import Pose2D
from floorbot.link.robot import Robot
from floorbot.link.units import duty_to_output, output_to_duty
from floorbot.robot_profile import MotionConstants, RobotProfile
from floorbot.vision.camera_source import FrameSource

F64 = NDArray[np.float64]
Frame = NDArray[np.uint8]


@dataclass
class Bench:
    """What the robot steps run on.

    Attributes:
        robot: connected.
        frames: the camera.
        clock: the robot's clock (the simulator's virtual one in simulation).
        camera: the camera profile believed so far (intrinsics; the mount is updated by
            each step's result before the next).
        robot_profile: the robot believed so far (motion constants plan the runs).
        say: progress lines for the user.
        ask: waits for the user to do what the text says (Enter on a terminal).
        on_frame: each frame looked at, with its squares (the live page).
        settle_s: [s] to wait after a stop before a still view (the wheels' lag).
        frame_period_s: [s] between frames while following a run (and between the two
            frames of a still view).
    """

    robot: Robot
    frames: FrameSource
    clock: Clock
    camera: CameraProfile
    robot_profile: RobotProfile
    say: Callable[[str], None] = print
    ask: Callable[[str], None] = field(default=lambda text: None)
    on_frame: Callable[[Frame, FloorView], None] | None = None
    settle_s: float = 0.5
    frame_period_s: float = 1.0 / 15.0

    def fresh_frame(self) -> Frame:
        """A frame taken now (the camera's buffered one is dropped)."""
        self.frames.grab()
        self.robot.wait(self.frame_period_s)
        return self.frames.grab()

    def still_view(self, floor: CameraOnFloor) -> FloorView:
        """Wait for the robot to settle, then the squares in F."""
        self.robot.wait(self.settle_s)
        frame = self.fresh_frame()
        view = squares_on_floor(frame, self.camera, floor)
        if self.on_frame is not None:
            self.on_frame(frame, view)
        return view


def quantised(duty: float) -> float:
    """The duty the firmware really drives for ``duty`` (whole PWM units)."""
    return output_to_duty(duty_to_output(duty))


# --- floor --------------------------------------------------------------------------


def collect_floor(bench: Bench, min_placements: int = 4, max_views: int = 10) -> list[F64]:
    """Views of the square(s) from the standing robot at the centre preset, until
    ``min_placements`` placements spread near and far, left and right (or the views run
    out): each placement's corners in undistorted pixels of the profile's image size.

    Raises:
        CalibrationError: no square in any view (the problems seen, said).
    """
    bench.robot.look("centre")
    bench.robot.wait_pan_settled(3.0)
    placements: list[F64] = []
    problems: list[str] = []
    i = bench.camera.intrinsics
    for view in range(max_views):
        bench.ask(
            "Lay the 21 cm square flat on the floor in view (25-90 cm ahead), "
            + (
                "then press Enter"
                if view == 0
                else "somewhere new (nearer, farther, left, right), then press Enter"
            )
        )
        bench.robot.wait(bench.settle_s)
        frame = bench.fresh_frame()
        camera = bench.camera.scaled(frame.shape[1], frame.shape[0])
        found = find_squares(frame, camera, pan_rad=camera.servo.pan_rad(camera.servo.centre_deg))
        if bench.on_frame is not None:
            bench.on_frame(frame, FloorView((), found.problems))
        problems.extend(p for p in found.problems if p not in problems)
        scale = np.array([i.width_px / frame.shape[1], i.height_px / frame.shape[0]])
        for square in found.squares:
            placements.append(square.corners_px * scale)
        bench.say(f"view {view + 1}: {len(found.squares)} square(s), {len(placements)} in all")
        if len(placements) >= min_placements and _spread(placements, i.width_px, i.height_px):
            break
    if not placements:
        raise CalibrationError(
            "no square found in view: "
            + (
                "; ".join(problems)
                if problems
                else "lay the white 21 cm square flat on the floor "
                "25-90 cm ahead of the camera, on a floor darker than the paper"
            )
        )
    return placements


def _spread(placements: list[F64], width: int, height: int) -> bool:
    """Placements both left and right of the picture's middle, and both in its lower and
    upper halves of the floor seen (near and far)."""
    centres = np.array([p.mean(axis=0) for p in placements])
    left = (centres[:, 0] < 0.45 * width).any() and (centres[:, 0] > 0.55 * width).any()
    rows = centres[:, 1]
    return bool(left and rows.max() - rows.min() > 0.15 * height)


# --- planning from the believed motion constants ------------------------------------


def duration_for(
    rate: float, deadband: float, duty: float, distance: float, ramp_time_s: float
) -> float:
    """[s] to command ``duty`` for a run of ``distance`` (the inverse of
    :func:`~floorbot.calibration.motion.run_distance`), at least the ramp plus 0.15 s."""
    effective = rate / (1.0 - deadband) * max(duty - deadband, 1e-3)
    t = distance / effective + ramp_time_s * (duty + deadband) / 2.0
    return max(t, ramp_time_s * duty + 0.15)


_SIDES: dict[RunKind, tuple[float, float]] = {
    "forward": (1.0, 1.0),
    "backward": (-1.0, -1.0),
    "spin_left": (-1.0, 1.0),
    "spin_right": (1.0, -1.0),
}


def _rate(motion: MotionConstants, kind: RunKind) -> float:
    return {
        "forward": motion.forward_m_s_at_full,
        "backward": motion.backward_m_s_at_full,
        "spin_left": motion.spin_left_rad_s_at_full,
        "spin_right": motion.spin_right_rad_s_at_full,
    }[kind]


def predicted_motion(motion: MotionConstants, kind: RunKind, distance: float) -> Pose2D:
    """The robot's motion for a run of ``distance`` ([m] or [rad])."""
    if kind == "spin_left":
        return Pose2D(0.0, 0.0, distance)
    if kind == "spin_right":
        return Pose2D(0.0, 0.0, -distance)
    sign = 1.0 if kind == "forward" else -1.0
    turn = motion.straight_curvature_rad_per_m * sign * distance
    return Pose2D(sign * distance, 0.0, turn)


@dataclass
class _Run:
    """A run as driven: commanded duration and, if followed, (t, pose) samples."""

    kind: RunKind
    duty: float
    duration_s: float
    samples: list[tuple[float, Pose2D]] = field(default_factory=list)


def drive_run(
    bench: Bench,
    kind: RunKind,
    duty: float,
    duration_s: float,
    follow: Callable[[Frame], Pose2D | None] | None = None,
) -> _Run:
    """Drive one timed run and stop (always, also when following fails)."""
    left, right = _SIDES[kind]
    clock = bench.clock
    samples: list[tuple[float, Pose2D]] = []
    try:
        # timed from the moment the command leaves: the stop command below takes as long
        # to arrive as this one, so the firmware drives for stop_at - start
        start = clock.now()
        bench.robot.drive(left * duty, right * duty)
        if follow is None:
            bench.robot.wait(duration_s)
        else:
            while clock.now() - start < duration_s:
                bench.robot.wait(min(bench.frame_period_s, duration_s - (clock.now() - start)))
                pose = follow(bench.frames.grab())
                if pose is not None:
                    samples.append((clock.now() - start, pose))
        stop_at = clock.now()
        bench.robot.stop()
        if follow is not None:
            while clock.now() - stop_at < 0.4:
                bench.robot.wait(bench.frame_period_s)
                pose = follow(bench.frames.grab())
                if pose is not None:
                    samples.append((clock.now() - start, pose))
    finally:
        bench.robot.stop()
    return _Run(kind, duty, stop_at - start, samples)


class _Tracker:
    """The robot's pose relative to the start, from the squares (a SquareMap)."""

    def __init__(self, bench: Bench, floor: CameraOnFloor, t: FloorToRobot) -> None:
        self.bench = bench
        self.floor = floor
        bench.robot.look("centre")
        bench.robot.wait_pan_settled(3.0)
        first = bench.still_view(floor)
        if not first.squares:
            raise CalibrationError(
                "no square in view to follow the robot by: "
                + ("; ".join(first.problems) or "lay the 21 cm square 40-70 cm ahead of the robot")
            )
        self.map = SquareMap(t.pose, first.squares)
        self.pose = Pose2D(0.0, 0.0, 0.0)
        self.seen: dict[int, Pose2D] = self.map.match(self.pose, first.squares)

    def locate(self, view: FloorView, guess: Pose2D, search_rad: float = 0.0) -> bool:
        """Update the pose from ``view`` near ``guess`` (trying turns within
        ±``search_rad``); False when no map square was matched."""
        found = self.map.locate(guess, view.squares, search_rad)
        if found is None:
            return False
        self.pose, self.seen = found
        return True

    def follow_frame(self, frame: Frame, guess: Pose2D) -> Pose2D | None:
        view = squares_on_floor(frame, self.bench.camera, self.floor)
        found = self.map.locate(guess, view.squares)
        return None if found is None else found[0]


# --- mount (phase 2) ----------------------------------------------------------------


def collect_mount(bench: Bench, floor: CameraOnFloor, guess: FloorToRobot) -> list[ObservedMotion]:
    """Short spins and straight runs from standstill to standstill; the camera frame's
    motion between stops, averaged over the squares seen at both."""
    motion = bench.robot_profile.motion
    ramp = bench.robot_profile.ramp_time_s
    duty = quantised(0.5)
    plan: list[tuple[RunKind, float]] = [
        ("spin_left", 0.45),
        ("spin_right", 0.9),
        ("spin_left", 0.45),
        ("forward", 0.12),
        ("backward", 0.24),
        ("forward", 0.12),
    ]
    tracker = _Tracker(bench, floor, guess)
    previous = tracker.seen
    out: list[ObservedMotion] = []
    for kind, distance in plan:
        duration = duration_for(_rate(motion, kind), motion.deadband_duty, duty, distance, ramp)
        drive_run(bench, kind, duty, duration)
        guess_pose = compose(tracker.pose, predicted_motion(motion, kind, distance))
        view = bench.still_view(floor)
        if not tracker.locate(view, guess_pose, search_rad=math.radians(15.0)):
            bench.say(f"the squares went out of view after the {kind.replace('_', ' ')} run")
            tracker.pose = guess_pose
            previous = {}
            continue
        common = sorted(set(previous) & set(tracker.seen))
        if common:
            # C maps F at this stop onto F at the last: the squares' corners, fitted at once
            c = fit_rigid(
                corners_of([tracker.seen[k] for k in common]),
                corners_of([previous[k] for k in common]),
            )
            out.append(ObservedMotion("spin" if kind.startswith("spin") else "straight", c))
        previous = tracker.seen
    return out


# --- servo presets --------------------------------------------------------------------


def collect_servo(bench: Bench, floor: CameraOnFloor, centre: FloorToRobot) -> list[PresetYaw]:
    """The camera's yaw and foot point at the left, centre and right presets."""
    servo = bench.robot_profile.servo
    bench.robot.look("centre")
    bench.robot.wait_pan_settled(3.0)
    at_centre = bench.still_view(floor).squares
    out = [PresetYaw(servo.centre_deg, centre.yaw_rad, (centre.x_m, centre.y_m), len(at_centre))]
    belief = bench.camera.servo
    for preset, deg in (("left", servo.left_deg), ("right", servo.right_deg)):
        bench.robot.look(preset)  # type: ignore[arg-type]
        bench.robot.wait_pan_settled(3.0)
        seen = bench.still_view(floor).squares
        # the preset's floor frame as the profile believes it, relative to the centre's
        turn = belief.pan_rad(deg) - belief.pan_rad(servo.centre_deg)
        believed = _preset_frame(bench.camera, centre, turn)
        views = []
        for s in at_centre:
            in_robot = compose(centre.pose, s)
            expected = compose(inverse(believed), in_robot)
            best = min(
                seen,
                key=lambda q: math.hypot(q.x_m - expected.x_m, q.y_m - expected.y_m),
                default=None,
            )
            if (
                best is not None
                and math.hypot(best.x_m - expected.x_m, best.y_m - expected.y_m) < 0.12
            ):
                views.append(PresetView(s, best))
        out.append(preset_yaw(centre.pose, deg, views, believed.theta_rad))
        bench.say(f"{preset} preset ({deg}°): {len(views)} square(s) seen from both")
    bench.robot.look("centre")
    bench.robot.wait_pan_settled(3.0)
    return out


def _preset_frame(camera: CameraProfile, centre: FloorToRobot, turn_rad: float) -> Pose2D:
    """F at a preset turned ``turn_rad`` from the centre one, about the believed axis."""
    m = camera.mount
    axis = np.array([centre.x_m, centre.y_m]) - m.forward_offset_m * np.array(
        [math.cos(centre.yaw_rad), math.sin(centre.yaw_rad)]
    )
    yaw = centre.yaw_rad + turn_rad
    foot = axis + m.forward_offset_m * np.array([math.cos(yaw), math.sin(yaw)])
    return Pose2D(float(foot[0]), float(foot[1]), yaw)


# --- motion constants ---------------------------------------------------------------


STRAIGHT_PAIRS = 6
"""Full-duty forward/backward pairs driven after the runs at every duty, for the
curvature and the wheels' response time. The curvature is a near-zero quantity (−0.03 to
−0.17 rad/m on the simulated robots: a turn of 0.3–2° per 20 cm run) and each run's turn
also carries the wheels' slip, a random walk of about ±0.1° per run in the simulator:
with only the six straight runs at the three duties (1.3 m) that noise alone put the
curvature 2.7 % off on seed 0, with perfect measurements. ``bench/calibration_accuracy.py
--seeds 0-5`` prints the effect."""


def collect_motion(
    bench: Bench,
    floor: CameraOnFloor,
    t: FloorToRobot,
    duties: tuple[float, ...] = (0.25, 0.5, 1.0),
    straight_pairs: int = STRAIGHT_PAIRS,
) -> tuple[list[TimedRun], list[TrackedRun]]:
    """Timed runs of every kind at ``duties`` (module docstring), measured, and
    ``straight_pairs`` more full-duty forward/backward pairs, followed frame by frame
    (see :data:`STRAIGHT_PAIRS`)."""
    from floorbot.calibration.motion import fit_motion

    profile = bench.robot_profile
    ramp = profile.ramp_time_s
    believed = profile.motion
    tracker = _Tracker(bench, floor, t)
    runs: list[TimedRun] = []
    tracked: list[TrackedRun] = []
    levels = sorted(quantised(d) for d in duties)
    # straight runs first (the squares stay in view whatever the speed), at every duty:
    # they fix the dead band, so the spins' rates are known from the slow spins before
    # the full-duty spins, whose turn of a whole revolution must end with the squares
    # back in view
    groups: list[list[tuple[RunKind, float, float]]] = [
        [(kind, duty, 0.25 if duty > 0.95 else 0.2) for duty in levels
         for kind in ("forward", "backward")],
        [(kind, duty, 0.6) for duty in levels if duty <= 0.95
         for kind in ("spin_left", "spin_right")],
        [(kind, duty, math.tau + 0.3) for duty in levels if duty > 0.95
         for kind in ("spin_left", "spin_right")],
        [(kind, levels[-1], 0.25) for _ in range(straight_pairs)
         for kind in ("forward", "backward")],
    ]  # fmt: skip
    for group in groups:
        for kind, duty, distance in group:
            full = duty > 0.95
            rate = _rate(believed, kind)
            duration = duration_for(rate, believed.deadband_duty, duty, distance, ramp)
            start = tracker.pose
            follow = None
            if full and kind in ("forward", "backward"):
                follow = _follower(tracker, start, believed, kind, duty)
            run = drive_run(bench, kind, duty, duration, follow)
            expected = run_distance(rate, believed.deadband_duty, duty, run.duration_s, ramp)
            guess = compose(start, predicted_motion(believed, kind, expected))
            view = bench.still_view(floor)
            search = math.radians(25.0 if full and kind.startswith("spin") else 10.0)
            if not tracker.locate(view, guess, search_rad=search):
                raise CalibrationError(
                    f"the squares were lost after the {kind.replace('_', ' ')} run at duty "
                    f"{duty:.2f}: give the robot room (50 cm all round) and keep the squares "
                    "40-70 cm ahead of it"
                )
            moved = compose(inverse(start), tracker.pose)
            runs.append(_timed(run, moved))
            if run.samples:
                tracked.append(_tracked(run, start))
        # plan the next runs from what was measured (they must end in view)
        with contextlib.suppress(CalibrationError):  # too few runs yet: keep the belief
            believed = fit_motion(runs, ramp, guess=believed, partial=True).constants
        bench.say(f"{len(runs)} runs measured")
    return runs, tracked


def _follower(
    tracker: _Tracker,
    start: Pose2D,
    believed: MotionConstants,
    kind: RunKind,
    duty: float,
) -> Callable[[Frame], Pose2D | None]:
    """Locate each frame of a straight run near the last pose found."""
    last = [start]
    sign = 1.0 if kind == "forward" else -1.0
    step = believed.forward_m_s_at_full * duty * tracker.bench.frame_period_s

    def follow(frame: Frame) -> Pose2D | None:
        guess = compose(last[0], Pose2D(sign * step, 0.0, 0.0))
        pose = tracker.follow_frame(frame, guess)
        if pose is not None:
            last[0] = pose
        return pose

    return follow


def _timed(run: _Run, moved: Pose2D) -> TimedRun:
    """The run's measured distance: arc length and turn (straight), or turn (spins)."""
    if run.kind.startswith("spin"):
        turn = moved.theta_rad
        return TimedRun(run.kind, run.duty, run.duration_s, abs(turn))
    chord = math.hypot(moved.x_m, moved.y_m)
    phi = moved.theta_rad
    arc = chord if abs(phi) < 1e-6 else chord * (0.5 * phi) / math.sin(0.5 * phi)
    return TimedRun(run.kind, run.duty, run.duration_s, arc, phi)


def _tracked(run: _Run, start: Pose2D) -> TrackedRun:
    """Distance along the run (start frame's x, signed forward) per sample."""
    sign = 1.0 if run.kind == "forward" else -1.0
    samples = []
    for t_s, pose in run.samples:
        moved = compose(inverse(start), pose)
        samples.append((t_s, sign * moved.x_m))
    return TrackedRun(run.kind, run.duty, run.duration_s, tuple(samples))
