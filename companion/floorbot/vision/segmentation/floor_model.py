"""The floor model shared by both moment segmenters: the floor's colours and tolerances
from the reference region (step 9 of :mod:`floorbot.vision.segmentation.fast`); a
reference that cannot be a floor sample gives a reason instead, and the frame is "unknown".

Colours are points (a, b, L): a, b the chromaticity plane (HSL chroma / lightness times
cos, sin of the hue; see :mod:`floorbot.vision.segmentation.hsl`), L the HSL lightness. The distance
of a pixel to a floor colour is relative (:func:`colour_distance`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from floorbot.vision.segmentation.params import MomentParams
from floorbot.vision.segmentation.reference import median, p90

Bool = NDArray[np.bool_]
Float = NDArray[np.floating]
F64 = NDArray[np.float64]


class FloorColour(NamedTuple):
    """One colour of the floor: chromaticity-plane a, b and lightness L ∈ (0, 1]."""

    a: float
    b: float
    lightness: float


@dataclass(frozen=True)
class FloorModel:
    """The floor's colours (the first is the reference's median) and the tolerances
    derived from the reference's spread around them [relative units]."""

    colours: tuple[FloorColour, ...]
    spread_uniform: float  # p90 distance of the uniform reference pixels (fx ≥ texture_fx)
    spread_texture: float  # p90 distance of the textured ones (fx < texture_fx)
    tol_uniform: float  # the colour tolerance at fx = 1
    tol_texture: float  # the colour tolerance at fx = 0


def colour_distance(
    a: Float, b: Float, lightness: Float, colour: FloorColour, params: MomentParams
) -> F64:
    """Relative distance of pixels (a, b, L) to a floor colour:
    √(s²·((a − a_f)² + (b − b_f)²) + (w·(L / L_f − 1))²), w = lightness_weight and
    s = :func:`chroma_scale` of the floor colour."""
    l_floor = max(colour.lightness, params.chroma_lightness_min)
    s = chroma_scale(colour, params)
    da = s * (np.asarray(a, dtype=np.float64) - colour.a)
    db = s * (np.asarray(b, dtype=np.float64) - colour.b)
    dl = params.lightness_weight * (np.asarray(lightness, dtype=np.float64) / l_floor - 1.0)
    return np.asarray(np.sqrt(da * da + db * db + dl * dl), dtype=np.float64)


def chroma_scale(colour: FloorColour, params: MomentParams) -> float:
    """Weight of the chromaticity difference to a floor colour: 1, or ρ_knee / ρ_f for a
    strongly coloured floor whose chromaticity ρ_f = |(a_f, b_f)| exceeds ρ_knee =
    ``chroma_knee``: its boards or fibres vary in saturation in proportion to it."""
    rho = float(np.hypot(colour.a, colour.b))
    return 1.0 if rho <= params.chroma_knee else params.chroma_knee / rho


def _enclosed(candidates: Bool) -> Bool:
    """The candidates not 4-connected (through candidates) to the zone's top row."""
    labels, _ = ndimage.label(candidates)
    touching = np.unique(labels[0])
    return candidates & ~np.isin(labels, touching[touching > 0])


GuardZone = Callable[[], tuple[Float, Float, Float, Bool]]
"""Returns (a, b, L, valid) of the guard zone: the ``guard_rows`` rows above the
reference region, in its columns."""


