#!/usr/bin/env python3
"""Phantom and missed stops of the camera perception along a path through the apartment.

The evaluation (``perception_eval.py``) scores masks and ranges on small test rooms; this
bench asks what the reactive strategy would *do* with them in the default world. It renders
the apartment along ``render_speed.py``'s path (a pose every 5 cm through the living room,
hallway, kitchen and dining area, the servo sweeping ±45°) at 320×240 and, per frame,
compares the stop decision of seed 002's loop (the nearest obstacle in the robot's corridor
≤ 15 cm, ``ReactiveParams.stop_distance_m``) on the session's perception's scan
(:class:`CameraPerception`, every segmenter) with the same decision on the scan of the true
floor the robot can drive on (the renderer's floor mask without the floor seen under
raised furniture, ``ground_truth.drivable_floor``; perfect segmentation through the same
calibration and scan):

* phantom stop: the perception would stop (≤ 15 cm) where the true mask is clear beyond
  30 cm;
* missed stop: the true mask says ≤ 15 cm and the perception sees more than 30 cm;
* unknown frame: the segmenter calls the whole frame unknown (the robot stops and looks
  again).

Rows: the floor material under the robot, and whether another material begins within 1 m
ahead (seed 002's floor model is one floor: a change of material looks like an obstacle).

Variants: each segmenter frame by frame (the session without a pose source), and with a
believed pose (``CameraPerception(pose_source=...)``: the learnt floor and the parallax
check): "+ pose" the path's TRUE poses (a test double standing in for the localization),
"+ odometry" the true motion between frames measured 3 % long with σ 0.5° of heading
error per step, as dead reckoning would; ``--with-foot-cut`` adds both with the foot cut
(``CameraPerceptionParams.foot_cut``, off by default), side by side.

Then (``--no-approaches`` skips it) the same perceptions on straight approaches to the
apartment's obstacles (``APPROACHES``: raised furniture, walls, a white fridge and a light
counter on light tiles, 3 cm lamp and coat stand bases, chair legs), a pose every 2.5 cm
until the robot would touch: the stops that must not be missed (the path has few), split
at 10 cm (nearer, the obstacle's face fills the bottom of the view, where the floor
model is taken), and the range error of the nearest obstacle in the corridor.

    .venv/bin/python bench/perception_path.py [--step 0.05] [--segmenter moments edges]
        [--with-foot-cut]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from collections import Counter
from collections.abc import Iterable
from functools import partial

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile
from floorbot.control.reactive import ReactiveParams
from floorbot.geometry import Pose2D, compose, relative
from floorbot.robot_profile import RobotProfile
from floorbot.sim.render.camera import RenderConditions, render_view
from floorbot.sim.world.model import DEFAULT_WORLD, FloorMaterial, World
from floorbot.sim.world.raster import WorldRaster, rasterize_world
from floorbot.vision import FloorMask
from floorbot.vision.camera_perception import (
    SEGMENTERS,
    CameraPerception,
    CameraPerceptionParams,
    StepTiming,
)
from floorbot.vision.scan import virtual_scan
from ground_truth import drivable_floor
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


#: The variants that run the session's perception with a believed pose: the TRUE poses
#: of the path (a test double standing in for the localization the lead is building),
#: and the true poses disturbed as dead reckoning would be between frames.
WITH_POSE = " + pose"
WITH_ODOMETRY = " + odometry"
#: ``--with-foot-cut``: the same perceptions with a believed pose, the moments' floor
#: climbing a face of its colour cut at the face's foot (``foot_cut``, off by default).
FOOT_CUT = ", foot cut"


class _Latest:
    """A frame source that hands out the frame the bench rendered last."""

    def __init__(self, frames: list[NDArray[np.uint8]]) -> None:
        self.frames = frames

    def grab(self) -> NDArray[np.uint8]:
        return self.frames[-1]

    def close(self) -> None:
        """Nothing to release."""


class _Odometry:
    """The true path as dead reckoning would believe it: every step between poses is
    measured with a 3 % scale error and a heading error of σ 0.5° (the relative motion
    between frames is what the parallax check uses; the drift that builds up does not
    matter to it)."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.last: Pose2D | None = None
        self.belief = Pose2D(0.0, 0.0, 0.0)

    def step(self, true_pose: Pose2D) -> Pose2D:
        if self.last is not None:
            motion = relative(self.last, true_pose)
            noisy = Pose2D(
                motion.x_m * 1.03,
                motion.y_m * 1.03,
                motion.theta_rad + math.radians(0.5) * float(self.rng.normal()),
            )
            self.belief = compose(self.belief, noisy)
        else:
            self.belief = true_pose
        self.last = true_pose
        return self.belief


