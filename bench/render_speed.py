#!/usr/bin/env python3
"""Synthetic camera speed: ms per rendered frame along a path through the apartment.

Renders the default world (``apartment``) with the default camera profile and conditions
at every pose of a path through the living room, hallway, kitchen and dining area (a pose
every 5 cm, the servo sweeping ±45°), on one core (cv2.setNumThreads(1)), and prints the
median and 90th percentile ms/frame at 320x240 and 640x480 (wall time, and the process's
CPU time, which on a machine shared with other jobs does not count their turns), frames
per second and the share of floor pixels; also the one-off cost of baking the world and
the first frame.

    .venv/bin/python bench/render_speed.py [--step 0.05] [--repeat 1]
"""

from __future__ import annotations

import argparse
import itertools
import math
import statistics
import time

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile
from floorbot.sim.render.camera import RenderConditions, render_view, scene_for
from floorbot.sim.world.model import DEFAULT_WORLD, World
from floorbot.sim.world.raster import FREE_ID, WorldRaster, rasterize_world

WAYPOINTS = (
    (3.0, 3.6),  # living room, the start
    (3.9, 3.5),
    (3.8, 2.2),  # through the hall opening into the hallway
    (3.8, 1.6),
    (5.2, 1.6),  # through the kitchen door
    (6.4, 1.9),
    (6.0, 3.2),  # through the kitchen opening into the dining area
    (4.7, 3.5),
    (3.0, 3.6),  # back through the living room, between the TV stand and the coffee table
    (0.8, 3.6),
)
PAN_SWEEP_RAD = math.radians(45.0)
SIZES = ((320, 240), (640, 480))


def path_poses(raster: WorldRaster, step_m: float) -> list[tuple[float, float, float, float]]:
    """(x, y, heading, pan) every ``step_m`` [m] along WAYPOINTS, where the robot stands on
    free floor."""
    poses = []
    travelled = 0.0
    for (x0, y0), (x1, y1) in itertools.pairwise(WAYPOINTS):
        length = math.hypot(x1 - x0, y1 - y0)
        heading = math.atan2(y1 - y0, x1 - x0)
        for k in range(max(1, round(length / step_m))):
            f = k * step_m / length
            x, y = x0 + f * (x1 - x0), y0 + f * (y1 - y0)
            pan = PAN_SWEEP_RAD * math.sin(travelled / 0.6)
            travelled += step_m
            if raster.object_at(x, y) == FREE_ID:
                poses.append((x, y, heading, pan))
    return poses


def camera_pose(
    profile: CameraProfile, x: float, y: float, heading: float, pan: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(R, t) of the camera in the world for a robot at (x, y, heading), servo at pan."""
    rotation, centre = profile.pose_in_robot(pan)
    c, s = math.cos(heading), math.sin(heading)
    yaw = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return yaw @ rotation, yaw @ centre + np.array([x, y, 0.0])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--step", type=float, default=0.05, help="metres between poses")
    parser.add_argument("--repeat", type=int, default=1, help="passes along the path")
    args = parser.parse_args()
    cv2.setNumThreads(1)
    world = World.named(DEFAULT_WORLD)
    raster = rasterize_world(world, 0.01)
    start = time.perf_counter()
    scene_for(raster, world)
    bake_s = time.perf_counter() - start
    poses = path_poses(raster, args.step)
    conditions = RenderConditions()
    print(
        f"world {DEFAULT_WORLD}: {len(poses)} poses every {args.step * 100:.0f} cm along the "
        f"path, pan sweeping ±{math.degrees(PAN_SWEEP_RAD):.0f}°, one core, default conditions"
    )
    print(f"baking the world (floor texture, contact shadows, tables): {bake_s * 1e3:.0f} ms")
    print(
        f"{'size':>9} | {'median ms':>9} | {'p90 ms':>6} | {'CPU ms':>6} | {'frames/s':>8} | "
        f"{'floor share':>11} | {'first frame ms':>14}"
    )
    for width, height in SIZES:
        profile = CameraProfile().scaled(width, height)
        rng = np.random.default_rng(0)
        times, cpu_times, floor_share = [], [], []
        first_ms = math.nan
        for repeat in range(args.repeat):
            for index, pose in enumerate(poses):
                rotation, position = camera_pose(profile, *pose)
                begin, cpu_begin = time.perf_counter(), time.process_time()
                frame = render_view(raster, world, profile, rotation, position, conditions, rng)
                elapsed = time.perf_counter() - begin
                cpu_elapsed = time.process_time() - cpu_begin
                if repeat == 0 and index == 0:
                    first_ms = elapsed * 1e3  # pixel rays and ray geometry for this size
                    continue
                times.append(elapsed * 1e3)
                cpu_times.append(cpu_elapsed * 1e3)
                floor_share.append(float(frame.floor.mean()))
        median = statistics.median(times)
        p90 = float(np.percentile(times, 90))
        print(
            f"{width:>4}x{height:<4} | {median:>9.2f} | {p90:>6.2f} | "
            f"{statistics.median(cpu_times):>6.2f} | {1e3 / median:>8.0f} | "
            f"{statistics.mean(floor_share):>10.0%} | {first_ms:>14.0f}"
        )


if __name__ == "__main__":
    main()
