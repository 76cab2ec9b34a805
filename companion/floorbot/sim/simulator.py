"""The simulated robot: a world, skid-steer physics, the firmware in the loop behind a
simulated USB cable, and a virtual clock.

Everything runs in one thread, in virtual time, deterministically for a seed. The
companion talks to it exactly as to a real robot: its :class:`floorbot.link.robot.Robot`
opens :meth:`Simulator.open_port` (a Transport) and waits on :attr:`Simulator.clock`,
whose ``sleep`` advances the simulation. The motors move only by what the firmware core
(C++, built for the host) drives them with after parsing the bytes it received.

Ground truth (the true pose, contacts, coverage) is kept here for evaluation; nothing on
the companion side reads it, except perception test doubles named as such (the oracle).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile
from floorbot.geometry import Pose2D
from floorbot.robot_profile import RobotProfile
from floorbot.sim.board.firmware import HostFirmware
from floorbot.sim.board.serial_link import LinkFaults, SimSerialLink, SimSerialPort
from floorbot.sim.eval.coverage import (
    CleanableArea,
    CoverageTracker,
    TrackerState,
    cleanable_area,
)
from floorbot.sim.physics.collision import CollisionChecker, ContactState
from floorbot.sim.physics.kinematics import DriveState, SimRobotHardware, step_drive
from floorbot.sim.world.model import World
from floorbot.sim.world.raster import WorldRaster, rasterize_world

US_PER_S = 1_000_000
_SLIP_BATCH = 1024
"""Physics steps' slip noise drawn at once."""


@dataclass(frozen=True)
class SimSetup:
    """Everything that defines a simulated run.

    Attributes:
        world: the floor, walls and furniture.
        profile: the robot as the companion believes it; its body (footprint, height,
            cleaning width) is also the simulated robot's.
        hardware: the robot's physical truth (wiring, motor asymmetry, slip, faults);
            None draws a realistic one from the seed (see :func:`realistic_hardware`).
        seed: all randomness (motor asymmetry, slip, link faults) comes from it.
        faults: what goes wrong on the USB cable.
        camera: the TRUE camera (intrinsics, distortion, mount, servo scale) the renderer
            and the oracle use; perception reads its own calibration profile, which may
            differ (an imperfect calibration).
        physics_dt_s: [s] the longest physics step (shorter when the clock sleeps less).
        raster_resolution_m: [m] world raster cell (collisions, ray casting).
        coverage_resolution_m: [m] coverage grid cell (a multiple of the raster's).
        trajectory_period_s: [s] how often the true pose is recorded for the report.
    """

    world: World
    profile: RobotProfile = field(default_factory=RobotProfile)
    hardware: SimRobotHardware | None = None
    seed: int = 0
    faults: LinkFaults = field(default_factory=LinkFaults)
    camera: CameraProfile = field(default_factory=CameraProfile)
    physics_dt_s: float = 0.01
    raster_resolution_m: float = 0.01
    coverage_resolution_m: float = 0.02
    trajectory_period_s: float = 0.1


def realistic_hardware(profile: RobotProfile, rng: np.random.Generator) -> SimRobotHardware:
    """Hardware as the profile says, with what no two real robots share: motor gains
    within ±5 % and 2 % per-step wheel slip noise."""
    gains = rng.uniform(0.95, 1.05, size=4)
    return SimRobotHardware.matching(
        profile,
        port_gain=(float(gains[0]), float(gains[1]), float(gains[2]), float(gains[3])),
        slip_noise_std=0.02,
    )


@dataclass(frozen=True)
class TruePose:
    """A sample of the trajectory: time [s] and the true pose."""

    t_s: float
    pose: Pose2D


@dataclass(frozen=True)
class TruthState:
    """The simulator's own truth, to save and restore it (a resumed simulated session):
    what the world knows, which the companion never reads.

    Attributes:
        now_us: [µs] simulated time.
        pose: the true pose (the wheels are at rest after a restore: the board of a new
            session has rebooted, its motors off).
        contacts: contacts with obstacles so far.
        collision_points: (x, y) [m] of each contact's start.
        teleports: (time [s], where) of each carry.
        coverage: the coverage tracker's (its mask is large: saved apart, less often).
    """

    now_us: int
    pose: Pose2D
    contacts: int
    collision_points: list[tuple[float, float]]
    teleports: list[tuple[float, Pose2D]]
    coverage: TrackerState


