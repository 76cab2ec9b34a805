"""Speed of the simulator's world: rasterization, ray casting, collision, coverage.

Run: .venv/bin/python bench/sim_world_speed.py
Targets: apartment raster at 0.01 m < 0.5 s; 360 rays < 2 ms; a collision check < 100 us;
a coverage update per 10 ms step < 50 us. Prints the best of several repeats.
"""

from __future__ import annotations

import functools
import math
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from floorbot.geometry import Pose2D
from floorbot.robot_profile import RobotProfile
from floorbot.sim.eval.coverage import CoverageTracker, cleanable_area
from floorbot.sim.physics.collision import CollisionChecker
from floorbot.sim.world.model import DEFAULT_WORLD, World
from floorbot.sim.world.raster import WorldRaster, rasterize_world
from floorbot.sim.world.raycast import cast_rays, scan_angles

MAPS = Path("/work/shared/data/maps")
LSE = MAPS / "willow_garage" / "roomba_stage_maps_lse_arena.yaml"
IPA_OFFICE = MAPS / "ipa" / "office_a_furnitures.png"


def best_of(repeats: int, action: Callable[[], object]) -> float:
    """Fastest of ``repeats`` runs [s]."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        action()
        times.append(time.perf_counter() - start)
    return min(times)


def per_call(calls: int, action: Callable[[int], object]) -> float:
    """Mean time per call over ``calls`` calls, best of 5 batches [s]."""

    def batch() -> None:
        for index in range(calls):
            action(index)

    return best_of(5, batch) / calls


def lse_world(folder: Path) -> World | None:
    if not LSE.is_file():
        return None
    world_path = folder / "lse.yaml"
    world_path.write_text(
        "format: floorbot-world/1\nname: lse arena\nstart: [1.0, 1.0, 0.0]\n"
        f"floor_plan:\n  ros_map: {LSE}\n"
        f"  image: {LSE.with_name('roomba_stage_maps_lse_arena.pgm')}\n",
        encoding="utf-8",
    )
    return World.from_file(world_path)


def ipa_world(folder: Path) -> World | None:
    if not IPA_OFFICE.is_file():
        return None
    world_path = folder / "ipa.yaml"
    world_path.write_text(
        "format: floorbot-world/1\nname: ipa office a\nstart: [10.0, 10.0, 0.0]\n"
        f"floor_plan:\n  image: {IPA_OFFICE}\n  resolution_m: 0.05\n",
        encoding="utf-8",
    )
    return World.from_file(world_path)


def report_raster(label: str, world: World) -> WorldRaster:
    seconds = best_of(5, lambda: rasterize_world(world, resolution_m=0.01))
    raster = rasterize_world(world, resolution_m=0.01)
    rows, cols = raster.shape
    print(f"rasterize {label:<22} 0.01 m: {seconds * 1e3:7.2f} ms  ({cols} x {rows} cells)")
    return raster


def main() -> None:
    profile = RobotProfile()
    world = World.named(DEFAULT_WORLD)
    raster = report_raster(f"{DEFAULT_WORLD} (default)", world)
    with tempfile.TemporaryDirectory() as folder:
        lse = lse_world(Path(folder))
        if lse is None:
            print(f"rasterize lse arena: skipped ({LSE} not found)")
        else:
            report_raster("lse arena", lse)
        ipa = ipa_world(Path(folder))
        if ipa is None:
            print(f"rasterize ipa office: skipped ({IPA_OFFICE} not found)")
        else:
            report_raster("ipa office_a (60x34 m)", ipa)

    angles = scan_angles(360)
    origin = (world.start.x_m, world.start.y_m)
    for max_range in (4.0, 8.0):
        seconds = best_of(50, functools.partial(cast_rays, raster, origin, angles, max_range))
        print(
            f"raycast 360 rays, max {max_range:.0f} m:       {seconds * 1e3:7.3f} ms"
            f"  ({360 / seconds:,.0f} rays/s)"
        )
    seconds = best_of(50, lambda: cast_rays(raster, origin, angles, 8.0, height_m=0.1))
    print(f"raycast 360 rays at 0.1 m height:  {seconds * 1e3:7.3f} ms")

    checker = CollisionChecker.for_robot(raster, profile)
    start = world.start
    check = per_call(2000, lambda i: checker.collides(Pose2D(start.x_m, start.y_m, 0.001 * i)))
    print(f"collision check (free pose):       {check * 1e6:7.1f} us")
    step_m = 0.003  # 0.3 m/s for 10 ms
    motion = per_call(
        2000,
        lambda i: checker.resolve_motion(
            Pose2D(start.x_m, start.y_m, 0.0), Pose2D(start.x_m + step_m, start.y_m, 0.0)
        ),
    )
    print(f"resolve_motion, one 10 ms step:    {motion * 1e6:7.1f} us")

    area_seconds = best_of(5, lambda: cleanable_area(raster, profile, world.start))
    print(f"cleanable area (0.02 m):           {area_seconds * 1e3:7.2f} ms")
    area = cleanable_area(raster, profile, world.start)
    tracker = CoverageTracker(area, profile.cleaning_width_m)
    tracker.update(world.start)

    def advance(i: int) -> None:
        # a 0.3 m/s drive with a slow turn, one 10 ms step per call
        theta = 0.002 * i
        tracker.update(
            Pose2D(
                start.x_m + 0.5 * math.sin(theta), start.y_m + 0.5 * (1 - math.cos(theta)), theta
            )
        )

    update = per_call(5000, advance)
    print(f"coverage update per 10 ms step:    {update * 1e6:7.1f} us")
    print(f"(numpy {np.__version__})")


if __name__ == "__main__":
    main()
