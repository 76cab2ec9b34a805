"""HSL colour coordinates for floor classification (seed 002: "converts the processed
image to HSL format").

OpenCV calls HSL "HLS" and stores the channels in the order **H, L, S**. For a float32
BGR image with values in [0, 1] (the only input used here), ``cv2.COLOR_BGR2HLS`` returns
H in degrees [0, 360), L and S in [0, 1]. (For uint8 input it would return H/2 in [0, 180)
and L, S scaled to [0, 255]; we never use that form.)

Colours are not compared in (H, L, S) itself: hue is circular and meaningless at low
chroma, and HLS saturation S is unstable near black and white (a one-level change of a
near-black pixel can swing S from 0 to 1). The HSL *bicone* fixes both: chroma
C = S·(1 − |2L − 1|) (= max − min of R, G, B) and the point (C·cos H, C·sin H, L), where a
hue difference counts in proportion to chroma.

The segmenter divides the bicone's chroma by the lightness, (a, b) = (C / L)(cos H, sin H)
(:func:`chromaticity_from_hls`): C / L = 2(max − min)/(max + min) is what the light does
not change (a surface in shade, in a vignetted corner or at dusk keeps it), while L is what
it does; the segmenter then compares lightness relative to the floor's.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

F32 = NDArray[np.float32]
F64 = NDArray[np.float64]


def hls_from_bgr01(bgr01: F32, dst: F32 | None = None) -> F32:
    """OpenCV HLS of a float32 BGR image in [0, 1]: channels (H [deg], L, S).

    ``dst``, if given, is an array of the same shape and dtype to write into.
    """
    return np.asarray(cv2.cvtColor(bgr01, cv2.COLOR_BGR2HLS, dst=dst), dtype=np.float32)


def hls_from_bgr01_direct(bgr01: NDArray[np.floating]) -> F64:
    """The HLS conversion of the OpenCV documentation (``cvtColor`` "RGB ↔ HLS"), written
    out in float64, to check :func:`hls_from_bgr01`'s channel order and ranges."""
    bgr = np.asarray(bgr01, dtype=np.float64)
    b, g, r = bgr[..., 0], bgr[..., 1], bgr[..., 2]
    vmax = np.maximum(np.maximum(r, g), b)
    vmin = np.minimum(np.minimum(r, g), b)
    diff = vmax - vmin
    lightness = (vmax + vmin) / 2.0
    grey = diff <= 0.0
    safe = np.where(grey, 1.0, diff)
    sat = np.where(
        lightness < 0.5,
        diff / np.where(grey, 1.0, vmax + vmin),
        diff / np.where(grey, 1.0, 2.0 - (vmax + vmin)),
    )
    hue = np.where(
        vmax == r,
        60.0 * (g - b) / safe,
        np.where(vmax == g, 120.0 + 60.0 * (b - r) / safe, 240.0 + 60.0 * (r - g) / safe),
    )
    hue = np.where(hue < 0.0, hue + 360.0, hue)
    sat = np.where(grey, 0.0, sat)
    hue = np.where(grey, 0.0, hue)
    return np.stack([hue, lightness, sat], axis=-1)


def chromaticity_from_hls(
    hls: F32,
    lightness_min: float,
    out: tuple[F32, F32, F32] | None = None,
    work: tuple[F32, F32, F32] | None = None,
) -> tuple[F32, F32, F32]:
    """Chromaticity plane (a, b) and lightness L of an HLS image (H [deg], L, S), float32.

    (a, b) = (C / L)(cos H, sin H) with the bicone chroma C = S·(1 − |2L − 1|) (= max −
    min of R, G, B) and L = (max + min)/2: C / L = 2(max − min)/(max + min) does not
    change when the light scales R, G and B alike (a shadow, vignetting, dusk), so a
    surface keeps its (a, b) in any light; L carries the light. Below ``lightness_min``
    the division uses ``lightness_min`` (near black the hue is noise).

    ``out`` (a, b, L) and ``work`` (three more), if given, are H×W float32 planes to
    write into; the results are ``out``.
    """
    shape = hls.shape[:2]
    a, b, lightness = (
        out if out is not None else tuple(np.empty(shape, np.float32) for _ in range(3))
    )
    hue, sat, tmp = (
        work if work is not None else tuple(np.empty(shape, np.float32) for _ in range(3))
    )
    ratio, hue, lightness = chromaticity_polar_from_hls(
        hls, lightness_min, (sat, hue, lightness), tmp
    )
    cv2.polarToCart(ratio, hue, x=a, y=b, angleInDegrees=True)
    return a, b, lightness


def chromaticity_polar_from_hls(
    hls: F32,
    lightness_min: float,
    out: tuple[F32, F32, F32] | None = None,
    tmp: F32 | None = None,
) -> tuple[F32, F32, F32]:
    """The chromaticity of :func:`chromaticity_from_hls` in polar form: (C / L, H [deg],
    L), float32. ``out`` (ratio, hue, L) and ``tmp``, if given, are H×W float32 planes."""
    shape = hls.shape[:2]
    ratio, hue, lightness = (
        out if out is not None else tuple(np.empty(shape, np.float32) for _ in range(3))
    )
    scratch = tmp if tmp is not None else np.empty(shape, np.float32)
    cv2.mixChannels([hls], [hue, lightness, ratio], [0, 0, 1, 1, 2, 2])  # ratio ← S
    _chroma_ratio(lightness, ratio, scratch, lightness_min)
    return ratio, hue, lightness


def _chroma_ratio(lightness: F32, sat: F32, tmp: F32, lightness_min: float) -> F32:
    """C / max(L, lightness_min), C = S·(1 − |2L − 1|) = 2·S·min(L, 1 − L), written into
    ``sat`` (``tmp`` is scratch). Single-channel planes only: OpenCV reads a bare float
    operand as the scalar (value, 0, 0, 0), which is the value for one channel."""
    # 2·S·min(L, 1 − L) / max(L, L_min): for L_min ≤ L ≤ ½ this is 2S.
    cv2.addWeighted(lightness, -1.0, lightness, 0.0, 1.0, dst=tmp)  # 1 − L
    cv2.min(tmp, lightness, dst=tmp)
    cv2.multiply(sat, tmp, dst=sat, scale=2.0)
    cv2.max(lightness, lightness_min, dst=tmp)
    cv2.divide(sat, tmp, dst=sat)
    return sat


def chromaticity_from_hls_direct(
    hls: NDArray[np.floating], lightness_min: float
) -> tuple[F64, F64, F64]:
    """:func:`chromaticity_from_hls` in plain float64 numpy: (C / max(L, L_min))·(cos H,
    sin H) and L."""
    h = np.asarray(hls, dtype=np.float64)
    hue_rad = np.deg2rad(h[..., 0])
    lightness = h[..., 1]
    chroma = h[..., 2] * (1.0 - np.abs(2.0 * lightness - 1.0))
    ratio = chroma / np.maximum(lightness, lightness_min)
    return ratio * np.cos(hue_rad), ratio * np.sin(hue_rad), lightness
