"""Rendered views of the simulated apartment for the benches of the camera's motion
checks (``bench/visual_yaw.py``, ``bench/floor_motion.py``): their shared command line
(``--step-m``, ``--camera``), the poses they start from and the frames they render."""

from __future__ import annotations

import argparse
import math

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile
from floorbot.errors import FloorbotError
from floorbot.geometry import Pose2D
from floorbot.sim.render.camera import RenderConditions, render_view
from floorbot.sim.world.model import World
from floorbot.sim.world.raster import FREE_ID, WorldRaster, rasterize_world
from render_speed import camera_pose


def parse_args(doc: str, argv: list[str] | None) -> tuple[CameraProfile, float]:
    """The camera profile (scaled to 320×240) and the pose grid step [m] of a bench's
    command line; a bad value is one usage line and exit 2."""
    parser = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    parser.add_argument("--step-m", type=float, default=0.5, help="pose grid step [m]")
    parser.add_argument("--camera", default="calibration/camera.yaml", help="camera profile")
    args = parser.parse_args(argv)
    if not args.step_m > 0:
        parser.error(f"--step-m must be positive, got {args.step_m}")
    try:
        camera = CameraProfile.from_file(args.camera).scaled(320, 240)
    except FloorbotError as exc:
        parser.error(str(exc))
    return camera, float(args.step_m)


def _clear(raster: WorldRaster, x_m: float, y_m: float, half_m: float) -> bool:
    """Free floor all over a square of half side ``half_m`` round (x, y)."""
    rows, cols = raster.world_to_cell([x_m - half_m, x_m + half_m], [y_m - half_m, y_m + half_m])
    window = raster.grid[max(int(rows[0]), 0) : rows[1] + 1, max(int(cols[0]), 0) : cols[1] + 1]
    return window.size > 0 and bool((window == FREE_ID).all())


class ApartmentViews:
    """The apartment, rendered through ``camera`` with fresh sensor noise per frame (one
    seeded generator, so a bench run is repeatable); one core for OpenCV."""

    def __init__(self, camera: CameraProfile) -> None:
        cv2.setNumThreads(1)
        self.camera = camera
        self.world = World.named("apartment")
        self.raster = rasterize_world(self.world, 0.01)
        self._rng = np.random.default_rng(0)

    def frame(self, pose: Pose2D) -> NDArray[np.uint8]:
        """The camera's frame with the robot at ``pose`` (world frame), pan centred."""
        rotation, position = camera_pose(self.camera, pose.x_m, pose.y_m, pose.theta_rad, 0.0)
        view = render_view(
            self.raster, self.world, self.camera, rotation, position, RenderConditions(), self._rng
        )
        return np.asarray(view.image_bgr, np.uint8)

    def poses(self, step_m: float) -> list[Pose2D]:
        """Poses every ``step_m`` over the rooms, 8 headings each, the robot's own square
        (0.3 m) free floor."""
        return [
            Pose2D(float(x), float(y), h * math.pi / 4)
            for x in np.arange(0.4, 7.2, step_m)
            for y in np.arange(0.4, 5.2, step_m)
            for h in range(8)
            if _clear(self.raster, float(x), float(y), 0.15)
        ]
