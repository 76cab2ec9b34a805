"""Hand-drawn maps and an independent body-against-map check for the planning tests.

The check rasterizes the robot's rectangle (cv2.fillConvexPoly) at poses along each leg
and during each turn in place, and looks for blocked cells under it: a different method
from the planner's (KD-tree over obstacle cells), so a bug in one is not hidden by the other.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.geometry import wrap_angle
from floorbot.planning.coverage_grid import CoverageGrid
from floorbot.planning.plan import CoveragePlan

RES = 0.02
"""Fine cell size of the hand-drawn maps [m]."""


def draw(rows: int, cols: int, boxes: list[tuple[float, float, float, float]]) -> NDArray[np.int8]:
    """An occupancy grid ``rows`` x ``cols`` at RES, walls round the edge, and boxes
    (x0, y0, x1, y1) [m] occupied."""
    occ = np.zeros((rows, cols), dtype=np.int8)
    occ[:2, :] = occ[-2:, :] = 100
    occ[:, :2] = occ[:, -2:] = 100
    for x0, y0, x1, y1 in boxes:
        occ[round(y0 / RES) : round(y1 / RES), round(x0 / RES) : round(x1 / RES)] = 100
    return occ


def body_overlap(
    grid: CoverageGrid, x: float, y: float, theta: float, shrink_m: float = 0.0
) -> bool:
    """Does the body rectangle at grid-frame pose (x, y [m], theta [rad]) cover any blocked
    fine cell centre? (``shrink_m`` [m] shrinks it, for tolerance.)"""
    body = grid.body
    half_l = 0.5 * body.length_m - shrink_m
    half_w = 0.5 * body.width_m - shrink_m
    c, s = math.cos(theta), math.sin(theta)
    cx, cy = x + body.centre_offset_x_m * c, y + body.centre_offset_x_m * s
    res = grid.frame.resolution_m
    mask = np.zeros(grid.blocked.shape, dtype=np.uint8)
    if body.round_body:
        cv2.circle(mask, (round(cx / res * 16 - 8), round(cy / res * 16 - 8)),
                   int(half_w / res * 16), 1, -1, cv2.LINE_8, 4)  # fmt: skip
    else:
        offsets = ((half_l, half_w), (-half_l, half_w), (-half_l, -half_w), (half_l, -half_w))
        corners = [(cx + c * a - s * b, cy + s * a + c * b) for a, b in offsets]
        pts = np.round((np.array(corners) / res - 0.5) * 16).astype(np.int32)
        cv2.fillConvexPoly(mask, pts, 1, cv2.LINE_8, 4)
    return bool((mask.astype(bool) & grid.blocked).any())


def plan_collisions(grid: CoverageGrid, plan: CoveragePlan, shrink_m: float = 0.0) -> list[str]:
    """Every place where the plan's body (driving each leg, turning at each waypoint) covers
    a blocked cell, as readable strings (empty: none)."""
    problems = []
    heading = grid.frame.heading_to_grid(plan.start.theta_rad)
    step = 0.5 * grid.frame.resolution_m
    for k, leg in enumerate(plan.legs):
        a = grid.frame.to_grid(np.array(leg.start_xy))
        b = grid.frame.to_grid(np.array(leg.end_xy))
        theta = grid.frame.heading_to_grid(leg.body_heading_rad)
        if k > 0 or leg.length_m > 0:
            turn = wrap_angle(theta - heading)
            for t in np.linspace(0.0, 1.0, max(2, int(abs(turn) / math.radians(2)) + 1)):
                if body_overlap(grid, a[0], a[1], heading + t * turn, shrink_m):
                    problems.append(f"turn before leg {k} ({leg.kind}) at {leg.start_xy}")
                    break
        n = max(2, math.ceil(leg.length_m / step) + 1)
        for t in np.linspace(0.0, 1.0, n):
            p = a + t * (b - a)
            if body_overlap(grid, p[0], p[1], theta, shrink_m):
                problems.append(f"leg {k} ({leg.kind}) at {tuple(np.round(p, 3))}")
                break
        heading = theta
    return problems
