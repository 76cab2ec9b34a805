"""Which board views to take, and when there are enough: ROS camera_calibration's coverage
bars, OpenCV interactive-calibration's steady-view auto-capture, and the stated rule.

Coverage, as ROS camera_calibration computes it (``calibrator.py``: ``get_parameters``,
``compute_goodenough``): each view is described by X and Y, the mean corner position with
the image shrunk by half the board's apparent size all round; Size, √(board area / image
area); and Skew, 2 × |90° − the angle at the board's top-right outer corner| [rad],
capped at 1. A bar is the range of a parameter over the views taken divided by its full
range (0.7, 0.7, 0.4, 0.5), capped at 1; for Size and Skew the range starts at 0 (a small
or square-on board earns nothing). A view within an L1 distance of 0.2 of one already
taken adds nothing and is not taken.

Auto-capture, as OpenCV's interactive-calibration does it: a view is taken when the board
has moved less than the image diagonal / 20 for about 0.8 s (a steady hand), is sharp
(variance of the Laplacian over the board, the usual focus measure) and is no
near-duplicate.

The "enough" rule (shown live with what still fails): at least 10 views; 1.96 σ / value
below 5 % for fx, fy, cx and cy (OpenCV's interactive-calibration criterion); RMS below
0.5 px; every bar full.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.intrinsics import BoardView, IntrinsicsCalibration

F64 = NDArray[np.float64]

BAR_NAMES = ("X", "Y", "Size", "Skew")
BAR_RANGES = (0.7, 0.7, 0.4, 0.5)
DUPLICATE_L1 = 0.2
ENOUGH_VIEWS = 10
ENOUGH_RELATIVE = 0.05
ENOUGH_RMS_PX = 0.5
STEADY_S = 0.8
BLUR_MIN_VARIANCE = 50.0
"""Variance of the Laplacian [grey levels²] below which a view is too blurred."""

ViewParameters = tuple[float, float, float, float]


def view_parameters(view: BoardView) -> ViewParameters:
    """(X, Y, Size, Skew) of a view, each in 0..1 (module docstring)."""
    width, height = view.size_px
    up_left, up_right, down_right, down_left = view.outline_px
    a = up_right - up_left
    b = down_right - up_right
    c = down_left - down_right
    p, q = b + c, a + b
    area = abs(float(p[0] * q[1] - p[1] * q[0])) / 2.0
    border = math.sqrt(area)
    xs, ys = view.image_points[:, 0], view.image_points[:, 1]
    p_x = min(1.0, max(0.0, (float(np.mean(xs)) - border / 2) / max(1.0, width - border)))
    p_y = min(1.0, max(0.0, (float(np.mean(ys)) - border / 2) / max(1.0, height - border)))
    p_size = math.sqrt(area / (width * height))
    ab, cb = up_left - up_right, down_right - up_right
    cosine = float(np.dot(ab, cb) / (np.linalg.norm(ab) * np.linalg.norm(cb)))
    skew = min(1.0, 2.0 * abs(math.pi / 2.0 - math.acos(max(-1.0, min(1.0, cosine)))))
    return p_x, p_y, p_size, skew


@dataclass(frozen=True)
class Bar:
    """One coverage bar: the parameter's name, the range covered and the progress 0..1."""

    name: str
    low: float
    high: float
    progress: float


def coverage(params: Sequence[ViewParameters]) -> tuple[Bar, ...]:
    """The four bars for the views taken (module docstring)."""
    if not params:
        return tuple(Bar(n, 0.0, 0.0, 0.0) for n in BAR_NAMES)
    array = np.asarray(params, dtype=np.float64)
    low = array.min(axis=0)
    high = array.max(axis=0)
    low[2:] = 0.0  # a small or square-on board earns nothing
    return tuple(
        Bar(name, float(lo), float(hi), min(1.0, float(hi - lo) / r))
        for name, lo, hi, r in zip(BAR_NAMES, low, high, BAR_RANGES, strict=True)
    )


def is_near_duplicate(params: ViewParameters, taken: Sequence[ViewParameters]) -> bool:
    """True when ``params`` is within L1 :data:`DUPLICATE_L1` of a view already taken."""
    return any(
        sum(abs(a - b) for a, b in zip(params, t, strict=True)) <= DUPLICATE_L1 for t in taken
    )


