"""Wall segments (split-and-merge, Hough) and the corners between them."""

from __future__ import annotations

import math

import numpy as np
import pytest
from synthetic_scans import room_grid

from floorbot.localization.corners import find_corners
from floorbot.localization.segments import SegmentParams, segments_from_grid, split_and_merge


def test_split_and_merge_finds_the_two_walls_of_a_corner() -> None:
    along_x = np.stack([np.linspace(0.0, 1.0, 30), np.zeros(30)], axis=1)
    along_y = np.stack([np.zeros(30), np.linspace(0.0, 1.0, 30)], axis=1)
    points = np.concatenate([along_x[::-1], along_y[1:]])  # ordered like a scan
    segments = split_and_merge(points)
    assert len(segments) == 2
    directions = sorted(math.degrees(s.direction_rad) for s in segments)
    assert directions == pytest.approx([0.0, 90.0], abs=0.5)
    assert all(s.length_m == pytest.approx(1.0, abs=0.04) for s in segments)


def test_a_gap_breaks_a_segment_and_short_pieces_are_not_walls() -> None:
    a = np.stack([np.linspace(0.0, 1.0, 30), np.zeros(30)], axis=1)
    b = np.stack([np.linspace(1.5, 2.5, 30), np.zeros(30)], axis=1)
    speck = np.array([[3.0, 1.0], [3.02, 1.0]])
    segments = split_and_merge(np.concatenate([a, b, speck]), SegmentParams())
    assert len(segments) == 2


def test_a_rectangular_room_has_four_walls_and_four_right_corners() -> None:
    res = 0.03
    walls = [(0.0, 0.0, 3.0, 0.06), (0.0, 1.94, 3.0, 2.0), (0.0, 0.0, 0.06, 2.0)]
    walls.append((2.94, 0.0, 3.0, 2.0))
    grid = room_grid(walls, (3.0, 2.0), res)
    inner = np.zeros_like(grid)
    inner[3:-3, 3:-3] = True  # the wall mask's inside, for the free side of each corner

    def is_free(x: float, y: float) -> bool | None:
        return bool(inner[int(y / res), int(x / res)]) if 0 < x < 3.0 and 0 < y < 2.0 else None

    segments = segments_from_grid(grid, res, (0.0, 0.0))
    assert len(segments) == 4
    corners = find_corners(segments, is_free=is_free)
    assert len(corners) == 4
    assert [math.degrees(c.opening_rad) for c in corners] == pytest.approx([90.0] * 4, abs=2.0)
    assert all(c.free_inside for c in corners)
