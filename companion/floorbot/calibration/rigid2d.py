"""Rigid motions of the floor plane, as the calibration chains them: a
:class:`~floorbot.geometry.Pose2D` (x, y [m], θ [rad] CCW) read as the map of a point p of
its own frame to ``R(θ) p + (x, y)``."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from floorbot.geometry import Pose2D

F64 = NDArray[np.float64]
Rigid = Pose2D


def compose(a: Rigid, b: Rigid) -> Rigid:
    """a ∘ b: first b, then a."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return Pose2D(a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2])


def inverse(a: Rigid) -> Rigid:
    """a⁻¹."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return Pose2D(-(c * a[0] + s * a[1]), -(-s * a[0] + c * a[1]), -a[2])


def apply(a: Rigid, points: ArrayLike) -> F64:
    """a applied to points (N, 2) [m]."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    c, s = math.cos(a[2]), math.sin(a[2])
    return np.asarray(p @ np.array([[c, s], [-s, c]]) + [a[0], a[1]], dtype=np.float64)


def nearest_turn(angle_rad: float, near_rad: float, period_rad: float) -> float:
    """``angle_rad`` plus the multiple of ``period_rad`` that brings it nearest ``near_rad``
    (a square's turn is known modulo 90°)."""
    return angle_rad + period_rad * round((near_rad - angle_rad) / period_rad)


def mean_rigid(motions: Sequence[Rigid]) -> Rigid:
    """The mean of nearby rigid motions (angles averaged on the circle)."""
    a = np.asarray(motions, dtype=np.float64)
    angle = math.atan2(float(np.mean(np.sin(a[:, 2]))), float(np.mean(np.cos(a[:, 2]))))
    base = float(a[0, 2])
    angle = nearest_turn(angle, base, math.tau)
    return Pose2D(float(np.mean(a[:, 0])), float(np.mean(a[:, 1])), angle)


def fit_rigid(source: ArrayLike, target: ArrayLike) -> Pose2D:
    """The rigid motion P minimising Σ |P(source_i) − target_i|² (2-D Kabsch): points
    (N, 2) [m], N ≥ 2 (or one point only shifts)."""
    src = np.asarray(source, dtype=np.float64).reshape(-1, 2)
    dst = np.asarray(target, dtype=np.float64).reshape(-1, 2)
    cs, cd = src.mean(axis=0), dst.mean(axis=0)
    a, b = src - cs, dst - cd
    angle = math.atan2(float(np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])), float(np.sum(a * b)))
    c, s = math.cos(angle), math.sin(angle)
    shift = cd - np.array([c * cs[0] - s * cs[1], s * cs[0] + c * cs[1]])
    return Pose2D(float(shift[0]), float(shift[1]), angle)
