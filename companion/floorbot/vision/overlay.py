"""Floor masks as pictures people look at: the three-level mask image (255 floor, 0 not
floor, 127 unknown) and the frame with the floor tinted (``floorbot segment``, the run
record's frames, the live page)."""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.vision.frame import FloorMask

MASK_FLOOR, MASK_OBSTACLE, MASK_UNKNOWN = 255, 0, 127


def mask_labels(mask: FloorMask) -> NDArray[np.uint8]:
    """The mask as one grey image ``[row, col]``: 255 floor, 0 not floor, 127 unknown."""
    labels: NDArray[np.uint8] = np.full(mask.floor.shape, MASK_OBSTACLE, dtype=np.uint8)
    labels[mask.floor] = MASK_FLOOR
    labels[mask.unknown] = MASK_UNKNOWN
    return labels


def overlay(image: NDArray[np.uint8], labels: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """The BGR image with floor tinted green, not-floor red and unknown grey (40 %)."""
    tint = np.empty_like(image)
    tint[labels == MASK_FLOOR] = (60, 200, 60)
    tint[labels == MASK_OBSTACLE] = (60, 60, 220)
    tint[labels == MASK_UNKNOWN] = (128, 128, 128)
    return np.asarray(cv2.addWeighted(image, 0.6, tint, 0.4, 0.0), dtype=np.uint8)
