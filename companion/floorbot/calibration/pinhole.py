"""Seed 002's pinhole camera and its floor mapping, in the seed's own terms.

The seed ("Camera calibration") writes the camera as

    [u', v', w']ᵀ = K · [[f, 0, 0, 0], [0, f, 0, 0], [0, 0, 1, 0]] · H · [x, y, z, t]ᵀ
                 = M · [x, y, z, t]ᵀ

with ``K = [[1, a·α, u0], [0, a, v0], [0, 0, 1]]`` (principal point u0, v0; aspect ratio a;
skew α: "the transform of v is a·[α, 1, 0]ᵀ"), H the scene-to-camera roto-translation
and M the 3×4 product. Multiplied out, K·diag(f, f, 1) is OpenCV's camera matrix
``[[fx, s, cx], [0, fy, cy], [0, 0, 1]]`` with fx = f, fy = a·f, s = a·α·f, cx = u0,
cy = v0 (:func:`seed_camera_matrix`, :func:`seed_intrinsics`); the seed's H is OpenCV's
[R | t] (named ``rotation``/``translation`` here, because this module's H is the floor
homography).

On the floor (z = 0) M's third column drops out and M becomes the 3×3 floor-to-image
homography (:func:`floor_homography`); the seed's closed-form inverse (S, D of its
equation 8) is that homography's inverse (:func:`seed_image_to_floor`, tested against
it). :func:`camera_on_floor_from_homography` is the plane decomposition that recovers the
camera's height, tilt and roll (and its yaw and foot point in the floor frame) from K and
a floor homography; :func:`seed_floor_to_robot` is the seed's phase-2 roto-translation T.

Frames: floor x, y [m] with z up; camera OpenCV (x right, y down, z forward); image u
right, v down [px]; undistorted pixels throughout (lens distortion is removed before).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

F64 = NDArray[np.float64]

# Camera axes (x right, y down, z forward) in a floor frame looking along +x, level.
_LEVEL_CAMERA = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


@dataclass(frozen=True)
class SeedIntrinsics:
    """The seed's intrinsic parameters: focal length f [px], principal point (u0, v0)
    [px], aspect ratio a [-] (fy / fx) and skew α [-] (K[0, 1] = a·α·f)."""

    f: float
    u0: float
    v0: float
    a: float
    alpha: float


def seed_camera_matrix(p: SeedIntrinsics) -> F64:
    """K · diag(f, f, 1) of the seed, i.e. OpenCV's 3×3 camera matrix."""
    seed_k = np.array([[1.0, p.a * p.alpha, p.u0], [0.0, p.a, p.v0], [0.0, 0.0, 1.0]])
    return np.asarray(seed_k @ np.diag([p.f, p.f, 1.0]), dtype=np.float64)


def seed_intrinsics(camera_matrix: ArrayLike) -> SeedIntrinsics:
    """The seed's (f, u0, v0, a, α) of an OpenCV camera matrix."""
    k = np.asarray(camera_matrix, dtype=np.float64)
    f = float(k[0, 0])
    a = float(k[1, 1]) / f
    return SeedIntrinsics(
        f=f, u0=float(k[0, 2]), v0=float(k[1, 2]), a=a, alpha=float(k[0, 1]) / (a * f)
    )


def projection_matrix(camera_matrix: ArrayLike, rotation: ArrayLike, translation: ArrayLike) -> F64:
    """The seed's M = K [R | t] (3×4): a scene point X maps to ``M @ [X, 1]`` [px·w'].

    ``rotation``, ``translation``: scene to camera, ``X_cam = R @ X + t`` [m].
    """
    k = np.asarray(camera_matrix, dtype=np.float64)
    rt = np.column_stack([np.asarray(rotation, np.float64), np.asarray(translation, np.float64)])
    return np.asarray(k @ rt, dtype=np.float64)


def floor_homography(m: ArrayLike) -> F64:
    """M restricted to the floor z = 0: the 3×3 floor (x, y) -> image homography (M's
    columns 1, 2 and 4)."""
    return np.asarray(np.asarray(m, dtype=np.float64)[:, [0, 1, 3]], dtype=np.float64)


