"""Phase 1's reference: seed 002's 21 cm white square, found in a camera frame with its
corners to a fraction of a pixel, on a floor of any colour or texture.

A white sheet is bright in every channel, so the search runs on the darkest channel of
each pixel (``min(B, G, R)``): a red, blue or wooden floor is dark there, and only a grey
floor as light as the paper hides it. Candidates are the four-sided outlines of the
bright regions at several thresholds (taken on the undistorted outline, so the lens's
curved edges do not add corners). Each candidate is then measured: along each side, the
darkest-channel profile across the edge is sampled in undistorted pixel coordinates
(through the lens model, without resampling the image), the edge is where the profile
falls fastest (a parabola through the steepest three samples), a straight line is fitted
to the edge points of each side with outliers dropped, and the corners are where the
lines meet. Straight floor edges are straight only without lens distortion, hence the
undistorted coordinates.

What can go wrong is said, not guessed around: a square touching the image border is
"partly out of view"; a side whose edge does not stand out, or saturated pixels right
around the sheet, is "glare" (or a floor too close to white).

Frames: image u right, v down [px]; ``frame[row, col, channel]`` BGR uint8.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile

F64 = NDArray[np.float64]

SQUARE_SIDE_M = 0.21
"""[m] the side of seed 002's white reference square."""
MIN_SIDE_PX = 8.0
"""[px] shorter sides are too small to measure."""
BORDER_MARGIN_PX = 3.0
"""[px] a coarse corner closer than this to the image border is out of view."""
MIN_CONTRAST = 20.0
"""[grey levels] the sheet must be this much brighter than the floor next to it."""
SATURATED = 250
"""[grey level] a pixel this bright in its darkest channel is clipped (glare)."""
GLARE = (
    "glare on or around the square: its edges are washed out; turn it, dim or move "
    "the light, or tilt the sheet away from the lamp"
)


@dataclass(frozen=True)
class SquareDetection:
    """One square found in a frame.

    Attributes:
        corners_px: (4, 2) corners in undistorted pixels [px], in an order that goes
            counter-clockwise on the floor.
        corners_raw_px: the same in the frame as delivered (distorted) [px].
        line_rms_px: RMS distance of the edge points from their fitted lines [px].
        edge_points: edge points used per side.
        contrast: sheet minus floor level next to it, the weakest side [grey levels].
    """

    corners_px: F64
    corners_raw_px: F64
    line_rms_px: float
    edge_points: tuple[int, int, int, int]
    contrast: float

    @property
    def centre_px(self) -> tuple[float, float]:
        """Mean of the undistorted corners [px]."""
        c = self.corners_px.mean(axis=0)
        return float(c[0]), float(c[1])

    @property
    def shortest_side_px(self) -> float:
        """[px] the shortest side in undistorted pixels."""
        return float(
            np.linalg.norm(self.corners_px - np.roll(self.corners_px, -1, 0), axis=1).min()
        )


@dataclass(frozen=True)
class SquareSearch:
    """What :func:`find_squares` saw: the squares measured, and the problems of the
    candidates it had to drop (one line each, for the user)."""

    squares: tuple[SquareDetection, ...]
    problems: tuple[str, ...]


def darkest_channel(frame_bgr: NDArray[np.uint8]) -> NDArray[np.float32]:
    """min(B, G, R) per pixel, float32 [grey levels]: white stands out on any colour."""
    return np.asarray(np.min(frame_bgr, axis=2), dtype=np.float32)


