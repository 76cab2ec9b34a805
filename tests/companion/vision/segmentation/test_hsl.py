"""HSL conversion (OpenCV's HLS: channel order H, L, S)."""

from __future__ import annotations

import numpy as np
import pytest

from floorbot.vision.segmentation.hsl import hls_from_bgr01, hls_from_bgr01_direct

# (B, G, R) in [0, 1] → (H [deg], L, S)
KNOWN = [
    ((0.0, 0.0, 1.0), (0.0, 0.5, 1.0)),  # red
    ((0.0, 1.0, 0.0), (120.0, 0.5, 1.0)),  # green
    ((1.0, 0.0, 0.0), (240.0, 0.5, 1.0)),  # blue
    ((0.0, 1.0, 1.0), (60.0, 0.5, 1.0)),  # yellow
    ((0.5, 0.5, 0.5), (0.0, 0.5, 0.0)),  # grey: no hue, no saturation
    ((150 / 255, 165 / 255, 185 / 255), (25.714285, 0.656863, 0.2)),  # beige floor
    ((0.2, 0.2, 0.6), (0.0, 0.4, 0.5)),  # dark red, L < 0.5 branch of S
]


@pytest.mark.parametrize(("bgr", "hls"), KNOWN)
def test_opencv_hls_channel_order_and_ranges(
    bgr: tuple[float, float, float], hls: tuple[float, float, float]
) -> None:
    pixel = np.array([[bgr]], dtype=np.float32)
    np.testing.assert_allclose(hls_from_bgr01(pixel)[0, 0], hls, atol=1e-4)
    np.testing.assert_allclose(hls_from_bgr01_direct(pixel)[0, 0], hls, atol=1e-4)


def test_opencv_hls_equals_the_documented_formula(rng: np.random.Generator) -> None:
    bgr = rng.random((40, 50, 3)).astype(np.float32)
    fast, direct = hls_from_bgr01(bgr), hls_from_bgr01_direct(bgr)
    np.testing.assert_allclose(fast[..., 1:], direct[..., 1:], atol=1e-5)
    hue_error = np.abs(fast[..., 0] - direct[..., 0])
    hue_error = np.minimum(hue_error, 360.0 - hue_error)
    assert float(hue_error.max()) < 1e-2
