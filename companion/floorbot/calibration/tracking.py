"""Where the squares lie on the floor in the camera's floor frame F, and where the robot is
relative to where it started, from the squares fixed on the floor.

A square's corners, mapped to F through phase 1's H, give its pose (centre and turn,
the turn known to 90°: a square looks the same turned by a quarter) by a least-squares
rigid fit (2-D Kabsch). :class:`SquareMap` keeps the squares' poses in the robot frame of
the starting pose; for a later frame the squares seen are matched to the map near where
the predicted motion puts them, and the robot's pose is the mean of what each matched
square says.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile
from floorbot.calibration.floor import square_corners
from floorbot.calibration.pinhole import CameraOnFloor, apply_homography
from floorbot.calibration.rigid2d import apply, compose, fit_rigid, inverse, nearest_turn
from floorbot.calibration.square import SQUARE_SIDE_M, find_squares
from floorbot.geometry import Pose2D

F64 = NDArray[np.float64]
QUARTER = 0.5 * math.pi
MATCH_M = 0.10
"""[m] a square seen farther than this from where the map predicts it is another one."""
FIT_M = 0.015
"""[m] RMS corner residual above which a set of matches is not the robot's pose."""


def corners_of(poses: Sequence[Pose2D], side_m: float = SQUARE_SIDE_M) -> F64:
    """The corners (4·N, 2) [m] of squares at ``poses`` (in the poses' frame), in order."""
    model = square_corners(side_m)
    if not poses:
        return np.zeros((0, 2))
    return np.concatenate([apply(p, model) for p in poses])


def square_pose(corners_floor: F64, side_m: float = SQUARE_SIDE_M) -> Pose2D:
    """The square's pose (centre, turn mod 90°) from its floor corners (4, 2) [m],
    counter-clockwise (least-squares rigid fit)."""
    model = square_corners(side_m)
    centre = corners_floor.mean(axis=0)
    p = corners_floor - centre
    cross = float(np.sum(model[:, 0] * p[:, 1] - model[:, 1] * p[:, 0]))
    dot = float(np.sum(model * p))
    return Pose2D(float(centre[0]), float(centre[1]), math.atan2(cross, dot))


@dataclass(frozen=True)
class FloorView:
    """What one frame shows of the floor: the squares' poses in F, and the problems."""

    squares: tuple[Pose2D, ...]
    problems: tuple[str, ...]


def squares_on_floor(
    frame_bgr: NDArray[np.uint8],
    camera: CameraProfile,
    floor: CameraOnFloor,
    side_m: float = SQUARE_SIDE_M,
) -> FloorView:
    """The squares in ``frame_bgr`` as poses in the camera's floor frame F (through the
    floor homography of ``floor`` and the intrinsics of ``camera``)."""
    height, width = frame_bgr.shape[:2]
    cam = camera.scaled(width, height)
    found = find_squares(frame_bgr, cam, pan_rad=None, side_m=side_m)
    to_floor = np.linalg.inv(floor.floor_to_image(cam.intrinsics.K))
    poses = tuple(
        square_pose(apply_homography(to_floor, s.corners_px), side_m) for s in found.squares
    )
    return FloorView(poses, found.problems)


class SquareMap:
    """The squares fixed on the floor, in the robot frame where the robot started.

    Args:
        floor_to_robot: T, F in the robot frame (the belief: matching needs it roughly).
        first: the squares' poses in F seen at the start.
    """

    def __init__(self, floor_to_robot: Pose2D, first: Sequence[Pose2D]) -> None:
        self.t = floor_to_robot
        self.squares: list[Pose2D] = [compose(floor_to_robot, s) for s in first]

    def match(self, robot: Pose2D, seen: Sequence[Pose2D]) -> dict[int, Pose2D]:
        """Map squares for the squares ``seen`` (F poses) with the robot at ``robot``
        (relative to the start): index -> the F pose, its turn unwrapped to the map's."""
        to_start = compose(robot, self.t)
        out: dict[int, Pose2D] = {}
        for s in seen:
            where = compose(to_start, s)
            distances = [math.hypot(where.x_m - m.x_m, where.y_m - m.y_m) for m in self.squares]
            k = int(np.argmin(distances)) if distances else -1
            if k < 0 or distances[k] > MATCH_M or k in out:
                continue
            # the map square's turn, seen from F: the turn of s nearest it, mod 90°
            expected = compose(inverse(to_start), self.squares[k]).theta_rad
            out[k] = Pose2D(s.x_m, s.y_m, nearest_turn(s.theta_rad, expected, QUARTER))
        return out

    def locate(
        self, guess: Pose2D, seen: Sequence[Pose2D], search_rad: float = 0.0
    ) -> tuple[Pose2D, dict[int, Pose2D]] | None:
        """The robot's pose relative to the start from the squares seen (F poses), near
        ``guess``: Q with Q T S_k = M_k for every matched square (their corners fitted at
        once, so squares far apart fix the turn); None if none matched consistently.

        With ``search_rad`` > 0 the guess's turn is also tried in 2° steps within
        ±search_rad; the turn that matches the most squares, and then fits them best,
        wins (a wrong match does not fit to within :data:`FIT_M`).
        """
        turns = [0.0]
        if search_rad > 0:
            step = math.radians(2.0)
            turns += [
                k * step * sign for k in range(1, int(search_rad / step) + 1) for sign in (1, -1)
            ]
        best: tuple[int, float, Pose2D, dict[int, Pose2D]] | None = None
        for extra in turns:
            trial = Pose2D(guess.x_m, guess.y_m, guess.theta_rad + extra)
            found = self._fit(trial, seen)
            if found is None:
                continue
            pose, matched, rms = found
            if best is None or (len(matched), -rms) > (best[0], -best[1]):
                best = (len(matched), rms, pose, matched)
            if len(matched) == len(seen) and rms < 0.2 * FIT_M:
                break
        return None if best is None else (best[2], best[3])

    def _fit(
        self, guess: Pose2D, seen: Sequence[Pose2D]
    ) -> tuple[Pose2D, dict[int, Pose2D], float] | None:
        matched = self.match(guess, seen)
        for _ in range(2):  # match, fit, and match again from the fitted pose
            if not matched:
                return None
            keys = sorted(matched)
            source = corners_of([matched[k] for k in keys])
            target = corners_of([self.squares[k] for k in keys])
            q_t = fit_rigid(source, target)
            q = compose(q_t, inverse(self.t))
            pose = Pose2D(q.x_m, q.y_m, nearest_turn(q.theta_rad, guess.theta_rad, math.tau))
            matched = self.match(pose, seen)
        if not matched:
            return None
        keys = sorted(matched)
        q_t = compose(pose, self.t)
        residual = apply(q_t, corners_of([matched[k] for k in keys])) - corners_of(
            [self.squares[k] for k in keys]
        )
        rms = float(np.sqrt(np.mean(np.sum(residual**2, axis=1))))
        if rms > FIT_M:
            return None
        return pose, matched, rms
