#!/usr/bin/env python3
"""Camera perception, evaluated on rendered frames with ground truth.

A fixed set of frames: every floor material (plain, texture, tiles, wood, rug) with three
obstacle layouts (a wall ahead, a box, chair legs) seen from several robot poses and pan
angles, under several lighting conditions (the room light, dusk, a ceiling lamp, bright
exposure, no contact shadows), rendered by the simulator's synthetic camera at 320×240.

Printed, per condition and for both segmenters (seed 002's moments, seed 000's edges):
  - floor mask IoU, precision and recall against the renderer's true floor mask, and
    the share of pixels called unknown;
  - the virtual scan's range error [cm] against ray casting in the world, per distance
    band of the true range (0-0.5 m, 0.5-1 m, 1-2 m): median and 90th percentile of
    |error| and the median signed error (the bias: − = nearer than the obstacle), over
    the rays whose true range is within the band (known rays only), and the share of
    such rays the scan reports as unknown. The scan is the session's: the feet refined on
    the frame (vision/feet.py).
Then two range tables (rays within 1 m, per band: median |error|, signed median):
  - the walls of the shipped ``empty_room`` seen from 0.25-1.2 m at several headings and
    pans (issue 11's range goal: median |error| ≤ 1.5 cm within 1 m, no bias);
  - raised furniture: a sofa on 8 cm feet, a bed and an armchair on 5 cm ones, whose
    lower edge a camera at 14 cm sees through the gap, 2-3× farther than the furniture
    stands; next to the segmenters, the scan of the renderer's own floor mask (which
    calls the floor under them floor) shows what a scan that trusts that gap reports.
The perception uses the same camera profile as the renderer (a perfect calibration), so
what is measured is segmentation plus the scan's pixel quantisation.

``--holdout`` evaluates a second, held-out scene set instead, for checking that a change
tuned on the first set generalises: other floor and wall colours, another room size,
other obstacles (a red-brown box, a grey bin, brown chair legs, a low dark box) at other
places, other poses and pan angles, other variants of the five lighting conditions, and
another noise seed. Nothing in the segmenters was tuned on it.

    .venv/bin/python bench/perception_eval.py [--size 320 240] [--holdout | --ranges-only]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from collections import defaultdict
from collections.abc import Iterator

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile
from floorbot.geometry import Pose2D
from floorbot.sim.render.camera import RenderConditions, render_view
from floorbot.sim.world.model import Box, Cylinder, Floor, FloorMaterial, Wall, World
from floorbot.sim.world.raster import WorldRaster, rasterize_world
from floorbot.sim.world.raycast import cast_rays
from floorbot.vision.camera_perception import SEGMENTERS, obstacle_rules_for, segment
from floorbot.vision.frame import FloorMask
from floorbot.vision.geometry import floor_geometry
from floorbot.vision.scan import virtual_scan

MATERIALS: dict[FloorMaterial, tuple[int, int, int]] = {  # a typical colour of each (RGB)
    "plain": (196, 190, 180),
    "texture": (170, 160, 140),
    "tiles": (205, 200, 190),
    "wood": (150, 110, 70),
    "rug": (120, 60, 60),
}
CONDITIONS = {
    "room light": RenderConditions(),
    "dusk": RenderConditions(light_level=0.35, noise_std=4.0),
    "ceiling lamp": RenderConditions(lamp_xyz_m=(2.0, 2.0, 2.4)),
    "bright exposure": RenderConditions(exposure=1.5),
    "no shadows": RenderConditions(shadows=False),
}
BANDS_M = ((0.0, 0.5), (0.5, 1.0), (1.0, 2.0))
ROBOT_HEIGHT_M = 0.12
LAYOUTS = ("wall", "box", "chair legs")

# The held-out set (--holdout): same five materials and five kinds of light, everything
# else different.
HOLDOUT_MATERIALS: dict[FloorMaterial, tuple[int, int, int]] = {
    "plain": (172, 176, 186),
    "texture": (140, 150, 122),
    "tiles": (186, 172, 150),
    "wood": (112, 76, 48),
    "rug": (72, 82, 128),
}
HOLDOUT_CONDITIONS = {
    "room light": RenderConditions(light_azimuth_deg=140.0, light_elevation_deg=40.0),
    "dusk": RenderConditions(light_level=0.3, noise_std=4.5),
    "ceiling lamp": RenderConditions(lamp_xyz_m=(3.0, 1.2, 2.5), lamp_falloff_m=2.5),
    "bright exposure": RenderConditions(exposure=1.35),
    "no shadows": RenderConditions(shadows=False, vignetting=0.3, shot_noise=0.05),
}
HOLDOUT_LAYOUTS = ("wall", "box and bin", "chair legs and step")
HOLDOUT_SEED = 7

# What real homes add (issue 11), evaluated after the conditions above in every run: each
# scene is (floor material, floor colour RGB, wall colour RGB, light and surfaces, clutter),
# seen through the same layouts and poses.
WHITE_WALL = (238, 238, 234)
Scene = tuple[FloorMaterial, tuple[int, int, int], tuple[int, int, int], RenderConditions, bool]
REAL_HOME: dict[str, Scene] = {
    "glossy tiles+windows": (
        "tiles",
        (205, 200, 190),
        (225, 222, 215),
        RenderConditions(gloss=0.3, windows=True),
        False,
    ),
    "white wall/light floor": (
        "plain",
        (222, 218, 210),
        WHITE_WALL,
        RenderConditions(skirting_m=0.07),
        False,
    ),
    "glossy wood grain": (
        "wood",
        (150, 110, 70),
        WHITE_WALL,
        RenderConditions(gloss=0.2, windows=True, skirting_m=0.07),
        False,
    ),
    "patterned carpet": ("rug", (120, 60, 60), (225, 222, 215), RenderConditions(), False),
    "cables and socks": (
        "texture",
        (170, 160, 140),
        (225, 222, 215),
        RenderConditions(skirting_m=0.07),
        True,
    ),
}


def clutter() -> tuple[Box, ...]:
    """Socks and cables where the layouts' poses look (a white and a dark sock, two cables
    8 mm thick)."""
    return (
        Box("white sock", (2.6, 1.7), (0.22, 0.09), 30.0, 0.0, 0.03, (236, 236, 232)),
        Box("dark sock", (4.2, 2.3), (0.22, 0.09), -40.0, 0.0, 0.03, (45, 40, 60)),
        Box("sock", (1.75, 2.05), (0.2, 0.08), 80.0, 0.0, 0.03, (200, 60, 60)),
        Box("cable", (3.0, 2.6), (1.6, 0.008), -10.0, 0.0, 0.008, (25, 25, 25)),
        Box("cable 2", (3.9, 1.6), (1.2, 0.008), 25.0, 0.0, 0.008, (235, 235, 235)),
    )


def room(
    material: FloorMaterial,
    layout: str,
    floor_colour: tuple[int, int, int] | None = None,
    wall_colour: tuple[int, int, int] = (225, 222, 215),
    extra: tuple[Box, ...] = (),
) -> World:
    """A 5 m × 4 m room (inner faces at 0 and 5 / 4) with one obstacle layout."""
    wall = Wall(
        "room",
        ((-0.05, -0.05), (5.05, -0.05), (5.05, 4.05), (-0.05, 4.05)),
        closed=True,
        thickness_m=0.1,
        colour=wall_colour,
    )
    furniture: tuple[Box | Cylinder, ...] = ()
    if layout == "box":
        furniture = (Box("box", (2.3, 2.2), (0.4, 0.3), 20.0, 0.0, 0.45, (60, 90, 150)),)
    elif layout == "chair legs":
        furniture = tuple(
            Cylinder(f"leg{i}", (2.0 + dx, 2.0 + dy), 0.015, 0.0, 0.45, (40, 35, 30))
            for i, (dx, dy) in enumerate(((0, 0), (0.4, 0), (0, 0.4), (0.4, 0.4)))
        )
    return World(
        name=f"{material}/{layout}",
        start=Pose2D(0.8, 2.0, 0.0),
        floor=Floor(material=material, colour=floor_colour or MATERIALS[material]),
        walls=(wall,),
        furniture=furniture + extra,
    )


def poses(layout: str) -> Iterator[tuple[Pose2D, float]]:
    """Robot poses and pan angles [rad] that look at the layout's obstacles."""
    if layout == "wall":
        for x in (3.2, 3.8, 4.4):
            yield Pose2D(x, 2.0, 0.0), 0.0
        yield Pose2D(4.2, 1.0, math.radians(30)), math.radians(-30)
    else:
        for x, y, heading_deg in ((1.0, 2.0, 0.0), (1.5, 1.6, 15.0), (1.8, 2.6, -25.0)):
            yield Pose2D(x, y, math.radians(heading_deg)), 0.0
        yield Pose2D(1.2, 2.2, math.radians(-55)), math.radians(55)


