"""coverage.png is written at the requested size, with or without a path."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from floorbot.geometry import Pose2D
from floorbot.robot_profile import RobotProfile
from floorbot.sim.eval.coverage import CoverageTracker, cleanable_area
from floorbot.sim.eval.plot import plot_coverage
from floorbot.sim.world.model import World
from floorbot.sim.world.raster import rasterize_world


@pytest.mark.parametrize(("size", "with_path"), [((1000, 800), True), ((640, 480), False)])
def test_png_is_written_at_its_size(tmp_path: Path, size: tuple[int, int], with_path: bool) -> None:
    profile = RobotProfile()
    world = World.named("table_legs")
    raster = rasterize_world(world)
    area = cleanable_area(raster, profile, world.start)
    tracker = CoverageTracker(area, profile.cleaning_width_m)
    poses = [Pose2D(2.0 + 0.01 * i, 2.2, 0.0) for i in range(50)] if with_path else []
    for pose in poses:
        tracker.update(pose)
    out = plot_coverage(
        raster,
        area,
        tracker.covered,
        np.array(poses).reshape(-1, 3),
        [(2.49, 2.2)] if with_path else [],
        tmp_path / "coverage.png",
        robot_height_m=profile.height_m,
        title="table_legs",
        size_px=size,
    )
    assert out == tmp_path / "coverage.png"
    image = cv2.imread(str(out))
    assert image is not None
    assert image.shape[:2] == (size[1], size[0])


def test_mismatched_mask_is_refused(tmp_path: Path) -> None:
    world = World.named("empty_room")
    raster = rasterize_world(world)
    area = cleanable_area(raster, RobotProfile(), world.start)
    with pytest.raises(ValueError, match="does not match"):
        plot_coverage(
            raster,
            area,
            np.zeros((2, 2), dtype=np.bool_),
            [],
            [],
            tmp_path / "c.png",
            robot_height_m=0.12,
        )