#: Straight approaches to the apartment's obstacles: (name, start x, y [m], heading [deg],
#: length [m]); a pose every 2.5 cm until the robot would touch it, the servo sweeping
#: ±30° (the stop decisions that must not be missed: the path above has few).
APPROACHES = (
    ("sofa (raised 8 cm), over the rug", 0.85, 3.65, 90.0, 1.0),
    ("armchair (raised 5 cm)", 3.5, 3.3, 90.0, 0.95),
    ("bed (raised 5 cm), side", 3.0, 1.1, 180.0, 0.85),
    ("living wall, over wood", 2.6, 4.4, -90.0, 1.25),
    ("kitchen counter on light tiles", 6.3, 2.2, -90.0, 1.5),
    ("fridge (white) on tiles", 4.83, 1.9, -90.0, 1.15),
    ("kitchen wall from the kitchen", 5.6, 1.1, 180.0, 1.05),
    ("shoe cabinet in the hallway", 3.45, 2.3, -90.0, 1.2),
    ("coat stand base (3 cm)", 4.1, 1.3, 90.0, 1.05),
    ("lamp base (3 cm) and pole", 0.3, 3.3, 90.0, 0.8),
    ("dining chair legs, over the opening", 5.65, 2.55, 90.0, 1.0),
    ("tv stand, from the hall opening", 3.3, 3.25, 180.0, 0.9),
)
APPROACH_STEP_M = 0.025
#: [m] a miss nearer than this: the obstacle fills the bottom of the view (its face is the
#: reference strip's "floor"); a robot that stopped at 15 cm never gets there.
NEAR_M = 0.10


