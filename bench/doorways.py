#!/usr/bin/env python3
"""How much of the floor beyond the apartment's doorways the camera sees, approaching them.

The living room's two openings are where the tiles begin (wood to the hallway's and the
kitchen's tiles): seed 002's floor model, taken in front of the robot, calls the tiles an
obstacle, so the map closes the openings and the robot cleans the upper rooms only. This
bench drives straight approaches through the openings (``APPROACHES``, a frame every
1.33 cm: 0.2 m/s at 15 frames/s, as the session's camera; servo centred), runs the
session's perception on each frame with a believed pose (the parallax check needs one),
and counts, over all frames, the scan's rays that pass through the opening (they cross
the living wall's line, y = 3 m, between the opening's jambs):

* through: the share of those rays the perception sees free at least 0.2 m past the line
  (into the tiled room), against the same share for the true floor (the renderer's floor
  mask the robot can drive on, through the same calibration and scan);
* overshoot: rays the perception sees free more than 0.10 m beyond where the true floor
  ends (floor claimed where there is something) [% of all rays in the frames];
* stop: frames where the perception's nearest obstacle in the robot's corridor (±11 cm)
  is within 15 cm while the truth's is beyond 30 cm (a phantom stop).

Variants: the parallax check's step 5 (a plain band followed up the obstacle to the first
rows that vote, ``ParallaxParams.beyond_plain_range_m``) off and on, and on against an
earlier view at least 8 cm back (``min_baseline_m``; default 3 cm); poses true ("pose")
or as dead reckoning would believe them ("odometry": each step 3 % long, σ 0.5° heading).

    .venv/bin/python bench/doorways.py
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from collections import Counter
from functools import partial

import cv2
import numpy as np

from floorbot.calibration.camera import CameraProfile
from floorbot.geometry import Pose2D
from floorbot.perception import VirtualScan
from floorbot.robot_profile import RobotProfile
from floorbot.sim.render.camera import RenderConditions, render_view
from floorbot.sim.world.model import DEFAULT_WORLD, World
from floorbot.sim.world.raster import rasterize_world
from floorbot.vision import FloorMask
from floorbot.vision.camera_perception import CameraPerception, CameraPerceptionParams
from floorbot.vision.parallax import ParallaxParams
from floorbot.vision.scan import virtual_scan
from ground_truth import drivable_floor
from perception_path import SIZE, _Latest, _Odometry
from render_speed import camera_pose

#: (name, start x, y [m], heading [deg], length [m], opening x0, x1 [m] on y = 3 m)
APPROACHES = (
    ("hall opening, straight", 3.8, 4.15, -90.0, 1.0, 3.35, 4.25),
    ("hall opening, from the left", 3.15, 3.85, -60.0, 0.9, 3.35, 4.25),
    ("hall opening, from the right", 4.35, 3.95, -115.0, 0.9, 3.35, 4.25),
    ("kitchen opening, straight", 6.0, 3.55, -90.0, 0.45, 5.3, 6.7),
    ("kitchen opening, from the left", 4.9, 3.7, -45.0, 0.8, 5.3, 6.7),
)
STEP_M = 0.2 / 15.0
WALL_Y_M = 3.0
PAST_M = 0.2
OVERSHOOT_M = 0.10
STOP_M, CLEAR_M, HALF_WIDTH_M = 0.15, 0.30, 0.11


def through_rays(
    scan: VirtualScan, pose: Pose2D, x0: float, x1: float
) -> tuple[np.ndarray, np.ndarray]:
    """(crossing, beyond): per ray, whether it points through the opening (crosses y = 3 m
    between x0 and x1 within the scan's reach), and whether it is seen free 0.2 m past the
    line."""
    c, s = math.cos(pose.theta_rad), math.sin(pose.theta_rad)
    ox = pose.x_m + c * scan.origin_xy_m[0] - s * scan.origin_xy_m[1]
    oy = pose.y_m + s * scan.origin_xy_m[0] + c * scan.origin_xy_m[1]
    angle = pose.theta_rad + scan.bearings_rad
    dy = np.sin(angle)
    with np.errstate(divide="ignore", invalid="ignore"):
        to_line = np.where(dy < -1e-6, (WALL_Y_M - oy) / dy, np.inf)
    x_at = ox + to_line * np.cos(angle)
    crossing = (to_line < scan.max_range_m - PAST_M) & (x_at > x0) & (x_at < x1)
    beyond = crossing & scan.known & (scan.ranges_m >= to_line + PAST_M)
    return crossing, beyond


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.parse_args()
    cv2.setNumThreads(1)
    world = World.named(DEFAULT_WORLD)
    raster = rasterize_world(world, 0.01)
    camera = CameraProfile().scaled(*SIZE)
    robot = RobotProfile()
    off = dataclasses.replace(ParallaxParams(), beyond_plain_range_m=0.0)
    settings = {
        "step 5 off": off,
        "step 5 on": ParallaxParams(),
        "step 5 on, ≥ 8 cm back": dataclasses.replace(ParallaxParams(), min_baseline_m=0.08),
    }
    variants = {
        f"{name}, {source}": (params, source)
        for name, params in settings.items()
        for source in ("pose", "odometry")
    }
    counts: dict[tuple[str, str], Counter[str]] = {}
    for name, x, y, heading_deg, length, x0, x1 in APPROACHES:
        heading = math.radians(heading_deg)
        current: list[np.ndarray] = []
        beliefs: dict[str, Pose2D] = {}
        odometry = _Odometry(np.random.default_rng(1))
        perceptions = {}
        for label, (params, source) in variants.items():
            perceptions[label] = CameraPerception(
                _Latest(current), camera, lambda: 0.0,
                CameraPerceptionParams(parallax=params),
                pose_source=partial(beliefs.__getitem__, source),
            )  # fmt: skip
        rng = np.random.default_rng(0)
        for k in range(int(length / STEP_M) + 1):
            d = k * STEP_M
            pose = Pose2D(x + d * math.cos(heading), y + d * math.sin(heading), heading)
            rotation, position = camera_pose(camera, pose.x_m, pose.y_m, heading, 0.0)
            frame = render_view(raster, world, camera, rotation, position, RenderConditions(), rng)
            drivable = drivable_floor(frame.floor, raster, camera, pose, 0.0, robot.height_m)
            truth = virtual_scan(FloorMask(drivable, np.zeros_like(drivable), "ok"), camera, 0.0)
            true_crossing, true_beyond = through_rays(truth, pose, x0, x1)
            true_near = truth.nearest_m(0.0, HALF_WIDTH_M)
            current[:] = [frame.image_bgr]
            beliefs["pose"] = pose
            beliefs["odometry"] = odometry.step(pose)
            for label, perception in perceptions.items():
                scan = perception.scan()
                crossing, beyond = through_rays(scan, pose, x0, x1)
                for group in (name, "all approaches"):
                    c = counts.setdefault((label, group), Counter())
                    c["frames"] += 1
                    c["rays"] += scan.ranges_m.size
                    c["crossing"] += int(crossing.sum())
                    c["beyond"] += int(beyond.sum())
                    c["true crossing"] += int(true_crossing.sum())
                    c["true beyond"] += int(true_beyond.sum())
                    free = np.where(scan.known, scan.ranges_m, 0.0)
                    c["overshoot"] += int((free > truth.ranges_m + OVERSHOOT_M).sum())
                    near = scan.nearest_m(0.0, HALF_WIDTH_M)
                    c["phantom"] += near <= STOP_M and true_near > CLEAR_M
    print(
        f"world {DEFAULT_WORLD}, {SIZE[0]}x{SIZE[1]}, a frame every {STEP_M * 100:.2f} cm; "
        f"through: rays through the opening seen free {PAST_M:.1f} m past the line "
        f"(truth: the drivable floor); overshoot: free more than {OVERSHOOT_M * 100:.0f} cm "
        "beyond the truth, % of all rays; phantom: frames stopping (≤ 15 cm) for nothing"
    )
    groups = [a[0] for a in APPROACHES] + ["all approaches"]
    print(f"\n{'approach':32s} {'variant':34s} {'frames':>6s} {'through':>8s} {'truth':>6s} "
          f"{'overshoot':>9s} {'phantom':>7s}")  # fmt: skip
    for group in groups:
        for label in variants:
            c = counts[(label, group)]
            through = 100.0 * c["beyond"] / max(c["crossing"], 1)
            truth_share = 100.0 * c["true beyond"] / max(c["true crossing"], 1)
            overshoot = 100.0 * c["overshoot"] / max(c["rays"], 1)
            print(f"{group:32s} {label:34s} {c['frames']:6d} {through:7.1f}% {truth_share:5.1f}% "
                  f"{overshoot:8.2f}% {c['phantom']:7d}")  # fmt: skip


if __name__ == "__main__":
    main()