class SimClock:
    """The virtual clock: ``sleep`` advances the simulator (a :class:`floorbot.clock.Clock`)."""

    def __init__(self, simulator: Simulator) -> None:
        self._sim = simulator

    def now(self) -> float:
        """Simulated time [s]."""
        return self._sim.now_us / US_PER_S

    def sleep(self, seconds: float) -> None:
        """Let ``seconds`` [s] of simulated time pass (at least 1 µs when positive)."""
        if seconds > 0:
            self._sim.advance(max(1, round(seconds * US_PER_S)))


class Simulator:
    """A simulated robot in a world; see the module docstring."""

    def __init__(self, setup: SimSetup) -> None:
        self.setup = setup
        self.profile = setup.profile
        seeds = np.random.SeedSequence(setup.seed).spawn(3)
        self._physics_rng = np.random.default_rng(seeds[0])
        self.hardware = setup.hardware or realistic_hardware(
            setup.profile, np.random.default_rng(seeds[1])
        )
        self.raster: WorldRaster = rasterize_world(setup.world, setup.raster_resolution_m)
        self.firmware = HostFirmware()
        self.link = SimSerialLink(self.firmware, setup.faults, np.random.default_rng(seeds[2]))
        self.collision = CollisionChecker.for_robot(self.raster, setup.profile)
        start = setup.world.start
        if self.collision.collides(start):
            raise ValueError(f"world {setup.world.name!r}: the start pose {start} collides")
        self.area: CleanableArea = cleanable_area(
            self.raster, setup.profile, start, setup.coverage_resolution_m
        )
        self.coverage = CoverageTracker(self.area, setup.profile.cleaning_width_m)
        self.coverage.update(start)
        self.drive = DriveState(start)
        self.contact = ContactState()
        self.collision_points: list[tuple[float, float]] = []
        self.trajectory: list[TruePose] = [TruePose(0.0, start)]
        self.clock = SimClock(self)
        self._now_us = 0
        self._physics_t_us = 0  # physics has been integrated up to here (<= now)
        self._physics_us = max(1, round(setup.physics_dt_s * US_PER_S))
        self._trajectory_us = max(1, round(setup.trajectory_period_s * US_PER_S))
        self._next_sample_us = self._trajectory_us
        self._watchers: list[tuple[int, int, Callable[[Simulator], None]]] = []
        self.teleports: list[tuple[float, Pose2D]] = []  # (time [s], where) of each carry
        self._slips: list[list[float]] = []
        self._camera_mount: tuple[float, NDArray[np.float64], NDArray[np.float64]] | None = None
        self._slip_next = 0

    # --- time ---------------------------------------------------------------------------

    @property
    def now_us(self) -> int:
        """[µs] simulated time."""
        return self._now_us

    @property
    def now_s(self) -> float:
        """[s] simulated time."""
        return self._now_us / US_PER_S

    def every(self, period_s: float, callback: Callable[[Simulator], None]) -> None:
        """Call ``callback(self)`` every ``period_s`` [s] of simulated time (progress bars,
        fault injection)."""
        period_us = max(1, round(period_s * US_PER_S))
        self._watchers.append((self._now_us + period_us, period_us, callback))

    def advance(self, dt_us: int) -> None:
        """Run the world for ``dt_us`` [µs].

        The cable and the firmware follow the clock exactly (the firmware's main loop runs
        every millisecond); physics runs in fixed steps of ``physics_dt_s`` with the motor
        outputs of the step's end, so the body lags the clock by less than one step (the
        link's many short waits for replies cost no extra physics).
        """
        target = self._now_us + dt_us
        while self._physics_t_us + self._physics_us <= target:
            step_end = self._physics_t_us + self._physics_us
            self.link.advance(step_end)
            self._step_physics(self._physics_us / US_PER_S)
            self._physics_t_us = step_end
            self._now_us = max(self._now_us, step_end)
            if self._physics_t_us >= self._next_sample_us:
                self.trajectory.append(TruePose(self._physics_t_us / US_PER_S, self.drive.pose))
                self._next_sample_us += self._trajectory_us
            if self._watchers:
                self._run_watchers()
        self.link.advance(target)
        self._now_us = target

    def _run_watchers(self) -> None:
        due = [w for w in self._watchers if w[0] <= self._now_us]
        if not due:
            return
        self._watchers = [w for w in self._watchers if w[0] > self._now_us]
        for at_us, period_us, callback in due:
            self._watchers.append((at_us + period_us, period_us, callback))
            callback(self)

    def _slip(self) -> tuple[float, float] | None:
        """This step's (left, right) slip draws, drawn from the physics rng in batches (the
        same numbers as a draw per step); None without slip noise."""
        std = self.hardware.slip_noise_std
        if std <= 0.0:
            return None
        if self._slip_next >= len(self._slips):
            self._slips = self._physics_rng.normal(0.0, std, size=(_SLIP_BATCH, 2)).tolist()
            self._slip_next = 0
        left, right = self._slips[self._slip_next]
        self._slip_next += 1
        return left, right

    def _step_physics(self, dt_s: float) -> None:
        motors = self.firmware.motors()
        moved = step_drive(self.hardware, self.drive, motors, dt_s, slip=self._slip())
        # The current pose is always the end of a resolved motion, hence free.
        result, self.contact = self.collision.move(
            self.drive.pose, moved.pose, self.contact, from_is_free=True
        )
        if result.collided:
            if self.contact.started:
                self.collision_points.append((result.pose.x_m, result.pose.y_m))
            # Against an obstacle the body keeps a part of the motion that is free: it
            # slides along (its translation, or the translation's x or y part along a
            # wall), or pivots on its rotation (a chassis scraping along a sofa); if no
            # part is free, the wheels stall (or spin in place) and the body stays put.
            # Without this a robot touching a long edge at an angle was wedged for good:
            # every motion, backing off included, swung a corner a fraction of a
            # millimetre into the edge.
            slid = self._slide(self.drive.pose, moved.pose)
            if slid is None:
                self.drive = DriveState(result.pose)
            else:  # the wheels keep turning
                self.drive = dataclasses.replace(moved, pose=slid)
        else:
            self.drive = moved
        self.coverage.update(self.drive.pose)

    def _slide(self, start: Pose2D, wanted: Pose2D) -> Pose2D | None:
        """The first free part of the motion ``start`` → ``wanted``: its translation alone,
        the translation's x or y component alone (sliding along a wall of the raster,
        whose faces run along x and y), or its rotation alone; None if none is free."""
        for part in (
            Pose2D(wanted.x_m, wanted.y_m, start.theta_rad),
            Pose2D(wanted.x_m, start.y_m, start.theta_rad),
            Pose2D(start.x_m, wanted.y_m, start.theta_rad),
            Pose2D(start.x_m, start.y_m, wanted.theta_rad),
        ):
            if (
                part != start
                and not self.collision.resolve_motion(start, part, from_is_free=True).collided
            ):
                return part
        return None

    # --- the robot side ---------------------------------------------------------------

    def open_port(self) -> SimSerialPort:
        """Open the companion's end of the USB cable (resets the board, as on an Uno).
        Use as the Robot's transport factory."""
        return self.link.open_port()

    @property
    def pose(self) -> Pose2D:
        """The true pose of the axle centre (world frame)."""
        return self.drive.pose

    @property
    def camera_pan_rad(self) -> float:
        """Where the camera really points, relative to the robot's x axis [rad, + = left]:
        the servo position the firmware drives, through the true camera's servo scale."""
        return self.setup.camera.servo.pan_rad(self.firmware.outputs().servo_deg)

    def _camera_in_robot(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(R, t) of the true camera in the robot frame at the servo's angle now (kept for
        the last angle: the servo holds still most of the time)."""
        pan = self.camera_pan_rad
        if self._camera_mount is None or self._camera_mount[0] != pan:
            self._camera_mount = (pan, *self.setup.camera.pose_in_robot(pan))
        return self._camera_mount[1], self._camera_mount[2]

    def camera_in_robot(self) -> tuple[float, float]:
        """The camera's optical centre in the robot frame now [m] (it moves with the pan)."""
        _, centre = self._camera_in_robot()
        return float(centre[0]), float(centre[1])

    def camera_pose_world(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(R, t) of the true camera in the world frame: a camera-frame point p (OpenCV
        axes) is at ``R @ p + t`` [m] (z up, floor at z = 0)."""
        rotation, centre = self._camera_in_robot()
        p = self.drive.pose
        c, s = math.cos(p.theta_rad), math.sin(p.theta_rad)
        yaw = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return yaw @ rotation, yaw @ centre + np.array([p.x_m, p.y_m, 0.0])

    def camera_position(self) -> tuple[float, float]:
        """The camera's optical centre in the world frame [m]."""
        _, t = self.camera_pose_world()
        return float(t[0]), float(t[1])

    @property
    def collisions(self) -> int:
        """Contacts with obstacles so far (each contact counted once)."""
        return self.contact.events

    # --- state (a resumed simulated session) ------------------------------------------

    def truth_state(self) -> TruthState:
        """The truth as it stands (see :class:`TruthState`)."""
        return TruthState(
            self._now_us,
            self.drive.pose,
            self.contact.events,
            list(self.collision_points),
            list(self.teleports),
            self.coverage.to_state(),
        )

    def restore_truth(self, state: TruthState, trajectory: list[TruePose]) -> None:
        """Go on from ``state`` (before the companion opens the port): the clock, the
        board's and the cable's time move to its time, the robot stands at its pose with
        the wheels at rest; ``trajectory`` is the true trajectory recorded up to then.

        Raises:
            ValueError: the pose collides, or the clock has already passed that time.
        """
        if self._now_us > state.now_us:
            raise ValueError("the simulator's clock is already past the saved truth's")
        if self.collision.collides(Pose2D(*state.pose)):
            raise ValueError(f"the saved true pose {state.pose} collides in this world")
        self.link.advance(state.now_us)
        self._now_us = self._physics_t_us = state.now_us
        self._next_sample_us = state.now_us + self._trajectory_us
        # watchers keep their phase: the next call is the first one due after the time
        self._watchers = [
            (at + max(0, -(-(state.now_us - at) // period)) * period, period, f)
            for at, period, f in self._watchers
        ]
        self.drive = DriveState(Pose2D(*state.pose))
        self.contact = ContactState(state.contacts)
        self.collision_points = list(state.collision_points)
        self.teleports = list(state.teleports)
        self.coverage.restore(state.coverage)
        self.trajectory = list(trajectory)

    # --- test scenarios -----------------------------------------------------------------

    def teleport(self, pose: Pose2D) -> None:
        """Carry the robot to ``pose`` (the kidnapped robot): wheels stopped, no contact;
        the carry itself cleans nothing (coverage restarts from the new pose)."""
        if self.collision.collides(pose):
            raise ValueError(f"cannot put the robot down at {pose}: it collides there")
        self.drive = DriveState(pose)
        self.contact = ContactState()
        self.coverage.last_pose = None
        self.coverage.update(pose)
        self.teleports.append((self.now_s, pose))

    def random_free_pose(self, rng: np.random.Generator, min_distance_m: float = 0.0) -> Pose2D:
        """A random pose where the robot fits, on the floor it can reach, at least
        ``min_distance_m`` [m] from where it is now, facing a random way."""
        area = self.area
        rows, cols = np.nonzero(area.reachable)
        here = self.pose
        for _ in range(10_000):
            k = int(rng.integers(len(rows)))
            x = area.origin_x_m + (cols[k] + 0.5) * area.resolution_m
            y = area.origin_y_m + (rows[k] + 0.5) * area.resolution_m
            pose = Pose2D(float(x), float(y), float(rng.uniform(-math.pi, math.pi)))
            far = math.hypot(x - here.x_m, y - here.y_m) >= min_distance_m
            if far and not self.collision.collides(pose):
                return pose
        raise ValueError("no free pose found for the robot")