def find_squares(
    frame_bgr: NDArray[np.uint8],
    camera: CameraProfile,
    max_squares: int = 8,
    pan_rad: float | None = 0.0,
    side_m: float = SQUARE_SIDE_M,
) -> SquareSearch:
    """The white squares in ``frame_bgr`` (module docstring).

    Args:
        frame_bgr: the frame as the camera delivers it (H×W×3 uint8).
        camera: its intrinsics and distortion (scaled to the frame if needed), and the
            mount believed so far.
        max_squares: at most this many, the largest first.
        pan_rad: where the camera looks [rad]; then a candidate must also look like a
            ``side_m`` square on the floor through the believed mount (sides within
            ±40 %, corners within 90 ± 30°), which tells a sheet from a rug's pattern or
            a tile. None skips that check (a mount not even roughly known).
        side_m: [m] the square's side.
    """
    height, width = frame_bgr.shape[:2]
    cam = camera
    if (cam.intrinsics.width_px, cam.intrinsics.height_px) != (width, height):
        cam = camera.scaled(width, height)
    level = darkest_channel(frame_bgr)
    smooth = np.asarray(cv2.GaussianBlur(level, (0, 0), 1.0), dtype=np.float32)
    squares: list[SquareDetection] = []
    problems: list[str] = []
    candidates, glare = _candidates(smooth, cam)
    for coarse in candidates:
        if any(_same_square(coarse, s.corners_raw_px) for s in squares):
            continue
        touches = (
            (coarse[:, 0] < BORDER_MARGIN_PX).any()
            or (coarse[:, 1] < BORDER_MARGIN_PX).any()
            or (coarse[:, 0] > width - 1 - BORDER_MARGIN_PX).any()
            or (coarse[:, 1] > height - 1 - BORDER_MARGIN_PX).any()
        )
        if touches:
            # said only of a white candidate smaller than a third of the picture (not a
            # wall) that could be part of a square on the floor (not a long light line)
            if (
                abs(_area(coarse)) < width * height / 3
                and _is_white(frame_bgr, coarse)
                and (pan_rad is None or _could_be_part(cam, coarse, pan_rad, side_m))
            ):
                _add(
                    problems,
                    "the square is partly out of view: move it (or the camera) so "
                    "all four corners are inside the picture",
                )
            continue
        measured = _refine(level, cam, coarse)
        if isinstance(measured, str):
            _add(problems, measured)
            continue
        if not _is_white(frame_bgr, measured.corners_raw_px):
            continue  # a light patch of a coloured floor pattern, not a sheet of paper
        if pan_rad is not None and not _plausible_on_floor(cam, measured, pan_rad, side_m):
            continue
        if _glare_around(frame_bgr, measured.corners_raw_px):
            _add(problems, GLARE)
            continue
        squares.append(measured)
    if glare and not squares:
        _add(problems, GLARE)
    squares.sort(key=lambda s: -_area(s.corners_px))
    return SquareSearch(tuple(squares[:max_squares]), tuple(problems))


def _add(problems: list[str], text: str) -> None:
    if text not in problems:
        problems.append(text)


def _area(poly: F64) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _same_square(a: F64, b: F64) -> bool:
    size = math.sqrt(abs(_area(b))) + 1e-9
    return bool(np.linalg.norm(a.mean(axis=0) - b.mean(axis=0)) < 0.3 * size)


