"""The calibration bench in simulation: a test double of the person with the board and the
square, on the simulated robot whose true camera is known.

- :func:`board_poses` is the person holding the chessboard: poses spread over the picture,
  near and far, tilted up to about 40°, as a careful user would (the coverage bars fill).
- :class:`SimBoardCamera` is a camera filmed while that person moves the board from pose
  to pose and holds it still at each (a frame source for the live wizard and the tests).
- :func:`calibration_world` is a room whose floor carries printed 21 cm squares at given
  places (floor regions of the world), where the simulated robot is calibrated.

Nothing here reads the truth back into the calibration: the frames are rendered through
the TRUE camera and the wizard sees only the frames (and the robot's link).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile
from floorbot.calibration.intrinsics import Board
from floorbot.calibration.robot_steps import Bench
from floorbot.calibration.square import SQUARE_SIDE_M
from floorbot.geometry import Pose2D
from floorbot.link.robot import Robot
from floorbot.robot_profile import MotionConstants, RobotProfile
from floorbot.sim.physics.kinematics import SimRobotHardware
from floorbot.sim.render.camera import SimCamera, SimCameraSource
from floorbot.sim.render.target import BoardScene, TargetSpec, board_corners, render_target_view
from floorbot.sim.simulator import SimSetup, Simulator
from floorbot.sim.world.model import Colour, Floor, FloorMaterial, FloorRegion, Wall, World

F64 = NDArray[np.float64]
BoardPose = tuple[F64, F64]
"""(R, t): a board point X [m] is at ``R @ X + t`` in the camera frame."""


def target_of(board: Board) -> TargetSpec:
    """The printed target of a board description."""
    return TargetSpec(board.kind, board.cols, board.rows, board.square_m, board.marker_m)


def board_poses(
    camera: CameraProfile,
    board: Board,
    count: int,
    rng: np.random.Generator,
    margin_px: float = 30.0,
) -> list[BoardPose]:
    """``count`` board poses whose corners all fall inside the picture, spread over it:
    the board's centre aimed at a jittered grid of image points, 1.2-3 board widths away,
    turned up to ±40° about its axes and ±30° in its plane."""
    target = target_of(board)
    corners = board_corners(target)
    centre = corners.mean(axis=0)
    points = np.column_stack([corners - centre, np.zeros(len(corners))])
    width = float((target.cols + 1) * target.square_m)
    i = camera.intrinsics
    poses: list[BoardPose] = []
    side = max(2, math.ceil(math.sqrt(count)))
    attempts = 0
    while len(poses) < count and attempts < 200 * count:
        attempts += 1
        cell = len(poses) % (side * side)
        gx, gy = (
            (cell % side + rng.uniform(0.1, 0.9)) / side,
            (cell // side + rng.uniform(0.1, 0.9)) / side,
        )
        u, v = gx * i.width_px, gy * i.height_px
        depth = rng.uniform(0.7, 2.2) * width * i.fx / 320.0
        ray = camera.undistort([[u, v]])[0]
        ray = np.linalg.solve(i.K, [ray[0], ray[1], 1.0])
        facing = _facing(ray)  # the board square-on to the ray, then turned
        turn = np.array([rng.uniform(-0.7, 0.7), rng.uniform(-0.7, 0.7), rng.uniform(-0.5, 0.5)])
        rotation = facing @ cv2.Rodrigues(turn)[0]
        translation = ray / ray[2] * depth
        cam_points = (rotation @ points.T).T + translation
        if np.any(cam_points[:, 2] < 0.1):
            continue
        pixels = camera.distort((i.K @ (cam_points / cam_points[:, 2:3]).T).T[:, :2])
        inside = (pixels[:, 0] > margin_px) & (pixels[:, 0] < i.width_px - margin_px)
        inside &= (pixels[:, 1] > margin_px) & (pixels[:, 1] < i.height_px - margin_px)
        if not inside.all():
            continue
        # the pose of the board frame (origin at its squares' corner, not its centre)
        t = translation - rotation @ np.array([centre[0], centre[1], 0.0])
        poses.append((rotation, t))
    return poses


def _facing(ray: F64) -> F64:
    """A rotation whose z axis is along ``ray`` and whose x axis stays horizontal."""
    z = ray / np.linalg.norm(ray)
    x = np.cross([0.0, 1.0, 0.0], z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def render_board(
    camera: CameraProfile,
    board: Board,
    pose: BoardPose,
    rng: np.random.Generator,
    scene: BoardScene | None = None,
) -> NDArray[np.uint8]:
    """The frame of ``board`` at ``pose`` seen by ``camera`` (the true one)."""
    return render_target_view(camera, target_of(board), pose[0], pose[1], rng, scene)


@dataclass
class SimBoardCamera:
    """Frames of a person moving a board through ``poses``: held still ``hold_s`` [s] at
    each, moved over ``move_s`` [s] between (straight and turning evenly), filmed at
    ``rate_hz``. Time is the frame count / rate (the live wizard runs it as fast as it
    can; a real camera's clock would be the wall). Once the poses are played out the
    camera stops delivering (a HardwareFaultError, as an unplugged camera)."""

    camera: CameraProfile
    board: Board
    poses: Sequence[BoardPose]
    rng: np.random.Generator
    hold_s: float = 1.3
    move_s: float = 0.7
    rate_hz: float = 15.0
    frame_count: int = 0

    @property
    def now_s(self) -> float:
        """[s] the time of the next frame."""
        return self.frame_count / self.rate_hz

    @property
    def duration_s(self) -> float:
        """[s] the whole film."""
        return len(self.poses) * (self.hold_s + self.move_s)

    def pose_at(self, t_s: float) -> BoardPose | None:
        """The board's pose at ``t_s`` [s], None after the film."""
        period = self.hold_s + self.move_s
        k = int(t_s // period)
        if k >= len(self.poses):
            return None
        into = t_s - k * period
        if into <= self.hold_s or k + 1 >= len(self.poses):
            return self.poses[k]
        w = (into - self.hold_s) / self.move_s
        (r0, t0), (r1, t1) = self.poses[k], self.poses[k + 1]
        relative = cv2.Rodrigues(r1 @ r0.T)[0].ravel()
        r = cv2.Rodrigues(relative * w)[0] @ r0
        return r, (1 - w) * t0 + w * t1

    def grab(self) -> NDArray[np.uint8]:
        """The next frame."""
        from floorbot.errors import HardwareFaultError

        pose = self.pose_at(self.now_s)
        if pose is None:
            raise HardwareFaultError("camera 'sim' stopped delivering frames (the film is over)")
        self.frame_count += 1
        return render_board(self.camera, self.board, pose, self.rng)

    def close(self) -> None:
        """Nothing to release."""


@dataclass(frozen=True)
class SquarePlacement:
    """A printed square on the floor: centre (x, y) [m] and turn [deg], world frame."""

    x_m: float
    y_m: float
    yaw_deg: float = 0.0


def calibration_world(
    squares: Sequence[SquarePlacement],
    start: Pose2D,
    material: FloorMaterial = "wood",
    colour: Colour = (150, 110, 80),
    side_m: float = SQUARE_SIDE_M,
    room_m: tuple[float, float] = (5.0, 4.0),
) -> World:
    """A room (inner faces at 0 and ``room_m``) with printed squares on its floor."""
    regions = tuple(
        FloorRegion(
            f"square {k + 1}", (s.x_m, s.y_m), (side_m, side_m), s.yaw_deg, "plain", (250, 250, 250)
        )
        for k, s in enumerate(squares)
    )
    w, d = room_m
    wall = Wall(
        "room",
        ((-0.05, -0.05), (w + 0.05, -0.05), (w + 0.05, d + 0.05), (-0.05, d + 0.05)),
        closed=True,
    )
    return World(
        name="calibration bench",
        start=start,
        floor=Floor(material, colour, regions),
        walls=(wall,),
        description="a room with printed 21 cm squares for floorbot calibrate --sim",
    )


BENCH_SQUARES = (
    (0.45, 0.0, 0.0),
    (0.85, 0.02, 10.0),
    (0.50, 0.27, 15.0),
    (0.75, 0.48, -10.0),
    (0.50, -0.27, -20.0),
    (0.75, -0.48, 25.0),
)
"""The squares of the simulated bench [m, m, deg], robot frame at the start: ahead near and
far, and two on each side where the centre and the side presets both see them."""
BENCH_START = Pose2D(1.6, 2.0, 0.0)


@dataclass
class SimBench:
    """A simulated robot on the calibration bench, connected, with its camera.

    Attributes:
        sim: the simulator (its true camera and hardware are the truth to compare with).
        robot: the companion's Robot on its cable, connected.
        frames: the camera (``size_px``, ``rate_hz``).
    """

    sim: Simulator
    robot: Robot
    frames: SimCameraSource

    def bench(
        self,
        camera: CameraProfile,
        robot_profile: RobotProfile,
        say: Callable[[str], None] = lambda text: None,
    ) -> Bench:
        """The robot steps' bench on this simulated robot (the user's answers are not
        waited for: the simulated squares are already on the floor)."""
        return Bench(self.robot, self.frames, self.sim.clock, camera, robot_profile, say=say)

    def close(self) -> None:
        """Stop the robot and close the link."""
        try:
            self.robot.stop()
        finally:
            self.robot.close()


def open_sim_bench(
    true_camera: CameraProfile,
    robot_profile: RobotProfile,
    seed: int = 0,
    material: FloorMaterial = "wood",
    colour: Colour = (150, 110, 80),
    size_px: tuple[int, int] = (640, 480),
    rate_hz: float = 30.0,
) -> SimBench:
    """The bench: :data:`BENCH_SQUARES` on a ``material`` floor, the robot at
    :data:`BENCH_START` (hardware drawn from ``seed`` as ``floorbot clean --sim`` draws
    it, so the same seed calibrates the robot a simulated clean drives)."""
    c, s = math.cos(BENCH_START.theta_rad), math.sin(BENCH_START.theta_rad)
    squares = [
        SquarePlacement(
            BENCH_START.x_m + c * x - s * y,
            BENCH_START.y_m + s * x + c * y,
            math.degrees(BENCH_START.theta_rad) + yaw,
        )
        for x, y, yaw in BENCH_SQUARES
    ]
    world = calibration_world(squares, BENCH_START, material, colour)
    sim = Simulator(SimSetup(world=world, profile=robot_profile, camera=true_camera, seed=seed))
    robot = Robot(sim.open_port, sim.clock, firmware=robot_profile.firmware_settings())
    robot.connect()
    frames = SimCameraSource(SimCamera(sim, size_px=size_px), rate_hz)
    return SimBench(sim, robot, frames)


def true_motion_constants(hardware: SimRobotHardware) -> MotionConstants:
    """The motion constants the simulated drive really has (for checking a calibration):
    each side rolls at the mean of its wheels, turns by the skid-steer effective track;
    the dead band is the wheels' (one for all). Only side-duty behaviour, as the
    profile's model; the wheels' per-step slip noise is left out (it averages to 0)."""

    def side_gain(side: str) -> float:  # a side rolls at the mean of its ports' wheels
        gains = [
            0.0 if p in hardware.stuck_ports else hardware.port_gain[p]
            for p in range(4)
            if hardware.port_side[p] == side
        ]
        return sum(gains) / len(gains)

    g_r, g_l = side_gain("right"), side_gain("left")
    speed = hardware.speed_at_full_m_s
    track = hardware.track_width_m * hardware.effective_track_factor
    forward = speed * (g_r + g_l) / 2.0
    spin = speed * (g_r + g_l) / track
    return MotionConstants(
        forward_m_s_at_full=forward,
        backward_m_s_at_full=forward,
        spin_left_rad_s_at_full=spin,
        spin_right_rad_s_at_full=spin,
        deadband_duty=hardware.deadband_pwm / 255.0,
        straight_curvature_rad_per_m=2.0 * (g_r - g_l) / (track * (g_r + g_l)),
        response_s=hardware.motor_time_constant_s,
        measured=True,
    )
