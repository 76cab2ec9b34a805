"""Floor segmentation by local moments (seed 002): hand-made frames with known masks."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import cv2
import numpy as np
import pytest

from floorbot.vision import (
    FloorMask,
    MomentParams,
    ParamsError,
    segment_moments,
    segment_moments_direct,
)

from .. import testframes as tf
from ..conftest import SMALL, SMALL_SHAPE, iou

Segmenter = Callable[[np.ndarray, MomentParams], FloorMask]
BOTH: list[Segmenter] = [segment_moments, segment_moments_direct]
BOTH_IDS = ["fast", "direct"]


def _far_from_edges(truth: np.ndarray, margin_px: float) -> np.ndarray:
    """Pixels farther than margin_px from the drawn boundary between floor and obstacle."""
    inside = cv2.distanceTransform(truth.astype(np.uint8), cv2.DIST_L2, 3)
    outside = cv2.distanceTransform((~truth).astype(np.uint8), cv2.DIST_L2, 3)
    return np.maximum(inside, outside) > margin_px


def _check_invariants(result: FloorMask, shape: tuple[int, int]) -> None:
    assert result.floor.shape == result.unknown.shape == shape
    assert result.floor.dtype == result.unknown.dtype == np.bool_
    assert not np.any(result.floor & result.unknown)


@pytest.mark.parametrize("segment", BOTH, ids=BOTH_IDS)
def test_box_on_uniform_floor_gives_the_drawn_mask(
    segment: Segmenter, rng: np.random.Generator
) -> None:
    frame, truth = tf.box_on_floor(SMALL_SHAPE, rng)
    result = segment(frame, SMALL)
    _check_invariants(result, SMALL_SHAPE)
    assert result.status == "ok" and result.reason == ""
    assert iou(result.floor, truth) >= 0.95
    assert iou(result.obstacle, ~truth) >= 0.85
    far = _far_from_edges(truth, SMALL.window_px)
    np.testing.assert_array_equal(result.floor[far], truth[far])
    assert not result.unknown.any()


@pytest.mark.parametrize(
    ("name", "kwargs"),
    [
        ("brown box", {}),
        ("black box", {"box_colour": (20.0, 20.0, 20.0)}),
        ("grey box", {"box_colour": (120.0, 122.0, 125.0)}),
        # Same mean colour as the floor, told apart only by its texture (the 4th moment).
        ("textured box", {"box_colour": tf.FLOOR_BEIGE, "box_texture": 40.0}),
        ("small box", {"box": (0.30, 0.45, 0.45, 0.60)}),
    ],
)
def test_obstacles_of_other_colour_or_texture(
    name: str, kwargs: dict[str, object], rng: np.random.Generator
) -> None:
    frame, truth = tf.box_on_floor(SMALL_SHAPE, rng, **kwargs)  # type: ignore[arg-type]
    result = segment_moments(frame, SMALL)
    assert result.status == "ok", result.reason
    assert iou(result.floor, truth) >= 0.95, name
    far = _far_from_edges(truth, SMALL.window_px)
    np.testing.assert_array_equal(result.floor[far], truth[far])


def test_default_params_at_320x240(rng: np.random.Generator) -> None:
    frame, truth = tf.box_on_floor((240, 320), rng)
    result = segment_moments(frame)
    assert iou(result.floor, truth) >= 0.98
    assert iou(result.obstacle, ~truth) >= 0.9
    frame, truth = tf.room_scene((240, 320), rng)
    result = segment_moments(frame)
    assert iou(result.floor, truth) >= 0.95
    assert iou(result.obstacle, ~truth) >= 0.9


@pytest.mark.parametrize(
    ("name", "render"),
    [
        ("noise texture", lambda shape, rng: tf.textured_floor(shape, rng, texture=12.0)),
        ("tiles", lambda shape, rng: tf.tiled_floor(shape, rng, tile_px=12, grout_px=1)),
        ("big tiles", lambda shape, rng: tf.tiled_floor(shape, rng, tile_px=24, grout_px=2)),
    ],
)
@pytest.mark.parametrize("shape_params", ["small", "default"])
def test_textured_floor_is_still_mostly_floor(
    name: str,
    render: Callable[[tuple[int, int], np.random.Generator], tuple[np.ndarray, np.ndarray]],
    shape_params: str,
    rng: np.random.Generator,
) -> None:
    small = shape_params == "small"
    shape, params = (SMALL_SHAPE, SMALL) if small else ((240, 320), MomentParams())
    frame, _ = render(shape, rng)
    result = segment_moments(frame, params)
    assert result.status == "ok", result.reason
    assert np.count_nonzero(result.floor) / result.floor.size >= 0.95, name


FRAMES: dict[str, Callable[[np.random.Generator], tuple[np.ndarray, np.ndarray]]] = {
    "box": lambda rng: tf.box_on_floor(SMALL_SHAPE, rng),
    "black box": lambda rng: tf.box_on_floor(SMALL_SHAPE, rng, box_colour=(20.0, 20.0, 20.0)),
    "textured box": lambda rng: tf.box_on_floor(
        SMALL_SHAPE, rng, box_colour=tf.FLOOR_BEIGE, box_texture=40.0
    ),
    "tiles": lambda rng: tf.tiled_floor(SMALL_SHAPE, rng, tile_px=12, grout_px=1),
    "noise texture": lambda rng: tf.textured_floor(SMALL_SHAPE, rng),
    "room": lambda rng: tf.room_scene(SMALL_SHAPE, rng),
    "odd size room": lambda rng: tf.room_scene((61, 83), rng),
}


@pytest.mark.parametrize("name", sorted(FRAMES))
@pytest.mark.parametrize(
    "params",
    [SMALL, MomentParams(step_px=3, window_px=9, median_px=0, strip_px=9 * 80)],
    ids=["small", "step3"],
)
def test_fast_and_direct_agree(name: str, params: MomentParams, rng: np.random.Generator) -> None:
    frame, _ = FRAMES[name](rng)
    fast = segment_moments(frame, params)
    direct = segment_moments_direct(frame, params)
    assert fast.status == direct.status == "ok"
    assert iou(fast.floor, direct.floor) >= 0.99
    if direct.obstacle.any():
        assert iou(fast.obstacle, direct.obstacle) >= 0.99
    np.testing.assert_array_equal(fast.unknown, direct.unknown)


def test_strip_height_does_not_change_the_mask(rng: np.random.Generator) -> None:
    frame, _ = tf.room_scene((61, 83), rng)
    reference = segment_moments(frame, SMALL)
    for strip_px in (1, 83 * 2, 83 * 6, 83 * 10, 83 * 64, 10**6):
        params = dataclasses.replace(SMALL, strip_px=strip_px)
        result = segment_moments(frame, params)
        np.testing.assert_array_equal(result.floor, reference.floor)


def test_input_frame_is_not_modified(rng: np.random.Generator) -> None:
    frame, _ = tf.room_scene(SMALL_SHAPE, rng)
    before = frame.copy()
    segment_moments(frame, SMALL)
    segment_moments_direct(frame, SMALL)
    np.testing.assert_array_equal(frame, before)


@pytest.mark.parametrize("segment", BOTH, ids=BOTH_IDS)
@pytest.mark.parametrize(
    ("value", "reason"), [(0, "underexposed"), (5, "underexposed"), (255, "overexposed")]
)
def test_black_and_saturated_frames_are_unknown(
    segment: Segmenter, value: int, reason: str
) -> None:
    frame = np.full((*SMALL_SHAPE, 3), value, dtype=np.uint8)
    result = segment(frame, SMALL)
    assert result.status == "unknown"
    assert result.reason.startswith(reason)
    assert result.image_unusable  # the image itself: a camera fault if it lasts
    assert not result.floor.any() and result.unknown.all()


def test_saturated_highlight_is_unknown_not_floor(rng: np.random.Generator) -> None:
    frame, _ = tf.box_on_floor(SMALL_SHAPE, rng)
    frame[5:15, 60:75] = 255  # a specular highlight on the floor
    result = segment_moments(frame, SMALL)
    assert result.status == "ok"
    assert result.unknown[5:15, 60:75].all()
    assert not result.floor[5:15, 60:75].any()
    assert not result.unknown[30:, :].any()


@pytest.mark.parametrize("segment", BOTH, ids=BOTH_IDS)
def test_checkerboard_floor_is_unknown(segment: Segmenter, rng: np.random.Generator) -> None:
    # Black and white tiles: seed 002's uniform-floor assumption fails everywhere.
    frame, _ = tf.tiled_floor(SMALL_SHAPE, rng, tile_px=6, grout_px=3, grout_drop=140.0)
    result = segment(frame, SMALL)
    assert result.status == "unknown"
    assert result.reason.startswith("frame too non-uniform")
    assert not result.image_unusable  # the scene, not the camera
    assert not result.floor.any() and result.unknown.all()


@pytest.mark.parametrize("segment", BOTH, ids=BOTH_IDS)
def test_textured_rug_on_the_reference_region_makes_the_frame_unknown(
    segment: Segmenter, rng: np.random.Generator
) -> None:
    # A rug of floor colour but strong texture right in front of the robot: the floor
    # model would be sampled from it, so nothing in this frame can be called floor.
    frame, _ = tf.box_on_floor(
        SMALL_SHAPE, rng, box=(0.75, 0.2, 1.0, 0.8), box_colour=tf.FLOOR_BEIGE, box_texture=40.0
    )
    result = segment(frame, SMALL)
    assert result.status == "unknown"
    assert result.reason.startswith("reference region not uniform: median fx")
    assert not result.image_unusable
    assert not result.floor.any()


def test_obstacle_on_the_reference_region_makes_the_frame_unknown(
    rng: np.random.Generator,
) -> None:
    # A box straddling the reference strip: its colour spread breaks the floor model.
    frame, _ = tf.box_on_floor(SMALL_SHAPE, rng, box=(0.80, 0.30, 1.0, 0.50))
    result = segment_moments(frame, SMALL)
    assert result.status == "unknown"
    assert result.reason.startswith("reference region not uniform: colour spread")


@pytest.mark.parametrize("segment", BOTH, ids=BOTH_IDS)
def test_noise_frame_is_unknown(segment: Segmenter, rng: np.random.Generator) -> None:
    frame = rng.integers(0, 250, (*SMALL_SHAPE, 3), dtype=np.uint8)
    result = segment(frame, SMALL)
    assert result.status == "unknown"
    assert "non-uniform" in result.reason


def test_invariants_on_random_scenes(rng: np.random.Generator) -> None:
    for _ in range(10):
        frame, _ = tf.room_scene(SMALL_SHAPE, rng)
        frame[rng.integers(0, 60), :] = 255  # a saturated row somewhere
        result = segment_moments(frame, SMALL)
        _check_invariants(result, SMALL_SHAPE)
        assert result.unknown[np.any(frame >= SMALL.saturated_level, axis=2)].all()


@pytest.mark.parametrize(
    "kwargs",
    [
        {"window_px": 10, "step_px": 4},
        {"ref_height_frac": 0.0},
        {"texture_fx": 1.5},
        {"kurtosis_step": 3.0},
        {"trend_gain_min": 1.2},
        {"palette_modes": 0},
        {"moment_max": 0.0},
        {"median_px": 4},
        {"dark_level": 250, "saturated_level": 250},
        {"strip_px": 0},
    ],
)
def test_inconsistent_params_are_rejected(kwargs: dict[str, object]) -> None:
    with pytest.raises(ParamsError):
        MomentParams(**kwargs)  # type: ignore[arg-type]


def test_overexposed_reference_region_makes_the_frame_unknown(rng: np.random.Generator) -> None:
    frame, _ = tf.box_on_floor(SMALL_SHAPE, rng)
    frame[45:, 20:60] = 255  # sunlight on the floor right in front of the robot
    result = segment_moments(frame, SMALL)
    assert result.status == "unknown"
    assert result.reason.startswith("reference region badly exposed")


# --- Robustness on camera-like frames (what rendering showed) -------------------------


def _scaled(
    frame: np.ndarray, gain: np.ndarray | float, rng: np.random.Generator, noise: float
) -> np.ndarray:
    """The frame under another light: levels × gain (per pixel or global) + sensor noise."""
    gain_hw = np.broadcast_to(np.asarray(gain, dtype=np.float64), frame.shape[:2])
    image = frame.astype(np.float64) * gain_hw[:, :, np.newaxis]
    image += rng.normal(0.0, noise, image.shape)
    return np.clip(np.rint(image), 0, 255).astype(np.uint8)


@pytest.mark.parametrize("segment", BOTH, ids=BOTH_IDS)
def test_a_box_at_dusk_is_found_as_in_room_light(
    segment: Segmenter, rng: np.random.Generator
) -> None:
    # 35 % of the light and σ = 4 noise: every contrast shrinks to a third, the noise does
    # not; moments relative to the floor's own and lightness relative to the floor's keep
    # the box apart (a fixed moment scale and an absolute lightness tolerance did not)
    frame, truth = tf.box_on_floor(SMALL_SHAPE, rng, box_colour=(120.0, 122.0, 125.0))
    dusk = _scaled(frame, 0.35, rng, noise=4.0)
    result = segment(dusk, SMALL)
    assert result.status == "ok", result.reason
    assert iou(result.floor, truth) >= 0.95
    far = _far_from_edges(truth, SMALL.window_px)
    np.testing.assert_array_equal(result.floor[far], truth[far])


@pytest.mark.parametrize("segment", BOTH, ids=BOTH_IDS)
def test_vignetted_corners_are_floor(segment: Segmenter, rng: np.random.Generator) -> None:
    # the corners 25 % darker than the middle (a wide-angle lens): the lightness trend
    # follows the floor into them
    frame, truth = tf.box_on_floor(SMALL_SHAPE, rng)
    h, w = SMALL_SHAPE
    y, x = np.mgrid[0:h, 0:w]
    r2 = ((x - (w - 1) / 2) ** 2 + (y - (h - 1) / 2) ** 2) / (
        ((w - 1) / 2) ** 2 + ((h - 1) / 2) ** 2
    )
    result = segment(_scaled(frame, 1.0 - 0.25 * r2, rng, noise=1.0), SMALL)
    assert result.status == "ok", result.reason
    for corner in (np.s_[-8:, :8], np.s_[-8:, -8:], np.s_[:8, :8], np.s_[:8, -8:]):
        assert result.floor[corner].all()
    assert iou(result.floor, truth) >= 0.95


def test_thin_dark_seams_are_floor_even_outside_the_reference(rng: np.random.Generator) -> None:
    # 1-px seams 40 % darker every 20 px, but none in the bottom strip the model comes
    # from: smoothed like texture (their windows are heavy-tailed, not steps)
    shape = (240, 320)
    image = tf.floor_base(shape)
    seams = np.zeros(shape, dtype=np.bool_)
    seams[10:190:20, :] = True
    seams[:190, 7::20] = True
    image[seams] *= 0.6
    frame = np.clip(np.rint(image + rng.normal(0.0, 2.0, image.shape)), 0, 255).astype(np.uint8)
    result = segment_moments(frame)
    assert result.status == "ok", result.reason
    assert np.count_nonzero(result.floor) / result.floor.size >= 0.95


@pytest.mark.parametrize("segment", BOTH, ids=BOTH_IDS)
def test_floor_coloured_things_beyond_an_obstacle_are_not_floor(
    segment: Segmenter, rng: np.random.Generator
) -> None:
    # a floor-coloured wall above its dark foot: matching colour, but no floor leads there
    frame, _ = tf.box_on_floor(
        SMALL_SHAPE, rng, box=(0.30, 0.0, 0.38, 1.0), box_colour=(40.0, 45.0, 50.0)
    )
    result = segment(frame, SMALL)
    assert not result.floor[:16].any()  # above the band
    assert result.floor[30:].all()
    unconnected = segment(frame, dataclasses.replace(SMALL, connect_to_reference=False))
    assert unconnected.floor[:16].mean() > 0.9  # what connectivity removes


def _patterned_floor(
    rng: np.random.Generator, wall_of_patch_colour: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Red rug with light square patches (one in the bottom strip); optionally a wall of
    the patches' colour across the top, above a dark skirting."""
    h, w = SMALL_SHAPE
    image = np.empty((h, w, 3))
    image[:] = (60.0, 60.0, 150.0)  # BGR: red
    truth = np.ones((h, w), dtype=np.bool_)
    for r0, c0 in ((52, 35), (36, 10), (36, 58), (22, 34)):
        image[r0 : r0 + 7, c0 : c0 + 9] = (185.0, 185.0, 190.0)
    if wall_of_patch_colour:
        image[:10] = (185.0, 185.0, 190.0)
        image[10:13] = (40.0, 40.0, 40.0)
        truth[:13] = False
    frame = np.clip(np.rint(image + rng.normal(0.0, 2.0, image.shape)), 0, 255).astype(np.uint8)
    return frame, truth


@pytest.mark.parametrize("segment", BOTH, ids=BOTH_IDS)
def test_a_second_floor_colour_counts_only_inside_the_floor(
    segment: Segmenter, rng: np.random.Generator
) -> None:
    frame, truth = _patterned_floor(rng, wall_of_patch_colour=False)
    patch = np.s_[38:41, 13:16]  # the middle of the left patch
    result = segment(frame, SMALL)
    assert result.status == "ok", result.reason
    assert iou(result.floor, truth) >= 0.95  # the patches are floor too
    assert result.floor[patch].all()
    one_colour = segment(frame, dataclasses.replace(SMALL, palette_modes=1))
    assert not one_colour.floor[patch].any()
    # a wall of the patches' colour is no floor: it is not enclosed by the floor
    frame, truth = _patterned_floor(rng, wall_of_patch_colour=True)
    result = segment(frame, SMALL)
    assert result.status == "ok", result.reason
    assert not result.floor[:13].any()
    assert iou(result.floor, truth) >= 0.9
