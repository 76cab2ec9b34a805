"""HSL conversion (OpenCV's HLS: channel order H, L, S) and bicone coordinates."""

from __future__ import annotations

import numpy as np
import pytest

from floorbot.vision.color import (
    bicone_from_hls,
    bicone_from_hls_direct,
    hls_from_bgr01,
    hls_from_bgr01_direct,
)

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


def test_bicone_chroma_is_max_minus_min(rng: np.random.Generator) -> None:
    bgr = rng.random((30, 40, 3)).astype(np.float32)
    a, b, lightness = bicone_from_hls(hls_from_bgr01(bgr))
    chroma = np.hypot(a, b)
    np.testing.assert_allclose(chroma, bgr.max(axis=2) - bgr.min(axis=2), atol=1e-5)
    np.testing.assert_allclose(lightness, (bgr.max(axis=2) + bgr.min(axis=2)) / 2, atol=1e-6)


def test_bicone_fast_equals_direct_and_leaves_input_alone(rng: np.random.Generator) -> None:
    hls = hls_from_bgr01(rng.random((30, 40, 3)).astype(np.float32))
    before = hls.copy()
    fast = bicone_from_hls(hls)
    direct = bicone_from_hls_direct(hls)
    for f, d in zip(fast, direct, strict=True):
        np.testing.assert_allclose(f, d, atol=1e-5)
    np.testing.assert_array_equal(hls, before)
    one = hls[:1, :1].copy()  # a 1×1 image: its channel slices are contiguous views
    bicone_from_hls(one)
    np.testing.assert_array_equal(one, before[:1, :1])


def test_near_black_colours_are_close_in_the_bicone() -> None:
    # HLS saturation swings from 0 to 1 between these two nearly black pixels; the bicone
    # distance stays at their tiny RGB difference.
    pixels = np.array([[[0.02, 0.02, 0.02], [0.02, 0.02, 0.03]]], dtype=np.float32)
    hls = hls_from_bgr01(pixels)
    assert hls[0, 1, 2] - hls[0, 0, 2] > 0.1
    a, b, _ = bicone_from_hls(hls)
    distance = np.sqrt((a[0, 1] - a[0, 0]) ** 2 + (b[0, 1] - b[0, 0]) ** 2)
    assert distance < 0.011