def sharpness(image_bgr: NDArray[np.uint8], view: BoardView) -> float:
    """Variance of the Laplacian over the board's bounding box [grey levels²]."""
    grey = image_bgr if image_bgr.ndim == 2 else cv2.cvtColor(image_bgr, cv2.COLOR_BGR2GRAY)
    x0, y0 = np.floor(view.image_points.min(axis=0)).astype(int)
    x1, y1 = np.ceil(view.image_points.max(axis=0)).astype(int)
    h, w = grey.shape[:2]
    patch = grey[max(0, y0) : min(h, y1 + 1), max(0, x0) : min(w, x1 + 1)]
    if patch.size < 9:
        return 0.0
    return float(cv2.Laplacian(patch, cv2.CV_64F).var())


def enough_failures(
    views: int, calibration: IntrinsicsCalibration | None, bars: Sequence[Bar]
) -> list[str]:
    """What still keeps the views from being enough (empty: enough), one line each."""
    out: list[str] = []
    if views < ENOUGH_VIEWS:
        out.append(f"views: {views} of at least {ENOUGH_VIEWS}")
    if calibration is None:
        out.append("no solution yet")
    else:
        for name in ("fx", "fy", "cx", "cy"):
            relative = calibration.relative_uncertainty(name)
            if not relative < ENOUGH_RELATIVE:
                out.append(
                    f"{name}: 1.96σ/value = {100 * relative:.1f} % (needs < "
                    f"{100 * ENOUGH_RELATIVE:.0f} %)"
                )
        if not calibration.rms_px < ENOUGH_RMS_PX:
            out.append(f"RMS {calibration.rms_px:.2f} px (needs < {ENOUGH_RMS_PX} px)")
    for bar in bars:
        if bar.progress < 1.0:
            out.append(f"{bar.name} bar at {100 * bar.progress:.0f} %")
    return out


@dataclass(frozen=True)
class CaptureDecision:
    """What the capture gate made of a frame: ``take`` it or not, and why (for the page)."""

    take: bool
    reason: str
    params: ViewParameters | None = None


class CaptureGate:
    """Auto-capture of steady, sharp, new views (module docstring).

    Args:
        steady_s: [s] how long the board must stay put.
        min_sharpness: [grey levels²] variance of the Laplacian below which it is blurred.
    """

    def __init__(
        self, steady_s: float = STEADY_S, min_sharpness: float = BLUR_MIN_VARIANCE
    ) -> None:
        self.steady_s = steady_s
        self.min_sharpness = min_sharpness
        self._anchor: F64 | None = None
        self._since_s = 0.0
        self._armed = True  # False right after a capture, until the board moves

    def offer(
        self,
        now_s: float,
        image_bgr: NDArray[np.uint8],
        view: BoardView | str,
        taken: Sequence[ViewParameters],
    ) -> CaptureDecision:
        """Consider one frame at time ``now_s`` [s] with its detection (or the reason none)."""
        if isinstance(view, str):
            self._anchor = None
            self._armed = True
            return CaptureDecision(False, view)
        width, height = view.size_px
        limit = math.hypot(width, height) / 20.0
        corners = view.outline_px
        if self._anchor is None or self._anchor.shape != corners.shape:
            self._anchor, self._since_s = corners, now_s
            return CaptureDecision(False, "hold the board still")
        moved = float(np.linalg.norm(corners - self._anchor, axis=1).max())
        if moved >= limit:
            self._anchor, self._since_s = corners, now_s
            self._armed = True
            return CaptureDecision(False, "hold the board still")
        if not self._armed:
            return CaptureDecision(False, "taken: move the board to a new place or angle")
        if now_s - self._since_s < self.steady_s:
            return CaptureDecision(False, "hold the board still")
        params = view_parameters(view)
        if sharpness(image_bgr, view) < self.min_sharpness:
            return CaptureDecision(False, "blurred: hold still, or add light", params)
        if is_near_duplicate(params, taken):
            self._armed = False
            return CaptureDecision(
                False, "like a view already taken: move or tilt the board", params
            )
        self._armed = False
        return CaptureDecision(True, "taken", params)
