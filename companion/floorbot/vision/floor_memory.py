"""A floor model that learns: the colours of the floor the robot has driven over.

Appearance-based obstacle detection (Ulrich & Nourbakhsh, "Appearance-Based Obstacle
Detection with Monocular Color Vision", AAAI 2000) keeps histograms of the colours of a
reference area known to be floor and calls a pixel an obstacle when its colour is rare in
them. Here the reference area is what the robot has *driven over*: when the robot stands
at a pose, its footprint is floor for sure, and the pixels that showed that footprint in
earlier frames (traced through the calibration and the pose change, see
:func:`footprint_pixels`) give the floor's colours. A rug, or a new material at a
doorway, is learnt once the robot has driven onto it; a floor whose reference strip is
patterned is judged against what the floor has been.

The model is a 3-D histogram over the segmenter's colour coordinates (a, b, L): the
chromaticity plane (C / L)(cos H, sin H) and the HSL lightness
(:mod:`floorbot.vision.segmentation.hsl`), so it keeps several floor colours at once (a
rug's ground and its diamonds, wood's planks). It forgets slowly: every update scales the
old counts by ``decay`` before adding the new ones (a half-life of ~140 updates at 0.995).

Colours are looked up on the moment grid's blocks (block means, :func:`grid_colours`),
not per pixel: the learnt model is a floor prior, the moment segmenter keeps the edges.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile
from floorbot.geometry import Pose2D
from floorbot.vision.segmentation.hsl import chromaticity_from_hls, hls_from_bgr01

F32 = NDArray[np.float32]
Bool = NDArray[np.bool_]

#: Chromaticity range covered by the histogram (C / L of indoor surfaces stays below it).
CHROMA_RANGE = 1.2


@dataclass(frozen=True)
class MemoryParams:
    """Attributes:
    chroma_bins: bins along each chromaticity axis (a, b) over ±CHROMA_RANGE: 0.15 wide.
    lightness_bins: bins along L over [0, 1]: 0.0625 wide.
    decay: the old counts' weight at each update (forget slowly).
    min_density: a colour is floor when its smoothed count reaches this share of the
        largest smoothed count (Ulrich & Nourbakhsh's bin threshold, made relative).
    min_samples: a model with fewer samples (decayed count) than this says nothing.
    """

    chroma_bins: int = 16
    lightness_bins: int = 16
    decay: float = 0.995
    min_density: float = 0.02
    min_samples: float = 200.0


def grid_colours(frame_bgr: NDArray[np.uint8], step_px: int) -> tuple[F32, F32, F32]:
    """(a, b, L) of the means of the frame's ``step_px`` × ``step_px`` blocks (the moment
    grid's blocks; the last partial blocks averaged over what they hold), each
    ceil(H / s) × ceil(W / s)."""
    h, w = frame_bgr.shape[:2]
    size = (math.ceil(w / step_px), math.ceil(h / step_px))
    small = cv2.resize(frame_bgr, size, interpolation=cv2.INTER_AREA).astype(np.float32)
    small *= np.float32(1.0 / 255.0)
    return chromaticity_from_hls(hls_from_bgr01(small), 0.05)


class FloorMemory:
    """The running histogram of floor colours (module docstring)."""

    def __init__(self, params: MemoryParams | None = None) -> None:
        self.params = params or MemoryParams()
        p = self.params
        self._counts = np.zeros((p.chroma_bins, p.chroma_bins, p.lightness_bins), np.float32)
        self._smoothed: F32 | None = None
        self.samples = 0.0

    def _bins(self, a: F32, b: F32, lightness: F32) -> NDArray[np.intp]:
        p = self.params
        scale = p.chroma_bins / (2.0 * CHROMA_RANGE)
        ia = np.clip(((a + CHROMA_RANGE) * scale).astype(np.intp), 0, p.chroma_bins - 1)
        ib = np.clip(((b + CHROMA_RANGE) * scale).astype(np.intp), 0, p.chroma_bins - 1)
        il = np.clip((lightness * p.lightness_bins).astype(np.intp), 0, p.lightness_bins - 1)
        return np.asarray((ia * p.chroma_bins + ib) * p.lightness_bins + il, dtype=np.intp)

    def update(self, a: F32, b: F32, lightness: F32) -> None:
        """Forget a little, then add the colours (arrays of one shape) as floor."""
        if a.size == 0:
            return
        self._counts *= np.float32(self.params.decay)
        self.samples *= self.params.decay
        flat = self._counts.reshape(-1)
        flat += np.bincount(self._bins(a, b, lightness).ravel(), minlength=flat.size).astype(
            np.float32
        )
        self.samples += float(a.size)
        self._smoothed = None

    @property
    def ready(self) -> bool:
        """The model has seen enough floor to say something."""
        return self.samples >= self.params.min_samples

    def floor_like(self, a: F32, b: F32, lightness: F32) -> Bool:
        """Colours (arrays of one shape) the floor has had: smoothed count ≥ min_density ×
        the largest. All False before :attr:`ready`."""
        if not self.ready:
            return np.zeros(a.shape, dtype=np.bool_)
        if self._smoothed is None:
            # a neighbouring bin counts too (a colour on a bin edge, a little more light)
            smoothed = self._counts.copy()
            for axis in range(3):
                smoothed = _box3(smoothed, axis)
            self._smoothed = smoothed
        density = self._smoothed.reshape(-1)
        threshold = np.float32(self.params.min_density * float(density.max()))
        return np.asarray(density[self._bins(a, b, lightness)] >= threshold, dtype=np.bool_)


def _box3(counts: F32, axis: int) -> F32:
    """Sum over a bin and its two neighbours along ``axis`` (zero beyond the ends)."""
    padded = np.pad(counts, [(1, 1) if k == axis else (0, 0) for k in range(3)])
    n = counts.shape[axis]
    parts = [np.take(padded, np.arange(i, i + n), axis=axis) for i in range(3)]
    return np.asarray(parts[0] + parts[1] + parts[2], dtype=np.float32)


def footprint_pixels(
    camera: CameraProfile,
    grid_hw: tuple[int, int],
    step_px: int,
    pan_rad: float,
    seen_from: Pose2D,
    now: Pose2D,
    footprint_xy_m: Sequence[tuple[float, float]],
) -> Bool:
    """The grid blocks of a frame taken at pose ``seen_from`` (camera pan ``pan_rad``) that
    show the floor now under the robot's footprint at pose ``now``.

    The footprint's corners (robot frame at ``now`` [m]) go to the world frame, into the
    robot frame at ``seen_from``, and through the calibration into that frame's image
    (:meth:`CameraProfile.floor_to_pixels`, distortion included); the polygon is filled on
    the block grid (block (k, l) centred at pixel (k·s + (s−1)/2, l·s + (s−1)/2)).

    Args:
        camera: the profile at the frame's full image size.
        grid_hw: (rows, cols) of the block grid.
        step_px: block side [px].
    """
    corners = np.asarray(footprint_xy_m, dtype=np.float64)
    c, s = math.cos(now.theta_rad), math.sin(now.theta_rad)
    world = corners @ np.array([[c, s], [-s, c]]) + np.array([now.x_m, now.y_m])
    c0, s0 = math.cos(seen_from.theta_rad), math.sin(seen_from.theta_rad)
    rel = world - np.array([seen_from.x_m, seen_from.y_m])
    local = rel @ np.array([[c0, -s0], [s0, c0]])
    pixels = camera.floor_to_pixels(local, pan_rad)
    mask = np.zeros(grid_hw, dtype=np.uint8)
    grid = (pixels - (step_px - 1) / 2.0) / step_px
    limit = 4.0 * max(grid_hw)
    if not np.all(np.abs(grid) < limit):  # NaN too: a corner behind the camera
        # (or far outside the view, where the lens model folds back): not in view
        return mask.view(np.bool_)
    cv2.fillConvexPoly(mask, np.round(grid * 16).astype(np.int32), 1, cv2.LINE_8, 4)
    return mask.view(np.bool_)