def holdout_room(material: FloorMaterial, layout: str) -> World:
    """A 4.4 m × 3.6 m room of the held-out set with one of its obstacle layouts."""
    wall = Wall(
        "room",
        ((-0.05, -0.05), (4.45, -0.05), (4.45, 3.65), (-0.05, 3.65)),
        closed=True,
        thickness_m=0.1,
        colour=(200, 206, 196),
    )
    furniture: tuple[Box | Cylinder, ...] = ()
    if layout == "box and bin":
        furniture = (
            Box("box", (2.6, 1.6), (0.5, 0.35), -15.0, 0.0, 0.40, (150, 62, 50)),
            Cylinder("bin", (2.2, 2.5), 0.15, 0.0, 0.40, (128, 130, 136)),
        )
    elif layout == "chair legs and step":
        legs = tuple(
            Cylinder(f"leg{i}", (2.3 + dx, 1.4 + dy), 0.02, 0.0, 0.45, (92, 70, 50))
            for i, (dx, dy) in enumerate(((0, 0), (0.45, 0), (0, 0.45), (0.45, 0.45)))
        )
        furniture = (*legs, Box("step", (2.0, 2.6), (0.6, 0.3), 5.0, 0.0, 0.10, (58, 52, 50)))
    return World(
        name=f"holdout {material}/{layout}",
        start=Pose2D(0.8, 1.8, 0.0),
        floor=Floor(material=material, colour=HOLDOUT_MATERIALS[material]),
        walls=(wall,),
        furniture=furniture,
    )


