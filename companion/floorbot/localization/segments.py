"""Wall segments: straight lines through obstacle points, seed 002's features.

Two extractors, one per kind of input:

* **Split-and-merge** (Pavlidis & Horowitz 1974; the classic for range scans, Nguyen et
  al. 2005 compare it with the others) for points ORDERED along a scan: the points are cut
  where consecutive ones are more than ``max_gap_m`` apart, each run is split recursively
  at the point farthest from the chord while that point is farther than ``split_m``, and
  neighbouring pieces are merged again when one line fits both within ``split_m``.
* **Hough transform** (OpenCV's probabilistic ``HoughLinesP``) for the UNORDERED occupied
  cells of a grid (the local map of the last metres, the global map): it finds the
  lines, and each is then refined by total least squares over the cells within
  ``split_m`` of it and cut where the cells along it have a gap longer than
  ``max_gap_m``. Collinear overlapping pieces are merged.

Every segment is refitted by total least squares (the principal axis of its points), so
its direction does not depend on which two points the extractor happened to start from.
A segment needs ``min_points`` points and ``min_length_m``; shorter pieces (chair legs,
noise) are not walls.

Frames: whatever frame the points are given in (robot frame for a scan, map frame for a
grid) [m]; directions [rad] CCW from +x, in [0, π) (a line has no sense).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class Segment:
    """A wall segment.

    Attributes:
        start, end: [m] endpoints (the extreme projections of its points on the line).
        direction_rad: [rad] angle of the line, in [0, π).
        rms_m: [m] RMS distance of its points to the line.
        points: how many points support it.
    """

    start: tuple[float, float]
    end: tuple[float, float]
    direction_rad: float
    rms_m: float
    points: int

    @property
    def length_m(self) -> float:
        """[m] length."""
        return math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1])

    @property
    def centroid(self) -> tuple[float, float]:
        """[m] midpoint."""
        return (0.5 * (self.start[0] + self.end[0]), 0.5 * (self.start[1] + self.end[1]))

    @property
    def normal(self) -> tuple[float, float]:
        """The unit normal (direction + 90°)."""
        return (-math.sin(self.direction_rad), math.cos(self.direction_rad))

    def distance_to_line(self, x_m: float, y_m: float) -> float:
        """[m] signed distance of a point to the segment's (infinite) line."""
        nx, ny = self.normal
        return (x_m - self.start[0]) * nx + (y_m - self.start[1]) * ny

    def transformed(self, x_m: float, y_m: float, theta_rad: float) -> Segment:
        """The segment moved by the rotation θ then the translation (x, y)."""
        c, s = math.cos(theta_rad), math.sin(theta_rad)

        def move(p: tuple[float, float]) -> tuple[float, float]:
            return (x_m + c * p[0] - s * p[1], y_m + s * p[0] + c * p[1])

        direction = (self.direction_rad + theta_rad) % math.pi
        return Segment(move(self.start), move(self.end), direction, self.rms_m, self.points)


@dataclass(frozen=True)
class SegmentParams:
    """Attributes:
    split_m: [m] a point farther than this from the line splits it (and lines merge when
        both fit within it). About twice the camera's range noise near the robot.
    max_gap_m: [m] consecutive points farther apart than this break a segment.
    min_points: the fewest points of a segment.
    min_length_m: [m] the shortest segment.
    hough_votes: the fewest cells on a Hough line.
    """

    split_m: float = 0.05
    max_gap_m: float = 0.25
    min_points: int = 8
    min_length_m: float = 0.3
    hough_votes: int = 12


def fit_segment(points: NDArray[np.float64]) -> Segment:
    """The total-least-squares segment through (N ≥ 2, 2) points [m]."""
    centre = points.mean(axis=0)
    centred = points - centre
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    axis = vt[0]
    along = centred @ axis
    across = centred @ vt[1]
    start = centre + axis * float(along.min())
    end = centre + axis * float(along.max())
    direction = math.atan2(float(axis[1]), float(axis[0])) % math.pi
    rms = float(np.sqrt(np.mean(across**2)))
    return Segment(
        (float(start[0]), float(start[1])),
        (float(end[0]), float(end[1])),
        direction,
        rms,
        len(points),
    )


def _chord_distances(points: NDArray[np.float64]) -> NDArray[np.float64]:
    a, b = points[0], points[-1]
    d = b - a
    norm = math.hypot(float(d[0]), float(d[1]))
    if norm < 1e-12:
        return np.asarray(np.hypot(points[:, 0] - a[0], points[:, 1] - a[1]))
    return np.asarray(np.abs((points[:, 0] - a[0]) * d[1] - (points[:, 1] - a[1]) * d[0]) / norm)


def _split(points: NDArray[np.float64], split_m: float, out: list[NDArray[np.float64]]) -> None:
    if len(points) < 3:
        out.append(points)
        return
    distance = _chord_distances(points)
    k = int(np.argmax(distance))
    if distance[k] > split_m and 0 < k < len(points) - 1:
        _split(points[: k + 1], split_m, out)
        _split(points[k:], split_m, out)
    else:
        out.append(points)


