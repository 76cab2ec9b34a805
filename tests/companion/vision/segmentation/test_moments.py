"""Local moments (seed 002 M1, M2): raw-moment identity, fast vs direct, interpolation."""

from __future__ import annotations

import numpy as np
import pytest

from floorbot.vision import ParamsError, central_m4_from_raw, local_moments, local_moments_direct
from floorbot.vision.segmentation.interpolation import upsample_linear, upsample_linear_direct
from floorbot.vision.segmentation.moments import (
    check_window,
    grid_moments,
    grid_shape,
    window_counts,
)


def test_raw_moment_identity_equals_direct_central_moment_on_random_windows(
    rng: np.random.Generator,
) -> None:
    image = rng.integers(0, 256, (50, 70)).astype(np.float64)
    for _ in range(200):
        r0, c0 = rng.integers(0, 40), rng.integers(0, 60)
        window = image[r0 : r0 + rng.integers(1, 11), c0 : c0 + rng.integers(1, 11)]
        x = window.ravel() - 128.0  # the shift the fast path uses
        raw = [np.array([np.mean(x**p)]) for p in (1, 2, 3, 4)]
        direct = np.mean((x - x.mean()) ** 4)
        via_raw = central_m4_from_raw(*raw)[0]
        assert via_raw == pytest.approx(direct, rel=1e-9, abs=1e-6)


def test_raw_moment_identity_is_clamped_at_zero() -> None:
    e1 = np.array([3.0])
    # A uniform window whose E[x⁴] lost a rounding bit: never a negative moment.
    m4 = central_m4_from_raw(e1, e1**2, e1**3, e1**4 - 1e-9)
    assert m4[0] == 0.0


@pytest.mark.parametrize(
    ("shape", "step", "window"),
    [
        ((60, 80), 4, 12),
        ((61, 83), 4, 20),  # partial blocks at the bottom and right edges
        ((37, 29), 3, 9),
        ((21, 20), 1, 5),  # every pixel
        ((50, 70), 2, 2),  # window of one block
        ((33, 47), 5, 15),
    ],
)
def test_fast_moments_equal_direct_transcription(
    rng: np.random.Generator, shape: tuple[int, int], step: int, window: int
) -> None:
    image = rng.integers(0, 256, (*shape, 3), dtype=np.uint8)
    image[5:20, 3:15] = (200, 40, 90)  # a uniform patch: cancellation-prone windows
    mu, m4 = local_moments(image, window, step)
    mu_d, m4_d = local_moments_direct(image, window, step)
    assert mu.shape == mu_d.shape == (*grid_shape(*shape, step), 3)
    np.testing.assert_allclose(mu, mu_d, rtol=0, atol=1e-4)
    # float32 block means: a few hundred levels⁴ at worst, against values up to ~1e8.
    np.testing.assert_allclose(m4, m4_d, rtol=1e-6, atol=300.0)


def test_single_channel_moments(rng: np.random.Generator) -> None:
    channel = rng.integers(0, 256, (40, 48), dtype=np.uint8)
    mu, m4 = local_moments(channel, 12, 4)
    mu_d, m4_d = local_moments_direct(channel, 12, 4)
    assert mu.shape == (10, 12)
    np.testing.assert_allclose(mu, mu_d, atol=1e-4)
    np.testing.assert_allclose(m4, m4_d, rtol=1e-6, atol=300.0)


def test_uniform_image_has_zero_moment() -> None:
    image = np.full((24, 32, 3), (0, 77, 255), dtype=np.uint8)
    mu, m4 = local_moments(image, 12, 4)
    np.testing.assert_allclose(mu, np.broadcast_to([0.0, 77.0, 255.0], mu.shape), atol=1e-9)
    assert float(m4.max()) <= 1.0  # exact up to float32 rounding, against 255⁴ ≈ 4e9