def holdout_poses(layout: str) -> Iterator[tuple[Pose2D, float]]:
    """Robot poses and pan angles [rad] of the held-out set."""
    if layout == "wall":
        yield Pose2D(3.0, 1.7, math.radians(10)), 0.0
        yield Pose2D(3.95, 2.4, math.radians(-20)), math.radians(15)
        yield Pose2D(3.5, 0.9, math.radians(-35)), 0.0
        yield Pose2D(3.0, 3.1, math.radians(60)), math.radians(-20)
    else:
        yield Pose2D(1.2, 1.6, math.radians(5)), 0.0
        yield Pose2D(1.95, 1.55, math.radians(-5)), math.radians(-15)
        yield Pose2D(1.0, 1.0, math.radians(30)), math.radians(10)
        yield Pose2D(3.6, 2.0, math.radians(180)), math.radians(-30)


def camera_pose(
    camera: CameraProfile, pose: Pose2D, pan_rad: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    rotation, centre = camera.pose_in_robot(pan_rad)
    c, s = math.cos(pose.theta_rad), math.sin(pose.theta_rad)
    yaw = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return yaw @ rotation, yaw @ centre + np.array([pose.x_m, pose.y_m, 0.0])


@dataclasses.dataclass
class Scores:
    """Accumulated counts of one (condition, segmenter)."""

    tp: int = 0
    frames: int = 0
    unknown_frames: int = 0
    fp: int = 0
    fn: int = 0
    unknown: int = 0
    pixels: int = 0
    errors: dict[int, list[float]] = dataclasses.field(default_factory=lambda: defaultdict(list))
    signed: dict[int, list[float]] = dataclasses.field(default_factory=lambda: defaultdict(list))
    unknown_rays: dict[int, int] = dataclasses.field(default_factory=lambda: defaultdict(int))
    rays: dict[int, int] = dataclasses.field(default_factory=lambda: defaultdict(int))

    def add_mask(self, mask: FloorMask, truth: NDArray[np.bool_]) -> None:
        floor = mask.floor
        self.tp += int(np.count_nonzero(floor & truth))
        self.fp += int(np.count_nonzero(floor & ~truth))
        self.fn += int(np.count_nonzero(~floor & truth))
        self.unknown += int(np.count_nonzero(mask.unknown))
        self.pixels += floor.size
        self.frames += 1
        self.unknown_frames += mask.status != "ok"

    def add_ranges(
        self, scan_m: NDArray[np.float64], known: NDArray[np.bool_], truth_m: NDArray[np.float64]
    ) -> None:
        for band, (lo, hi) in enumerate(BANDS_M):
            inside = (truth_m >= lo) & (truth_m < hi)
            self.rays[band] += int(np.count_nonzero(inside))
            self.unknown_rays[band] += int(np.count_nonzero(inside & ~known))
            self.errors[band].extend(np.abs(scan_m - truth_m)[inside & known].tolist())
            self.signed[band].extend((scan_m - truth_m)[inside & known].tolist())

    def row(self) -> str:
        precision = self.tp / max(self.tp + self.fp, 1)
        recall = self.tp / max(self.tp + self.fn, 1)
        iou = self.tp / max(self.tp + self.fp + self.fn, 1)
        cells = [
            f"{iou:5.3f}",
            f"{precision:5.3f}",
            f"{recall:5.3f}",
            f"{100 * self.unknown / max(self.pixels, 1):5.1f}%",
            f"{self.unknown_frames:3d}/{self.frames:<3d}",
        ]
        for band in range(len(BANDS_M)):
            errors = self.errors[band]
            if errors:
                med, p90 = np.percentile(np.array(errors) * 100, [50, 90])
                bias = float(np.median(self.signed[band])) * 100
                cells.append(f"{med:5.1f}/{p90:5.1f} {bias:+5.1f}")
            else:
                cells.append("    -/-          ")
            cells.append(f"{100 * self.unknown_rays[band] / max(self.rays[band], 1):4.0f}%")
        return " | ".join(cells)


def true_ranges(
    raster: WorldRaster,
    pose: Pose2D,
    camera: CameraProfile,
    pan_rad: float,
    bearings: NDArray[np.float64],
    max_range_m: float,
) -> NDArray[np.float64]:
    """Ray casting from the camera centre along the scan's bearings (robot frame)."""
    _, centre = camera_pose(camera, pose, pan_rad)
    hits = cast_rays(
        raster,
        (centre[0], centre[1]),
        pose.theta_rad + bearings,
        max_range_m,
        stops=raster.blocking_ids(ROBOT_HEIGHT_M),
    )
    return np.asarray(hits.range_m, dtype=np.float64)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--size", type=int, nargs=2, default=(320, 240), metavar=("W", "H"))
    parser.add_argument(
        "--holdout", action="store_true", help="evaluate the held-out scene set instead"
    )
    parser.add_argument(
        "--ranges-only",
        action="store_true",
        help="only the two range tables (empty room walls, raised furniture)",
    )
    args = parser.parse_args()
    cv2.setNumThreads(1)
    camera = CameraProfile().scaled(*args.size)
    if args.ranges_only:
        range_tables(camera, np.random.default_rng(11))
        return
    if args.holdout:
        materials, conditions, layouts = HOLDOUT_MATERIALS, HOLDOUT_CONDITIONS, HOLDOUT_LAYOUTS
        make_room, make_poses = holdout_room, holdout_poses
        rng = np.random.default_rng(HOLDOUT_SEED)
    else:
        materials, conditions, layouts = MATERIALS, CONDITIONS, LAYOUTS
        make_room, make_poses = room, poses
        rng = np.random.default_rng(2024)
    scores: dict[tuple[str, str], Scores] = defaultdict(Scores)
    by_material: dict[tuple[str, str], Scores] = defaultdict(Scores)
    jobs: list[tuple[str, str, World, dict[str, RenderConditions]]] = []
    for material in materials:
        for layout in layouts:
            jobs.append(("", material, make_room(material, layout), conditions))
    if not args.holdout:
        for scene, (kind, floor, wall, light, cluttered) in REAL_HOME.items():
            for layout in layouts:
                world = room(kind, layout, floor, wall, clutter() if cluttered else ())
                jobs.append((scene, kind, world, {scene: light}))
    frames = 0
    n_poses = 0
    for scene, material_name, world, lights in jobs:
        raster = rasterize_world(world, 0.01)
        layout_poses = list(make_poses(world.name.split("/", 1)[1]))
        n_poses = len(layout_poses)
        for pose, pan in layout_poses:
            rotation, position = camera_pose(camera, pose, pan)
            geometry = floor_geometry(camera, camera.intrinsics.width_px,
                                      camera.intrinsics.height_px, pan)  # fmt: skip
            for condition, render_conditions in lights.items():
                frame = render_view(
                    raster, world, camera, rotation, position, render_conditions, rng
                )
                frames += 1
                for name in SEGMENTERS:
                    mask = segment(name, frame.image_bgr, None, geometry)
                    rules = obstacle_rules_for(name)
                    scan = virtual_scan(mask, camera, pan, rules=rules, frame_bgr=frame.image_bgr)
                    truth = true_ranges(
                        raster, pose, camera, pan, scan.bearings_rad, scan.max_range_m
                    )
                    tables = [(scores, (condition, name))]
                    if not scene:
                        tables.append((by_material, (material_name, name)))
                    for table, index in tables:
                        table[index].add_mask(mask, frame.floor)
                        table[index].add_ranges(scan.ranges_m, scan.known, truth)
    bands = " | ".join(f"{lo:.1f}-{hi:.1f} m |err| cm med/p90 bias | unk" for lo, hi in BANDS_M)
    header = f"{'':22} {'segmenter':9} | IoU   | prec  | recall| unknown | unk.frames | {bands}"
    print(
        f"{frames} rendered frames at {args.size[0]}×{args.size[1]}"
        f"{' (held-out set)' if args.holdout else ''}, "
        f"{len(materials)} floor materials × {len(layouts)} layouts × {n_poses} poses × "
        f"{len(conditions)} lights"
        + (
            ""
            if args.holdout
            else f", then {len(REAL_HOME)} real-home scenes × {len(layouts)} layouts"
        )
    )
    sections: tuple[tuple[str, dict[tuple[str, str], Scores], list[str]], ...] = (
        (
            "by lighting and real-home scene",
            scores,
            list(conditions) + ([] if args.holdout else list(REAL_HOME)),
        ),
        ("by floor material", by_material, list(materials)),
    )
    for title, table, keys in sections:
        print(f"\n{title}\n{header}")
        for key in keys:
            for name in SEGMENTERS:
                print(f"{key:22} {name:9} | {table[(key, name)].row()}")
    if not args.holdout:
        range_tables(camera, np.random.default_rng(11))


RANGE_BANDS_M = ((0.0, 0.5), (0.5, 1.0))
TRUE_MASK = "renderer's floor mask"


def raised_room() -> World:
    """A 5 m × 4 m room on a wood floor with a sofa on 8 cm feet, a bed and an armchair on
    5 cm ones (the apartment's), far enough apart to be approached one by one."""
    wall = Wall("room", ((-0.05, -0.05), (5.05, -0.05), (5.05, 4.05), (-0.05, 4.05)),
                closed=True, thickness_m=0.1, colour=(225, 222, 215))  # fmt: skip
    furniture = (
        Box("sofa", (1.2, 3.45), (2.0, 0.85), 0.0, 0.08, 0.75, (70, 90, 120)),
        Box("bed", (4.0, 1.2), (1.5, 2.0), 0.0, 0.05, 0.5, (200, 190, 220)),
        Box("armchair", (1.0, 0.6), (0.8, 0.8), 0.0, 0.05, 0.8, (90, 110, 80)),
    )
    return World("raised furniture", Pose2D(2.5, 2.0, 0.0),
                 Floor(material="wood", colour=(176, 132, 88)), (wall,), (), furniture)  # fmt: skip


def raised_poses() -> Iterator[tuple[Pose2D, float]]:
    """Facing the sofa's front (y = 3.025), the bed's side (x = 3.25) and the armchair's
    front (y = 1.0) from 0.2-0.8 m, servo centred and turned."""
    for d in (0.2, 0.3, 0.4, 0.55, 0.7, 0.85):
        for pan_deg in (0.0, 20.0, -20.0):
            pan = math.radians(pan_deg)
            yield Pose2D(1.2, 3.025 - d - 0.12, math.pi / 2), pan
            yield Pose2D(3.25 - d - 0.12, 1.2, 0.0), pan
            yield Pose2D(1.0, 1.0 + d + 0.12, -math.pi / 2), pan


def wall_poses() -> Iterator[tuple[Pose2D, float]]:
    """The empty room's east wall (x = 4) from 0.25-1.2 m, at headings and pans."""
    for d in np.arange(0.25, 1.21, 0.05):
        for yaw_deg, pan_deg in ((0, 0), (20, 0), (-20, 15), (0, -30), (0, 30)):
            pose = Pose2D(4.0 - float(d) - 0.12, 1.5 + 0.3 * math.sin(float(d) * 7.0),
                          math.radians(yaw_deg))  # fmt: skip
            yield pose, math.radians(pan_deg)


def range_tables(camera: CameraProfile, rng: np.random.Generator) -> None:
    """The two range tables (module docstring)."""
    scenes = (
        ("walls of the empty room", World.named("empty_room"), list(wall_poses())),
        ("raised furniture", raised_room(), list(raised_poses())),
    )
    names = [*SEGMENTERS, TRUE_MASK]
    for title, world, scene_poses in scenes:
        raster = rasterize_world(world, 0.01)
        signed: dict[tuple[str, int], list[float]] = defaultdict(list)
        for pose, pan in scene_poses:
            rotation, position = camera_pose(camera, pose, pan)
            frame = render_view(raster, world, camera, rotation, position, RenderConditions(), rng)
            geometry = floor_geometry(camera, camera.intrinsics.width_px,
                                      camera.intrinsics.height_px, pan)  # fmt: skip
            for name in names:
                if name == TRUE_MASK:
                    mask = FloorMask(frame.floor, np.zeros_like(frame.floor), "ok")
                    scan = virtual_scan(mask, camera, pan)
                else:
                    mask = segment(name, frame.image_bgr, None, geometry)  # type: ignore[arg-type]
                    scan = virtual_scan(mask, camera, pan, rules=obstacle_rules_for(name),  # type: ignore[arg-type]
                                        frame_bgr=frame.image_bgr)  # fmt: skip
                truth = true_ranges(raster, pose, camera, pan, scan.bearings_rad, scan.max_range_m)
                hit = scan.known & (scan.ranges_m < scan.max_range_m)
                for band, (lo, hi) in enumerate(RANGE_BANDS_M):
                    inside = hit & (truth >= lo) & (truth < hi)
                    signed[(name, band)].extend((scan.ranges_m - truth)[inside].tolist())
        print(f"\n{title}: {len(scene_poses)} frames, obstacle rays within 1 m (known hits)")
        header = " | ".join(f"{lo:.1f}-{hi:.1f} m: rays, median |err|, bias [cm]"
                            for lo, hi in RANGE_BANDS_M)  # fmt: skip
        print(f"{'':22} | {header}")
        for name in names:
            cells = []
            for band in range(len(RANGE_BANDS_M)):
                e = np.array(signed[(name, band)]) * 100.0
                cells.append(f"{e.size:5d}, {np.median(np.abs(e)):5.1f}, {np.median(e):+5.1f}"
                             if e.size else f"{0:5d},     -,     -")  # fmt: skip
            print(f"{name:22} | " + " | ".join(f"{c:34}" for c in cells))


if __name__ == "__main__":
    main()