def split_and_merge(
    points: NDArray[np.float64], params: SegmentParams | None = None
) -> list[Segment]:
    """Segments of ORDERED points (N, 2) [m] (module docstring)."""
    p = params or SegmentParams()
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(pts) < p.min_points:
        return []
    steps = np.hypot(*np.diff(pts, axis=0).T)
    cuts = np.flatnonzero(steps > p.max_gap_m) + 1
    pieces: list[NDArray[np.float64]] = []
    for run in np.split(pts, cuts):
        if len(run) >= 2:
            _split(run, p.split_m, pieces)
    # merge neighbours that one line fits
    merged: list[NDArray[np.float64]] = []
    for piece in pieces:
        if merged:
            joint = np.concatenate([merged[-1], piece])
            gap = float(np.hypot(*(piece[0] - merged[-1][-1])))
            if gap <= p.max_gap_m and fit_segment(joint).rms_m <= 0.5 * p.split_m:
                merged[-1] = joint
                continue
        merged.append(piece)
    segments = [fit_segment(m) for m in merged if len(m) >= p.min_points]
    return [s for s in segments if s.length_m >= p.min_length_m]


def segments_from_grid(
    occupied: NDArray[np.bool_],
    resolution_m: float,
    origin_xy_m: tuple[float, float],
    params: SegmentParams | None = None,
) -> list[Segment]:
    """Segments of a grid's occupied cells ``[row, col]`` (row 0 = lowest y), in the
    grid's frame [m] (module docstring)."""
    p = params or SegmentParams()
    rows, cols = np.nonzero(occupied)
    if len(rows) < p.min_points:
        return []
    xs = origin_xy_m[0] + (cols + 0.5) * resolution_m
    ys = origin_xy_m[1] + (rows + 0.5) * resolution_m
    cells = np.stack([xs, ys], axis=1)
    image = occupied.astype(np.uint8) * 255
    lines = cv2.HoughLinesP(
        image,
        rho=1.0,
        theta=math.radians(1.0),
        threshold=p.hough_votes,
        minLineLength=max(2, round(p.min_length_m / resolution_m)),
        maxLineGap=max(1, round(p.max_gap_m / resolution_m)),
    )
    if lines is None:
        return []
    used = np.zeros(len(cells), dtype=np.bool_)
    segments: list[Segment] = []
    # longest lines first: they claim their cells before the short ones through them
    found = sorted(
        (tuple(float(v) for v in line) for line in np.asarray(lines).reshape(-1, 4)),
        key=lambda l4: -math.hypot(l4[2] - l4[0], l4[3] - l4[1]),
    )
    for c0, r0, c1, r1 in found:
        a = np.array(
            [origin_xy_m[0] + (c0 + 0.5) * resolution_m, origin_xy_m[1] + (r0 + 0.5) * resolution_m]
        )
        b = np.array(
            [origin_xy_m[0] + (c1 + 0.5) * resolution_m, origin_xy_m[1] + (r1 + 0.5) * resolution_m]
        )
        for piece in _cells_along(cells, used, a, b, p):
            seg = fit_segment(cells[piece])
            if seg.points >= p.min_points and seg.length_m >= p.min_length_m:
                used[piece] = True
                segments.append(seg)
    return merge_collinear(segments, p)


def _cells_along(
    cells: NDArray[np.float64],
    used: NDArray[np.bool_],
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    p: SegmentParams,
) -> list[NDArray[np.int64]]:
    """Indices of unused cells within ``split_m`` of the line a-b (extended by the gap),
    cut into runs at gaps longer than ``max_gap_m``."""
    d = b - a
    length = math.hypot(float(d[0]), float(d[1]))
    if length < 1e-9:
        return []
    axis = d / length
    rel = cells - a
    along = rel @ axis
    across = np.abs(rel[:, 0] * axis[1] - rel[:, 1] * axis[0])
    near = (
        (~used) & (across <= p.split_m) & (along >= -p.max_gap_m) & (along <= length + p.max_gap_m)
    )
    idx = np.flatnonzero(near)
    if len(idx) < p.min_points:
        return []
    order = idx[np.argsort(along[idx])]
    gaps = np.flatnonzero(np.diff(along[order]) > p.max_gap_m) + 1
    return [run for run in np.split(order, gaps) if len(run) >= p.min_points]


def merge_collinear(segments: list[Segment], params: SegmentParams | None = None) -> list[Segment]:
    """Merge segments that lie on one line (directions within 5°, each end within
    ``split_m`` of the other's line) and overlap or nearly touch (gap ≤ ``max_gap_m``)."""
    p = params or SegmentParams()
    pool = sorted(segments, key=lambda s: -s.length_m)
    merged: list[Segment] = []
    for seg in pool:
        for i, kept in enumerate(merged):
            turn = abs(
                (seg.direction_rad - kept.direction_rad + math.pi / 2) % math.pi - math.pi / 2
            )
            if turn > math.radians(5.0):
                continue
            if (
                max(abs(kept.distance_to_line(*seg.start)), abs(kept.distance_to_line(*seg.end)))
                > p.split_m
            ):
                continue
            if _gap_along(kept, seg) > p.max_gap_m:
                continue
            points = np.array([kept.start, kept.end, seg.start, seg.end])
            joined = fit_segment(points)
            merged[i] = Segment(
                joined.start,
                joined.end,
                kept.direction_rad if kept.length_m >= seg.length_m else seg.direction_rad,
                max(kept.rms_m, seg.rms_m),
                kept.points + seg.points,
            )
            break
        else:
            merged.append(seg)
    return merged


def _gap_along(a: Segment, b: Segment) -> float:
    """[m] the gap between two roughly collinear segments along a's line (< 0: overlap)."""
    c, s = math.cos(a.direction_rad), math.sin(a.direction_rad)

    def t(p: tuple[float, float]) -> float:
        return (p[0] - a.start[0]) * c + (p[1] - a.start[1]) * s

    a0, a1 = sorted((t(a.start), t(a.end)))
    b0, b1 = sorted((t(b.start), t(b.end)))
    return max(b0 - a1, a0 - b1)
