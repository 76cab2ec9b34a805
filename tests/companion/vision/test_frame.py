"""Frame validation and the FloorMask result type."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from floorbot.errors import FloorbotError
from floorbot.vision import (
    FloorMask,
    FrameError,
    check_frame,
    segment_edges,
    segment_moments,
    segment_moments_direct,
)

from .conftest import SMALL

SEGMENTERS: list[Callable[[np.ndarray], FloorMask]] = [
    lambda f: segment_moments(f, SMALL),
    lambda f: segment_moments_direct(f, SMALL),
    segment_edges,
]

BAD_FRAMES = {
    "float32": np.zeros((60, 80, 3), dtype=np.float32),
    "uint16": np.zeros((60, 80, 3), dtype=np.uint16),
    "grey 2-D": np.zeros((60, 80), dtype=np.uint8),
    "BGRA": np.zeros((60, 80, 4), dtype=np.uint8),
    "empty": np.zeros((0, 0, 3), dtype=np.uint8),
    "empty rows": np.zeros((0, 80, 3), dtype=np.uint8),
    "tiny": np.zeros((4, 4, 3), dtype=np.uint8),
    "list": [[[0, 0, 0]]],
}


@pytest.mark.parametrize("name", sorted(BAD_FRAMES))
@pytest.mark.parametrize("segment", SEGMENTERS, ids=["moments", "direct", "edges"])
def test_bad_frames_raise_frame_error_naming_the_expected_shape(
    segment: Callable[[object], FloorMask], name: str
) -> None:
    with pytest.raises(FrameError) as info:
        segment(BAD_FRAMES[name])
    message = str(info.value)
    assert "H×W×3 uint8 BGR" in message
    assert isinstance(info.value, FloorbotError)


def test_check_frame_names_what_was_found() -> None:
    with pytest.raises(FrameError, match=r"found dtype float32"):
        check_frame(np.zeros((60, 80, 3), dtype=np.float32))
    with pytest.raises(FrameError, match=r"found shape \(60, 80\)"):
        check_frame(np.zeros((60, 80), dtype=np.uint8))
    with pytest.raises(FrameError, match=r"empty frame"):
        check_frame(np.zeros((0, 80, 3), dtype=np.uint8))


def test_check_frame_accepts_non_contiguous_views() -> None:
    big = np.zeros((60, 160, 3), dtype=np.uint8)
    view = big[:, ::2]
    checked = check_frame(view)
    assert checked.flags.c_contiguous
    assert checked.shape == (60, 80, 3)


def _mask(floor: list[list[int]], unknown: list[list[int]]) -> FloorMask:
    return FloorMask(
        floor=np.array(floor, dtype=bool), unknown=np.array(unknown, dtype=bool), status="ok"
    )


def test_floor_mask_classes_partition_the_image() -> None:
    mask = _mask([[1, 0, 0]], [[0, 1, 0]])
    assert mask.obstacle.tolist() == [[False, False, True]]
    assert mask.to_image().tolist() == [[255, 0, 0]]
    assert mask.to_image().dtype == np.uint8


def test_floor_mask_is_read_only() -> None:
    mask = _mask([[1, 0]], [[0, 0]])
    with pytest.raises(ValueError):
        mask.floor[0, 1] = True


def test_floor_mask_rejects_inconsistent_content() -> None:
    with pytest.raises(ValueError, match="both floor and unknown"):
        _mask([[1, 0]], [[1, 0]])
    with pytest.raises(ValueError, match="same H×W"):
        _mask([[1, 0]], [[0, 0, 0]])
    with pytest.raises(ValueError, match="reason"):
        FloorMask(np.zeros((2, 2), bool), np.ones((2, 2), bool), status="unknown")
    with pytest.raises(ValueError, match="reason"):
        FloorMask(np.zeros((2, 2), bool), np.zeros((2, 2), bool), status="ok", reason="x")


def test_all_unknown_is_never_free() -> None:
    mask = FloorMask.all_unknown((3, 4), "because")
    assert mask.status == "unknown" and mask.reason == "because"
    assert not mask.floor.any() and mask.unknown.all() and not mask.obstacle.any()


def test_floor_mask_leaves_the_callers_arrays_writable() -> None:
    floor = np.zeros((2, 2), dtype=bool)
    FloorMask(floor=floor, unknown=np.zeros((2, 2), dtype=bool), status="ok")
    floor[0, 0] = True  # still writable
