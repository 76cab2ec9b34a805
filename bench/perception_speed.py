#!/usr/bin/env python3
"""The whole perception step on one core: segment (seed 002's moments, or seed 000's
edges) + virtual scan, on rendered frames of the apartment, at 640×480 and 320×240.

Goal: ≤ 15 ms per step at 640×480. The scan's pixel->floor table is built once per pan
position (timed separately: it is paid at the first frame of each servo preset).

    .venv/bin/python bench/perception_speed.py [--frames 40]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import cv2
import numpy as np

from floorbot.calibration.camera import CameraProfile
from floorbot.geometry import Pose2D
from floorbot.sim.render.camera import render_view
from floorbot.sim.world.model import DEFAULT_WORLD, World
from floorbot.sim.world.raster import rasterize_world
from floorbot.vision import segment_edges, segment_moments
from floorbot.vision.scan import virtual_scan


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=40)
    args = parser.parse_args()
    cv2.setNumThreads(1)
    world = World.named(DEFAULT_WORLD)
    raster = rasterize_world(world, 0.01)
    rng = np.random.default_rng(5)
    print(
        f"world {DEFAULT_WORLD}, {args.frames} rendered frames per size, cv2.setNumThreads(1), "
        "median ms"
    )
    print(
        f"{'size':>8} | {'segment':>8} | {'scan':>6} | {'step':>6} | "
        f"{'goal':>6} | {'edges step':>10} | {'scan table (once per pan)':>25}"
    )
    for width, height in ((640, 480), (320, 240)):
        camera = CameraProfile().scaled(width, height)
        frames = []
        for i in range(args.frames):
            start = world.start
            pose = Pose2D(start.x_m + 0.05 * i, start.y_m, start.theta_rad + 0.02 * i)
            rotation, centre = camera.pose_in_robot(0.0)
            c, s = math.cos(pose.theta_rad), math.sin(pose.theta_rad)
            yaw = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
            position = yaw @ centre + np.array([pose.x_m, pose.y_m, 0.0])
            frames.append(render_view(raster, world, camera, yaw @ rotation, position, None,
                                      rng).image_bgr)  # fmt: skip
        t0 = time.perf_counter()
        virtual_scan(segment_moments(frames[0]), camera, math.radians(7.0))  # a new pan
        table_ms = 1e3 * (time.perf_counter() - t0)
        virtual_scan(segment_moments(frames[0]), camera, 0.0)
        seg, scan, edges = [], [], []
        for frame in frames:
            t0 = time.perf_counter()
            mask = segment_moments(frame)
            t1 = time.perf_counter()
            virtual_scan(mask, camera, 0.0)
            t2 = time.perf_counter()
            virtual_scan(segment_edges(frame), camera, 0.0)
            t3 = time.perf_counter()
            seg.append(t1 - t0)
            scan.append(t2 - t1)
            edges.append(t3 - t2)
        s_ms, c_ms = 1e3 * statistics.median(seg), 1e3 * statistics.median(scan)
        step = s_ms + c_ms
        goal = "≤15 ok" if width < 640 or step <= 15.0 else "OVER"
        print(
            f"{width}x{height:<4} | {s_ms:8.2f} | {c_ms:6.2f} | {step:6.2f} | "
            f"{goal:>6} | {1e3 * statistics.median(edges):10.2f} | {table_ms:22.0f} ms"
        )


if __name__ == "__main__":
    main()
