"""Local window moments on a subsampled grid (seed 002, IMAGE ANALYSIS).

Seed 002 defines, for each colour channel c and each pixel (x, y), over a window W around
it holding N pixels:

* (M1) local mean           μ_c(x,y) = Σ_{(i,j)∈W(x,y)} c(i,j) / N
* (M2) 4th-order moment     m_c(x,y) = Σ_{(i,j)∈W(x,y)} (c(i,j) − μ_c(i,j))⁴ / N

Alongside (M2) we keep the window's 2nd central moment (its variance) v_c, which the raw
moments of (M2) give for free: the segmenter uses m_c / v_c², the 4th *standardised*
moment (kurtosis), to tell a step between two surfaces (an obstacle's edge, kurtosis ≈ 1)
from texture, noise and thin lines (≥ 3); see :mod:`floorbot.vision.segmentation.normalise`.

The seed writes μ_c(i,j) inside the sum, i.e. the mean *at the summed pixel*. Read
literally that mixes every pixel's own neighbourhood mean into the window and is not a
moment of anything; we read it as the 4th central moment of the window about its own
mean, (c(i,j) − μ_c(x,y))⁴. That is the statistic the seed describes ("higher moment values
indicate obstacles, lower values uniform floor").

The seed's optimisation ("analysis is performed only on a subset of pixels ... linear
interpolation fills in missing data") is done with a grid:

* The image is tiled into ``step_px``×``step_px`` blocks; block (k, l) covers rows
  [k·s, (k+1)·s) and cols [l·s, (l+1)·s), clipped to the image. Grid point (k, l) sits at
  the block centre, row k·s + (s−1)/2, col l·s + (s−1)/2 [px].
* The window of grid point (k, l) is the square of (2h+1)×(2h+1) whole blocks centred on
  its block, ``window_px = (2h+1)·step_px``, clipped to the image; N counts the pixels
  inside the image only (no padding enters a statistic).
* :mod:`floorbot.vision.segmentation.interpolation` brings grid values back to every pixel.

Two implementations of (M1)/(M2) live here: :func:`local_moments` (box filters on raw
moments, the one the segmenter uses) and :func:`local_moments_direct` (a loop over windows,
written to be obviously equal to the formulas; for tests and the benchmark).
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.vision.frame import ParamsError

F64 = NDArray[np.float64]
F32 = NDArray[np.float32]


def check_window(window_px: int, step_px: int) -> int:
    """Return the window half-width h in blocks, ``window_px = (2h+1)·step_px``.

    Raises:
        ParamsError: if ``step_px < 1`` or ``window_px`` is not an odd multiple of it.
    """
    if step_px < 1:
        raise ParamsError(f"step_px: expected an integer ≥ 1, found {step_px}")
    blocks, rest = divmod(window_px, step_px)
    if window_px < 1 or rest != 0 or blocks % 2 != 1:
        raise ParamsError(
            f"window_px: expected an odd multiple of step_px={step_px} "
            f"(e.g. {step_px}, {3 * step_px}, {5 * step_px}), found {window_px}"
        )
    return blocks // 2


def grid_shape(height_px: int, width_px: int, step_px: int) -> tuple[int, int]:
    """Grid size (rows, cols) for an image of the given size: one point per block."""
    return math.ceil(height_px / step_px), math.ceil(width_px / step_px)


def window_counts(length_px: int, step_px: int, half_blocks: int) -> NDArray[np.int64]:
    """Pixels along one axis inside the window of each grid index (clipped to the image)."""
    n_grid = math.ceil(length_px / step_px)
    k = np.arange(n_grid)
    start = np.maximum(0, (k - half_blocks) * step_px)
    stop = np.minimum(length_px, (k + half_blocks + 1) * step_px)
    return (stop - start).astype(np.int64)


def central_m2_from_raw(e1: F64, e2: F64) -> F64:
    """2nd central moment (variance) from raw moments: E[(x−μ)²] = E[x²] − μ², μ = E[x],
    clamped at 0 (rounding)."""
    m2 = e1 * e1
    np.subtract(e2, m2, out=m2)
    return np.maximum(m2, 0.0, out=m2)


def central_m4_from_raw(e1: F64, e2: F64, e3: F64, e4: F64) -> F64:
    """4th central moment from raw moments E[x], E[x²], E[x³], E[x⁴] (binomial expansion):

    E[(x−μ)⁴] = E[x⁴] − 4μE[x³] + 6μ²E[x²] − 3μ⁴,  μ = E[x].

    The terms cancel heavily when the window is nearly uniform, so callers shift the data
    close to zero first (central moments do not change under a shift) and work in float64.
    Tiny negative results from rounding are clamped to 0.
    """
    # Horner form: E[x⁴] − μ(4E[x³] − μ(6E[x²] − 3μ²)); fewer temporaries, same terms.
    mu = e1
    m4 = mu * mu
    m4 *= -3.0
    m4 += 6.0 * e2
    m4 *= mu
    np.subtract(4.0 * e3, m4, out=m4)
    m4 *= mu
    np.subtract(e4, m4, out=m4)
    return np.maximum(m4, 0.0, out=m4)


def _as_hwc(image: NDArray[np.uint8]) -> NDArray[np.uint8]:
    if image.dtype != np.uint8 or image.ndim not in (2, 3):
        raise ParamsError(
            f"local moments: expected an H×W or H×W×C uint8 image, "
            f"found {image.dtype} {image.shape}"
        )
    return image[:, :, np.newaxis] if image.ndim == 2 else image


#: Shift of the data before the raw powers [levels]. Central moments do not change under a
#: shift; centring 8-bit data keeps |x'| ≤ 128, so x'⁴ ≤ 2.7e8 and the float32 rounding of
#: the block sums leaves an absolute error of a few hundred levels⁴ in m after the
#: cancellation of :func:`central_m4_from_raw` (checked against the direct version in the
#: tests), far below any moment_max of interest (~1e6–1e7 levels⁴).
MOMENT_SHIFT = 128.0

#: The shift as an OpenCV scalar for 1-4 channel images (typed Any: OpenCV's stubs know
#: array operands only, the bindings take a 4-tuple as a scalar).
_SHIFT4: Any = (MOMENT_SHIFT,) * 4

#: Default rows per strip [px] of the full-resolution passes (see MomentParams.strip_px).
STRIP_ROWS = 64


def strip_rows_for(width_px: int, step_px: int, strip_px: int) -> int:
    """Rows per strip [px] holding about ``strip_px`` pixels of a ``width_px`` wide image:
    a multiple of ``step_px``, at least one block."""
    return max(step_px, strip_px // max(1, width_px) // step_px * step_px)


def _cv(array: NDArray[Any]) -> NDArray[Any]:
    """View an H×W×1 array as H×W, the shape OpenCV uses for single-channel images."""
    return array[:, :, 0] if array.ndim == 3 and array.shape[2] == 1 else array


def _block_reduce(power: F32, step_px: int, row_sums: F32, cells: F32) -> None:
    """Σ over each block's rows, mean over its cols, of one power strip (its rows a
    multiple of step_px), into ``cells`` (one grid row per block row); ``row_sums`` is
    scratch."""
    if step_px == 1:
        cells[...] = power.reshape(cells.shape)
        return
    cv2.add(power[0::step_px], power[1::step_px], dst=row_sums)
    for k in range(2, step_px):
        cv2.add(row_sums, power[k::step_px], dst=row_sums)
    size = (cells.shape[1], cells.shape[0])
    cv2.resize(row_sums, size, dst=cells, interpolation=cv2.INTER_AREA)


def block_sums(hwc: NDArray[np.uint8], step_px: int, strip_rows: int = STRIP_ROWS) -> list[F32]:
    """Sums of x', x'², x'³, x'⁴ (x' = x − MOMENT_SHIFT) over each step×step block,
    divided by step_px (the grid's scale in :func:`grid_central_moments` takes the rest).

    Per strip of rows, the full-resolution passes are: x' as float32 (one conversion),
    x'² = x'·x', x'³ = x'²·x', x'⁴ = x'²·x'² (products of integers below 2²⁴ are exact
    in float32 up to x'⁴, which is rounded once, as a lookup table would), and for each
    power the sum over the block's rows (step_px − 1 adds of row-strided views, a quarter
    of the pixels each at step 4) and the mean over its cols (``cv2.resize(INTER_AREA)``
    by the exact integer factor, on the already row-summed strip).

    Blocks cut by the bottom or right image edge are zero-padded: their partial sums hold
    their real pixels only, which the window's pixel count N in :func:`grid_moments`
    accounts for.

    Returns:
        Four Hg×Wg×C float32 arrays, for x', x'², x'³, x'⁴.
    """
    h, w, channels = hwc.shape
    hg, wg = grid_shape(h, w, step_px)
    out = [np.empty((hg, wg, channels), dtype=np.float32) for _ in range(4)]
    rows = max(step_px, strip_rows // step_px * step_px)
    # Scratch strips reused for every strip (and their zero padding, if any): letting
    # each call allocate its output is markedly slower.
    x1, x2, xp = (np.zeros((rows, wg * step_px, channels), dtype=np.float32) for _ in range(3))
    row_sums = np.empty((rows // step_px, wg * step_px, channels), dtype=np.float32)
    for r0 in range(0, h, rows):
        strip = _cv(hwc[r0 : r0 + rows])
        n_rows = strip.shape[0]
        g0, g1 = r0 // step_px, math.ceil((r0 + n_rows) / step_px)
        p1, p2, pp = (_cv(b[: (g1 - g0) * step_px]) for b in (x1, x2, xp))
        if n_rows < p1.shape[0]:
            for buffer in (p1, p2, pp):
                buffer[n_rows:] = 0.0  # partial blocks at the bottom edge: zero padding
        if w == p1.shape[1]:
            cv2.subtract(strip, _SHIFT4, dst=p1[:n_rows], dtype=cv2.CV_32F)
        else:  # the pad columns stay zero
            shifted = cv2.subtract(strip, _SHIFT4, dtype=cv2.CV_32F)
            p1[:n_rows, :w] = np.asarray(shifted).reshape(p1[:n_rows, :w].shape)
        sums = _cv(row_sums[: g1 - g0])
        _block_reduce(p1, step_px, sums, _cv(out[0][g0:g1]))
        cv2.multiply(p1, p1, dst=p2)
        _block_reduce(p2, step_px, sums, _cv(out[1][g0:g1]))
        cv2.multiply(p2, p1, dst=pp)
        _block_reduce(pp, step_px, sums, _cv(out[2][g0:g1]))
        cv2.multiply(p2, p2, dst=pp)
        _block_reduce(pp, step_px, sums, _cv(out[3][g0:g1]))
    return out


def grid_moments(
    hwc: NDArray[np.uint8], step_px: int, half_blocks: int, strip_rows: int = STRIP_ROWS
) -> tuple[F64, F64]:
    """Core of :func:`local_moments` for an H×W×C uint8 image: (mu, m4), see
    :func:`grid_central_moments`."""
    mu, _, m4 = grid_central_moments(hwc, step_px, half_blocks, strip_rows)
    return mu, m4


@lru_cache(maxsize=16)
def _window_scale(h: int, w: int, step_px: int, half_blocks: int, channels: int) -> F64:
    """s / N of every grid window, Hg×Wg×C (read-only, cached: the frame size recurs)."""
    hg, wg = grid_shape(h, w, step_px)
    counts = np.outer(
        window_counts(h, step_px, half_blocks), window_counts(w, step_px, half_blocks)
    )
    scale = np.empty((hg, wg, channels), dtype=np.float64)
    scale[...] = (float(step_px) / counts)[:, :, np.newaxis]
    scale.setflags(write=False)
    return scale


def grid_central_moments(
    hwc: NDArray[np.uint8], step_px: int, half_blocks: int, strip_rows: int = STRIP_ROWS
) -> tuple[F64, F64, F64]:
    """Local mean, variance and 4th central moment of every grid window, fast version.

    Args:
        hwc: H×W×C uint8 image.
        step_px: grid step s [px].
        half_blocks: window half-width h in blocks (window = (2h+1)·s px).
        strip_rows: processing strip height [px]; does not change the result.

    Returns:
        (mu, m2, m4) as Hg×Wg×C float64, in levels, levels² and levels⁴.
    """
    h, w, channels = hwc.shape
    hg, wg = grid_shape(h, w, step_px)
    size = 2 * half_blocks + 1
    # Σ over the window's blocks of block sums / s, × s / N: the raw moments E[x'ᵖ] (the
    # zero padding of partial blocks is exactly accounted for by N). The box sums stay in
    # float32 (9-25 terms of at most 2.7e8: ~1e-7 relative error); the cancellation in
    # central_m4_from_raw happens in float64.
    scale = _window_scale(h, w, step_px, half_blocks, channels)
    raw = []
    for means in block_sums(hwc, step_px, strip_rows):
        sums = cv2.boxFilter(
            means, -1, (size, size), normalize=False, borderType=cv2.BORDER_CONSTANT
        )
        moment = np.asarray(sums, dtype=np.float64).reshape(hg, wg, channels)
        moment *= scale
        raw.append(moment)
    e1, e2, e3, e4 = raw
    m2 = central_m2_from_raw(e1, e2)
    m4 = central_m4_from_raw(e1, e2, e3, e4)
    mu = e1 + MOMENT_SHIFT
    return mu, m2, m4


def local_moments(channel: NDArray[np.uint8], window_px: int, step_px: int) -> tuple[F64, F64]:
    """Local mean μ (M1) and 4th central moment m (M2) on the grid, fast version.

    Implements seed 002 (M1) and (M2) with box filters on raw moments:

    1. shift the data by :data:`MOMENT_SHIFT` (central moments are shift-invariant; this
       keeps the powers small so the raw-moment cancellation stays benign),
    2. x', x'², x'³, x'⁴ by one conversion and three products per pixel (uint8 input:
       exact up to the float32 rounding of x'⁴),
    3. block sums: row-strided adds over the block's rows, then ``cv2.resize(INTER_AREA)``
       by the exact integer factor ``step_px`` along the cols (steps 2-3 are the only
       full-resolution passes, done in strips; see :func:`block_sums`),
    4. window sums at grid scale with one unnormalised ``cv2.boxFilter`` (float32,
       BORDER_CONSTANT zero, so windows are clipped to the image) and division by the
       clipped pixel count N,
    5. m from the raw moments with :func:`central_m4_from_raw`.

    Args:
        channel: H×W uint8 colour channel, or an H×W×C stack of them (moments per
            channel; the segmenter passes the B, G, R frame at once).
        window_px: window side [px], an odd multiple of ``step_px``.
        step_px: grid step [px]; 1 evaluates at every pixel.

    Returns:
        (mu, m4): float64 arrays of shape grid_shape(H, W, step)[+ (C,) when the input has
        channels]; mu in input intensity units, m4 in intensity⁴.
    """
    half = check_window(window_px, step_px)
    hwc = _as_hwc(channel)
    mu, m4 = grid_moments(hwc, step_px, half)
    if channel.ndim == 2:
        return mu[:, :, 0], m4[:, :, 0]
    return mu, m4


def local_moments_direct(
    channel: NDArray[np.uint8], window_px: int, step_px: int
) -> tuple[F64, F64]:
    """Same result as :func:`local_moments`, transcribed literally from the seed.

    For every grid point: take its window (clipped to the image), N = pixels in it,
    μ = Σ c / N (M1), m = Σ (c − μ)⁴ / N (M2), in float64. Slow on purpose: it is the
    reference for tests and the benchmark.
    """
    mu, _, m4 = window_moments_direct(channel, window_px, step_px)
    return mu, m4


def window_moments_direct(
    channel: NDArray[np.uint8], window_px: int, step_px: int
) -> tuple[F64, F64, F64]:
    """(μ, v, m) of every grid window by a loop over windows, in float64: the mean (M1),
    the variance v = Σ (c − μ)² / N and the 4th central moment (M2). The reference for
    :func:`grid_central_moments`."""
    half = check_window(window_px, step_px)
    hwc = _as_hwc(channel).astype(np.float64)
    h, w, channels = hwc.shape
    hg, wg = grid_shape(h, w, step_px)
    mu = np.empty((hg, wg, channels), dtype=np.float64)
    m2 = np.empty((hg, wg, channels), dtype=np.float64)
    m4 = np.empty((hg, wg, channels), dtype=np.float64)
    for k in range(hg):
        r0, r1 = max(0, (k - half) * step_px), min(h, (k + half + 1) * step_px)
        for col in range(wg):
            c0, c1 = max(0, (col - half) * step_px), min(w, (col + half + 1) * step_px)
            window = hwc[r0:r1, c0:c1, :]
            n = window.shape[0] * window.shape[1]
            mean = window.sum(axis=(0, 1)) / n  # (M1)
            mu[k, col] = mean
            m2[k, col] = ((window - mean) ** 2).sum(axis=(0, 1)) / n
            m4[k, col] = ((window - mean) ** 4).sum(axis=(0, 1)) / n  # (M2), about μ(x,y)
    if channel.ndim == 2:
        return mu[:, :, 0], m2[:, :, 0], m4[:, :, 0]
    return mu, m2, m4
