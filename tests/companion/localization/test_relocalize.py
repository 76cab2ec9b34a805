"""Seed 002's global relocalization: a submap against the global map by the angles between
walls; known answers on hand-made rooms, and "not localized" where a room cannot tell."""

from __future__ import annotations

import math

import numpy as np
import pytest
from synthetic_scans import as_plan, polygon_room, rotate_about, spin_submap

from floorbot.geometry import Pose2D
from floorbot.localization.relocalize import GlobalRelocalizer
from floorbot.localization.submap import Submap
from floorbot.mapping.grid import OccupancyGrid

L_ROOM = [(0.5, 0.5), (4.5, 0.5), (4.5, 2.0), (2.5, 2.0), (2.5, 3.5), (0.5, 3.5)]


def relocalizer_for(occupied: np.ndarray) -> GlobalRelocalizer:
    return GlobalRelocalizer(OccupancyGrid.from_plan(as_plan(occupied)))


def pose_error(a: Pose2D, b: Pose2D) -> tuple[float, float]:
    return (
        math.hypot(a.x_m - b.x_m, a.y_m - b.y_m),
        abs(math.degrees(math.remainder(a.theta_rad - b.theta_rad, math.tau))),
    )


@pytest.mark.parametrize("room_turn_deg", [0.0, 20.0, -35.0])
def test_an_l_shaped_room_rotated_and_shifted_is_recovered(room_turn_deg: float) -> None:
    corners = rotate_about(L_ROOM, (2.5, 2.0), math.radians(room_turn_deg))
    shifted = [(x + 0.4, y + 0.3) for x, y in corners]
    occupied = polygon_room(shifted, (6.0, 5.0))
    true = Pose2D(*rotate_about([(1.5, 1.2)], (2.5, 2.0), math.radians(room_turn_deg))[0], 0.3)
    true = Pose2D(true.x_m + 0.4, true.y_m + 0.3, 0.3)
    submap = spin_submap(occupied, true, odometry_spin=1.03)
    assert isinstance(submap, Submap)
    found = relocalizer_for(occupied)(submap)
    assert found is not None, "not relocalized"
    robot_now = Pose2D(true.x_m, true.y_m, true.theta_rad + 2.0 * math.pi)
    distance, degrees = pose_error(found.pose, robot_now)
    assert distance < 0.04
    assert degrees < 1.5


def test_random_rectilinear_rooms_are_recovered_or_refused_never_wrong() -> None:
    rng = np.random.default_rng(7)
    found_right = 0
    for _ in range(8):
        w, h = rng.uniform(2.5, 4.0), rng.uniform(2.0, 3.5)
        nx, ny = rng.uniform(0.8, w - 0.8), rng.uniform(0.8, h - 0.8)
        # an L: a notch cut from one corner of a w x h rectangle
        room = [(0.3, 0.3), (0.3 + w, 0.3), (0.3 + w, 0.3 + ny), (0.3 + nx, 0.3 + ny),
                (0.3 + nx, 0.3 + h), (0.3, 0.3 + h)]  # fmt: skip
        occupied = polygon_room(room, (w + 1.0, h + 1.0))
        true = Pose2D(0.3 + 0.5 * nx, 0.3 + 0.5 * ny, float(rng.uniform(-math.pi, math.pi)))
        found = relocalizer_for(occupied)(spin_submap(occupied, true))  # type: ignore[arg-type]
        if found is None:
            continue
        distance, degrees = pose_error(found.pose, Pose2D(true.x_m, true.y_m, true.theta_rad))
        assert distance < 0.3 and degrees < 10.0, "a confident wrong pose"
        found_right += 1
    assert found_right >= 6


def test_a_round_room_is_not_localized() -> None:
    angles = np.linspace(0, math.tau, 72)
    ring = [(2.0 + 1.5 * math.cos(a), 2.0 + 1.5 * math.sin(a)) for a in angles]
    occupied = polygon_room(ring, (4.0, 4.0))
    reloc = relocalizer_for(occupied)
    # a ring has no corners, or corners everywhere alike: never a confident pose
    assert reloc(spin_submap(occupied, Pose2D(2.2, 1.9, 0.5))) is None  # type: ignore[arg-type]
    assert "corner" in reloc.last_reason or "ambiguous" in reloc.last_reason


def test_a_long_corridor_is_not_localized() -> None:
    corridor = [(0.3, 0.3), (8.3, 0.3), (8.3, 1.3), (0.3, 1.3)]
    occupied = polygon_room(corridor, (8.6, 1.6))
    reloc = relocalizer_for(occupied)
    # in the middle the camera sees only the two long walls: nothing fixes x
    assert reloc(spin_submap(occupied, Pose2D(4.3, 0.8, 0.0))) is None  # type: ignore[arg-type]


def test_an_empty_submap_is_not_localized() -> None:
    occupied = polygon_room(L_ROOM, (5.0, 4.0))
    reloc = relocalizer_for(occupied)
    assert reloc(Submap()) is None
    assert "too small" in reloc.last_reason
