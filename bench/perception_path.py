#!/usr/bin/env python3
"""Phantom and missed stops of the camera perception along a path through the apartment.

The evaluation (``perception_eval.py``) scores masks and ranges on small test rooms; this
bench asks what the reactive strategy would *do* with them in the default world. It renders
the apartment along ``render_speed.py``'s path (a pose every 5 cm through the living room,
hallway, kitchen and dining area, the servo sweeping ±45°) at 320×240 and, per frame,
compares the stop decision of seed 002's loop (the nearest obstacle in the robot's corridor
≤ 15 cm, ``ReactiveParams.stop_distance_m``) on the perception's scan with the same
decision on the scan of the renderer's true floor mask (perfect segmentation through the
same calibration and scan):

* phantom stop: the perception would stop (≤ 15 cm) where the true mask is clear beyond
  30 cm;
* missed stop: the true mask says ≤ 15 cm and the perception sees more than 30 cm;
* unknown frame: the segmenter calls the whole frame unknown (the robot stops and looks
  again).

Rows: the floor material under the robot, and whether another material begins within 1 m
ahead (seed 002's floor model is one floor: a change of material looks like an obstacle).

    .venv/bin/python bench/perception_path.py [--step 0.05] [--segmenter moments edges]
"""

from __future__ import annotations

import argparse
import math
from collections import Counter
from collections.abc import Iterable

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile
from floorbot.control.reactive import ReactiveParams
from floorbot.geometry import Pose2D
from floorbot.robot_profile import RobotProfile
from floorbot.sim.render.camera import RenderConditions, render_view
from floorbot.sim.world.model import DEFAULT_WORLD, FloorMaterial, World
from floorbot.sim.world.raster import rasterize_world
from floorbot.vision import FloorMask
from floorbot.vision.camera_perception import (
    SEGMENTERS,
    CameraPerception,
    obstacle_rules_for,
    segment,
)
from floorbot.vision.geometry import floor_geometry
from floorbot.vision.scan import virtual_scan
from render_speed import camera_pose, path_poses

SIZE = (320, 240)  # (width, height) [px], the simulator's camera
CLEAR_M = 0.30  # [m] "clear": the other decision is beyond this


def material_at(world: World, x: float, y: float) -> FloorMaterial:
    """The floor material at world (x, y): the last region drawn over it, else the base."""
    for region in reversed(world.floor.regions):
        yaw = math.radians(region.yaw_deg)
        dx, dy = x - region.centre[0], y - region.centre[1]
        u = math.cos(yaw) * dx + math.sin(yaw) * dy
        v = -math.sin(yaw) * dx + math.cos(yaw) * dy
        if abs(u) <= region.size[0] / 2 and abs(v) <= region.size[1] / 2:
            return region.material
    return world.floor.material


def change_ahead(world: World, x: float, y: float, heading: float) -> bool:
    """Another floor material begins within 1 m ahead of (x, y)."""
    here = material_at(world, x, y)
    return any(
        material_at(world, x + d * math.cos(heading), y + d * math.sin(heading)) != here
        for d in np.arange(0.1, 1.01, 0.1)
    )


LEARNING = "fused + learnt floor (true poses)"


class _Latest:
    """A frame source that hands out the frame the bench rendered last."""

    def __init__(self, frames: list[NDArray[np.uint8]]) -> None:
        self.frames = frames

    def grab(self) -> NDArray[np.uint8]:
        return self.frames[-1]

    def close(self) -> None:
        """Nothing to release."""


def table(rows: Iterable[tuple[str, Counter[str]]]) -> None:
    print(f"{'':34} | frames | phantom stops | missed stops | unknown frames")
    for label, c in rows:
        n = c["frames"]
        if n == 0:
            continue
        print(
            f"{label:34} | {n:6d} | {c['phantom']:5d} ({c['phantom'] / n:5.1%}) | "
            f"{c['missed']:4d} ({c['missed'] / n:5.1%}) | "
            f"{c['unknown']:4d} ({c['unknown'] / n:5.1%})"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--step", type=float, default=0.05, help="metres between poses")
    parser.add_argument("--segmenter", choices=SEGMENTERS, nargs="+", default=list(SEGMENTERS))
    args = parser.parse_args()
    cv2.setNumThreads(1)
    world = World.named(DEFAULT_WORLD)
    raster = rasterize_world(world, 0.01)
    poses = path_poses(raster, args.step)
    camera = CameraProfile().scaled(*SIZE)
    stop_m = ReactiveParams().stop_distance_m
    half_width = 0.5 * RobotProfile().footprint.width_m + ReactiveParams().corridor_margin_m
    counts: dict[tuple[str, str], Counter[str]] = {}
    rng = np.random.default_rng(0)
    # The fused segmenter as the session runs it, learning the floor from the footprints
    # it drives over: the poses it is given are the TRUE ones (a test double standing in
    # for the localization the lead is building).
    current: list[NDArray[np.uint8]] = []
    true_pose: list[Pose2D] = []
    pan_now: list[float] = []
    learning = CameraPerception(
        _Latest(current), camera, lambda: pan_now[-1], pose_source=lambda: true_pose[-1]
    )
    variants: list[str] = [*args.segmenter]
    if "fused" in args.segmenter:
        variants.append(LEARNING)
    for x, y, heading, pan in poses:
        rotation, position = camera_pose(camera, x, y, heading, pan)
        frame = render_view(raster, world, camera, rotation, position, RenderConditions(), rng)
        truth = FloorMask(frame.floor, np.zeros_like(frame.floor), "ok")
        true_m = virtual_scan(truth, camera, pan).nearest_m(0.0, half_width)
        groups = (
            "all frames",
            f"on {material_at(world, x, y)}",
            "another material within 1 m" if change_ahead(world, x, y, heading) else
            "one material within 1 m",
        )  # fmt: skip
        geometry = floor_geometry(camera, SIZE[0], SIZE[1], pan)
        current[:] = [frame.image_bgr]
        true_pose[:] = [Pose2D(x, y, heading)]
        pan_now[:] = [pan]
        for name in variants:
            if name == LEARNING:
                scan = learning.scan()
                assert learning.last_mask is not None
                mask = learning.last_mask
            else:
                mask = segment(name, frame.image_bgr, None, geometry)  # type: ignore[arg-type]
                rules = obstacle_rules_for(name)  # type: ignore[arg-type]
                scan = virtual_scan(mask, camera, pan, rules=rules)
            seen_m = scan.nearest_m(0.0, half_width)
            for group in groups:
                c = counts.setdefault((name, group), Counter())
                c["frames"] += 1
                if mask.status == "unknown":
                    c["unknown"] += 1
                elif seen_m <= stop_m and true_m > CLEAR_M:
                    c["phantom"] += 1
                elif true_m <= stop_m and seen_m > CLEAR_M:
                    c["missed"] += 1
    print(
        f"world {DEFAULT_WORLD}: {len(poses)} poses every {args.step * 100:.0f} cm, "
        f"{SIZE[0]}x{SIZE[1]}, stop at ≤ {stop_m * 100:.0f} cm in a corridor of "
        f"±{half_width * 100:.0f} cm; phantom/missed: the other decision beyond "
        f"{CLEAR_M * 100:.0f} cm"
    )
    for name in variants:
        print(f"\nsegmenter {name}")
        labels = sorted({g for (n, g) in counts if n == name}, key=lambda g: (g != "all frames", g))
        table((label, counts[(name, label)]) for label in labels)


if __name__ == "__main__":
    main()
