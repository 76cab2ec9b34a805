"""VirtualScan: what "the nearest obstacle ahead" means, on hand-made scans."""

from __future__ import annotations

import math

import numpy as np
import pytest

from floorbot.perception import VirtualScan


def scan(bearings_deg: list[float], ranges_m: list[float], known: list[bool] | None = None,
         max_range_m: float = 2.5) -> VirtualScan:  # fmt: skip
    n = len(bearings_deg)
    return VirtualScan(
        origin_xy_m=(0.1, 0.0),
        bearings_rad=np.radians(np.array(bearings_deg, dtype=np.float64)),
        ranges_m=np.array(ranges_m, dtype=np.float64),
        known=np.array(known if known is not None else [True] * n, dtype=np.bool_),
        max_range_m=max_range_m,
    )


def test_clear_corridor_reports_the_maximum_range() -> None:
    assert scan([-10, 0, 10], [2.5, 2.5, 2.5]).nearest_m(0.0, 0.1) == 2.5


def test_obstacle_straight_ahead() -> None:
    assert scan([-10, 0, 10], [2.5, 0.8, 2.5]).nearest_m(0.0, 0.1) == pytest.approx(0.8)


def test_obstacle_beside_the_corridor_is_not_ahead() -> None:
    # 30° at 0.5 m is 0.25 m to the side: outside a 0.11 m half-width corridor
    s = scan([0, 30], [2.5, 0.5])
    assert s.nearest_m(0.0, 0.11) == 2.5
    assert s.nearest_m(0.0, 0.3) == pytest.approx(0.5 * math.cos(math.radians(30)))


def test_direction_turns_the_corridor() -> None:
    s = scan([-65, 0], [0.4, 2.5])
    assert s.nearest_m(math.radians(-65), 0.1) == pytest.approx(0.4)
    assert s.nearest_m(0.0, 0.1) == 2.5


def test_unknown_counts_as_an_obstacle_where_knowledge_ends() -> None:
    s = scan([0, 5], [0.3, 2.5], known=[False, True])
    assert s.nearest_m(0.0, 0.1) == pytest.approx(0.3)


def test_rays_behind_the_sensor_are_ignored() -> None:
    assert scan([180], [0.1]).nearest_m(0.0, 0.5) == 2.5


def test_shapes_must_agree() -> None:
    with pytest.raises(ValueError, match="equally long"):
        VirtualScan((0.0, 0.0), np.zeros(3), np.zeros(2), np.ones(3, dtype=np.bool_), 2.5)


def test_cone_takes_the_nearest_ray_within_its_half_angle() -> None:
    s = scan([-70, -65, -50, 0], [0.9, 0.6, 0.3, 2.5])
    assert s.nearest_in_cone_m(math.radians(-65), math.radians(10)) == pytest.approx(0.6)
    assert s.nearest_in_cone_m(math.radians(-65), math.radians(20)) == pytest.approx(0.3)
    assert s.nearest_in_cone_m(math.radians(90), math.radians(10)) == 2.5
