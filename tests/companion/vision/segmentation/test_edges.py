"""Seed 000's edge pipeline: MATLAB building blocks and the segmenter."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

from floorbot.vision import EdgeParams, ParamsError, segment_edges
from floorbot.vision.segmentation.edges import (
    fill_holes,
    otsu_level,
    prewitt_edges,
    rank_filter,
    remove_small_objects,
)

from .. import testframes as tf
from ..conftest import SMALL_SHAPE, iou


def test_prewitt_step_response_is_half_the_step() -> None:
    # MATLAB scales Prewitt by 1/6: a step of d (in [0, 1]) gives d/2 on both sides of it.
    gray = np.zeros((9, 10), dtype=np.uint8)
    gray[:, 5:] = 102  # d = 0.4
    loose = prewitt_edges(gray, threshold=0.19, thinning=False)
    assert loose[:, 4:6].all() and not loose[:, :4].any() and not loose[:, 6:].any()
    assert not prewitt_edges(gray, threshold=0.21, thinning=False).any()
    thin = prewitt_edges(gray, threshold=0.19, thinning=True)
    # Equal magnitudes on both sides: MATLAB's rule (left < b, right ≤ b) keeps the left.
    assert thin[:, 4].all() and not thin[:, 5].any()


def test_otsu_level_separates_two_modes(rng: np.random.Generator) -> None:
    gray = np.where(rng.random((40, 40)) < 0.5, 60, 200).astype(np.uint8)
    assert 60 / 255 <= otsu_level(gray) < 200 / 255


def test_rank_filter_is_ordfilt2(rng: np.random.Generator) -> None:
    mask = (rng.random((30, 40)) < 0.45).astype(np.uint8)
    expected = ndimage.rank_filter(mask, rank=14, size=5, mode="constant", cval=0)
    np.testing.assert_array_equal(rank_filter(mask, 5, 15), expected)


def test_remove_small_objects_is_bwareaopen(rng: np.random.Generator) -> None:
    mask = (rng.random((40, 50)) < 0.4).astype(np.uint8)
    labels, n = ndimage.label(mask, structure=np.ones((3, 3)))
    sizes = ndimage.sum(mask, labels, index=np.arange(1, n + 1))
    expected = np.isin(labels, np.flatnonzero(sizes >= 5) + 1).astype(np.uint8)
    np.testing.assert_array_equal(remove_small_objects(mask, 5), expected)


def test_fill_holes_is_imfill_holes(rng: np.random.Generator) -> None:
    mask = (rng.random((40, 50)) < 0.5).astype(np.uint8)
    expected = ndimage.binary_fill_holes(mask).astype(np.uint8)  # 4-connected background
    np.testing.assert_array_equal(fill_holes(mask), expected)
    ring = np.zeros((7, 7), dtype=np.uint8)
    ring[1:6, 1:6] = 1
    ring[2:5, 2:5] = 0
    assert fill_holes(ring)[1:6, 1:6].all()


@pytest.mark.parametrize("shape", [SMALL_SHAPE, (240, 320)])
def test_box_on_uniform_floor(shape: tuple[int, int], rng: np.random.Generator) -> None:
    frame, truth = tf.box_on_floor(shape, rng)
    result = segment_edges(frame)
    assert result.status == "ok", result.reason
    assert iou(result.floor, truth) >= 0.95
    assert not result.floor[~truth].any() or iou(result.obstacle, ~truth) >= 0.75
    assert not np.any(result.floor & result.unknown)


@pytest.mark.parametrize(("value", "reason"), [(0, "underexposed"), (255, "overexposed")])
def test_black_and_saturated_frames_are_unknown(value: int, reason: str) -> None:
    result = segment_edges(np.full((*SMALL_SHAPE, 3), value, dtype=np.uint8))
    assert result.status == "unknown" and result.reason.startswith(reason)
    assert not result.floor.any()


def test_edges_across_the_reference_strip_make_the_frame_unknown(
    rng: np.random.Generator,
) -> None:
    frame, _ = tf.tiled_floor((240, 320), rng, tile_px=8, grout_px=2, grout_drop=80.0)
    result = segment_edges(frame)
    assert result.status == "unknown"
    assert result.reason.startswith("reference region not free of edges")


def test_edge_params_are_validated() -> None:
    with pytest.raises(ParamsError):
        EdgeParams(rank_order=26)
    with pytest.raises(ParamsError):
        EdgeParams(gaussian_ksize_px=4)
