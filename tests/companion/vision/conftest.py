"""Shared fixtures of the vision tests: small frames (80×60) so the direct transcriptions
run in milliseconds, and parameters scaled to them."""

from __future__ import annotations

import numpy as np
import pytest

from floorbot.vision import MomentParams

#: 80×60 test frames: (H, W) [px].
SMALL_SHAPE = (60, 80)

#: MomentParams for 80×60 frames: the default 12-px window would span 15 % of the width.
SMALL = MomentParams(step_px=2, window_px=6, median_px=3, strip_px=16 * 80)


def iou(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection over union of two boolean masks (1.0 when both are empty)."""
    union = np.count_nonzero(a | b)
    return 1.0 if union == 0 else np.count_nonzero(a & b) / union


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20240611)