def approach_poses(
    raster: WorldRaster, x: float, y: float, heading_deg: float, length_m: float
) -> list[tuple[float, float, float, float]]:
    """(x, y, heading, pan) every 2.5 cm along one approach while the robot's footprint
    stays on free floor (a conservative 0.13 m circle)."""
    heading = math.radians(heading_deg)
    out = []
    blocked = raster.blocking_mask(RobotProfile().height_m)
    for k in range(int(length_m / APPROACH_STEP_M) + 1):
        d = k * APPROACH_STEP_M
        px, py = x + d * math.cos(heading), y + d * math.sin(heading)
        around = [(px + 0.13 * math.cos(a), py + 0.13 * math.sin(a))
                  for a in np.linspace(0.0, 2.0 * math.pi, 16, endpoint=False)]  # fmt: skip
        rows, cols = raster.world_to_cell(*np.array([(px, py), *around]).T)
        if blocked[
            np.clip(rows, 0, raster.shape[0] - 1), np.clip(cols, 0, raster.shape[1] - 1)
        ].any():
            break
        out.append((px, py, heading, math.radians(30.0) * math.sin(d / 0.3)))
    return out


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
    parser.add_argument("--no-approaches", dest="approaches", action="store_false",
                        help="the path only, not the approaches to obstacles")  # fmt: skip
    parser.add_argument("--with-foot-cut", action="store_true",
                        help="also the variants with a believed pose with the foot cut "
                             "(CameraPerceptionParams.foot_cut), side by side")  # fmt: skip
    args = parser.parse_args()
    if not args.step > 0.0:
        parser.error(f"--step must be positive, got {args.step}")
    cv2.setNumThreads(1)
    world = World.named(DEFAULT_WORLD)
    raster = rasterize_world(world, 0.01)
    poses = path_poses(raster, args.step)
    camera = CameraProfile().scaled(*SIZE)
    robot = RobotProfile()
    stop_m = ReactiveParams().stop_distance_m
    half_width = 0.5 * robot.footprint.width_m + ReactiveParams().corridor_margin_m
    rng = np.random.default_rng(0)
    current: list[NDArray[np.uint8]] = []
    pan_now: list[float] = []
    beliefs: dict[str, Pose2D] = {}
    odometry = _Odometry(np.random.default_rng(1))
    perceptions: dict[str, CameraPerception] = {}
    for name in args.segmenter:
        params = CameraPerceptionParams(segmenter=name)
        # per frame, as the session runs without a pose source
        perceptions[name] = CameraPerception(_Latest(current), camera, lambda: pan_now[-1], params)
        if name == "edges":
            continue
        for suffix in (WITH_POSE, WITH_ODOMETRY):
            perceptions[name + suffix] = CameraPerception(
                _Latest(current), camera, lambda: pan_now[-1], params,
                pose_source=partial(beliefs.get, suffix),
            )  # fmt: skip
            if args.with_foot_cut:
                perceptions[name + suffix + FOOT_CUT] = CameraPerception(
                    _Latest(current), camera, lambda: pan_now[-1],
                    dataclasses.replace(params, foot_cut=True),
                    pose_source=partial(beliefs.get, suffix),
                )  # fmt: skip
    legs: list[tuple[str, list[tuple[float, float, float, float]]]] = [("path", poses)]
    if args.approaches:
        legs += [(name, approach_poses(raster, *spec)) for name, *spec in APPROACHES]
    counts: dict[tuple[str, str], Counter[str]] = {}
    errors: dict[tuple[str, str], list[float]] = {}
    approach_groups = {"all approaches", *(a[0] for a in APPROACHES)}
    timings: dict[str, list[StepTiming]] = {}
    for leg, leg_poses in legs:
        for x, y, heading, pan in leg_poses:
            pose = Pose2D(x, y, heading)
            rotation, position = camera_pose(camera, x, y, heading, pan)
            conditions = RenderConditions()
            frame = render_view(raster, world, camera, rotation, position, conditions, rng)
            drivable = drivable_floor(frame.floor, raster, camera, pose, pan, robot.height_m)
            truth = FloorMask(drivable, np.zeros_like(drivable), "ok")
            true_m = virtual_scan(truth, camera, pan).nearest_m(0.0, half_width)
            groups: tuple[str, ...]
            if leg == "path":
                ahead = change_ahead(world, x, y, heading)
                groups = (
                    "all frames",
                    f"on {material_at(world, x, y)}",
                    "another material within 1 m" if ahead else "one material within 1 m",
                )
            else:
                groups = ("all approaches", leg)  # fmt: skip
            current[:] = [frame.image_bgr]
            pan_now[:] = [pan]
            beliefs[WITH_POSE] = pose
            beliefs[WITH_ODOMETRY] = odometry.step(pose)
            for name, perception in perceptions.items():
                seen_m = perception.scan().nearest_m(0.0, half_width)
                assert perception.last_mask is not None and perception.last_timing is not None
                timings.setdefault(name, []).append(perception.last_timing)
                ok = perception.last_mask.status == "ok"
                for group in groups:
                    c = counts.setdefault((name, group), Counter())
                    c["frames"] += 1
                    c["true stops"] += true_m <= stop_m
                    if not ok:
                        c["unknown"] += 1
                    elif seen_m <= stop_m and true_m > CLEAR_M:
                        c["phantom"] += 1
                    elif true_m <= stop_m and seen_m > CLEAR_M:
                        c["missed"] += 1
                        c["missed near"] += true_m < NEAR_M
                    if ok and leg != "path" and true_m < 1.0:
                        errors.setdefault((name, group), []).append(seen_m - true_m)
    print(
        f"world {DEFAULT_WORLD}: {len(poses)} poses every {args.step * 100:.0f} cm, "
        f"{SIZE[0]}x{SIZE[1]}, stop at ≤ {stop_m * 100:.0f} cm in a corridor of "
        f"±{half_width * 100:.0f} cm; phantom/missed: the other decision beyond "
        f"{CLEAR_M * 100:.0f} cm; truth: the renderer's floor the robot can drive on "
        f"({counts[(args.segmenter[0], 'all frames')]['true stops']} path frames where it "
        "must stop)"
    )
    for name in perceptions:
        t = timings[name]
        stages = "  ".join(
            f"{label} {np.median(v):.1f}/{np.percentile(v, 90):.1f}"
            for label, v in (("segment", [x.segment_ms for x in t]),
                             ("temporal checks", [x.parallax_ms for x in t]),
                             ("scan", [x.scan_ms for x in t]))
        )  # fmt: skip
        print(f"\nsegmenter {name}   (ms median/p90, one core: {stages})")
        labels = sorted({g for (n, g) in counts if n == name} - approach_groups,
                        key=lambda g: (g != "all frames", g))  # fmt: skip
        table((label, counts[(name, label)]) for label in labels)
        if args.approaches:
            approach_table(
                (label, counts.get((name, label), Counter()), errors.get((name, label), []))
                for label in ["all approaches", *(a[0] for a in APPROACHES)]
            )


def approach_table(rows: Iterable[tuple[str, Counter[str], list[float]]]) -> None:
    """Missed and phantom stops on the approaches, and the nearest obstacle's range
    error."""
    print(f"{'approach':38} | frames | must stop | missed ≥ {NEAR_M * 100:.0f} cm | "
          f"missed < {NEAR_M * 100:.0f} cm | phantom | unknown | "
          "nearest seen − true (< 1 m) median / p10 [cm]")  # fmt: skip
    for label, c, errs in rows:
        if c["frames"] == 0:
            continue
        e = np.array(errs) * 100.0
        spread = f"{np.median(e):+6.1f} / {np.percentile(e, 10):+6.1f}" if e.size else "-"
        far = c["missed"] - c["missed near"]
        print(
            f"{label:38} | {c['frames']:6d} | {c['true stops']:9d} | {far:13d} | "
            f"{c['missed near']:13d} | {c['phantom']:7d} | {c['unknown']:7d} | {spread}"
        )


if __name__ == "__main__":
    main()