def floor_model(
    a: Float,
    b: Float,
    lightness: Float,
    fx: Float,
    valid: Bool,
    params: MomentParams,
    guard: GuardZone | None = None,
) -> tuple[FloorModel | None, str]:
    """Floor model from the reference region, or None and the reason it cannot be one.

    The first floor colour is the per-coordinate median (robust to a few odd pixels) of
    the processed reference pixels; further colours (a patterned floor) are the medians
    of the reference pixels far from every colour so far, if they make up a large enough
    share and lie in regions enclosed by the floor: not 4-connected, through far pixels
    of the reference and of the guard zone above it, to the guard zone's top row (see
    :class:`MomentParams`, palette). The spreads are the 90th percentiles of the
    reference pixels' distances to their nearest colour, for the uniform
    (fx ≥ texture_fx) and the textured pixels apart.

    Args:
        a, b, lightness: chromaticity-plane coordinates and lightness of the processed
            pixels of the reference region.
        fx: their uniformity (seed M4).
        valid: their exposure mask (True = well exposed).
        guard: the guard zone, asked for only if a second colour is considered; None:
            no guard zone (the reference region's own top row is the guard's top).
    """
    # Every ref_sample_px-th pixel in both directions: medians and a p90 do not need all
    # of them, and the partial sorts are the costliest part of the model.
    k = params.ref_sample_px
    ref_a, ref_b, ref_l, ref_fx = (
        np.asarray(v[::k, ::k], dtype=np.float64) for v in (a, b, lightness, fx)
    )
    ref_valid = np.asarray(valid[::k, ::k], dtype=np.bool_)
    n_valid = int(np.count_nonzero(ref_valid))
    valid_frac = n_valid / ref_valid.size
    if valid_frac < params.ref_valid_frac:
        return None, (
            f"reference region badly exposed: {valid_frac:.0%} usable "
            f"(need {params.ref_valid_frac:.0%})"
        )
    colours = [FloorColour(*(median(v[ref_valid]) for v in (ref_a, ref_b, ref_l)))]
    nearest = colour_distance(ref_a, ref_b, ref_l, colours[0], params)
    zone: tuple[F64, F64, F64, Bool] | None = None  # guard zone + reference, subsampled
    zone_nearest = nearest
    while len(colours) < params.palette_modes:
        far = (nearest > params.colour_tol) & ref_valid
        if int(np.count_nonzero(far)) < params.palette_min_share * n_valid:
            break  # (the common case: a one-colour floor; no guard zone needed)
        if zone is None:
            zone = _zone(ref_a, ref_b, ref_l, ref_valid, guard, k)
            zone_nearest = colour_distance(zone[0], zone[1], zone[2], colours[0], params)
            for colour in colours[1:]:
                np.minimum(
                    zone_nearest, colour_distance(*zone[:3], colour, params), out=zone_nearest
                )
        first = zone[0].shape[0] - ref_a.shape[0]
        far = _enclosed((zone_nearest > params.colour_tol) & zone[3])[first:] & ref_valid
        share = int(np.count_nonzero(far)) / n_valid
        if not params.palette_min_share <= share <= params.palette_max_share:
            break
        colour = FloorColour(*(median(v[far]) for v in (ref_a, ref_b, ref_l)))
        colours.append(colour)
        np.minimum(nearest, colour_distance(ref_a, ref_b, ref_l, colour, params), out=nearest)
        np.minimum(zone_nearest, colour_distance(*zone[:3], colour, params), out=zone_nearest)
    dist = nearest[ref_valid]
    textured = ref_fx[ref_valid] < params.texture_fx
    uniform = ~textured
    n_textured = int(np.count_nonzero(textured))
    n_uniform = int(np.count_nonzero(uniform))
    # A handful of textured pixels, or textured pixels spread wider than any floor's
    # texture, are the edge of something in the strip, not the floor's texture: then the
    # textured tolerance is the uniform one.
    enough = max(1, round(params.texture_min_share * dist.size))
    spread_uniform = p90(dist[uniform]) if n_uniform >= enough else p90(dist)
    strict = params.strict_reference
    if spread_uniform > params.ref_spread_max and strict:
        return None, (
            f"reference region not uniform: colour spread {spread_uniform:.3f} > "
            f"{params.ref_spread_max}"
        )
    spread_texture = p90(dist[textured]) if n_textured >= enough else spread_uniform
    if spread_texture > params.ref_spread_max and strict:
        spread_texture = spread_uniform
    gain, tol = params.ref_spread_gain, params.colour_tol
    cap = np.inf if strict else params.lenient_tol_max
    return FloorModel(
        colours=tuple(colours),
        spread_uniform=spread_uniform,
        spread_texture=spread_texture,
        tol_uniform=min(cap, max(tol, gain * spread_uniform)),
        tol_texture=min(cap, max(tol, gain * spread_texture)),
    ), ""


def _zone(
    ref_a: F64, ref_b: F64, ref_l: F64, ref_valid: Bool, guard: GuardZone | None, k: int
) -> tuple[F64, F64, F64, Bool]:
    """The guard zone (subsampled like the reference) stacked above the reference."""
    if guard is None:
        return ref_a, ref_b, ref_l, ref_valid
    g_a, g_b, g_l, g_valid = guard()
    stacked = [
        np.concatenate([np.asarray(g[::k, ::k], dtype=np.float64), r])
        for g, r in ((g_a, ref_a), (g_b, ref_b), (g_l, ref_l))
    ]
    valid = np.concatenate([np.asarray(g_valid[::k, ::k], dtype=np.bool_), ref_valid])
    return stacked[0], stacked[1], stacked[2], valid