def test_step_edge_gives_the_two_point_moment() -> None:
    # Columns 0..5 are 0, 6..11 are 80. At col 4 (step 1, window 5) the window holds cols
    # 2..6: 4 zeros, 1 eighty, so p = 1/5 and m = p(1−p)(1−3p+3p²)·d⁴ (two-point law).
    image = np.zeros((12, 12), dtype=np.uint8)
    image[:, 6:] = 80
    mu, m4 = local_moments(image, 5, 1)
    p, d = 0.2, 80.0
    assert mu[6, 4] == pytest.approx(p * d)
    assert m4[6, 4] == pytest.approx(p * (1 - p) * (1 - 3 * p + 3 * p * p) * d**4, rel=1e-6)
    assert m4[6, 0] == 0.0  # window cols 0..2, all zero
    # Half on each side (step 2, window 6 = 3 blocks, grid col 2 covers cols 2..7): d⁴/16.
    image = np.zeros((12, 12), dtype=np.uint8)
    image[:, 5:] = 80
    mu, m4 = local_moments(image, 6, 2)
    assert m4[3, 2] == pytest.approx(d**4 / 16, rel=1e-6)


def test_strip_height_does_not_change_the_moments(rng: np.random.Generator) -> None:
    image = rng.integers(0, 256, (61, 83, 3), dtype=np.uint8)
    reference = grid_moments(image, 4, 1, strip_rows=64)
    for strip_rows in (1, 4, 7, 8, 24, 1000):
        mu, m4 = grid_moments(image, 4, 1, strip_rows=strip_rows)
        np.testing.assert_array_equal(mu, reference[0])
        np.testing.assert_array_equal(m4, reference[1])


def test_window_counts_clip_to_the_image() -> None:
    # 10 px, step 4 → blocks [0,4) [4,8) [8,10); window of 3 blocks around each.
    assert window_counts(10, 4, 1).tolist() == [8, 10, 6]


@pytest.mark.parametrize(("window", "step"), [(10, 4), (8, 4), (0, 1), (4, 0), (-3, 1)])
def test_window_must_be_an_odd_multiple_of_the_step(window: int, step: int) -> None:
    with pytest.raises(ParamsError):
        check_window(window, step)


def test_moments_reject_non_uint8() -> None:
    with pytest.raises(ParamsError, match="uint8"):
        local_moments(np.zeros((8, 8), dtype=np.float32), 3, 1)


@pytest.mark.parametrize(("shape", "step"), [((60, 80), 4), ((61, 83), 4), ((37, 29), 3)])
def test_upsample_equals_its_direct_transcription(
    rng: np.random.Generator, shape: tuple[int, int], step: int
) -> None:
    grid = rng.random((*grid_shape(*shape, step), 3))
    np.testing.assert_allclose(
        upsample_linear(grid, shape, step),
        upsample_linear_direct(grid, shape, step),
        atol=1e-6,
    )


def test_upsample_of_a_sub_rectangle_is_the_crop_of_the_full_result(
    rng: np.random.Generator,
) -> None:
    shape, step = (61, 83), 4
    grid = rng.random((*grid_shape(*shape, step), 3)).astype(np.float32)
    full = upsample_linear(grid, shape, step)
    for _ in range(50):
        r0, c0 = int(rng.integers(0, 60)), int(rng.integers(0, 82))
        r1, c1 = int(rng.integers(r0 + 1, 62)), int(rng.integers(c0 + 1, 84))
        part = upsample_linear(grid, shape, step, slice(r0, r1), slice(c0, c1))
        np.testing.assert_array_equal(part, full[r0:r1, c0:c1])


def test_grid_points_sit_at_block_centres() -> None:
    # A grid ramp g[k] = k interpolates to (y − 1.5) / 4 between the outer grid points
    # (grid point k at pixel 4k + 1.5) and holds the edge value outside them.
    grid = np.tile(np.arange(5, dtype=np.float64)[:, np.newaxis], (1, 3))
    up = upsample_linear_direct(grid, (20, 12), 4)[:, 0]
    inner = np.arange(2, 18)
    np.testing.assert_allclose(up[inner], (inner - 1.5) / 4)
    assert up[0] == up[1] == 0.0 and up[18] == up[19] == 4.0