def seed_image_to_floor(m: ArrayLike, uv_px: ArrayLike) -> F64:
    """The seed's closed-form inverse (equation 8): undistorted pixels (N, 2) -> floor
    points (N, 2) [m] of M's scene frame, z = 0.

    With m1..m12 the entries of M row by row, the seed solves u = u'/w', v = v'/w' for the
    two floor coordinates:

        S = (m8 − v·m12 − (v·m9 − m5)(m4 − m12·u)/(u·m9 − m1))
            / ((v·m9 − m5)(m2 − u·m10)/(u·m9 − m1) + v·m10 − m6)
        D = ((m2 − u·m10)·S + m4 − m12·u) / (u·m9 − m1)

    Substituting back shows that D is the first floor coordinate (x, M's first column) and
    S the second (y): the seed then writes T·[S, D, 0, 1]ᵀ with the two swapped, and
    divides by z', which is 0 on the floor. The sound reading, used here: (x, y) = (D, S),
    and no division (a rigid T keeps w = 1). Pixels on the horizon (a zero denominator)
    give inf or NaN, as the homography's inverse does.
    """
    mm = np.asarray(m, dtype=np.float64).reshape(3, 4)
    m1, m2, _, m4 = mm[0]
    m5, m6, _, m8 = mm[1]
    m9, m10, _, m12 = mm[2]
    uv = np.asarray(uv_px, dtype=np.float64).reshape(-1, 2)
    u, v = uv[:, 0], uv[:, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        c = u * m9 - m1
        s = (m8 - v * m12 - (v * m9 - m5) * (m4 - m12 * u) / c) / (
            (v * m9 - m5) * (m2 - u * m10) / c + v * m10 - m6
        )
        d = ((m2 - u * m10) * s + m4 - m12 * u) / c
    return np.column_stack([d, s])


def seed_floor_to_robot(alpha_rad: float, dx_m: float, dy_m: float) -> F64:
    """The seed's phase-2 T (4×4) for its angle α and translation (Δx, Δy) [m]:
    ``[[cos α, sin α, 0, Δx], [−sin α, cos α, 0, Δy], [0, 0, 1, 0], [0, 0, 0, 1]]``.

    Its 2×2 block [[a, b], [c, d]] meets the seed's conditions a² + c² = 1, b² + d² = 1,
    ab + cd = 0 for any α. Those conditions also admit reflections (det = −1), which no
    camera on a robot is; one angle admits rotations only. Note the seed's block turns a
    vector by −α: floorbot's angles are counter-clockwise, so the camera's yaw ψ in the
    robot frame is −α (:func:`floorbot.calibration.robot_frame.FloorToRobot.seed_matrix`).
    """
    c, s = math.cos(alpha_rad), math.sin(alpha_rad)
    return np.array(
        [[c, s, 0.0, dx_m], [-s, c, 0.0, dy_m], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
    )


def apply_homography(h: ArrayLike, points: ArrayLike) -> F64:
    """Points (N, 2) through a 3×3 homography (dehomogenised)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    out = (np.asarray(h, dtype=np.float64) @ np.column_stack([p, np.ones(len(p))]).T).T
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.asarray(out[:, :2] / out[:, 2:3], dtype=np.float64)


@dataclass(frozen=True)
class CameraOnFloor:
    """Where a camera is above the floor, in a floor frame F of its own: origin at the
    camera's foot point (the floor point under the optical centre), x along the optical
    axis's horizontal direction, z up. So only three numbers: the optical centre's
    ``height_m`` [m] above the floor, the optical axis pitched down by ``tilt_rad`` [rad]
    and rolled about itself by ``roll_rad`` [rad] (+ = clockwise in the image), the same
    convention as :class:`floorbot.calibration.camera.Mount`."""

    height_m: float
    tilt_rad: float
    roll_rad: float

    def rotation(self, yaw_rad: float = 0.0) -> F64:
        """Camera axes in F (columns), turned ``yaw_rad`` about z: p_F = R @ p_cam."""
        return camera_rotation(yaw_rad, self.tilt_rad, self.roll_rad)

    def floor_to_image(self, camera_matrix: ArrayLike) -> F64:
        """The floor (F) -> undistorted image homography K [r1 r2 t]."""
        r = self.rotation()
        centre = np.array([0.0, 0.0, self.height_m])
        m = projection_matrix(camera_matrix, r.T, -r.T @ centre)
        return floor_homography(m)


def camera_rotation(yaw_rad: float, tilt_rad: float, roll_rad: float) -> F64:
    """Camera axes in a z-up floor frame: yaw about z, pitch down about the camera's
    horizontal axis, roll about the optical axis (the order of
    :meth:`floorbot.calibration.camera.CameraProfile.pose_in_robot`)."""
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    roll = np.array([[cr, -sr, 0.0], [sr, cr, 0.0], [0.0, 0.0, 1.0]])
    ct, st = math.cos(tilt_rad), math.sin(tilt_rad)
    pitch = np.array([[ct, 0.0, st], [0.0, 1.0, 0.0], [-st, 0.0, ct]])
    cy, sy = math.cos(yaw_rad), math.sin(yaw_rad)
    yaw = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    return np.asarray(yaw @ pitch @ _LEVEL_CAMERA @ roll, dtype=np.float64)


def angles_of_camera_rotation(rotation: ArrayLike) -> tuple[float, float, float]:
    """(yaw, tilt, roll) [rad] of camera axes in a z-up floor frame; the inverse of
    :func:`camera_rotation` (tilt within ±90°)."""
    r = np.asarray(rotation, dtype=np.float64)
    axis = r[:, 2]
    tilt = math.asin(max(-1.0, min(1.0, -float(axis[2]))))
    yaw = math.atan2(float(axis[1]), float(axis[0]))
    rest = camera_rotation(yaw, tilt, 0.0).T @ r
    roll = math.atan2(float(rest[1, 0]), float(rest[0, 0]))
    return yaw, tilt, roll


@dataclass(frozen=True)
class PlaneDecomposition:
    """A floor homography decomposed: the camera on the floor, and where its floor frame F
    lies in the homography's floor frame W (``yaw_rad`` of F's x axis, ``foot_m`` F's
    origin, both in W)."""

    camera: CameraOnFloor
    yaw_rad: float
    foot_m: tuple[float, float]


def camera_on_floor_from_homography(
    camera_matrix: ArrayLike,
    floor_to_image: ArrayLike,
    seen_floor_point: tuple[float, float] = (0.0, 0.0),
) -> PlaneDecomposition:
    """Plane decomposition (Zhang 2000, §3.1; Hartley & Zisserman §8.8): H = λ K [r1 r2 t]
    for a floor frame W; r1, r2 are made orthonormal (the nearest rotation, by SVD) and
    the sign of λ puts ``seen_floor_point`` (W [m], a point the camera saw) in front of
    the camera.

    Raises:
        ValueError: H is singular, or puts the camera below the floor (W left-handed:
            the floor points were listed mirrored).
    """
    k = np.asarray(camera_matrix, dtype=np.float64)
    h = np.asarray(floor_to_image, dtype=np.float64)
    b = np.linalg.solve(k, h)
    scale = 0.5 * (np.linalg.norm(b[:, 0]) + np.linalg.norm(b[:, 1]))
    if not scale > 0.0 or not np.all(np.isfinite(b)):
        raise ValueError("the floor homography is singular")
    b = b / scale
    if float(b[2] @ [seen_floor_point[0], seen_floor_point[1], 1.0]) < 0.0:
        b = -b  # the seen point must be in front of the camera (z_cam > 0)
    r1, r2, t = b[:, 0], b[:, 1], b[:, 2]
    u, _, vt = np.linalg.svd(np.column_stack([r1, r2, np.cross(r1, r2)]))
    rotation = u @ vt  # world (W) -> camera, det +1
    if np.linalg.det(rotation) < 0.0:
        rotation = u @ np.diag([1.0, 1.0, -1.0]) @ vt
    centre = -rotation.T @ t
    if centre[2] <= 0.0:
        raise ValueError("the floor homography puts the camera below the floor (mirrored points)")
    yaw, tilt, roll = angles_of_camera_rotation(rotation.T)
    return PlaneDecomposition(
        CameraOnFloor(float(centre[2]), tilt, roll), yaw, (float(centre[0]), float(centre[1]))
    )
