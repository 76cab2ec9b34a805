"""Floor markings told from obstacles by parallax: the floor moves as its homography says.

Seed 002's floor model is one colour (a few, with the palette) taken in front of the robot:
a rug's border, a change of material at a doorway (wood to tiles), a shaded patch are not
that colour and so are "obstacles" — in the simulated apartment a fifth of the frames
stopped the robot for nothing (``bench/perception_path.py``). Issue 11 asks for temporal
evidence: when the robot moves, floor texture moves exactly as the floor homography
predicts, a standing obstacle does not.

The test (a choice between two planes, per image column, against an earlier view taken
``min_baseline_m``-``max_baseline_m`` away, through the believed pose change):

1. The column's first obstacle foot (the scan's rules, :func:`floorbot.vision.scan.
   blocked_pixels`) at floor range r_f, and the band of rows above it whose floor points
   lie between r_f and r_f·(1 + ``max_rise``), no higher than ``max_height_m`` on a face
   standing at r_f (the band a standing obstacle fills with its face from its foot up).
2. Two hypotheses for every pixel of the band (the column and ``half_width_px`` either
   side): the *floor* — the pixel's ray meets the floor (z = 0) — and the *standing face*
   — the ray meets a vertical plane through the foot, across the line of sight, at the
   height h·(1 − r_f / r) the ray has there (h the camera's height, r the pixel's floor
   range). Both points are carried into the earlier view (the pose change, then the
   camera's projection with its lens distortion) and the earlier (blurred) grey image is
   sampled there.
3. The residual of each hypothesis, |now − earlier|, after removing the band's median
   difference (vignetting, a light change), averaged over chunks of rows up the band.
   A chunk votes only where the two hypotheses predict places at least
   ``min_disparity_px`` apart (near the foot they coincide) and one residual is clearly
   the smaller: below ``ratio`` times the other and ``min_gain_levels`` grey levels
   under it. An untextured band (a plain wall, a uniform rug border) does not vote.
4. The band up to the last *floor* chunk below the first *face* chunk is floor (a
   marking); the column is then tested again from above it (the real wall behind the
   rug), up to ``passes`` times. A column with no floor chunk keeps its obstacle.

5. A plain band (no chunk voted, all of it in the earlier view: a doorway's plain tiles,
   whose 4 mm grout lines are too faint and too few near the foot) is followed on up the
   obstacle, every row, while its pixels stay blocked (rows the mask calls floor end it),
   below the horizon and within ``beyond_plain_range_m``: the first window of
   ``chunk_rows`` rows that votes decides, and at the first *edge* (``edge_levels``:
   where the image changes fast, past the foot's own) the window on it decides, voting or
   not. Floor: the band up to there is floor; the column is tested again from above it,
   except from above an edge (what lies above an edge is another thing — a 3 cm coat
   stand base on the hallway's tiles — for which this foot's two hypotheses no longer
   stand). Why the first vote and the edge: the far end of a plain patch of another
   material is a line *on the floor* (the floor hypothesis predicts it exactly), the top
   of a plain box is a line *on its face*; a 3 cm base beyond the tiles' line was cleared
   with the tiles when the floor behind it could vote for it (``bench/doorways.py``).

So nothing is ever *made* an obstacle, and an obstacle is cleared only where the earlier
view shows, in the texture above its foot, that the floor hypothesis explains the image
and the standing one does not. A plain obstacle (untextured) stays; a low thing (a 3 cm
lamp base) stays, as the top edge of its face votes "face" before the floor behind it
can vote "floor". Without a believed pose or an earlier view at the right distance the
check is skipped (the frame stands alone).

Pure compute; image ``[row, col]``, row 0 at the top unless said "bottom-first".
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile
from floorbot.geometry import Pose2D, relative
from floorbot.vision.frame import FloorMask, ParamsError
from floorbot.vision.scan import (
    MAX_RANGE_M,
    REGION_RULES,
    ObstacleRules,
    ScanGeometry,
    blocked_pixels,
    scan_geometry,
)

F32 = NDArray[np.float32]
F64 = NDArray[np.float64]


@dataclass(frozen=True)
class ParallaxParams:
    """Attributes (module docstring for the steps):
    min_baseline_m, max_baseline_m: [m] how far the camera's optical centre moved between
        the earlier view and now (nearer: too little parallax; farther: the views differ
        too much and the pose change is less certain).
    max_range_m: [m] feet farther than this are not tested (the parallax of a 5 cm
        baseline is under a pixel there).
    max_rise: the band reaches floor ranges up to (1 + max_rise)·r_f.
    max_height_m: [m] ... and heights up to this on a face standing at r_f.
    chunk_rows: rows per vote at 240 image rows (scaled with the image height).
    half_width_px: [px] columns either side of the tested one, at 240 rows (scaled).
    min_disparity_px: [px] at 240 rows (scaled): a chunk votes where the two hypotheses
        predict places at least this far apart.
    ratio, min_gain_levels: a hypothesis wins a chunk when its residual is below ratio ×
        the other's and at least min_gain_levels [grey levels] under it.
    min_contrast_levels: [grey levels] a chunk votes only where the earlier view differs
        by this much (mean absolute) between the places the two hypotheses predict: on a
        plain surface both predictions look alike and nothing is learnt.
    passes: columns are tested again above a cleared band this many times at most.
    blur_px: [px] Gaussian σ of the grey images compared (at 240 rows, scaled).
    tolerance_px: [px] at 240 rows (scaled): each hypothesis is also sampled this far
        either side of its prediction, along the line to the other's, and the best of the
        three counts (the renderer's texture filtering, the lens blur and the pose leave
        edges a fraction of a pixel off).
    beyond_plain_range_m: [m] step 5 follows a plain band up the obstacle to floor
        ranges this far at most; 0: off.
    edge_levels: [grey levels per row] step 5: an edge is where the (blurred) grey image
        changes this fast from row to row, above the foot's own edge (the rows from the
        foot on that change this fast) and at least ``edge_skip_px`` rows above the foot.
    edge_skip_px: [px] at 240 rows (scaled).
    """

    min_baseline_m: float = 0.03
    max_baseline_m: float = 0.30
    max_range_m: float = 1.5
    max_rise: float = 1.5
    max_height_m: float = 0.12
    chunk_rows: int = 4
    half_width_px: int = 2
    min_disparity_px: float = 1.5
    ratio: float = 0.6
    min_gain_levels: float = 0.5
    min_contrast_levels: float = 2.0
    passes: int = 8
    blur_px: float = 1.0
    tolerance_px: float = 0.75
    beyond_plain_range_m: float = 3.0
    edge_levels: float = 20.0
    edge_skip_px: int = 2

    def __post_init__(self) -> None:
        if not 0.0 < self.min_baseline_m < self.max_baseline_m:
            raise ParamsError(
                "min_baseline_m, max_baseline_m: expected 0 < min < max, found "
                f"{self.min_baseline_m}, {self.max_baseline_m}"
            )
        if self.chunk_rows < 1 or self.half_width_px < 0 or self.passes < 1:
            raise ParamsError(
                "chunk_rows ≥ 1, half_width_px ≥ 0, passes ≥ 1 expected, found "
                f"{self.chunk_rows}, {self.half_width_px}, {self.passes}"
            )
        if not 0.0 < self.ratio < 1.0:
            raise ParamsError(f"ratio: expected a value in (0, 1), found {self.ratio}")
        if self.beyond_plain_range_m < 0.0 or self.edge_levels <= 0.0 or self.edge_skip_px < 0:
            raise ParamsError(
                "beyond_plain_range_m ≥ 0, edge_levels > 0, edge_skip_px ≥ 0 expected, found "
                f"{self.beyond_plain_range_m}, {self.edge_levels}, {self.edge_skip_px}"
            )


@dataclass(frozen=True)
class View:
    """A frame as the parallax check keeps it.

    Attributes:
        grey: H×W float32 grey image [grey levels], blurred (``ParallaxParams.blur_px``),
            as the camera delivered it (distorted).
        pose: the believed pose of the robot's axle centre (a fixed frame) when taken.
        pan_rad: [rad] the camera's pan then.
    """

    grey: F32
    pose: Pose2D
    pan_rad: float


def view_of(
    frame_bgr: NDArray[np.uint8], pose: Pose2D, pan_rad: float, params: ParallaxParams | None = None
) -> View:
    """The :class:`View` of a frame (H×W×3 uint8 BGR)."""
    p = params or ParallaxParams()
    grey = np.asarray(cv2.cvtColor(frame_bgr, cv2.COLOR_BGR2GRAY), dtype=np.float32)
    sigma = p.blur_px * frame_bgr.shape[0] / 240.0
    return View(np.asarray(cv2.GaussianBlur(grey, (0, 0), sigma), np.float32), pose, pan_rad)


def optical_centre(camera: CameraProfile, view: View) -> tuple[float, float]:
    """(x, y) [m] of the camera's optical centre in the pose's frame when ``view`` was
    taken."""
    _, centre = camera.pose_in_robot(view.pan_rad)
    c, s = math.cos(view.pose.theta_rad), math.sin(view.pose.theta_rad)
    return (
        view.pose.x_m + c * centre[0] - s * centre[1],
        view.pose.y_m + s * centre[0] + c * centre[1],
    )


def baseline_m(camera: CameraProfile, now: View, past: View) -> float:
    """[m] how far the optical centre moved from ``past`` to ``now``."""
    (x0, y0), (x1, y1) = optical_centre(camera, past), optical_centre(camera, now)
    return math.hypot(x1 - x0, y1 - y0)


def clear_markings(
    mask: FloorMask,
    now: View,
    past: View,
    camera: CameraProfile,
    rules: ObstacleRules = REGION_RULES,
    params: ParallaxParams | None = None,
    max_range_m: float = MAX_RANGE_M,
) -> FloorMask:
    """``mask`` with the floor markings the parallax check finds made floor (module
    docstring). ``camera`` is the calibration profile (scaled to the mask's size here);
    ``rules`` and ``max_range_m`` those of the scan that will read the mask."""
    p = params or ParallaxParams()
    if mask.status != "ok":
        return mask
    h, w = mask.floor.shape
    if (camera.intrinsics.width_px, camera.intrinsics.height_px) != (w, h):
        camera = camera.scaled(w, h)
    if now.grey.shape != (h, w) or past.grey.shape != (h, w):
        raise ValueError(f"views {now.grey.shape}, {past.grey.shape} for a mask {(h, w)}")
    scale = h / 240.0
    chunk = max(1, round(p.chunk_rows * scale))
    half = round(p.half_width_px * scale)
    g = scan_geometry(camera, now.pan_rad, max_range_m)
    blocked, unknown = blocked_pixels(mask, g, rules)
    project = _projector(camera, now, past)
    height = float(camera.pose_in_robot(now.pan_rad)[1][2])
    # the band's far end: the rise, or the height limit on a face standing at the foot
    rise = 1.0 + p.max_rise
    if p.max_height_m < height:
        rise = min(rise, 1.0 / (1.0 - p.max_height_m / height))
    rows = np.arange(h)[:, np.newaxis]
    here_grey = now.grey[::-1]  # bottom-first
    if p.beyond_plain_range_m > 0.0:  # step 5's edges
        skip = max(1, round(p.edge_skip_px * scale))
        gradient = np.zeros_like(here_grey)
        gradient[1:-1] = 0.5 * np.abs(here_grey[2:] - here_grey[:-2])
        edges = gradient >= p.edge_levels
        edge_row, plain_row = _edge_rows(edges), _edge_rows(~edges)
    sight = _Sight(g, blocked, here_grey, past.grey, project, height, w, h)
    cleared = np.zeros((h, w), dtype=np.bool_)  # bottom-first
    start = np.zeros(w, dtype=np.intp)
    active = np.ones(w, dtype=np.bool_)
    all_cols = np.arange(w)
    for _ in range(p.passes):
        pending = blocked & (rows >= start[np.newaxis, :])
        first = pending.argmax(axis=0)
        foot_m = g.range_m[first, all_cols]
        with np.errstate(invalid="ignore"):
            near = foot_m <= p.max_range_m
        test = pending[first, all_cols] & active & ~unknown[first, all_cols] & near
        cols = np.flatnonzero(test)
        if cols.size == 0:
            break
        k, r_f = first[cols], foot_m[cols]
        with np.errstate(invalid="ignore"):
            in_band = (
                (rows >= k[np.newaxis, :])
                & g.in_reach[:, cols]
                & (g.range_m[:, cols] <= rise * r_f[np.newaxis, :])
            )
        # at most MAX_SAMPLES rows per band, evenly spaced (a near foot's band is tall)
        stride = np.maximum(1, -(-in_band.sum(axis=0) // MAX_SAMPLES))
        n_chunks = in_band.sum(axis=0) // (stride * chunk)
        active[cols[n_chunks == 0]] = False
        keep = n_chunks > 0
        cols, k, r_f, stride, n_chunks = (a[keep] for a in (cols, k, r_f, stride, n_chunks))
        if cols.size == 0:
            break
        samples = int(n_chunks.max()) * chunk
        index = np.arange(samples)[:, np.newaxis]
        j = np.minimum(k + index * stride, h - 1)  # (samples, n) bottom-first rows
        inside = index < (n_chunks * chunk)[np.newaxis, :]
        per_row = _hypotheses(sight, j, cols, r_f, inside, p, scale)
        # chunk sums, pooled with the candidate columns ``half`` either side
        shape = (samples // chunk, chunk, cols.size)
        sums = [a.reshape(shape).sum(axis=1) for a in per_row]
        full, floor_vote, face_vote = _votes(sums, cols, w, half, chunk, p, scale)
        # the band as far as the earlier view covers it
        ends = ~full | (np.arange(shape[0])[:, np.newaxis] >= n_chunks)
        stop = np.where(ends.any(axis=0), ends.argmax(axis=0), shape[0])
        valid = np.arange(shape[0])[:, np.newaxis] < stop[np.newaxis, :]
        floor_vote &= valid
        face_vote &= valid
        # a face standing at the foot's distance anywhere in the band: the obstacle is
        # there (a sofa's front above the floor seen under it), nothing is cleared
        found = np.asarray(floor_vote.any(axis=0) & ~face_vote.any(axis=0))
        last = shape[0] - 1 - floor_vote[::-1].argmax(axis=0)  # the last floor chunk
        top = np.minimum(k + (last + 1) * chunk * stride, h)  # the row above the band
        done = np.zeros(cols.size, dtype=np.bool_)
        if p.beyond_plain_range_m > 0.0:
            # step 5: a plain band (no chunk voted, all of it in the earlier view) is
            # followed up the obstacle to the first rows that vote
            plain = ~(floor_vote | face_vote).any(axis=0) & (stop >= n_chunks)
            if plain.any():
                # (its first edge: past the foot's own, the rows from the foot on that
                # change as fast)
                foot = k[plain]
                past_foot = np.minimum(np.maximum(plain_row[foot, cols[plain]], foot + skip), h - 1)
                first_edge = edge_row[past_foot, cols[plain]]  # (h: none)
                up, up_top, at_edge = _first_vote_up(sight, cols[plain], foot, r_f[plain],
                                                     first_edge, p, scale)  # fmt: skip
                found[plain] = up
                top[plain] = np.where(up, up_top, top[plain])
                done[plain] = at_edge  # the last pass: above an edge is another thing
        band = (rows >= k[np.newaxis, :]) & (rows < top[np.newaxis, :]) & found
        cleared[:, cols] |= band
        start[cols[found]] = top[found]
        active[cols[~found | done]] = False
    if not cleared.any():
        return mask
    floor = mask.floor | (cleared[::-1] & ~mask.unknown)
    return dataclasses.replace(mask, floor=floor)


def _edge_rows(edges: NDArray[np.bool_]) -> NDArray[np.intp]:
    """(H, W): for each bottom-first row and column, the first row at or above it that is
    an edge in ``edges`` (H×W, bottom-first); H where none is."""
    h = edges.shape[0]
    rows = np.where(edges, np.arange(h)[:, np.newaxis], h)
    return np.asarray(np.minimum.accumulate(rows[::-1], axis=0)[::-1], dtype=np.intp)


#: Rows sampled per band at most (every few rows of a tall band near the robot).
MAX_SAMPLES = 24


@dataclass(frozen=True)
class _Sight:
    """What step 5 reads of a frame: the scan geometry, the blocked pixels (bottom-first),
    the grey images (now bottom-first, the earlier view as taken), the projector into the
    earlier view, the camera's height [m] and the image size [px]."""

    g: ScanGeometry
    blocked: NDArray[np.bool_]
    here_grey: F32
    past_grey: F32
    project: _Project
    height_m: float
    width_px: int
    height_px: int


def _first_vote_up(
    s: _Sight,
    cols: NDArray[np.intp],
    k: NDArray[np.intp],
    r_f: F64,
    first_edge: NDArray[np.intp],
    p: ParallaxParams,
    scale: float,
) -> tuple[NDArray[np.bool_], NDArray[np.intp], NDArray[np.bool_]]:
    """Step 5 (module docstring) for columns whose band did not vote, their feet at rows
    ``k`` and ``r_f`` [m], their first edges at rows ``first_edge`` (H: none): (found,
    top, at_edge) per column — the first deciding window votes floor; the bottom-first row
    the floor reaches (the window's middle, or the row above the edge); whether it was
    the edge's window (the column's last pass)."""
    g, h = s.g, s.height_px
    chunk = max(1, round(p.chunk_rows * scale))
    half = round(p.half_width_px * scale)
    steps = h - int(k.min())
    t = np.arange(steps)[:, np.newaxis]
    j = np.minimum(k[np.newaxis, :] + t, h - 1)
    with np.errstate(invalid="ignore"):
        run = (
            (k[np.newaxis, :] + t < h)
            & s.blocked[j, cols]
            & g.in_reach[j, cols]
            & (g.range_m[j, cols] <= p.beyond_plain_range_m)
        )
    run = np.cumprod(run, axis=0).astype(np.bool_)  # contiguous from the foot up
    length = run.sum(axis=0)  # rows per column
    steps = int(length.max())
    found = np.zeros(cols.size, dtype=np.bool_)
    top = k.copy()
    if steps < chunk:
        return found, top, found
    run, j = run[:steps], j[:steps]
    per_row = _hypotheses(s, j, cols, r_f, run, p, scale)
    # sliding windows of ``chunk`` rows (a cumulative sum), pooled with the neighbours
    windows = steps - chunk + 1
    sums = []
    for a in per_row:
        c = np.vstack([np.zeros((1, cols.size)), np.cumsum(a, axis=0)])
        sums.append(c[chunk:] - c[:windows])
    _, floor_vote, face_vote = _votes(sums, cols, s.width_px, half, chunk, p, scale)
    # the first window that votes decides; at the first edge (``edge_levels``), the
    # window centred on it decides whether it votes or not (what lies above an edge is
    # another thing: a 3 cm lamp base on the tiles beyond a doorway's line)
    decided = floor_vote | face_vote
    first = np.where(decided.any(axis=0), decided.argmax(axis=0), windows)
    at_edge = np.clip(first_edge - k - chunk // 2, 0, windows - 1)
    # (an edge where the obstacle ends is the mask's own boundary: the floor takes over)
    edged = (first_edge < h) & (at_edge + chunk <= length)
    first = np.where(edged, np.minimum(first, at_edge), first)
    index = np.arange(cols.size)
    found = (first < windows) & floor_vote[np.minimum(first, windows - 1), index]
    top = np.minimum(k + first + chunk // 2, h)
    at = found & (first == at_edge) & edged
    top = np.where(at, first_edge + 1, top)
    return found, top, at


def _hypotheses(
    s: _Sight,
    j: NDArray[np.intp],
    cols: NDArray[np.intp],
    r_f: F64,
    inside: NDArray[np.bool_],
    p: ParallaxParams,
    scale: float,
) -> tuple[F64, F64, F64, F64, F64]:
    """Step 2 for the pixels at bottom-first rows ``j`` (samples, n) of columns ``cols``
    whose foot is at ``r_f`` [m], where ``inside``: (ok, e_floor, e_face, disparity,
    contrast) per pixel, each (samples, n) float, 0 where not ok — whether both
    hypotheses land in the earlier view, their residuals [grey levels], how far apart
    they land [px] and how much the earlier view differs between the two places."""
    g = s.g
    ox, oy = g.origin_xy_m
    r = g.range_m[j, cols]
    b = g.bearing_rad[j, cols]
    cos_b, sin_b = np.cos(b), np.sin(b)
    with np.errstate(divide="ignore", invalid="ignore"):
        face_z = s.height_m * (1.0 - r_f / r)
    q_floor = s.project(ox + r * cos_b, oy + r * sin_b, np.zeros_like(r))
    q_face = s.project(ox + r_f * cos_b, oy + r_f * sin_b, face_z)
    here = np.asarray(s.here_grey[j, cols], dtype=np.float64)
    # a registration tolerance along the line between the two predictions (texture
    # filtering, blur and the pose leave edges a fraction of a pixel off)
    apart = q_face - q_floor
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = apart / np.maximum(np.hypot(apart[..., 0], apart[..., 1]), 1e-9)[..., None]
    shift = p.tolerance_px * scale * unit
    s_floor = [_sample(s.past_grey, q_floor + f * shift) for f in (0.0, -1.0, 1.0)]
    s_face = [_sample(s.past_grey, q_face + f * shift) for f in (0.0, -1.0, 1.0)]
    ok = inside & np.isfinite(s_floor[0]) & np.isfinite(s_face[0]) & np.isfinite(r)
    e_floor = _residual(here, s_floor, ok)
    e_face = _residual(here, s_face, ok)
    disparity = np.where(ok, np.hypot(*(q_floor - q_face).transpose(2, 0, 1)), 0.0)
    contrast = np.where(ok, np.abs(s_floor[0] - s_face[0]), 0.0)
    return ok.astype(np.float64), e_floor, e_face, disparity, contrast


def _votes(
    sums: list[F64],
    cols: NDArray[np.intp],
    width: int,
    half: int,
    chunk: int,
    p: ParallaxParams,
    scale: float,
) -> tuple[NDArray[np.bool_], NDArray[np.bool_], NDArray[np.bool_]]:
    """Step 3 for the sums of :func:`_hypotheses`' arrays over chunks of ``chunk`` rows
    (chunks, n): (full, floor, face) per chunk — the chunk (pooled with the candidate
    columns ``half`` either side) lies in the earlier view, it votes floor, it votes
    face."""
    px, ef, ev, dv, cv = (_pool(a, cols, width, half) for a in sums)
    full = px >= 0.9 * chunk * _pool(np.ones((1, cols.size)), cols, width, half)
    ef, ev, dv, cv = (a / np.maximum(px, 1.0) for a in (ef, ev, dv, cv))
    votes = full & (dv >= p.min_disparity_px * scale) & (cv >= p.min_contrast_levels)
    floor_vote = votes & (ef < p.ratio * ev) & (ev - ef > p.min_gain_levels)
    face_vote = votes & (ev < p.ratio * ef) & (ef - ev > p.min_gain_levels)
    return full, floor_vote, face_vote


def _pool(values: F64, cols: NDArray[np.intp], width: int, half: int) -> F64:
    """(chunks, n) sums over each candidate column and the candidates up to ``half``
    image columns either side of it."""
    if half == 0:
        return values
    full = np.zeros((values.shape[0], width + 2 * half))
    full[:, cols + half] = values
    cumulative = np.cumsum(full, axis=1)
    cumulative = np.hstack([np.zeros((values.shape[0], 1)), cumulative])
    window = cumulative[:, cols + 2 * half + 1] - cumulative[:, cols]
    return np.asarray(window, dtype=np.float64)


def _residual(here: F64, there: list[F64], ok: NDArray[np.bool_]) -> F64:
    """(samples, n): min over the shifted samples ``there[i]`` of |here − g·there[i]|
    where ok (0 elsewhere), g the median ratio here / there[0] of each column's valid
    samples (a light change, the lens's vignetting: the same floor point is darker near
    the image's corners)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(ok, here / np.maximum(there[0], 1.0), np.nan)
    count = ok.sum(axis=0)
    ordered = np.sort(ratio, axis=0)  # NaN sorts last
    lo = np.maximum((count - 1) // 2, 0)
    hi = np.maximum(count // 2, 0)
    cols = np.arange(ratio.shape[1])
    gain = np.where(count > 0, 0.5 * (ordered[lo, cols] + ordered[hi, cols]), 1.0)
    best = np.full(here.shape, np.inf)
    for shifted in there:
        with np.errstate(invalid="ignore"):
            best = np.fmin(best, np.abs(here - gain[np.newaxis, :] * shifted))
    return np.where(ok, best, 0.0)


def _sample(image: F32, uv: F64) -> F64:
    """Bilinear samples of ``image`` at pixel positions ``uv`` (..., 2) (u right, v down);
    NaN outside the image, where ``uv`` is NaN or the image is."""
    h, w = image.shape
    u = uv[..., 0].reshape(-1)
    v = uv[..., 1].reshape(-1)
    with np.errstate(invalid="ignore"):
        inside = (u >= 0) & (u <= w - 1) & (v >= 0) & (v <= h - 1)
    n = u.size
    side = _MAP_WIDTH * math.ceil(max(n, 1) / _MAP_WIDTH)  # remap wants maps < 32767 a side
    map_u = np.full(side, -1.0, dtype=np.float32)
    map_v = np.full(side, -1.0, dtype=np.float32)
    map_u[:n] = np.where(inside, u, -1.0)
    map_v[:n] = np.where(inside, v, -1.0)
    out = cv2.remap(image, map_u.reshape(-1, _MAP_WIDTH), map_v.reshape(-1, _MAP_WIDTH),
                    cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                    borderValue=float("nan"))  # fmt: skip
    values = np.where(inside, np.asarray(out, dtype=np.float64).reshape(-1)[:n], np.nan)
    return values.reshape(uv.shape[:-1])


#: Columns of the sampling maps (cv2.remap takes maps under 32767 pixels a side).
_MAP_WIDTH = 1024


def _projector(camera: CameraProfile, now: View, past: View) -> _Project:
    """Points (x, y, z arrays) in the robot frame now [m] -> pixels (..., 2) of the earlier
    view as the lens delivered it (OpenCV's radial-tangential distortion, as
    cv2.projectPoints); NaN behind its camera or outside its field of view (where the
    distortion polynomial folds back)."""
    motion = relative(past.pose, now.pose)  # now's robot frame in past's
    c, s = math.cos(motion.theta_rad), math.sin(motion.theta_rad)
    to_past = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    rotation, centre = camera.pose_in_robot(past.pan_rad)
    m = rotation.T @ to_past  # robot-now -> past camera frame
    t = rotation.T @ (np.array([motion.x_m, motion.y_m, 0.0]) - centre)
    i = camera.intrinsics
    k1, k2, p1, p2, k3 = i.dist
    limit = _max_radius2(camera)

    def project(x: F64, y: F64, z: F64) -> F64:
        cx = m[0, 0] * x + m[0, 1] * y + m[0, 2] * z + t[0]
        cy = m[1, 0] * x + m[1, 1] * y + m[1, 2] * z + t[1]
        cz = m[2, 0] * x + m[2, 1] * y + m[2, 2] * z + t[2]
        with np.errstate(divide="ignore", invalid="ignore"):
            a = np.where(cz > 0.02, cx / cz, np.nan)
            b = np.where(cz > 0.02, cy / cz, np.nan)
            r2 = a * a + b * b
            a = np.where(r2 <= limit, a, np.nan)
            radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
            ad = a * radial + 2.0 * p1 * a * b + p2 * (r2 + 2.0 * a * a)
            bd = b * radial + p1 * (r2 + 2.0 * b * b) + 2.0 * p2 * a * b
        u = i.fx * ad + i.skew * bd + i.cx
        v = i.fy * bd + i.cy
        return np.stack([u, v], axis=-1)

    return project


@lru_cache(maxsize=8)
def _max_radius2(camera: CameraProfile) -> float:
    """The largest squared undistorted radius (x/z)² + (y/z)² in view (the image corners),
    with a 20 % margin."""
    i = camera.intrinsics
    corners = camera.undistort([[0, 0], [i.width_px - 1, 0], [0, i.height_px - 1],
                                [i.width_px - 1, i.height_px - 1]])  # fmt: skip
    normal = (corners - np.array([i.cx, i.cy])) / np.array([i.fx, i.fy])
    return 1.2**2 * float((normal**2).sum(axis=1).max())


_Project = Callable[[F64, F64, F64], F64]
