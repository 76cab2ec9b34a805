"""The floor's lightness trend across the image (step 6 of
:mod:`floorbot.vision.segmentation.fast`): the floor model follows the floor into a
vignetted corner and along a lamp's falloff. Works on a sample of the moment grid.
"""

from __future__ import annotations

import math
from functools import lru_cache

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.vision.segmentation.params import MomentParams
from floorbot.vision.segmentation.reference import median

F64 = NDArray[np.float64]
Float = NDArray[np.floating]

#: Coefficients of the lightness trend: 1, u, u², v, v² (see :func:`lightness_trend`).
TREND_TERMS = 5
#: About this many grid windows are enough for the trend (a smooth surface of 5 terms):
#: larger grids (80×60 at 320×240, 160×120 at 640×480) are sampled every k-th row and col.
TREND_FIT_CELLS = 1200


@lru_cache(maxsize=8)
def _trend_design(grid_hw: tuple[int, int], stride: int) -> tuple[F64, F64, F64]:
    """Normalised grid coordinates u (cols) and v (rows) in (−0.5, 0.5), and the design
    of the trend's terms 1, u, u², v, v² on every stride-th row and col (read-only,
    cached)."""
    hg, wg = grid_hw
    u = (np.arange(wg, dtype=np.float64) + 0.5) / wg - 0.5
    v = (np.arange(hg, dtype=np.float64) + 0.5) / hg - 0.5
    us, vs = u[::stride], v[::stride]
    design = np.empty((vs.size, us.size, TREND_TERMS), dtype=np.float64)
    design[:, :, 0] = 1.0
    design[:, :, 1] = us[np.newaxis, :]
    design[:, :, 2] = (us * us)[np.newaxis, :]
    design[:, :, 3] = vs[:, np.newaxis]
    design[:, :, 4] = (vs * vs)[:, np.newaxis]
    for array in (u, v, design):
        array.setflags(write=False)
    return u, v, design


def trend_stride(grid_hw: tuple[int, int]) -> int:
    """Every how many grid rows and cols the lightness trend samples the grid: a smooth
    surface of 5 terms needs about :data:`TREND_FIT_CELLS` windows, not all."""
    return max(1, round(math.sqrt(grid_hw[0] * grid_hw[1] / TREND_FIT_CELLS)))


