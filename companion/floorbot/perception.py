"""What the robot perceives of obstacles: a virtual scan in the robot frame.

Every perception (the ground-truth oracle of the simulator, the camera pipeline of
floorbot.vision) produces a :class:`VirtualScan`, and strategies use only that. Robot
frame: x forward, y left, origin at the centre of the axle; bearings [rad] counter-
clockwise from x.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class KeyView:
    """How far the view turned since a key frame, an earlier view of the same scene
    (:mod:`floorbot.vision.visual_yaw`): what frame-to-frame readings miss adds up here.

    Attributes:
        frame: this frame's number (the frames the sensor compared, counted from 1).
        key_frame: the key frame's number; equal to ``frame`` when this frame became the
            key (nothing measured).
        yaw_rad: [rad] the sensor's turn (+ = left) since the key frame, None when it could
            not be told for this frame (a blank view, a weak correlation peak).
    """

    frame: int
    key_frame: int
    yaw_rad: float | None


@dataclass(frozen=True)
class VirtualScan:
    """Obstacle ranges along bearings from one sensor origin.

    Attributes:
        origin_xy_m: the sensor's position in the robot frame [m] (the camera).
        bearings_rad: (N,) ray directions in the robot frame [rad], + = left.
        ranges_m: (N,) distance from the origin to the nearest obstacle [m];
            ``max_range_m`` where none was seen (seed 002: "a large distance, e.g. 250").
            For a ray that is not ``known``: how far it is known to be free (0 if not at
            all).
        known: (N,) False where the sensor could not tell what lies beyond ``ranges_m``:
            unknown, which is never free.
        max_range_m: [m] the farthest the sensor reports.
        view_change_levels: how much the sensor's view changed over its last few frames
            (a camera: mean absolute change of a small grey thumbnail [grey levels]); a
            robot driving forward whose view stays still is stuck. None when the sensor
            cannot tell (not enough frames yet, or a sensor without a view).
        view_yaw_rad: [rad] how far the sensor's view turned (+ = left) since its previous
            frame, from the image alone (:mod:`floorbot.vision.visual_yaw`); None when it
            cannot tell (the first frame, a blank view, the pan moved).
        view_advance_m: [m] how far the sensor's view of the floor moved forward (+)
            since its previous frame, from the floor's texture alone
            (:mod:`floorbot.vision.floor_motion`); None when it cannot tell (a plain or
            covered floor, a grain along the robot's axis, the pan moved).
        view_key: the view's turn since its key frame (:class:`KeyView`); None for a
            sensor without a view, or a frame with no key yet.
    """

    origin_xy_m: tuple[float, float]
    bearings_rad: NDArray[np.float64]
    ranges_m: NDArray[np.float64]
    known: NDArray[np.bool_]
    max_range_m: float
    view_change_levels: float | None = None
    view_yaw_rad: float | None = None
    view_advance_m: float | None = None
    view_key: KeyView | None = None

    def __post_init__(self) -> None:
        n = self.bearings_rad.shape
        if self.ranges_m.shape != n or self.known.shape != n or len(n) != 1:
            raise ValueError("bearings_rad, ranges_m and known must be 1-D and equally long")

    def nearest_m(self, direction_rad: float, half_width_m: float) -> float:
        """Distance [m] along ``direction_rad`` (robot frame) from the sensor to the nearest
        obstacle inside a corridor ``half_width_m`` either side of that line: what a robot
        of that half width would hit first going that way.

        Where a ray is unknown beyond some range, that range counts as an obstacle: the
        robot stops rather than drive into what it cannot see. Rays pointing behind the
        sensor are ignored. Returns ``max_range_m`` when the corridor is clear.
        """
        offset = self.bearings_rad - direction_rad
        along = self.ranges_m * np.cos(offset)
        across = np.abs(self.ranges_m * np.sin(offset))
        ahead = np.abs(offset) < math.pi / 2
        obstacle = (self.ranges_m < self.max_range_m) | ~self.known
        in_corridor = ahead & obstacle & (across <= half_width_m)
        if not in_corridor.any():
            return self.max_range_m
        return float(along[in_corridor].min())

    def nearest_in_cone_m(self, direction_rad: float, half_angle_rad: float) -> float:
        """Distance [m] from the sensor to the nearest obstacle on a ray within
        ``half_angle_rad`` of ``direction_rad``: a beam, like an ultrasonic sensor's, for
        comparing how open two directions are. Unknown rays count where knowledge ends;
        ``max_range_m`` when the cone is clear or holds no ray."""
        offset = np.abs(np.angle(np.exp(1j * (self.bearings_rad - direction_rad))))
        in_cone = offset <= half_angle_rad
        if not in_cone.any():
            return self.max_range_m
        return float(self.ranges_m[in_cone].min())


class Perception(Protocol):
    """A source of virtual scans (camera pipeline, or the simulator's oracle)."""

    name: str

    def scan(self) -> VirtualScan:
        """Obstacles as seen now, in the direction the camera points.

        Raises:
            floorbot.errors.HardwareFaultError: the sensor is gone (e.g. the camera stopped
                delivering frames); the session stops the robot.
        """
        ...
