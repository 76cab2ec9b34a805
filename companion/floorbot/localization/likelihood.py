"""Scan-to-map refinement: how far each seen obstacle point lies from the map's walls.

The map's occupied cells are turned into a distance field (the likelihood field of a range
sensor, Thrun, Burgard & Fox, *Probabilistic Robotics* §6.4): for every cell, the distance
[m] to the nearest occupied cell, capped at ``max_distance_m``. A scan's obstacle points,
placed at a pose, should lie on walls: the pose that minimises their robust squared
distances, regularised by the filter's prediction, is the maximum a posteriori pose
(an iterated extended Kalman update, solved by Gauss-Newton; the field's bilinear
interpolation gives the gradients, as in Hector SLAM, Kohlbrecher et al. 2011).

This complements seed 002's feature matching (corners and segments,
:mod:`floorbot.localization.voting`, :mod:`floorbot.localization.refine`) between its
fixes: it uses every obstacle point of every scan, also the feet of furniture and round
things that make no straight wall, so the pose stays continuous between the seed's fixes.

Frames: map frame for the field and the pose; the points in the robot frame (x forward,
y left) [m]. Fields are ``[row, col]`` with row 0 = lowest y (the grid's convention).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from floorbot.geometry import Pose2D
from floorbot.localization.walls import WallField


@dataclass(frozen=True)
class DistanceField:
    """Distance [m] from each cell centre to the nearest occupied cell centre.

    Attributes:
        distance_m: ``[row, col]``, capped at ``max_distance_m``.
        resolution_m: [m] cell size.
        origin_x_m, origin_y_m: [m] lower-left corner of cell (0, 0).
        max_distance_m: [m] the cap.
        known: ``[row, col]`` cells the map knows (seen free or occupied), or None (all):
            a point in an unknown cell takes no part in a match (module docstring of
            :func:`match_points`).
    """

    distance_m: NDArray[np.float32]
    resolution_m: float
    origin_x_m: float
    origin_y_m: float
    max_distance_m: float
    known: NDArray[np.bool_] | None = None

    @classmethod
    def of(
        cls,
        occupied: NDArray[np.bool_],
        resolution_m: float,
        origin_xy_m: tuple[float, float],
        max_distance_m: float = 0.3,
        known: NDArray[np.bool_] | None = None,
    ) -> DistanceField:
        """The field of an occupied mask ``[row, col]`` (and the known cells, if given)."""
        if not occupied.any():
            distance = np.full(occupied.shape, max_distance_m, dtype=np.float32)
        else:
            edt = ndimage.distance_transform_edt(~occupied) * resolution_m
            distance = np.minimum(edt, max_distance_m).astype(np.float32)
        return cls(distance, resolution_m, origin_xy_m[0], origin_xy_m[1], max_distance_m, known)

    def is_known(self, x_m: NDArray[np.float64], y_m: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Whether the cells holding the points are known (all inside ones, without a
        known mask); points outside the field are unknown."""
        res = self.resolution_m
        cols = np.floor((np.asarray(x_m) - self.origin_x_m) / res).astype(np.int64)
        rows = np.floor((np.asarray(y_m) - self.origin_y_m) / res).astype(np.int64)
        h, w = self.distance_m.shape
        inside = (rows >= 0) & (cols >= 0) & (rows < h) & (cols < w)
        if self.known is None:
            return np.asarray(inside, dtype=np.bool_)
        out = np.zeros(inside.shape, dtype=np.bool_)
        out[inside] = self.known[rows[inside], cols[inside]]
        return out

    def lookup(
        self, x_m: NDArray[np.float64], y_m: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Distance [m] and its gradient (d/dx, d/dy) at map points, bilinearly
        interpolated between cell centres; points outside the field read the cap with a
        zero gradient."""
        res = self.resolution_m
        u = (np.asarray(x_m) - self.origin_x_m) / res - 0.5  # column coordinate of centres
        v = (np.asarray(y_m) - self.origin_y_m) / res - 0.5
        rows, cols = self.distance_m.shape
        c0 = np.floor(u).astype(np.int64)
        r0 = np.floor(v).astype(np.int64)
        inside = (c0 >= 0) & (r0 >= 0) & (c0 < cols - 1) & (r0 < rows - 1)
        d = np.full(u.shape, self.max_distance_m)
        gx = np.zeros(u.shape)
        gy = np.zeros(u.shape)
        if inside.any():
            ci, ri = c0[inside], r0[inside]
            fu, fv = u[inside] - ci, v[inside] - ri
            f = self.distance_m
            d00, d01 = f[ri, ci], f[ri, ci + 1]
            d10, d11 = f[ri + 1, ci], f[ri + 1, ci + 1]
            d[inside] = (
                d00 * (1 - fu) * (1 - fv)
                + d01 * fu * (1 - fv)
                + d10 * (1 - fu) * fv
                + d11 * fu * fv
            )
            gx[inside] = ((d01 - d00) * (1 - fv) + (d11 - d10) * fv) / res
            gy[inside] = ((d10 - d00) * (1 - fu) + (d11 - d01) * fu) / res
        return d, gx, gy


@dataclass(frozen=True)
class PointMatch:
    """The result of :func:`match_points`.

    Attributes:
        pose: the MAP pose (map frame).
        covariance: (3, 3) its covariance over (x [m], y [m], theta [rad]).
        information: (3, 3) the information the points alone carry about the pose (the
            Gauss-Newton Hessian without the prior): near-singular along a direction the
            scan cannot observe (a lone wall, a corridor).
        rms_m: [m] RMS distance of the inlier points to the map at the pose.
        inlier_fraction: share of points within ``inlier_m`` of a wall at the pose.
        points: how many points took part.
        iterations: Gauss-Newton iterations run.
    """

    pose: Pose2D
    covariance: NDArray[np.float64]
    information: NDArray[np.float64]
    rms_m: float
    inlier_fraction: float
    points: int
    iterations: int


@dataclass(frozen=True)
class MatchParams:
    """Attributes:
    sigma_m: [m] the std of a point's distance to its wall (camera range noise and the
        grid's quantisation; docs/vision.md measures 3-5 cm near the robot).
    huber_m: [m] beyond this a point's weight falls as 1/distance.
    gate_m: [m] a point farther than this from any wall (at the current iterate) takes no
        part: it sees what the map does not hold (a part of the room not mapped yet, a
        phantom, furniture moved); without the gate such points all pull the pose toward
        the nearest mapped wall.
    correlation: the points of one scan are not independent (one segmentation, one
        calibration): their information is divided by this.
    inlier_m: [m] a point this close to a wall counts as an inlier.
    max_iterations: Gauss-Newton iterations at most.
    min_points: fewer points than this: no match.
    """

    sigma_m: float = 0.04
    huber_m: float = 0.06
    gate_m: float = 0.12
    correlation: float = 8.0
    inlier_m: float = 0.08
    max_iterations: int = 6
    min_points: int = 8


def match_points(
    points_robot_m: NDArray[np.float64],
    walls: WallField,
    prior: Pose2D,
    prior_covariance: NDArray[np.float64],
    params: MatchParams | None = None,
    origins_robot_m: NDArray[np.float64] | None = None,
) -> PointMatch | None:
    """The pose that puts ``points_robot_m`` (N, 2, robot frame) on the map's walls,
    given a prior pose and its covariance (3, 3); None with too few points.
    ``origins_robot_m`` (N, 2 or 1, 2): where the rays that saw them start (the camera),
    so a point is never matched to the far face of a wall.

    Minimises ``Σ ρ(r_i / σ)² / correlation + (ξ - ξ0)ᵀ P0⁻¹ (ξ - ξ0)`` over ξ = (x, y, θ),
    r_i the point's distance to its nearest wall along that wall's normal
    (:class:`~floorbot.localization.walls.WallField`), ρ Huber's: the iterated EKF update
    for a measurement "these points lie on walls" (point-to-line ICP with a prior). The
    returned covariance is the inverse of the final Gauss-Newton Hessian.

    Which points take part is decided at the prior pose: those in cells the map knows.
    A point where the map knows nothing (in a room not mapped yet) would be pulled to the
    nearest mapped wall. At each iteration a point farther than ``gate_m`` from any wall
    cell takes no part (a phantom, furniture moved).
    """
    p = params or MatchParams()
    pts = np.asarray(points_robot_m, dtype=np.float64).reshape(-1, 2)
    if len(pts) < p.min_points or not walls.has_walls:
        return None
    c0, s0 = math.cos(prior.theta_rad), math.sin(prior.theta_rad)
    known = walls.known_at(
        prior.x_m + c0 * pts[:, 0] - s0 * pts[:, 1], prior.y_m + s0 * pts[:, 0] + c0 * pts[:, 1]
    )
    pts = pts[known]
    rays = None
    if origins_robot_m is not None:
        rays = np.broadcast_to(
            np.asarray(origins_robot_m, dtype=np.float64).reshape(-1, 2), (len(known), 2)
        )
        rays = pts - rays[known]
    if len(pts) < p.min_points:
        return None
    prior_info = np.linalg.inv(prior_covariance)
    xi0 = np.array(prior, dtype=np.float64)
    xi = xi0.copy()
    scale = 1.0 / (p.sigma_m**2 * p.correlation)
    hessian = prior_info
    information = np.zeros((3, 3))
    iterations = 0
    for iterations in range(1, p.max_iterations + 1):  # noqa: B007 (reported)
        c, s = math.cos(xi[2]), math.sin(xi[2])
        wx = xi[0] + c * pts[:, 0] - s * pts[:, 1]
        wy = xi[1] + s * pts[:, 0] + c * pts[:, 1]
        vx = vy = None
        if rays is not None:
            vx = c * rays[:, 0] - s * rays[:, 1]
            vy = s * rays[:, 0] + c * rays[:, 1]
        r, gx, gy, dist = walls.residuals(wx, wy, view_x=vx, view_y=vy)
        # d(world point)/d(theta)
        dx_dt = -s * pts[:, 0] - c * pts[:, 1]
        dy_dt = c * pts[:, 0] - s * pts[:, 1]
        jac = np.stack([gx, gy, gx * dx_dt + gy * dy_dt], axis=1)
        ar = np.abs(r)
        weight = np.where(ar <= p.huber_m, 1.0, p.huber_m / np.maximum(ar, 1e-9))
        weight = np.where(dist > p.gate_m, 0.0, weight)  # no wall near: no pull
        wj = jac * (weight * scale)[:, None]
        information = wj.T @ jac
        hessian = information + prior_info
        delta_prior = xi - xi0
        delta_prior[2] = math.remainder(delta_prior[2], math.tau)
        gradient = wj.T @ r + prior_info @ delta_prior
        try:
            step = -np.linalg.solve(hessian, gradient)
        except np.linalg.LinAlgError:
            return None
        step[2] = float(np.clip(step[2], -0.1, 0.1))
        step[:2] = np.clip(step[:2], -0.1, 0.1)
        xi = xi + step
        if abs(step[0]) < 5e-4 and abs(step[1]) < 5e-4 and abs(step[2]) < 5e-4:
            break
    c, s = math.cos(xi[2]), math.sin(xi[2])
    wx = xi[0] + c * pts[:, 0] - s * pts[:, 1]
    wy = xi[1] + s * pts[:, 0] + c * pts[:, 1]
    vx = vy = None
    if rays is not None:
        vx = c * rays[:, 0] - s * rays[:, 1]
        vy = s * rays[:, 0] + c * rays[:, 1]
    r, _, _, dist = walls.residuals(wx, wy, view_x=vx, view_y=vy)
    inliers = (dist <= p.gate_m) & (np.abs(r) <= p.inlier_m)
    rms = float(np.sqrt(np.mean(r[inliers] ** 2))) if inliers.any() else math.inf
    covariance = np.linalg.inv(hessian)
    return PointMatch(
        Pose2D(float(xi[0]), float(xi[1]), float(xi[2])),
        0.5 * (covariance + covariance.T),
        0.5 * (information + information.T),
        rms,
        float(inliers.mean()),
        len(pts),
        iterations,
    )