def _candidates(level: NDArray[np.float32], cam: CameraProfile) -> tuple[list[F64], bool]:
    """Coarse corners (4, 2) in the frame [px] of the bright quadrilaterals, and whether a
    bright region that is no quadrilateral holds clipped pixels (a sheet under glare, a
    lamp's reflection running into it)."""
    image = np.clip(level, 0, 255).astype(np.uint8)
    otsu, _ = cv2.threshold(image, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    top = float(np.percentile(image, 99.5))
    thresholds = sorted({int(t) for t in np.linspace(otsu, max(otsu + 1.0, top - 10.0), 3)})
    found: list[F64] = []
    glare = False
    for threshold in thresholds:
        _, mask = cv2.threshold(image, threshold, 255, cv2.THRESH_BINARY)
        contours, _ = cv2.findContours(mask, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
        for contour in contours:
            if len(contour) < 4 * MIN_SIDE_PX or cv2.contourArea(contour) < MIN_SIDE_PX**2:
                continue
            # the outline within a pixel (fewer points to undistort), then without the lens
            raw = cv2.approxPolyDP(contour, 0.7, True).reshape(-1, 2).astype(np.float64)
            if len(raw) < 4:
                continue
            straight = cam.undistort(raw)
            area = cv2.contourArea(straight.astype(np.float32))
            # the four-sided polygon that adds the least area to the outline (approxPolyN)
            quad = cv2.approxPolyN(
                straight.astype(np.float32), 4, epsilon_percentage=-1.0, ensure_convex=True
            ).reshape(-1, 2)
            # the bright region must fill its quadrilateral (not an L, a disc or a blob)
            if len(quad) != 4 or area < 0.9 * cv2.contourArea(quad):
                glare = glare or _clipped_inside(image, np.asarray(contour, np.int32))
                continue
            corners = _ordered(np.asarray(quad, dtype=np.float64))
            sides = np.linalg.norm(corners - np.roll(corners, -1, 0), axis=1)
            if sides.min() < MIN_SIDE_PX:
                continue
            raw_corners = _nearest_contour_points(raw, straight, corners)
            if any(_same_square(raw_corners, f) for f in found):
                continue
            found.append(raw_corners)
    return found, glare


def _clipped_inside(image: NDArray[np.uint8], contour: NDArray[np.int32]) -> bool:
    """More than 5 % of the region inside ``contour`` is clipped white."""
    x, y, w, h = cv2.boundingRect(contour)
    mask = np.zeros((h, w), dtype=np.uint8)
    cv2.drawContours(mask, [contour - [x, y]], -1, 1, -1)
    inside = image[y : y + h, x : x + w][mask > 0]
    return inside.size > 0 and float(np.mean(inside >= SATURATED)) > 0.05


def _nearest_contour_points(raw: F64, straight: F64, corners: F64) -> F64:
    """The frame pixels of the contour points nearest each undistorted corner."""
    out = np.empty((4, 2))
    for i, corner in enumerate(corners):
        out[i] = raw[int(np.argmin(np.linalg.norm(straight - corner, axis=1)))]
    return out


def _ordered(corners: F64) -> F64:
    """Corners sorted by angle about their centre so that the signed area in (u, v) is
    negative: with v down that is counter-clockwise on the floor seen from above."""
    centre = corners.mean(axis=0)
    angles = np.arctan2(corners[:, 1] - centre[1], corners[:, 0] - centre[0])
    ordered = corners[np.argsort(-angles)]
    return ordered if _area(ordered) < 0 else ordered[::-1]


def _refine(
    level: NDArray[np.float32], cam: CameraProfile, coarse_raw: F64
) -> SquareDetection | str:
    """Measure a candidate: sub-pixel edge lines and corners, or the problem (text)."""
    corners = _ordered(cam.undistort(coarse_raw))
    half_width = 4.0
    sides: list[_Side] | str = "no edges"
    for _ in range(4):
        sides = _measure_sides(level, cam, corners, half_width)
        if isinstance(sides, str):
            return sides
        lines = [side.line for side in sides]
        new = np.array([_intersect(lines[i - 1], lines[i]) for i in range(4)])
        if not np.all(np.isfinite(new)) or _area(new) >= 0:
            return "the square's outline is not a quadrilateral (is it folded or covered?)"
        moved = float(np.abs(new - corners).max())
        corners = new
        # profiles wide enough for the blur seen (the edge's 10-90 % width)
        wanted = float(np.clip(1.5 * max(s.width_px for s in sides) + 1.0, 3.0, 16.0))
        if moved < 0.01 and abs(wanted - half_width) < 0.5:
            break
        half_width = wanted
    if isinstance(sides, str):
        return sides
    rms = float(np.sqrt(np.mean(np.concatenate([s.residuals for s in sides]) ** 2)))
    counts = tuple(len(s.residuals) for s in sides)
    return SquareDetection(
        corners_px=corners,
        corners_raw_px=cam.distort(corners),
        line_rms_px=rms,
        edge_points=(counts[0], counts[1], counts[2], counts[3]),
        contrast=float(min(s.contrast for s in sides)),
    )


@dataclass(frozen=True)
class _Side:
    """One side measured: its line (a, b, c with a·u + b·v = c, (a, b) the unit outward
    normal), the edge points' residuals [px], the contrast [grey levels] and the edge's
    10-90 % width [px]."""

    line: F64
    residuals: F64
    contrast: float
    width_px: float


def _inward_depth(corners: F64, i: int, points: F64, normal: F64) -> F64:
    """[px] how far each point on side i can go inwards (along -normal) before it leaves
    the quadrilateral through another side."""
    depth = np.full(len(points), np.inf)
    inward = -normal
    for j in range(4):
        if j == i:
            continue
        a, b = corners[j], corners[(j + 1) % 4]
        edge = b - a
        # solve points + s·inward = a + r·edge for s
        m = np.array([[inward[0], -edge[0]], [inward[1], -edge[1]]])
        if abs(np.linalg.det(m)) < 1e-9:
            continue
        sr = np.linalg.solve(m, (a[None, :] - points).T)
        s = sr[0]
        depth = np.where((s > 1e-6) & (s < depth), s, depth)
    return depth


def _measure_sides(
    level: NDArray[np.float32], cam: CameraProfile, corners: F64, half_width: float
) -> list[_Side] | str:
    """Each side's edge points across the edge (module docstring) and their line."""
    sides: list[_Side] = []
    centre = corners.mean(axis=0)
    for i in range(4):
        p, q = corners[i], corners[(i + 1) % 4]
        length = float(np.linalg.norm(q - p))
        if length < MIN_SIDE_PX:
            return "the square is too small in the picture: bring it closer"
        direction = (q - p) / length
        normal = np.array([direction[1], -direction[0]])
        if np.dot(normal, 0.5 * (p + q) - centre) < 0:
            normal = -normal
        count = int(np.clip(length / 1.5, 8, 80))
        along = np.linspace(0.08, 0.92, count)
        base = p[None, :] + along[:, None] * (q - p)[None, :]
        # keep the inner half of each profile inside the sheet, away from the other sides
        depth = _inward_depth(corners, i, base, normal)
        width = min(half_width, 0.45 * float(np.max(depth)))
        usable = depth >= 1.8 * width
        if usable.sum() < 4 or width < 1.5:
            return "the square is too small in the picture: bring it closer"
        base = base[usable]
        count = len(base)
        offsets = np.arange(-width, width + 1e-9, 0.25)
        samples = base[:, None, :] + offsets[None, :, None] * normal[None, None, :]
        raw = cam.distort(samples.reshape(-1, 2)).astype(np.float32)
        profile = cv2.remap(
            level,
            raw[:, 0].reshape(1, -1),
            raw[:, 1].reshape(1, -1),
            cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_REPLICATE,
        )
        profile = np.asarray(profile, dtype=np.float64).reshape(count, len(offsets))
        ends = max(2, len(offsets) // 6)
        inner = profile[:, :ends].mean(axis=1)
        outer = profile[:, -ends:].mean(axis=1)
        contrast = float(np.median(inner - outer))
        if contrast < MIN_CONTRAST:
            return (
                "the square does not stand out from the floor on one side (glare, a "
                "shadow, or a floor nearly as white as the sheet): put it on a darker "
                "patch or change the light"
            )
        edge, spread, found = _crossings(profile, inner, outer, offsets)
        points = base + edge[:, None] * normal[None, :]
        points = points[found]
        if len(points) < 0.5 * count or len(points) < 4:
            return (
                "a side of the square has no clear edge (glare or a shadow across it): "
                "change the light or move the square"
            )
        line, residuals = _robust_line(points, normal)
        sides.append(_Side(line, residuals, contrast, float(np.median(spread[found]))))
    return sides


def _crossings(
    profile: F64, inner: F64, outer: F64, offsets: F64
) -> tuple[F64, F64, NDArray[np.bool_]]:
    """Per profile row: where it crosses halfway between the sheet and the floor (nearest
    its steepest fall) [px along the normal], the 10-90 % width of the fall [px], and
    whether a clear edge was found.

    Bilinear samples make the slope piecewise constant, so its peak is good to a pixel
    only; the halfway crossing is good to a few hundredths.
    """
    count, n = profile.shape
    rows = np.arange(count)
    slope = -np.diff(profile, axis=1)
    mid = 0.5 * (inner + outer)
    above = profile >= mid[:, None]
    crossing = above[:, :-1] & ~above[:, 1:]
    steepest = np.argmax(slope, axis=1)
    index = np.arange(n - 1)[None, :]
    distance = np.where(crossing, np.abs(index - steepest[:, None]), 10**6)
    k = np.argmin(distance, axis=1)
    a, b = profile[rows, k], profile[rows, k + 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        fraction = np.where(a > b, (a - mid) / (a - b), 0.5)
    step = float(offsets[1] - offsets[0])
    edge = offsets[k] + np.clip(fraction, 0.0, 1.0) * step
    # 10-90 % width: samples between the two levels, times the step
    span = (inner - outer)[:, None]
    between = (profile < outer[:, None] + 0.9 * span) & (profile > outer[:, None] + 0.1 * span)
    spread = between.sum(axis=1) * step
    peak = slope[rows, steepest]
    found = crossing[rows, k] & (peak > 0.35 * float(np.median(peak))) & (peak > 0.0)
    return edge, spread, found


def _robust_line(points: F64, normal: F64) -> tuple[F64, F64]:
    """Total-least-squares line through ``points``, twice, dropping points farther than
    3 median absolute deviations (at least 0.3 px) after the first fit."""
    keep = np.ones(len(points), dtype=bool)
    line = np.zeros(3)
    for _ in range(2):
        chosen = points[keep]
        mean = chosen.mean(axis=0)
        centred = chosen - mean
        _, vectors = np.linalg.eigh(centred.T @ centred)
        n = vectors[:, 0]  # the direction of least spread: the line's normal
        if np.dot(n, normal) < 0:
            n = -n
        line = np.array([n[0], n[1], float(n @ mean)])
        distance = points @ n - line[2]
        mad = float(np.median(np.abs(distance[keep])))
        keep = np.abs(distance) <= max(0.3, 3.0 * 1.4826 * mad)
        if keep.sum() < 4:
            keep = np.ones(len(points), dtype=bool)
    distance = points[keep] @ line[:2] - line[2]
    return line, distance


def _intersect(a: F64, b: F64) -> F64:
    """Where lines a·(u, v) = c meet."""
    m = np.array([a[:2], b[:2]])
    if abs(np.linalg.det(m)) < 1e-9:
        return np.array([np.nan, np.nan])
    return np.asarray(np.linalg.solve(m, [a[2], b[2]]), dtype=np.float64)


def _is_white(frame_bgr: NDArray[np.uint8], corners_raw: F64) -> bool:
    """True when the inside of the outline is a neutral colour (white paper, also in a
    tinted light): its channels within 30 % of each other."""
    centre = corners_raw.mean(axis=0)
    inner = centre + 0.6 * (corners_raw - centre)
    pixels = _inside(frame_bgr, [inner]).astype(np.float64)
    if len(pixels) == 0:
        return False
    colour = np.median(pixels, axis=0)
    return bool(colour.min() >= 0.7 * max(colour.max(), 1.0))


def _plausible_on_floor(
    cam: CameraProfile, square: SquareDetection, pan_rad: float, side_m: float
) -> bool:
    """The outline seen through the believed mount: a ``side_m`` square, roughly."""
    floor = cam.pixels_to_floor(square.corners_raw_px, pan_rad)
    if not np.all(np.isfinite(floor)):
        return False
    sides = np.linalg.norm(floor - np.roll(floor, -1, axis=0), axis=1)
    if not np.all((sides > 0.6 * side_m) & (sides < 1.4 * side_m)):
        return False
    for i in range(4):
        a = floor[i - 1] - floor[i]
        b = floor[(i + 1) % 4] - floor[i]
        cosine = float(np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b)))
        if abs(cosine) > math.sin(math.radians(30.0)):
            return False
    return True


def _could_be_part(cam: CameraProfile, coarse: F64, pan_rad: float, side_m: float) -> bool:
    """The outline on the floor (believed mount) is no longer than the square's diagonal."""
    floor = cam.pixels_to_floor(coarse, pan_rad)
    if not np.all(np.isfinite(floor)):
        return False
    sides = np.linalg.norm(floor - np.roll(floor, -1, axis=0), axis=1)
    return bool(sides.max() < 1.5 * side_m)


def _inside(frame_bgr: NDArray[np.uint8], polygons: list[F64],
            holes: list[F64] | None = None) -> NDArray[np.uint8]:  # fmt: skip
    """The pixels (N, 3) inside ``polygons`` and outside ``holes``, drawn only over their
    bounding box (a frame-sized mask per candidate costs more than the rest)."""
    height, width = frame_bgr.shape[:2]
    every = np.concatenate(polygons)
    x0, y0 = np.clip(np.floor(every.min(axis=0)).astype(int), 0, [width - 1, height - 1])
    x1, y1 = np.clip(np.ceil(every.max(axis=0)).astype(int) + 1, 1, [width, height])
    if x1 <= x0 or y1 <= y0:
        return np.zeros((0, 3), dtype=np.uint8)
    mask = np.zeros((y1 - y0, x1 - x0), dtype=np.uint8)
    shift = np.array([x0, y0])
    cv2.fillPoly(mask, [np.round(p - shift).astype(np.int32) for p in polygons], 1)
    if holes:
        cv2.fillPoly(mask, [np.round(p - shift).astype(np.int32) for p in holes], 0)
    return np.asarray(frame_bgr[y0:y1, x0:x1][mask > 0])


def _glare_around(frame_bgr: NDArray[np.uint8], corners_raw: F64) -> bool:
    """True when more than 5 % of a ring just outside the sheet is clipped white."""
    height, width = frame_bgr.shape[:2]
    centre = corners_raw.mean(axis=0)
    size = math.sqrt(abs(_area(corners_raw)))
    grow = max(3.0, 0.25 * size)
    outer = centre + (corners_raw - centre) * (1.0 + grow / max(size * 0.5, 1.0))
    inner = centre + (corners_raw - centre) * (1.0 + 2.0 / max(size * 0.5, 1.0))
    del height, width
    values = np.min(_inside(frame_bgr, [outer], [inner]), axis=1)
    if values.size == 0:
        return False
    return float(np.mean(values >= SATURATED)) > 0.05
