"""Does the robot's body touch an obstacle? The exact footprint check of the edge pass.

Poses are grid-frame (u, v [m], θ [rad]) of the axle centre. The body is the footprint
rectangle (robot frame: x forward, y left; ``length_m`` along x centred at
``centre_offset_x_m``, ``width_m`` along y) grown by a margin, or a disc for a round body.
A blocked fine cell touches it when the cell's centre lies in the grown body grown again
by half the cell's diagonal (res·√2/2: the whole cell is within that of its centre), so
the check never passes a pose whose body overlaps a blocked cell.

Only blocked cells next to free ones (and the ring just off the map) are looked at: a body
whose centre is free cannot reach further into an obstacle without crossing them.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage
from scipy.spatial import cKDTree

from floorbot.planning.body import BodyModel
from floorbot.planning.grid_frame import GridFrame


class FootprintChecker:
    """Body-against-map checks on the fine cells ``blocked`` ``[row, col]`` (see the module
    doc); ``margin_m`` [m] is kept around the body."""

    def __init__(
        self, blocked: NDArray[np.bool_], frame: GridFrame, body: BodyModel, margin_m: float
    ) -> None:
        res = frame.resolution_m
        padded = np.pad(blocked, 1, constant_values=True)
        free = ~padded
        boundary = padded & ndimage.binary_dilation(
            free, structure=ndimage.generate_binary_structure(2, 1)
        )
        rows, cols = np.nonzero(boundary)
        self._points = np.stack([(cols - 0.5) * res, (rows - 0.5) * res], axis=1)
        self._tree = cKDTree(self._points) if len(self._points) else None
        grow = margin_m + res * math.sqrt(0.5)
        self.round_body = body.round_body
        self.offset_m = body.centre_offset_x_m
        self.half_length_m = 0.5 * body.length_m + grow
        self.half_width_m = 0.5 * body.width_m + grow
        self.radius_m = 0.5 * body.width_m + grow
        self.search_m = math.hypot(self.half_length_m, self.half_width_m)
        self.resolution_m = res
        self.reach_m = body.reach_radius_m

    def poses_clear(self, poses: ArrayLike) -> NDArray[np.bool_]:
        """Per pose (N, 3) grid frame [m, m, rad]: the body touches no blocked cell."""
        p = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
        result = np.ones(len(p), dtype=np.bool_)
        if self._tree is None or len(p) == 0:
            return result
        c, s = np.cos(p[:, 2]), np.sin(p[:, 2])
        centre = p[:, :2] + self.offset_m * np.stack([c, s], axis=1)
        hits = self._tree.query_ball_point(centre, self.search_m)
        counts = np.fromiter((len(h) for h in hits), dtype=np.int64, count=len(hits))
        if counts.sum() == 0:
            return result
        owner = np.repeat(np.arange(len(p)), counts)
        index = np.concatenate([np.asarray(h, dtype=np.int64) for h in hits if h])
        rel = self._points[index] - centre[owner]
        if self.round_body:
            touch = np.hypot(rel[:, 0], rel[:, 1]) <= self.radius_m
        else:
            x = c[owner] * rel[:, 0] + s[owner] * rel[:, 1]
            y = -s[owner] * rel[:, 0] + c[owner] * rel[:, 1]
            touch = (np.abs(x) <= self.half_length_m) & (np.abs(y) <= self.half_width_m)
        result[np.unique(owner[touch])] = False
        return result

    def segment_poses(self, a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
        """Poses along a straight drive a→b (grid frame [m]) at its heading, half a fine
        cell apart, both ends included."""
        pa, pb = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
        length = math.dist(pa, pb)
        theta = math.atan2(pb[1] - pa[1], pb[0] - pa[0])
        n = max(2, math.ceil(length / (0.5 * self.resolution_m)) + 1)
        t = np.linspace(0.0, 1.0, n)[:, None]
        xy = pa + t * (pb - pa)
        return np.column_stack([xy, np.full(n, theta)])

    def turn_poses(self, at: ArrayLike, theta_from: float, theta_to: float) -> NDArray[np.float64]:
        """Poses of a turn in place at ``at`` (grid frame [m]) the short way from
        ``theta_from`` to ``theta_to`` [rad], the farthest corner moving half a cell apart."""
        delta = math.remainder(theta_to - theta_from, math.tau)
        step = 0.5 * self.resolution_m / max(self.reach_m, 1e-6)
        n = max(2, math.ceil(abs(delta) / step) + 1)
        theta = theta_from + np.linspace(0.0, delta, n)
        xy = np.asarray(at, dtype=np.float64)
        return np.column_stack([np.tile(xy, (n, 1)), theta])

    def drives_clear(self, a: ArrayLike, b: ArrayLike) -> NDArray[np.bool_]:
        """Per straight drive a→b ((m, 2) each, grid frame [m]): touches nothing."""
        pa = np.asarray(a, dtype=np.float64).reshape(-1, 2)
        pb = np.asarray(b, dtype=np.float64).reshape(-1, 2)
        if len(pa) == 0:
            return np.zeros(0, dtype=np.bool_)
        d = pb - pa
        n = max(2, math.ceil(float(np.hypot(*d.T).max()) / (0.5 * self.resolution_m)) + 1)
        t = np.linspace(0.0, 1.0, n)
        xy = pa[:, None, :] + t[None, :, None] * d[:, None, :]
        theta = np.repeat(np.arctan2(d[:, 1], d[:, 0]), n)
        poses = np.column_stack([xy.reshape(-1, 2), theta])
        clear = np.asarray(self.poses_clear(poses).reshape(-1, n).all(axis=1), dtype=np.bool_)
        return clear

    def turns_clear(
        self, at: ArrayLike, theta_from: ArrayLike, theta_to: ArrayLike
    ) -> NDArray[np.bool_]:
        """Per turn in place (at (m, 2) [m], from/to (m,) [rad]): touches nothing."""
        points = np.asarray(at, dtype=np.float64).reshape(-1, 2)
        t_from = np.asarray(theta_from, dtype=np.float64).reshape(-1)
        t_to = np.asarray(theta_to, dtype=np.float64).reshape(-1)
        if len(points) == 0:
            return np.zeros(0, dtype=np.bool_)
        if self.round_body:
            t_to = t_from
        delta = np.remainder(t_to - t_from + math.pi, math.tau) - math.pi
        step = 0.5 * self.resolution_m / max(self.reach_m, 1e-6)
        n = max(2, math.ceil(float(np.abs(delta).max()) / step) + 1)
        theta = t_from[:, None] + np.linspace(0.0, 1.0, n)[None, :] * delta[:, None]
        poses = np.column_stack([np.repeat(points, n, axis=0), theta.reshape(-1)])
        clear = np.asarray(self.poses_clear(poses).reshape(-1, n).all(axis=1), dtype=np.bool_)
        return clear

    def drive_clear(self, a: ArrayLike, b: ArrayLike) -> bool:
        """The straight drive a→b (grid frame [m]) touches nothing."""
        return bool(self.poses_clear(self.segment_poses(a, b)).all())

    def turn_clear(self, at: ArrayLike, theta_from: float, theta_to: float) -> bool:
        """The turn in place at ``at`` from ``theta_from`` to ``theta_to`` [rad] touches nothing."""
        if self.round_body:
            return bool(self.poses_clear(self.turn_poses(at, theta_from, theta_from)).all())
        return bool(self.poses_clear(self.turn_poses(at, theta_from, theta_to)).all())