def lightness_trend(
    a: Float,
    b: Float,
    lightness: Float,
    fx: Float,
    grid_hw: tuple[int, int],
    ref_cells: tuple[slice, slice],
    params: MomentParams,
) -> F64:
    """The floor's relative lightness g across the image, on the grid (1 = as at the
    reference region): a smooth model of vignetting and of light that changes over the
    floor, fitted on the grid windows that are surely floor.

    The inputs are the grid sampled every k-th row and col, k = :func:`trend_stride`
    (``x[::k, ::k]``). Candidates: windows whose local-mean colour (a, b, L: chromaticity
    plane and lightness of μ, see :mod:`floorbot.vision.segmentation.hsl`) is within ``colour_tol``
    of the reference's median chromaticity, within ±``trend_range`` of its lightness,
    uniform (fx ≥ ``trend_fx_min``), and 4-connected through such windows to the
    reference region. On them, L / L_ref is fitted by least squares with the separable
    quadratic c₀ + c₁u + c₂u² + c₃v + c₄v² (u, v: normalised column and row; vignetting
    1 − k(u² + v²) is one), twice, the second time without residuals beyond 3 robust
    standard deviations. Outside the rows and columns the candidates span the trend holds
    its edge value (no extrapolation, up the image or to the sides), it is normalised to
    1 at the reference region (median) and clipped to [``trend_gain_min``,
    ``trend_gain_max``]. Fewer than ``trend_min_cells`` candidates: g = 1 everywhere.

    Args:
        a, b, lightness: sampled chromaticity-plane coordinates and lightness of μ.
        fx: sampled uniformity (seed M4).
        grid_hw: (Hg, Wg) of the full grid.
        ref_cells: full-grid rows and cols of the reference region.

    Returns:
        Hg×Wg relative lightness g.
    """
    flat = np.ones(grid_hw, dtype=np.float64)
    if params.trend_range <= 0.0:
        return flat
    stride = trend_stride(grid_hw)
    sampled_hw = (-(-grid_hw[0] // stride), -(-grid_hw[1] // stride))
    for name, x in (("a", a), ("b", b), ("lightness", lightness), ("fx", fx)):
        if x.shape[:2] != sampled_hw:
            raise ValueError(
                f"lightness_trend: {name} must be the grid sampled every {stride}-th row and "
                f"col ({sampled_hw}), found {x.shape[:2]}"
            )
    ref = (_strided(ref_cells[0], stride), _strided(ref_cells[1], stride))
    a0, b0, l0 = (median(x[ref]) for x in (a, b, lightness))
    if l0 <= 0.0:
        return flat
    u, v, design = _trend_design(grid_hw, stride)
    relative = lightness / l0
    candidate = (
        (np.hypot(a - a0, b - b0) < params.colour_tol)
        & (np.abs(relative - 1.0) < params.trend_range)
        & (fx >= params.trend_fx_min)
    )
    n_labels, labels = cv2.connectedComponents(candidate.view(np.uint8), connectivity=4)
    connected = np.zeros(n_labels, dtype=np.bool_)
    connected[labels[ref].ravel()] = True
    connected[0] = False
    candidate = connected[labels]
    if int(np.count_nonzero(candidate)) < params.trend_min_cells:
        return flat
    x, y = design[candidate], relative[candidate]
    keep = np.ones(y.size, dtype=np.bool_)
    coef: F64 = np.zeros(TREND_TERMS)
    for _ in range(2):
        if int(np.count_nonzero(keep)) < params.trend_min_cells:
            break
        xk, yk = x[keep], y[keep]
        # least squares by the normal equations (5 unknowns, well conditioned: u, v are
        # centred and bounded); lstsq's SVD costs more than the rest of the trend.
        try:
            coef = np.asarray(np.linalg.solve(xk.T @ xk, xk.T @ yk), dtype=np.float64)
        except np.linalg.LinAlgError:  # candidates on one row or col: no trend
            return flat
        residual = np.abs(y - x @ coef)
        robust_sigma = 1.4826 * median(residual[keep])
        keep = residual <= max(3.0 * robust_sigma, 0.01)
    # No extrapolation: outside the rows and cols the candidates span, the trend holds
    # its value at their edge.
    # (a sampled row or col stands for the stride rows or cols from it on)
    in_rows = np.flatnonzero(candidate.any(axis=1)) * stride
    in_cols = np.flatnonzero(candidate.any(axis=0)) * stride
    last_row = min(int(in_rows[-1]) + stride - 1, grid_hw[0] - 1)
    last_col = min(int(in_cols[-1]) + stride - 1, grid_hw[1] - 1)
    v_held = np.clip(v, v[in_rows[0]], v[last_row])
    u_held = np.clip(u, u[in_cols[0]], u[last_col])
    along_cols = coef[1] * u_held + coef[2] * u_held * u_held
    along_rows = coef[0] + coef[3] * v_held + coef[4] * v_held * v_held
    trend = along_rows[:, np.newaxis] + along_cols[np.newaxis, :]
    at_ref = median(trend[ref_cells])
    if not at_ref > 0.0:
        return flat
    trend *= 1.0 / at_ref
    np.clip(trend, params.trend_gain_min, params.trend_gain_max, out=trend)
    return np.asarray(trend, dtype=np.float64)


def _strided(cells: slice, stride: int) -> slice:
    """The rows (or cols) of every stride-th grid row that lie in ``cells`` (at least
    one)."""
    first = -(-cells.start // stride)
    return slice(first, max(first + 1, -(-cells.stop // stride)))
