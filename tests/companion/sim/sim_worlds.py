"""Small worlds built by hand for the simulator tests."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from floorbot.geometry import Pose2D
from floorbot.sim.world.model import Door, Furniture, Wall, World

WriteYaml = Callable[..., Path]
"""The ``write_yaml`` fixture: (data or text, name="world.yaml") -> path."""


def room_walls(width_m: float, depth_m: float, thickness_m: float = 0.1) -> Wall:
    """A closed wall whose inner faces are x = 0, x = width_m, y = 0, y = depth_m."""
    h = 0.5 * thickness_m
    return Wall(
        name="room",
        points=((-h, -h), (width_m + h, -h), (width_m + h, depth_m + h), (-h, depth_m + h)),
        closed=True,
        thickness_m=thickness_m,
    )


def room(
    width_m: float = 4.0,
    depth_m: float = 3.0,
    *,
    furniture: tuple[Furniture, ...] = (),
    doors: tuple[Door, ...] = (),
    extra_walls: tuple[Wall, ...] = (),
    start: Pose2D | None = None,
) -> World:
    """An empty room (inner faces at 0 and at the given sizes [m]) with extra geometry."""
    return World(
        name="room",
        start=start or Pose2D(width_m / 2, depth_m / 2, 0.0),
        walls=(room_walls(width_m, depth_m), *extra_walls),
        doors=doors,
        furniture=furniture,
    )
