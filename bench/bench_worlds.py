"""Worlds for the benchmarks: the shipped default, and real floor plans read from
/work/shared/data/maps (never copied into the project), with a start pose chosen in the
middle of the largest free space."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
from scipy import ndimage

from floorbot.geometry import Pose2D
from floorbot.robot_profile import RobotProfile
from floorbot.sim.world.file import read_world
from floorbot.sim.world.model import World
from floorbot.sim.world.raster import rasterize_world

MAPS = Path(__file__).resolve().parents[2] / "shared" / "data" / "maps"
LSE_ARENA_YAML = MAPS / "willow_garage" / "roomba_stage_maps_lse_arena.yaml"
LSE_ARENA_PGM = MAPS / "willow_garage" / "roomba_stage_maps_lse_arena.pgm"


def lse_arena(folder: Path) -> World:
    """The LSE arena (ROS map_server map, 4 m x 3 m at 0.05 m/px)."""
    if not LSE_ARENA_YAML.exists():
        raise SystemExit(f"the LSE arena map is not at {LSE_ARENA_YAML}")
    world_file = folder / "lse_arena.yaml"
    world_file.write_text(
        "format: floorbot-world/1\nname: lse_arena\nstart: [0, 0, 0]\n"
        f"floor_plan:\n  ros_map: {LSE_ARENA_YAML}\n  image: {LSE_ARENA_PGM}\n"
    )
    return with_open_start(read_world(world_file))


def with_open_start(world: World, profile: RobotProfile | None = None) -> World:
    """``world`` with its start moved to the free cell farthest from any obstacle."""
    profile = profile or RobotProfile()
    raster = rasterize_world(world, 0.01)
    free = ~raster.blocking_mask(profile.height_m)
    distance = ndimage.distance_transform_edt(free)
    row, col = np.unravel_index(int(np.argmax(distance)), distance.shape)
    x, y = raster.cell_centre(row, col)
    return dataclasses.replace(world, start=Pose2D(float(x), float(y), math.pi / 4))


IPA_PLANS = ("office_a_furnitures", "lab_a_scan_furnitures", "lab_ipa_furnitures")
"""The IPA floor plans (0.05 m per pixel) the benches use as worlds; Freiburg52 and the
Willow Garage office are larger than a 30-minute session explores."""


def ipa_world(name: str, folder: Path) -> World:
    """An IPA floor plan as a world (a plain image at 0.05 m/px, the start in its most open
    spot)."""
    image = MAPS / "ipa" / f"{name}.png"
    if not image.exists():
        raise SystemExit(f"the IPA plan {name} is not at {image}")
    world_file = folder / f"{name}.yaml"
    world_file.write_text(
        f"format: floorbot-world/1\nname: {name}\nstart: [0, 0, 0]\n"
        f"floor_plan:\n  image: {image}\n  resolution_m: 0.05\n"
    )
    return with_open_start(read_world(world_file))


def real_worlds() -> list[World]:
    """The real floor plans as worlds: the LSE arena and the IPA plans of IPA_PLANS. The
    world files are written to a temporary folder (the plans are read where they are)."""
    import tempfile

    folder = Path(tempfile.mkdtemp(prefix="floorbot-worlds-"))
    return [lse_arena(folder)] + [ipa_world(name, folder) for name in IPA_PLANS]
