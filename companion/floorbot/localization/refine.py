"""Seed 002's refinement by segment matching: the pose that lays the local map's wall
segments onto the global map's.

"Segments are compared based on angular difference, centroid distance, and alignment.
This refines the robot's estimated position." (seed 002, Self-localization.)

At the current pose, each local segment is paired with the global segment that is
compatible — angular difference below ``max_angle_rad``, both ends within
``max_offset_m`` of the global line (alignment), the two overlapping along the line
(their centroids' distance along it at most half their lengths plus ``max_gap_m``) — and
best aligned (the smallest mean distance of its ends to the global line). The pose is then
refined by least squares on the distances of points along each local segment (every
``sample_m``, so a long wall counts more than a short one) to the line of its partner
(Gauss-Newton on x, y, θ), and the pairing is done again, ``iterations`` times.

The covariance is the inverse of the least-squares information times the residual
variance (at least ``min_sigma_m``²); ``directions`` counts the distinct wall directions
matched (more than 30° apart): with one, the pose along the walls is not observed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from floorbot.geometry import Pose2D
from floorbot.localization.segments import Segment


@dataclass(frozen=True)
class RefineParams:
    """Attributes:
    max_angle_rad: [rad] largest angular difference of a pair.
    max_offset_m: [m] largest distance of a local end to the global line.
    max_gap_m: [m] how far apart along the line two paired segments may be.
    sample_m: [m] spacing of the points taken along a local segment.
    iterations: pairing + least squares rounds.
    min_sigma_m: [m] the least residual std assumed for the covariance.
    """

    max_angle_rad: float = math.radians(10.0)
    max_offset_m: float = 0.25
    max_gap_m: float = 0.3
    sample_m: float = 0.05
    iterations: int = 5
    min_sigma_m: float = 0.02


@dataclass(frozen=True)
class Refinement:
    """The refined pose, its covariance (3, 3), the pairs used, the distinct directions
    among them, and the RMS residual [m]."""

    pose: Pose2D
    covariance: NDArray[np.float64]
    pairs: int
    directions: int
    rms_m: float


def _angle_difference(a: float, b: float) -> float:
    return abs((a - b + 0.5 * math.pi) % math.pi - 0.5 * math.pi)


def pair_segments(
    local_in_map: Sequence[Segment], global_: Sequence[Segment], params: RefineParams
) -> list[tuple[int, int]]:
    """(local index, global index) pairs at the current pose (module docstring)."""
    pairs = []
    for i, ls in enumerate(local_in_map):
        best, best_offset = -1, math.inf
        for j, gs in enumerate(global_):
            if _angle_difference(ls.direction_rad, gs.direction_rad) > params.max_angle_rad:
                continue
            offset = max(abs(gs.distance_to_line(*ls.start)), abs(gs.distance_to_line(*ls.end)))
            if offset > params.max_offset_m:
                continue
            c, s = math.cos(gs.direction_rad), math.sin(gs.direction_rad)
            along = (ls.centroid[0] - gs.centroid[0]) * c + (ls.centroid[1] - gs.centroid[1]) * s
            if abs(along) > 0.5 * (ls.length_m + gs.length_m) + params.max_gap_m:
                continue
            if offset < best_offset:
                best, best_offset = j, offset
        if best >= 0:
            pairs.append((i, best))
    return pairs


def _directions(angles: list[float]) -> int:
    distinct: list[float] = []
    for a in angles:
        if all(_angle_difference(a, d) > math.radians(30.0) for d in distinct):
            distinct.append(a)
    return len(distinct)


def refine_by_segments(
    local: Sequence[Segment],
    global_: Sequence[Segment],
    start: Pose2D,
    params: RefineParams | None = None,
) -> Refinement | None:
    """Refine ``start`` (the local frame's pose in the global frame); None when no pair."""
    p = params or RefineParams()
    xi = np.array(start, dtype=np.float64)
    pairs: list[tuple[int, int]] = []
    info = np.zeros((3, 3))
    residuals = np.zeros(0)
    for _ in range(p.iterations):
        moved = [s.transformed(float(xi[0]), float(xi[1]), float(xi[2])) for s in local]
        pairs = pair_segments(moved, global_, p)
        if not pairs:
            return None
        rows, res = [], []
        c, s = math.cos(xi[2]), math.sin(xi[2])
        for i, j in pairs:
            ls, gs = local[i], global_[j]
            n = max(2, math.ceil(ls.length_m / p.sample_m) + 1)
            ts = np.linspace(0.0, 1.0, n)
            px = ls.start[0] + ts * (ls.end[0] - ls.start[0])
            py = ls.start[1] + ts * (ls.end[1] - ls.start[1])
            wx = xi[0] + c * px - s * py
            wy = xi[1] + s * px + c * py
            nx, ny = gs.normal
            res.append((wx - gs.start[0]) * nx + (wy - gs.start[1]) * ny)
            dwx = -s * px - c * py
            dwy = c * px - s * py
            rows.append(np.stack([np.full(n, nx), np.full(n, ny), nx * dwx + ny * dwy], axis=1))
        jac = np.concatenate(rows)
        residuals = np.concatenate(res)
        info = jac.T @ jac
        step = -np.linalg.lstsq(jac, residuals, rcond=None)[0]
        xi = xi + step
        if np.abs(step).max() < 1e-5:
            break
    rms = float(np.sqrt(np.mean(residuals**2))) if residuals.size else math.inf
    sigma2 = max(rms, p.min_sigma_m) ** 2
    covariance = np.asarray(np.linalg.pinv(info) * sigma2, dtype=np.float64)
    directions = _directions([global_[j].direction_rad for _, j in pairs])
    return Refinement(
        Pose2D(float(xi[0]), float(xi[1]), math.remainder(float(xi[2]), math.tau)),
        covariance,
        len(pairs),
        directions,
        rms,
    )
