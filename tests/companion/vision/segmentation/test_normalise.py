"""The grid-level decisions of the moment segmenter: moment scale, step likeness,
lightness trend (floorbot.vision.segmentation.normalise), and the (M2) variance they use."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from floorbot.vision import MomentParams
from floorbot.vision.segmentation.moments import grid_central_moments, window_moments_direct
from floorbot.vision.segmentation.normalise import moment_scale, reference_cells, step_likeness
from floorbot.vision.segmentation.trend import lightness_trend, trend_stride

P = MomentParams()


def window_stats(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(variance, 4th central moment) of one window's values, as 1×1×1 grids."""
    x = values.astype(np.float64).ravel()
    d = x - x.mean()
    return np.array([[[np.mean(d**2)]]]), np.array([[[np.mean(d**4)]]])


def test_a_step_is_step_like_and_noise_and_lines_are_not(rng: np.random.Generator) -> None:
    half = np.r_[np.zeros(72), np.full(72, 80.0)]  # a window straddling a step
    third = np.r_[np.zeros(48), np.full(96, 80.0)]
    noise = rng.normal(100.0, 3.0, 144)
    line = np.r_[np.zeros(12), np.full(132, 80.0)]  # a 1-px dark line in a 12-px window
    likeness = {
        name: float(step_likeness(*window_stats(values), P)[0, 0, 0])
        for name, values in (("half", half), ("third", third), ("noise", noise), ("line", line))
    }
    assert likeness["half"] == pytest.approx(1.0)
    assert likeness["third"] == pytest.approx(0.75)  # kurtosis 1.5
    assert likeness["noise"] < 0.5  # kurtosis ≈ 3 (estimated from 144 samples: ±0.4)
    assert likeness["line"] == 0.0  # kurtosis ≈ 10


def test_the_moment_scale_follows_the_floor_and_is_bounded() -> None:
    floor = np.full((9, 32, 3), 48.0)  # 3σ⁴ of σ = 2 levels
    assert moment_scale(floor, P) == pytest.approx(P.noise_gain * 48.0)
    # a noiseless floor: the noise floor of σ = noise_floor_levels
    assert moment_scale(np.zeros((9, 32, 3)), P) == pytest.approx(P.noise_gain * 3.0)
    # a floor of strong texture: never above the seed's absolute moment_max
    assert moment_scale(np.full((9, 32, 3), 1e9), P) == P.moment_max
    # the median: a few windows on an edge do not move it
    floor[:2] = 1e7
    assert moment_scale(floor, P) == pytest.approx(P.noise_gain * 48.0)


def test_the_variance_of_the_fast_moments_equals_the_direct_one(
    rng: np.random.Generator,
) -> None:
    image = rng.integers(0, 256, (61, 83, 3), dtype=np.uint8)
    _, var, _ = grid_central_moments(image, 4, 1)
    _, var_direct, _ = window_moments_direct(image, 12, 4)
    np.testing.assert_allclose(var, var_direct, rtol=1e-6, atol=1e-3)


def grid_of(shape: tuple[int, int], lightness: np.ndarray) -> tuple[np.ndarray, ...]:
    """A uniform-grey grid (chromaticity 0) with the given lightness, fx = 1."""
    zeros = np.zeros(shape)
    return zeros, zeros.copy(), lightness, np.ones(shape)


def test_the_trend_recovers_vignetting() -> None:
    grid_hw = (60, 80)
    u = (np.arange(80) + 0.5) / 80 - 0.5
    v = (np.arange(60) + 0.5) / 60 - 0.5
    vignetting = 1.0 - 0.8 * (u[np.newaxis, :] ** 2 + v[:, np.newaxis] ** 2)  # 20 % off in corners
    a, b, lightness, fx = grid_of(grid_hw, 0.6 * vignetting)
    ref = reference_cells((240, 320), grid_hw, 4, slice(204, 240), slice(96, 224))
    sa, sb, sl, sf = (x[::2, ::2] for x in (a, b, lightness, fx))
    gain = lightness_trend(sa, sb, sl, sf, grid_hw, ref, P)
    assert trend_stride(grid_hw) == 2
    expected = vignetting / np.median(vignetting[ref])
    np.testing.assert_allclose(gain, expected, atol=0.01)


def test_the_trend_ignores_what_is_not_floor_and_does_not_extrapolate() -> None:
    grid_hw = (60, 80)
    u = (np.arange(80) + 0.5) / 80 - 0.5
    slope = np.broadcast_to(1.0 + 0.3 * u[np.newaxis, :], grid_hw)  # light from the right
    a, b, lightness, fx = grid_of(grid_hw, 0.5 * slope)
    lightness = lightness.copy()
    a[:20] = 0.8  # a coloured wall across the top third: not floor, not fitted
    lightness[:20] = 0.2
    ref = reference_cells((240, 320), grid_hw, 4, slice(204, 240), slice(96, 224))
    k = trend_stride(grid_hw)
    sa, sb, sl, sf = (x[::k, ::k] for x in (a, b, lightness, fx))
    gain = lightness_trend(sa, sb, sl, sf, grid_hw, ref, P)
    np.testing.assert_allclose(gain[20:], slope[20:] / np.median(slope[ref]), atol=0.01)
    # above the highest floor window the trend holds its value
    np.testing.assert_allclose(gain[:20], np.broadcast_to(gain[20], (20, 80)))


def test_no_trend_when_disabled_or_without_floor() -> None:
    grid_hw = (30, 40)
    a, b, lightness, fx = grid_of(grid_hw, np.full(grid_hw, 0.5))
    ref = reference_cells((120, 160), grid_hw, 4, slice(102, 120), slice(48, 112))
    off = dataclasses.replace(P, trend_range=0.0)
    np.testing.assert_array_equal(lightness_trend(a, b, lightness, fx, grid_hw, ref, off), 1.0)
    textured = np.zeros(grid_hw)  # fx 0 everywhere: no window is surely floor
    assert trend_stride(grid_hw) == 1
    gain = lightness_trend(a, b, lightness, textured, grid_hw, ref, P)
    np.testing.assert_array_equal(gain, 1.0)


def test_the_trend_wants_the_sampled_grid() -> None:
    grid_hw = (60, 80)
    a, b, lightness, fx = grid_of(grid_hw, np.full(grid_hw, 0.5))
    ref = reference_cells((240, 320), grid_hw, 4, slice(204, 240), slice(96, 224))
    with pytest.raises(ValueError, match="sampled every 2-th"):
        lightness_trend(a, b, lightness, fx, grid_hw, ref, P)


def test_reference_cells_hold_the_block_centres_inside_the_region() -> None:
    rows, cols = reference_cells((240, 320), (60, 80), 4, slice(204, 240), slice(96, 224))
    assert (rows.start, rows.stop) == (51, 60)  # centres 205.5 .. 237.5
    assert (cols.start, cols.stop) == (24, 56)
    # a region thinner than a block still has its block
    rows, _ = reference_cells((240, 320), (60, 80), 4, slice(238, 240), slice(0, 320))
    assert rows.stop - rows.start == 1
