"""The mask-level steps of the fast moment segmenter (10-12 of
:mod:`floorbot.vision.segmentation.fast`): a patterned floor's further colours only inside the
floor, strongly textured blocks never floor, and floor only where it is connected to the
reference region. :mod:`floorbot.vision.segmentation.direct` writes the same rules with scipy.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

Bool = NDArray[np.bool_]
U8 = NDArray[np.uint8]

#: 3×3 structuring element.
BLOCK_3X3 = np.ones((3, 3), dtype=np.uint8)


def enclosed_palette_floor(classes: U8) -> U8:
    """Step 10 for a patterned floor: pixels of a further floor colour (2) are floor only
    in regions (8-connected) that neither touch the image's top row nor a pixel that
    matches no floor colour (0): a rug's light diamond lies inside the rug; a wall of the
    diamond's colour reaches up the image or meets the floor at its dark foot. Returns
    the 0/1 floor."""
    primary = classes == 1
    secondary = (classes == 2).view(np.uint8)
    touching = cv2.dilate((classes == 0).view(np.uint8), BLOCK_3X3) > 0
    n_labels, labels = cv2.connectedComponents(secondary, connectivity=8)
    rejected = np.zeros(n_labels, dtype=np.bool_)
    rejected[labels[touching]] = True
    rejected[labels[0]] = True
    rejected[0] = True  # not secondary
    keep = ~rejected[labels]
    keep |= primary
    return keep.view(np.uint8)


def reject_texture_blocks(floor: U8, texture_block: Bool, step_px: int) -> None:
    """Step 5's texture blocks are never floor: each pixel takes its block's verdict
    (nearest-neighbour upscaling by exactly step_px replicates the blocks), on the band of
    rows that holds such blocks only."""
    h, w = floor.shape
    block_rows = np.flatnonzero(texture_block.any(axis=1))
    g0, g1 = int(block_rows[0]), int(block_rows[-1]) + 1
    band = texture_block[g0:g1].view(np.uint8)
    up = cv2.resize(
        band,
        (band.shape[1] * step_px, band.shape[0] * step_px),
        interpolation=cv2.INTER_NEAREST,
    )
    r0, r1 = g0 * step_px, min(h, g1 * step_px)
    floor[r0:r1][up[: r1 - r0, :w] > 0] = 0


#: Flood fills tried before step 12 labels the whole mask instead (a reference region
#: broken into many pieces).
_MAX_FILLS = 8


def connected_to_reference(floor: U8, rows: slice, cols: slice) -> Bool:
    """Step 12: the 8-connected regions of ``floor`` (0/1 bytes, overwritten) that hold
    a floor pixel of the reference region, as a bool mask. Flood fills from the
    reference's floor pixels (usually one region); labelling if there are many."""
    ref = floor[rows, cols]  # a view: fills show in it
    for _ in range(_MAX_FILLS):
        unfilled = np.flatnonzero(ref == 1)
        if unfilled.size == 0:
            return np.asarray(floor == 2, dtype=np.bool_)
        r, c = divmod(int(unfilled[0]), ref.shape[1])
        cv2.floodFill(floor, None, (cols.start + c, rows.start + r), 2, flags=8)
    n_labels, labels = cv2.connectedComponents(np.asarray(floor > 0, np.uint8), connectivity=8)
    lut = np.zeros(n_labels, dtype=np.bool_)
    lut[labels[rows, cols].ravel()] = True  # the labels the reference region holds
    lut[0] = False  # the background
    return np.asarray(lut[labels], dtype=np.bool_)
