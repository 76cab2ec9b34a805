"""The rays of the synthetic camera's pixels, cached per camera and per mount rotation.

Frames: camera OpenCV (x right, y down, z forward); world x, y [m] on the floor, z up [m].
Images are flattened row-major: pixel (u, v) is index ``v * W + u``.

The camera's rotation splits into a turn about the world z axis and a fixed rest,
``R_world_cam = Rz(yaw) @ rest`` (the rest holds tilt, roll and the mount; the yaw changes
as the robot turns and the servo pans). For a fixed rest every pixel's ray has a constant
horizontal direction relative to the yaw (its azimuth) and a constant slope (height
gained per horizontal metre), so both are computed once per camera and rest
(:class:`ViewGeometry`); a frame only moves and turns them. Pixels are grouped by azimuth
into bins :data:`BIN_PITCH_PX` pixels wide, the directions the raster is marched along.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import Intrinsics

BIN_PITCH_PX = 0.5
"""Width of an azimuth bin [px at the principal point]: vertical edges are placed to a
quarter pixel."""
_STEEP_SLOPE = 1e9
"""Slope given to rays that point straight up or down (no horizontal component)."""
_UNDISTORT = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-15)


@dataclass(frozen=True, eq=False)
class PixelRays:
    """The camera-frame ray of every pixel of the distorted image, row-major.

    Attributes:
        width_px, height_px: image size [px].
        rays: (N, 3) undistorted normalised coordinates ``(x, y, 1)``: where the lens
            puts that direction is the pixel's centre (cv2.projectPoints to 1e-12 px).
        radius: (N,) distance of the pixel from the principal point over the largest
            such distance in the image (0..1), for vignetting.
        views, gains: caches of the view geometries and the sensor gains
            (:func:`floorbot.sim.render.shading.sensor_gain`) of these rays.
    """

    width_px: int
    height_px: int
    rays: NDArray[np.float64]
    radius: NDArray[np.float32]
    views: list[ViewGeometry] = field(default_factory=list, repr=False)
    gains: dict[tuple[float, float], NDArray[np.float32]] = field(default_factory=dict, repr=False)


@functools.lru_cache(maxsize=8)
def pixel_rays(intrinsics: Intrinsics) -> PixelRays:
    """The rays of every pixel (cached per intrinsics).

    OpenCV's undistortion is iterated to convergence (its default five iterations leave up
    to 4 px of error at the corners of a strongly distorted wide-angle image). Like
    cv2.projectPoints, the skew of K is ignored.
    """
    w, h = intrinsics.width_px, intrinsics.height_px
    u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    pixels = np.stack([u.ravel(), v.ravel()], axis=1).reshape(-1, 1, 2)
    undistorted = cv2.undistortPoints(pixels, intrinsics.K, intrinsics.D, None, None, None,
                                      _UNDISTORT)  # fmt: skip
    normalised = np.asarray(undistorted, dtype=np.float64).reshape(-1, 2)
    rays = np.column_stack([normalised, np.ones(len(normalised))])
    radius = np.hypot(u.ravel() - intrinsics.cx, v.ravel() - intrinsics.cy)
    radius /= max(float(radius.max()), 1e-9)
    return PixelRays(w, h, rays, radius.astype(np.float32))


def split_yaw(rotation: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
    """``rotation = Rz(yaw) @ rest``: the yaw [rad] of the optical axis (of the image's
    right-hand axis + 90° when the camera looks straight up or down) and the rest."""
    axis = rotation[:, 2]
    if math.hypot(axis[0], axis[1]) > 1e-6:
        yaw = math.atan2(axis[1], axis[0])
    else:
        yaw = math.atan2(rotation[1, 0], rotation[0, 0]) + 0.5 * math.pi
    c, s = math.cos(yaw), math.sin(yaw)
    unturn = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    return yaw, unturn @ rotation


@dataclass(frozen=True, eq=False)
class ViewGeometry:
    """Per-pixel ray geometry for one camera and one rest rotation (see the module doc).

    Attributes:
        rest: the rotation left after removing the yaw.
        slope: (N,) height gained per horizontal metre along the pixel's ray.
        cos_az, sin_az: (N,) the ray's horizontal direction relative to the yaw.
        stretch: (N,) 3-D distance per horizontal metre, ``sqrt(1 + slope²)``.
        slope32: the slope in float32.
        pixel_bin: (N,) the pixel's azimuth bin.
        bin_cos, bin_sin: (bins,) each bin's direction relative to the yaw.
        bin_slope_min, bin_slope_max: (bins,) the slopes of the bin's pixels.
    """

    rest: NDArray[np.float64]
    slope: NDArray[np.float64]
    cos_az: NDArray[np.float32]
    sin_az: NDArray[np.float32]
    stretch: NDArray[np.float32]
    slope32: NDArray[np.float32]
    pixel_bin: NDArray[np.int64]
    bin_cos: NDArray[np.float64]
    bin_sin: NDArray[np.float64]
    bin_slope_min: NDArray[np.float64]
    bin_slope_max: NDArray[np.float64]
    _tables: dict[int, NDArray[np.float32]] = field(default_factory=dict, repr=False)

    def sample_offsets(self, steps: int) -> NDArray[np.float32]:
        """(bins, steps + 1, 2): sample k of bin b at ``k * (cos, sin)`` [cells], cached."""
        table = self._tables.get(steps)
        if table is None:
            k = np.arange(steps + 1, dtype=np.float64)
            table = np.stack([np.outer(self.bin_cos, k), np.outer(self.bin_sin, k)], axis=2).astype(
                np.float32
            )
            self._tables.clear()
            self._tables[steps] = table
        return table


def view_geometry(rays: PixelRays, fx_px: float, rest: NDArray[np.float64]) -> ViewGeometry:
    """The geometry for ``rest`` (cached on ``rays``, the last four rests)."""
    for view in rays.views:
        if float(np.abs(view.rest - rest).max()) <= 1e-12:
            return view
    view = _build_view(rays, fx_px, rest)
    rays.views.insert(0, view)
    del rays.views[4:]
    return view


def _build_view(rays: PixelRays, fx_px: float, rest: NDArray[np.float64]) -> ViewGeometry:
    world = rays.rays @ rest.T
    horizontal = np.hypot(world[:, 0], world[:, 1])
    flat = horizontal < 1e-12
    safe = np.where(flat, 1.0, horizontal)
    slope = np.where(flat, np.sign(world[:, 2]) * _STEEP_SLOPE, world[:, 2] / safe)
    cos_az = np.where(flat, 1.0, world[:, 0] / safe)
    sin_az = np.where(flat, 0.0, world[:, 1] / safe)
    pitch_rad = BIN_PITCH_PX / fx_px
    index = np.rint(np.arctan2(sin_az, cos_az) / pitch_rad).astype(np.int64)
    bins, pixel_bin = np.unique(index, return_inverse=True)
    order = np.argsort(pixel_bin, kind="stable")
    starts = np.searchsorted(pixel_bin[order], np.arange(len(bins)))
    sorted_slope = slope[order]
    return ViewGeometry(
        rest=rest.copy(),
        slope=slope,
        cos_az=cos_az.astype(np.float32),
        sin_az=sin_az.astype(np.float32),
        stretch=np.sqrt(1.0 + slope * slope).astype(np.float32),
        slope32=slope.astype(np.float32),
        pixel_bin=pixel_bin.astype(np.int64),
        bin_cos=np.cos(bins * pitch_rad),
        bin_sin=np.sin(bins * pitch_rad),
        bin_slope_min=np.minimum.reduceat(sorted_slope, starts),
        bin_slope_max=np.maximum.reduceat(sorted_slope, starts),
    )
