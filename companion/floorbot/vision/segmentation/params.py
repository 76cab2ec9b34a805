"""Parameters of the local-moment floor segmenter (seed 002, IMAGE ANALYSIS).

Defaults are chosen for a 640×480 (or 320×240) camera looking down at the floor in front of
the robot, and checked on rendered frames (``bench/perception_eval.py``, with its held-out
set). Colour distances are *relative*: chromaticity (chroma / lightness, see
:mod:`floorbot.vision.segmentation.hsl`) and lightness as a fraction of the floor's own, so a
distance of 0.1 means "10 % off", whatever the light. Intensities are 8-bit levels
[0, 255].
"""

from __future__ import annotations

from dataclasses import dataclass

from floorbot.vision.frame import ParamsError
from floorbot.vision.segmentation.moments import check_window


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
    # The seed's moment_max of (M3) and (M4) is set per frame, relative to the floor's own
    # 4th moment: noise_gain × the median 4th moment of the reference windows (mean over
    # the channels). That median is the floor's sensor noise and fine texture (3σ⁴ for
    # Gaussian noise of σ), so a neighbourhood counts as fully non-uniform (m_norm = 1)
    # when its 4th moment is 30× the floor's, its deviations 30^¼ ≈ 2.3× larger: a window
    # straddling a step of 2·90^¼·σ ≈ 6σ (12 levels at σ = 2, 25 at dusk's σ = 4). A
    # fixed scale is not illumination invariant (a moment scales with the light⁴: at 35 %
    # light an edge's moment is 1.5 % of its value in room light) and smooths low-contrast
    # edges into the local mean, which blurs them over the window; a per-frame *maximum*
    # would stretch the noise of an empty floor to 1.
    noise_gain: float = 30.0
    # Lower bound of the floor's 4th moment in that rule, as a noise σ [levels]: a clean
    # synthetic frame (no noise) must not make every quantisation step an edge.
    noise_floor_levels: float = 1.0
    # Upper bound of the moment scale, and the absolute scale of the frame-level trust
    # checks below [levels⁴]: (80 / 2)⁴, a window straddling an 80-level step (m = d⁴/16)
    # or Gaussian texture of σ ≈ 30 levels (m = 3σ⁴). Also the scale of fx_min.
    moment_max: float = 40.0**4
    # Kurtosis (4th standardised moment m / v², v the window's variance) of a window that
    # is a clean step between two surfaces (1: half and half) and of one that is texture
    # (3: Gaussian noise; a thin line or speckle is above). (M3) keeps a pixel's own colour
    # (new = μ + (x − μ)·m_norm) only as far as its window is step-like, falling linearly
    # from kurtosis_step to kurtosis_texture: at an obstacle's edge the boundary stays
    # sharp, while the thin dark lines of the floor itself (wood seams, tile grout, both
    # steps of a few pixels in a 12-px window, kurtosis ≥ 3) are smoothed into the local
    # mean like any other texture instead of standing out as obstacles.
    kurtosis_step: float = 1.0
    kurtosis_texture: float = 3.0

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

    # --- Colour distance -----------------------------------------------------------------
    # Chromaticity is chroma / lightness (HSL's C / L, invariant to the light's level and
    # to vignetting); below this lightness the division would amplify noise, so it
    # divides by this instead (0.05 ≈ 13 levels, near dark_level).
    chroma_lightness_min: float = 0.05
    # Weight of the relative lightness difference L / L_floor − 1 against the
    # chromaticity difference. Lightness is what light changes most, but after the trend
    # (below) the floor's own lightness varies little, while a wall in shade, the dark
    # foot of a wall or a grey box on a grey floor differ from it *only* in lightness:
    # 1.0 makes a 15 % lightness change as decisive as a 0.15 chromaticity change.
    lightness_weight: float = 1.0
    # Chromaticity of a "strongly coloured" floor (C / L; beige and grey floors ~0.1, a
    # wooden floor ~0.7): above it the chromaticity difference is weighted by
    # chroma_knee / (the floor's chromaticity), because boards, tiles and fibres of one
    # floor vary in saturation in proportion to it (wood: each plank its own tone and
    # warmth, ±10 %); a plain floor keeps the full weight.
    chroma_knee: float = 0.3

    # --- Dynamic threshold (seed M4) -----------------------------------------------------
    # Colour tolerance [relative units] for a floor pixel: a pixel is floor when its
    # distance to the nearest floor colour is below tol(fx). 0.15: a 15 % lightness change
    # (vignetting left after the trend, the floor's own shading) is still floor; a wall in
    # shade (~30 % darker), the dark foot of a wall (~25 %), a brown box on a beige floor
    # (chromaticity 0.3 off) are not.
    colour_tol: float = 0.15
    # The seed's dynamic threshold: fx (M4) moves each pixel's tolerance between that of
    # the floor's uniform parts (fx = 1) and that of its textured parts (fx = 0),
    # tol(fx) = tol_texture + (tol_uniform − tol_texture)·fx, both measured on the
    # reference: tol = max(colour_tol, ref_spread_gain × p90 distance of its pixels to
    # the model), over the pixels with fx ≥ texture_fx and those below respectively
    # (where fewer than texture_min_share of the reference are below, or their spread
    # exceeds ref_spread_max, they are the edge of something in the strip, not the
    # floor's texture, and the textured tolerance is the uniform one). A floor whose
    # texture is in the strip (grout, grain, a rug's pile) widens its own tolerance for
    # textured pixels only; a uniform dark region stays judged by the uniform tolerance.
    # A floor pixel as odd as the reference's 90th percentile sits at half the tolerance.
    ref_spread_gain: float = 2.0
    texture_fx: float = 0.5
    texture_min_share: float = 0.10
    # Pixels whose own window is wildly non-uniform on the absolute scale (mean
    # min(m / moment_max, 1) over the channels above 1 − fx_min) and not step-like
    # (channel-mean step likeness below ½: texture, not an edge) are never floor ("higher
    # moment values indicate obstacles"): strongly textured things of floor colour.
    # Decided per grid block (the pixels of the block take its verdict), for areas of
    # such blocks (a 3×3 opening): the neighbourhood of a thin dark chair leg is as
    # non-uniform and not step-like, but only a block or two wide.
    fx_min: float = 0.05

    # --- Lightness trend (the floor model follows the floor across the image) ----------
    # The floor darkens towards the corners (vignetting: 20 % in the corners of a typical
    # wide-angle camera) and with the light (a lamp's falloff); a smooth trend of the
    # floor's relative lightness is fitted on the moment grid (see
    # :func:`floorbot.vision.segmentation.trend.lightness_trend`) and every pixel is compared
    # with the floor as it would look *there*. Candidate windows: within colour_tol in
    # chromaticity, within ±trend_range in lightness, fx ≥ trend_fx_min, connected to the
    # reference; at least trend_min_cells of them, else no trend. The trend is clipped to
    # [trend_gain_min, trend_gain_max] of the reference's lightness: vignetting and a
    # lamp's falloff stay within ±30 %; anything more is not the same floor. trend_range
    # 0 disables the trend.
    trend_range: float = 0.25
    trend_fx_min: float = 0.5
    trend_min_cells: int = 12
    trend_gain_min: float = 0.7
    trend_gain_max: float = 1.3

    # --- Floor palette (a patterned floor has several colours) -------------------------
    # Up to palette_modes colours make the floor model: the reference's median colour,
    # then the median of the reference pixels farther than colour_tol from every colour so
    # far, while those are between palette_min_share and palette_max_share of the
    # reference (a rug's light diamonds on its red ground). An obstacle reaching into the
    # strip must not become a floor colour: only pixels of regions *enclosed* by the floor
    # count, regions touching the top of a zone palette_guard × the strip's height above
    # the strip are discarded (anything standing on the floor in front of the robot
    # reaches up through the strip and beyond; a floor patch ends). Over the image, too, a
    # further colour is floor only in regions of it enclosed by the floor (touching
    # neither the top row nor a pixel of no floor colour): a wall of a rug diamond's
    # colour is no floor. 1 disables the palette.
    palette_modes: int = 3
    palette_min_share: float = 0.10
    palette_max_share: float = 0.40
    palette_guard: float = 1.0

    # --- Clean-up ------------------------------------------------------------------------
    # Side [px] of the median filter applied to the binary floor image (odd; 0 or 1
    # disables). Removes isolated pixels that match the floor colour by chance inside
    # textured obstacles, and isolated noise rejects on the floor. 3 px removes all the
    # isolated specks of the synthetic test scenes, as 5 px does, at a ninth of the cost
    # (OpenCV's 5×5 byte median takes a slower histogram path).
    median_px: int = 3
    # Floor must be 8-connected to the reference region: the top of a box or a wall that
    # happens to match the floor's colour far up the image is not floor unless the floor
    # leads there.
    connect_to_reference: bool = True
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
    # The reference region must itself be floor, else the frame is "unknown": its median
    # fx on the absolute scale (moment_max) must reach ref_fx_min (0.5: half the moment
    # budget; plain, noisy, carpet-like and tiled floors sit above 0.9, a strongly
    # textured rug or an edge across the strip below), the p90 distance of its uniform
    # pixels to the nearest floor colour must stay below ref_spread_max (0.25: the
    # floors' own spread stays below 0.15; an obstacle or a pattern the palette cannot
    # explain on more than a tenth of the strip exceeds it), and at least ref_valid_frac
    # (half) of it must be well exposed.
    ref_fx_min: float = 0.5
    ref_spread_max: float = 0.25
    ref_valid_frac: float = 0.5
    # A frame whose median fx on the absolute scale is below this is "wildly non-uniform"
    # (heavy noise, a cluttered close-up, a checkerboard floor): most of it breaks seed
    # 002's uniform-floor assumption, the floor model does not apply, the frame is
    # "unknown".
    frame_fx_min: float = 0.2
    # The seed's reading (True): a frame whose reference region is not uniform, or too
    # spread in colour, or whose whole frame is wildly non-uniform, is "unknown" as a
    # whole. Real floors break that test (glossy tiles with reflections, wood grain, a
    # patterned carpet, light changing across the strip: issue 11 measured half of a set
    # of real indoor photos refused), so the fused segmenter (floorbot.vision.fused) runs
    # with False: the reference is always taken as the floor sample, its palette gets up
    # to palette_modes colours, and its tolerances are capped at lenient_tol_max (a floor
    # spread wider than that is judged by the cap, not refused). Only frames that cannot
    # be read (badly exposed) stay "unknown".
    strict_reference: bool = True
    lenient_tol_max: float = 0.35

    def __post_init__(self) -> None:
        check_window(self.window_px, self.step_px)
        fractions = {
            "ref_height_frac": self.ref_height_frac,
            "ref_width_frac": self.ref_width_frac,
            "texture_fx": self.texture_fx,
            "texture_min_share": self.texture_min_share,
            "fx_min": self.fx_min,
            "trend_fx_min": self.trend_fx_min,
            "palette_min_share": self.palette_min_share,
            "palette_max_share": self.palette_max_share,
            "max_clipped_frac": self.max_clipped_frac,
            "ref_fx_min": self.ref_fx_min,
            "ref_valid_frac": self.ref_valid_frac,
            "frame_fx_min": self.frame_fx_min,
            "chroma_lightness_min": self.chroma_lightness_min,
        }
        if not self.chroma_knee > 0.0:
            raise ParamsError(f"chroma_knee: expected a value > 0, found {self.chroma_knee}")
        for name, value in fractions.items():
            if not 0.0 <= value <= 1.0:
                raise ParamsError(f"{name}: expected a fraction in [0, 1], found {value}")
        if self.ref_height_frac == 0.0 or self.ref_width_frac == 0.0:
            raise ParamsError("ref_height_frac, ref_width_frac: expected > 0")
        if self.chroma_lightness_min == 0.0:
            raise ParamsError("chroma_lightness_min: expected > 0")
        positives = {
            "noise_gain": self.noise_gain,
            "moment_max": self.moment_max,
            "colour_tol": self.colour_tol,
            "ref_spread_max": self.ref_spread_max,
            "lenient_tol_max": self.lenient_tol_max,
        }
        for name, value in positives.items():
            if not value > 0.0:
                raise ParamsError(f"{name}: expected a value > 0, found {value}")
        non_negative = {
            "noise_floor_levels": self.noise_floor_levels,
            "ref_spread_gain": self.ref_spread_gain,
            "lightness_weight": self.lightness_weight,
            "trend_range": self.trend_range,
            "palette_guard": self.palette_guard,
        }
        for name, value in non_negative.items():
            if not value >= 0.0:
                raise ParamsError(f"{name}: expected a value ≥ 0, found {value}")
        if not 0.0 <= self.kurtosis_step < self.kurtosis_texture:
            raise ParamsError(
                "kurtosis_step, kurtosis_texture: expected 0 ≤ kurtosis_step < "
                f"kurtosis_texture, found {self.kurtosis_step}, {self.kurtosis_texture}"
            )
        if not 0.0 < self.trend_gain_min <= 1.0 <= self.trend_gain_max:
            raise ParamsError(
                "trend_gain_min, trend_gain_max: expected 0 < min ≤ 1 ≤ max, found "
                f"{self.trend_gain_min}, {self.trend_gain_max}"
            )
        if self.palette_min_share > self.palette_max_share:
            raise ParamsError("palette_min_share: expected ≤ palette_max_share")
        for name in ("ref_sample_px", "strip_px", "palette_modes"):
            if getattr(self, name) < 1:
                raise ParamsError(f"{name}: expected an integer ≥ 1, found {getattr(self, name)}")
        if self.trend_min_cells < TREND_MIN_FIT:
            raise ParamsError(
                f"trend_min_cells: expected ≥ {TREND_MIN_FIT} (the trend has 5 terms), "
                f"found {self.trend_min_cells}"
            )
        if self.median_px < 0 or (self.median_px > 1 and self.median_px % 2 == 0):
            raise ParamsError(f"median_px: expected 0, 1 or an odd size, found {self.median_px}")
        if not 0 <= self.dark_level < self.saturated_level <= 255:
            raise ParamsError(
                "dark_level, saturated_level: expected 0 ≤ dark_level < saturated_level ≤ 255, "
                f"found {self.dark_level}, {self.saturated_level}"
            )


#: Fewest grid windows a lightness trend (5 coefficients) is fitted on.
TREND_MIN_FIT = 6
