"""Parameters of the local-moment floor segmenter (seed 002, IMAGE ANALYSIS).

Defaults are chosen for a 640×480 (or 320×240) camera looking down at the floor in front of
the robot; colour distances are in HSL-bicone units where L and chroma span [0, 1] (see
:mod:`floorbot.vision.color`); intensities are 8-bit levels [0, 255].
"""

from __future__ import annotations

from dataclasses import dataclass

from floorbot.vision.frame import ParamsError
from floorbot.vision.moments import check_window


@dataclass(frozen=True)
class MomentParams:
    """Every tunable of :func:`floorbot.vision.segment_moments`, with its default."""

    # --- Local statistics, seed (M1)/(M2) -----------------------------------------------
    # Grid step [px] of the seed's "analysis on a subset of pixels": moments are evaluated
    # once per step×step block and linearly interpolated back. 4 px keeps the grid at
    # 160×120 for 640×480 (16× fewer evaluations) while an interpolated moment still
    # changes within a few pixels of an obstacle edge.
    step_px: int = 4
    # Window side [px] of (M1)/(M2), an odd multiple of step_px (the window is whole
    # blocks centred on the grid point). 12 px = 144 pixels per window: enough samples for
    # a stable 4th moment (its relative standard error on Gaussian noise is ~0.3), small
    # enough that the band of raised moments around an obstacle edge stays ±6 px.
    window_px: int = 12

    # --- Normalisation of the moments ----------------------------------------------------
    # moment_max [levels⁴] of seed (M4); also the scale of m_norm = min(m / moment_max, 1)
    # used in (M3). A fixed scale, not a per-frame maximum or percentile: dividing by the
    # frame's own maximum would stretch the sensor noise of an empty, uniform floor to 1
    # and call it an obstacle. (80 / 2)⁴: a window straddling a step of 80 levels (half on
    # each side, m = d⁴/16) reaches m_norm = 1, as does Gaussian texture of σ ≈ 30 levels
    # (m = 3σ⁴); sensor noise (σ ≈ 3, m ≈ 250) stays at ~1e-4.
    moment_max: float = 40.0**4

    # --- Floor model: reference region --------------------------------------------------
    # The floor model is the colour of a strip known to be floor: the bottom-centre of the
    # image, just in front of the robot (the robot stands on it; the reactive loop of seed
    # 002 stops before anything gets this close). Height and width as fractions of the
    # frame: the bottom 15 % of rows, the middle 40 % of columns.
    ref_height_frac: float = 0.15
    ref_width_frac: float = 0.40
    # The model uses every ref_sample_px-th reference pixel in both directions [px]: 2
    # still leaves ~4600 samples at 640×480 (~300 at 160×120) for medians and a p90.
    ref_sample_px: int = 2

    # --- Dynamic threshold (seed M4) -----------------------------------------------------
    # Colour tolerance [bicone units] for a perfectly uniform pixel (fx = 1): the pixel is
    # floor when its distance to the floor model is below tol(fx). 0.10 is a chroma change
    # of 25 levels (max − min of R, G, B) or, with lightness_weight 0.5, a lightness change
    # of 0.2 (51 levels): a brown box on a beige floor is 0.22 away, a mid-grey one 0.15.
    colour_tol: float = 0.10
    # The tolerance at fx = 0, as a fraction of the tolerance at fx = 1; in between it is
    # linear: tol(fx) = tol₁·(tol_at_fx0 + (1 − tol_at_fx0)·fx). Near an obstacle edge fx
    # is low and (M3) keeps the raw pixel colour (with its noise), so the threshold shrinks
    # to demand a closer match there without rejecting noisy floor right at the edge:
    # 0.5 × 0.10 = 0.05 is about twice the bicone noise of σ = 3 levels of sensor noise.
    tol_at_fx0: float = 0.5
    # Threshold adaptation to the floor's own texture: tol₁ = max(colour_tol,
    # ref_spread_gain × p90 distance of the reference pixels to the model). A tiled or
    # patterned floor widens its own tolerance (a floor pixel as odd as the reference's
    # 90th percentile sits at half the tolerance); a plain floor keeps colour_tol.
    ref_spread_gain: float = 2.0
    # Pixels with fx below this are never floor: their neighbourhood is so non-uniform
    # (mean m_norm > 0.95: all three channels at or near moment_max) that the seed's
    # assumption fails there ("higher moment values indicate obstacles"). Floor within
    # window_px/2 of a step of ≥ 80 levels in all three channels (a black object on a
    # light floor) therefore counts as obstacle: a safety margin of up to 6 px.
    fx_min: float = 0.05
    # Weight of the lightness difference in the bicone distance. Lightness is what
    # illumination changes most (shadows, vignetting, auto-exposure); 0.5 tolerates a
    # ±0.2 L change on a plain floor while dark or bright obstacles still stand out.
    lightness_weight: float = 0.5
    # Side [px] of the median filter applied to the binary floor image (odd; 0 or 1
    # disables). Removes isolated pixels that match the floor colour by chance inside
    # textured obstacles, and isolated noise rejects on the floor. 3 px removes all the
    # isolated specks of the synthetic test scenes, as 5 px does, at a ninth of the cost
    # (OpenCV's 5×5 byte median takes a slower histogram path).
    median_px: int = 3
    # Pixels per processing strip of the fast path's full-resolution passes (the strip
    # height is this over the frame width, rounded down to a multiple of step_px). Does
    # not change the result (tested). 64 rows at 640 px (128 at 320 px) keep each scratch
    # array near 0.5 MB, in cache and recycled by the allocator instead of page-faulted
    # anew on every frame, with few enough strips that call overhead stays small.
    strip_px: int = 64 * 640

    # --- Exposure: pixels and frames that cannot be trusted --------------------------------
    # A pixel with any channel ≥ saturated_level is clipped (its colour is not the
    # surface's; cameras and JPEG clip a few levels below 255); one with every channel
    # ≤ dark_level carries no colour (at 12 levels, σ ≈ 3 sensor noise is a quarter of
    # the signal and the hue is noise). Both are "unknown", never floor.
    saturated_level: int = 250
    dark_level: int = 12
    # The frame is "unknown" when more than this fraction of its pixels is clipped bright,
    # or more than this fraction is dark: then the exposure is wrong, not the scene.
    max_clipped_frac: float = 0.5

    # --- Frame-level trust in the floor model --------------------------------------------
    # The reference region must itself be uniform floor, else the frame is "unknown":
    # its median fx must reach ref_fx_min (0.5: half the moment budget; plain, noisy,
    # carpet-like and tiled floors sit above 0.9, a textured rug or an edge across the
    # strip below), the p90 distance of its pixels to the model must stay below
    # ref_spread_max (0.12, just above colour_tol: an obstacle on more than a tenth of the
    # strip fails it), and at least ref_valid_frac (half) of it must be well exposed.
    ref_fx_min: float = 0.5
    ref_spread_max: float = 0.12
    ref_valid_frac: float = 0.5
    # A frame whose median fx is below this is "wildly non-uniform" (heavy noise, a
    # cluttered close-up, a checkerboard floor): most of it breaks seed 002's
    # uniform-floor assumption, the floor model does not apply, the frame is "unknown".
    frame_fx_min: float = 0.2

    def __post_init__(self) -> None:
        check_window(self.window_px, self.step_px)
        fractions = {
            "ref_height_frac": self.ref_height_frac,
            "ref_width_frac": self.ref_width_frac,
            "tol_at_fx0": self.tol_at_fx0,
            "fx_min": self.fx_min,
            "max_clipped_frac": self.max_clipped_frac,
            "ref_fx_min": self.ref_fx_min,
            "ref_valid_frac": self.ref_valid_frac,
            "frame_fx_min": self.frame_fx_min,
        }
        for name, value in fractions.items():
            if not 0.0 <= value <= 1.0:
                raise ParamsError(f"{name}: expected a fraction in [0, 1], found {value}")
        if self.ref_height_frac == 0.0 or self.ref_width_frac == 0.0:
            raise ParamsError("ref_height_frac, ref_width_frac: expected > 0")
        positives = {
            "moment_max": self.moment_max,
            "colour_tol": self.colour_tol,
            "ref_spread_max": self.ref_spread_max,
        }
        for name, value in positives.items():
            if not value > 0.0:
                raise ParamsError(f"{name}: expected a value > 0, found {value}")
        if self.ref_spread_gain < 0.0 or self.lightness_weight < 0.0:
            raise ParamsError("ref_spread_gain, lightness_weight: expected values ≥ 0")
        if self.ref_sample_px < 1:
            raise ParamsError(f"ref_sample_px: expected an integer ≥ 1, found {self.ref_sample_px}")
        if self.strip_px < 1:
            raise ParamsError(f"strip_px: expected an integer ≥ 1, found {self.strip_px}")
        if self.median_px < 0 or (self.median_px > 1 and self.median_px % 2 == 0):
            raise ParamsError(f"median_px: expected 0, 1 or an odd size, found {self.median_px}")
        if not 0 <= self.dark_level < self.saturated_level <= 255:
            raise ParamsError(
                "dark_level, saturated_level: expected 0 ≤ dark_level < saturated_level ≤ 255, "
                f"found {self.dark_level}, {self.saturated_level}"
            )
