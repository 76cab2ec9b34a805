"""Corners: where two walls meet, and the angle between them (seed 002: "uses angles between
walls as features for map matching").

A corner is made of two wall segments whose lines meet at an angle of at least
``min_angle_rad`` (parallel walls make no corner), at a point within ``reach_m`` of an end
of each segment (two walls that would meet only far beyond their ends are not a corner
that is seen). Its description:

* ``apex``: where the two lines meet [m];
* ``ray_a``, ``ray_b``: the directions [rad] from the apex along each wall (towards the
  wall's far end), ordered so that the *opening* from ``ray_a`` counter-clockwise to
  ``ray_b`` is below π;
* ``opening_rad``: that angle, the seed's feature: a room corner and a box's corner are
  both 90°, the corner of an L-shaped room seen from inside its reflex part 90° too;
* ``free_inside``: whether the floor inside the opening is free (a room's corner seen from
  inside) or not (the corner of a piece of furniture seen from the room), when known.

The rotation that maps one corner onto another is the difference of their ``ray_a``;
the translation then maps apex onto apex.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from floorbot.localization.segments import Segment


@dataclass(frozen=True)
class Corner:
    """A corner between two walls (module docstring); frame: that of the segments."""

    apex: tuple[float, float]
    ray_a_rad: float
    ray_b_rad: float
    opening_rad: float
    free_inside: bool | None
    walls: tuple[int, int]

    @property
    def bisector_rad(self) -> float:
        """[rad] the direction halfway through the opening."""
        return self.ray_a_rad + 0.5 * self.opening_rad


def _ray_from(apex: tuple[float, float], seg: Segment) -> float:
    """Direction from the apex along the segment, towards its far end [rad]."""
    d0 = math.hypot(seg.start[0] - apex[0], seg.start[1] - apex[1])
    d1 = math.hypot(seg.end[0] - apex[0], seg.end[1] - apex[1])
    far = seg.end if d1 >= d0 else seg.start
    return math.atan2(far[1] - apex[1], far[0] - apex[0])


def _intersection(a: Segment, b: Segment) -> tuple[float, float] | None:
    ca, sa = math.cos(a.direction_rad), math.sin(a.direction_rad)
    cb, sb = math.cos(b.direction_rad), math.sin(b.direction_rad)
    det = ca * sb - sa * cb
    if abs(det) < 1e-9:
        return None
    dx, dy = b.start[0] - a.start[0], b.start[1] - a.start[1]
    t = (dx * sb - dy * cb) / det
    return (a.start[0] + t * ca, a.start[1] + t * sa)


def _end_distance(p: tuple[float, float], seg: Segment) -> float:
    return min(
        math.hypot(seg.start[0] - p[0], seg.start[1] - p[1]),
        math.hypot(seg.end[0] - p[0], seg.end[1] - p[1]),
    )


def find_corners(
    segments: Sequence[Segment],
    reach_m: float = 0.3,
    min_angle_rad: float = math.radians(30.0),
    is_free: Callable[[float, float], bool | None] | None = None,
    probe_m: float = 0.15,
) -> list[Corner]:
    """Corners between the segments (module docstring). ``is_free(x, y)`` says whether the
    floor at a point is free (None: not known); it decides ``free_inside`` by probing
    ``probe_m`` into the opening."""
    corners: list[Corner] = []
    for i in range(len(segments)):
        for j in range(i + 1, len(segments)):
            a, b = segments[i], segments[j]
            turn = abs(
                (a.direction_rad - b.direction_rad + 0.5 * math.pi) % math.pi - 0.5 * math.pi
            )
            if turn < min_angle_rad:
                continue
            apex = _intersection(a, b)
            if apex is None or _end_distance(apex, a) > reach_m or _end_distance(apex, b) > reach_m:
                continue
            ra, rb = _ray_from(apex, a), _ray_from(apex, b)
            opening = (rb - ra) % math.tau
            walls = (i, j)
            if opening > math.pi:
                ra, rb, opening, walls = rb, ra, math.tau - opening, (j, i)
            free = None
            if is_free is not None:
                mid = ra + 0.5 * opening
                free = is_free(apex[0] + probe_m * math.cos(mid), apex[1] + probe_m * math.sin(mid))
            corners.append(Corner(apex, ra, rb, opening, free, walls))
    return corners
