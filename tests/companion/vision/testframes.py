"""Synthetic camera frames with known floor masks, for tests and benchmarks.

Pure functions: the randomness comes in as a ``numpy.random.Generator``. Geometry is given
as fractions of the frame, so one scene renders at 80×60 for tests and at 640×480 for the
benchmark. Every function returns ``(frame_bgr, floor_truth)``: an H×W×3 uint8 BGR frame
and the H×W bool mask of the floor as drawn.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

Frame = NDArray[np.uint8]
Mask = NDArray[np.bool_]
BGR = tuple[float, float, float]

FLOOR_BEIGE: BGR = (150.0, 165.0, 185.0)
BOX_BROWN: BGR = (60.0, 95.0, 140.0)


def _finish(image: NDArray[np.float64], rng: np.random.Generator, noise: float) -> Frame:
    """Add Gaussian sensor noise of σ = ``noise`` levels and quantise to uint8."""
    noisy = image + rng.normal(0.0, noise, image.shape) if noise > 0 else image
    return np.clip(np.rint(noisy), 0, 255).astype(np.uint8)


def _shading(shape: tuple[int, int], gradient: float) -> NDArray[np.float64]:
    """Multiplicative illumination: ``1 − gradient`` at the top row, 1 at the bottom."""
    h, w = shape
    ramp = np.linspace(1.0 - gradient, 1.0, h)[:, np.newaxis]
    return np.broadcast_to(ramp, (h, w))[:, :, np.newaxis]


def _box_px(
    shape: tuple[int, int], box: tuple[float, float, float, float]
) -> tuple[int, int, int, int]:
    """(top, left, bottom, right) fractions → pixel bounds (r0, c0, r1, c1), end exclusive."""
    h, w = shape
    top, left, bottom, right = box
    return round(top * h), round(left * w), round(bottom * h), round(right * w)


def _blurred_noise(
    shape: tuple[int, int], rng: np.random.Generator, sigma_px: float
) -> NDArray[np.float64]:
    """Unit Gaussian noise blurred by a Gaussian of σ = sigma_px [px]."""
    noise = rng.normal(0.0, 1.0, shape)
    return np.asarray(cv2.GaussianBlur(noise, (0, 0), sigma_px), dtype=np.float64)


def floor_base(
    shape: tuple[int, int],
    colour: BGR = FLOOR_BEIGE,
    gradient: float = 0.06,
) -> NDArray[np.float64]:
    """Plain floor colour with a gentle top-to-bottom illumination gradient (float)."""
    h, w = shape
    base = np.empty((h, w, 3), dtype=np.float64)
    base[:] = np.asarray(colour, dtype=np.float64)
    return base * _shading(shape, gradient)


def box_on_floor(
    shape: tuple[int, int],
    rng: np.random.Generator,
    box: tuple[float, float, float, float] = (0.25, 0.30, 0.60, 0.65),
    box_colour: BGR = BOX_BROWN,
    box_texture: float = 0.0,
    noise: float = 3.0,
) -> tuple[Frame, Mask]:
    """Uniform floor with mild noise and one axis-aligned box.

    Args:
        shape: (H, W) [px].
        box: (top, left, bottom, right) as fractions of H and W.
        box_colour: mean BGR of the box [levels].
        box_texture: σ [levels] of independent per-pixel texture on the box (0 = plain).
        noise: σ [levels] of sensor noise everywhere.
    """
    image = floor_base(shape)
    r0, c0, r1, c1 = _box_px(shape, box)
    image[r0:r1, c0:c1] = np.asarray(box_colour)
    if box_texture > 0:
        image[r0:r1, c0:c1] += rng.normal(0.0, box_texture, (r1 - r0, c1 - c0, 3))
    truth = np.ones(shape, dtype=np.bool_)
    truth[r0:r1, c0:c1] = False
    return _finish(image, rng, noise), truth


def tiled_floor(
    shape: tuple[int, int],
    rng: np.random.Generator,
    tile_px: int = 24,
    grout_px: int = 2,
    grout_drop: float = 35.0,
    tile_jitter: float = 4.0,
    noise: float = 3.0,
) -> tuple[Frame, Mask]:
    """A tiled floor: square tiles of slightly varying shade, darker grout lines.

    Args:
        tile_px: tile pitch [px]; grout_px: grout width [px]; grout_drop: grout darker
            than the tiles by this many levels; tile_jitter: σ [levels] of per-tile shade.
    """
    h, w = shape
    image = floor_base(shape)
    rows, cols = np.arange(h) % tile_px, np.arange(w) % tile_px
    tile_id = (np.arange(h) // tile_px)[:, np.newaxis] * 1000 + np.arange(w) // tile_px
    shades = rng.normal(0.0, tile_jitter, int(tile_id.max()) + 1)
    image += shades[tile_id][:, :, np.newaxis]
    grout = (rows < grout_px)[:, np.newaxis] | (cols < grout_px)[np.newaxis, :]
    image[grout] -= grout_drop
    return _finish(image, rng, noise), np.ones(shape, dtype=np.bool_)


def textured_floor(
    shape: tuple[int, int], rng: np.random.Generator, texture: float = 10.0, noise: float = 3.0
) -> tuple[Frame, Mask]:
    """A floor with fine random texture (carpet, speckled linoleum): σ = ``texture``
    levels, correlated over ~2 px, identical in the three channels (a luminance texture)."""
    h, w = shape
    image = floor_base(shape)
    grain = _blurred_noise((h, w), rng, sigma_px=0.8)
    image += (grain * (texture / max(float(grain.std()), 1e-9)))[:, :, np.newaxis]
    return _finish(image, rng, noise), np.ones(shape, dtype=np.bool_)


def room_scene(shape: tuple[int, int], rng: np.random.Generator) -> tuple[Frame, Mask]:
    """A plausible view from the robot: a wall with a skirting board across the top,
    a lightly textured floor with a soft shadow, a brown box, a dark chair leg, a grey
    bin and a striped rug (a textured obstacle of floor-like mean colour).
    """
    h, w = shape
    image = floor_base(shape, gradient=0.10)
    grain = _blurred_noise((h, w), rng, sigma_px=1.0)
    image += (grain * (4.0 / max(float(grain.std()), 1e-9)))[:, :, np.newaxis]
    truth = np.ones(shape, dtype=np.bool_)

    # Soft shadow on the floor (still floor): 12 % darker, smooth edge.
    hard_shadow = np.zeros((h, w), dtype=np.float64)
    r0, c0, r1, c1 = _box_px(shape, (0.45, 0.05, 0.75, 0.30))
    hard_shadow[r0:r1, c0:c1] = 0.12
    shadow = np.asarray(cv2.GaussianBlur(hard_shadow, (0, 0), max(1.0, 0.02 * w)), np.float64)
    image *= (1.0 - shadow)[:, :, np.newaxis]

    def paint(box: tuple[float, float, float, float], colour: BGR, texture: float = 0.0) -> None:
        r0, c0, r1, c1 = _box_px(shape, box)
        image[r0:r1, c0:c1] = np.asarray(colour)
        if texture > 0:
            image[r0:r1, c0:c1] += rng.normal(0.0, texture, (r1 - r0, c1 - c0, 3))
        truth[r0:r1, c0:c1] = False

    paint((0.0, 0.0, 0.22, 1.0), (205.0, 212.0, 215.0))  # wall
    paint((0.22, 0.0, 0.26, 1.0), (235.0, 238.0, 240.0))  # skirting board
    paint((0.30, 0.08, 0.55, 0.30), BOX_BROWN)  # box
    paint((0.26, 0.70, 0.62, 0.74), (40.0, 42.0, 48.0))  # chair leg
    paint((0.35, 0.45, 0.58, 0.58), (128.0, 128.0, 130.0), texture=4.0)  # grey bin
    # Striped rug: alternating 2-px stripes around the floor colour.
    r0, c0, r1, c1 = _box_px(shape, (0.62, 0.78, 0.80, 0.98))
    stripes = np.where((np.arange(c1 - c0) // 2) % 2 == 0, 55.0, -55.0)
    image[r0:r1, c0:c1] = np.asarray(FLOOR_BEIGE) + stripes[np.newaxis, :, np.newaxis]
    truth[r0:r1, c0:c1] = False
    return _finish(image, rng, 3.0), truth
