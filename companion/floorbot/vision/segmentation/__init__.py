"""Floor segmentation of one camera frame: pure compute, a frame in, a
:class:`~floorbot.vision.frame.FloorMask` out.

Seed 002's local-moment method (IMAGE ANALYSIS) as a pipeline of stages, one module each,
in the order a frame goes through them (:mod:`.fast` runs them; :mod:`.direct` is the
literal transcription the fast path is checked against):

====  ======================  ===============================================================
step  module                  what
====  ======================  ===============================================================
1     :mod:`.trust`           exposure: clipped and dark pixels are unknown; a badly exposed
                              frame is unknown as a whole
M1,   :mod:`.moments`         local mean μ_c and 4th central moment m_c per channel on a grid
M2                            (the seed's "subset of pixels"), with the window's variance
3     :mod:`.trust`           seed 002's uniform-floor assumption on the absolute scale
4, 5  :mod:`.normalise`       m_norm relative to the floor's own moment, (M4)'s fx, the (M3)
                              weights from each window's step likeness
6     :mod:`.trend`           the floor's lightness across the image (vignetting, a lamp)
7     :mod:`.interpolation`   linear interpolation back to every pixel ("linear interpolation
                              fills in missing data"), then (M3)'s processed image
8     :mod:`.hsl`             HSL, the chromaticity plane C/L and the lightness
9     :mod:`.floor_model`     the floor's colours from the reference region
                              (:mod:`.reference`)
M4    :mod:`.fast`            the dynamic threshold: each pixel's tolerance moves with fx
10-   :mod:`.regions`         a patterned floor's further colours, texture blocks, the median,
12                            floor connected to the reference region
====  ======================  ===============================================================

:mod:`.edges` is seed 000's edge pipeline, kept as a segmenter for comparison and as the
floor–wall boundary evidence the fused segmenter uses.
"""

from floorbot.vision.segmentation.direct import segment_moments_direct
from floorbot.vision.segmentation.edges import EdgeParams, segment_edges
from floorbot.vision.segmentation.fast import segment_moments
from floorbot.vision.segmentation.params import MomentParams

__all__ = [
    "EdgeParams",
    "MomentParams",
    "segment_edges",
    "segment_moments",
    "segment_moments_direct",
]
