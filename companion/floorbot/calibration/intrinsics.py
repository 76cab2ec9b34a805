"""Intrinsics K and lens distortion from views of a chessboard or a ChArUco board.

Detection is OpenCV's (``cv2.findChessboardCorners`` then ``cv2.cornerSubPix`` with an
11×11 window, as OpenCV's calibration tutorial does; ``cv2.aruco.CharucoDetector`` for
ChArUco), the solve is ``cv2.calibrateCameraExtended``: the RMS reprojection error, the
error of each view, and the standard deviation of each parameter (fx, fy, cx, cy, k1, k2,
p1, p2, k3), from which the wizard's "enough" rule and the live page's uncertainties come.

One view whose corners disagree with the others drags the whole solution: of the
wizard's 20 simulated views of the simulator's camera, seeds 1-3 each had one such view,
at 1.3-1.9 px against 0.1-0.3 px for the others (why its corners were found off was not
looked into), and it put cx 5-15 px and fx 3-7 px off, the truth within 0.5 px without
it (the old `calibrate all --sim --seed 1` printed cx 334.85 px for the true 319.5; seeds
2-3 from a one-off solve with and without the view). So the worst view is dropped when
its error is more than ``OUTLIER_RATIO`` times the views' median and the others, solved
without it, have less than ``OUTLIER_SHARE`` of the RMS with it (the view carried most of
the error), and that again, while more than ``2 * MIN_VIEWS`` views are left and at most
a quarter of them have gone; the views dropped are reported. OpenCV's sample views keep
all 13: their worst (left02.jpg, 0.89 px, 4.6 times the median) leaves 0.23 of 0.34 px
without it.

A board is given by its INNER corners, COLS × ROWS (a printed 10 × 7-square chessboard
has 9 × 6 inner corners), the commonest confusion of camera calibration (ROS
camera_calibration #461): a view whose corners are found for another count is reported
with the count found.

Frames: image u right, v down [px]; board x along its rows, y down its columns, z into
the board [m].
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import Intrinsics
from floorbot.calibration.floor import CalibrationError

F64 = NDArray[np.float64]
BoardKind = Literal["chessboard", "charuco"]
SUBPIX_WINDOW = (11, 11)
SUBPIX_CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 0.001)
MIN_VIEWS = 3
"""Fewer views cannot determine K and the distortion at all."""
OUTLIER_RATIO = 3.0  # a view this many times the median per-view error may be dropped...
OUTLIER_SHARE = 0.5  # ...when the others, solved without it, keep less than this of the RMS
ARUCO_DICTIONARY = "DICT_4X4_50"


@dataclass(frozen=True)
class Board:
    """A calibration board.

    Attributes:
        kind: "chessboard" or "charuco".
        cols, rows: INNER corners along a row and down a column.
        square_m: side of a square [m].
        marker_m: side of a ChArUco board's markers [m] (unused for a chessboard).
    """

    kind: BoardKind = "chessboard"
    cols: int = 9
    rows: int = 6
    square_m: float = 0.025
    marker_m: float = 0.018

    def __post_init__(self) -> None:
        if self.cols < 2 or self.rows < 2:
            raise ValueError("a board needs at least 2 x 2 inner corners")
        if not self.square_m > 0.0:
            raise ValueError("the board's square must be > 0 m")

    @property
    def pattern(self) -> tuple[int, int]:
        """(cols, rows) of inner corners, OpenCV's patternSize."""
        return self.cols, self.rows

    @property
    def label(self) -> str:
        """``9x6 chessboard, 25 mm squares``."""
        return f"{self.cols}x{self.rows} {self.kind}, {1000 * self.square_m:g} mm squares"

    def object_points(self) -> NDArray[np.float32]:
        """Inner corners on the board (N, 3) [m], row by row, z = 0."""
        grid = np.indices((self.cols, self.rows)).T.reshape(-1, 2).astype(np.float32)
        return np.column_stack([grid * self.square_m, np.zeros(len(grid), np.float32)]).astype(
            np.float32
        )

    def charuco(self) -> cv2.aruco.CharucoBoard:
        """The OpenCV ChArUco board (squares = inner corners + 1 each way)."""
        dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, ARUCO_DICTIONARY))
        return cv2.aruco.CharucoBoard(
            (self.cols + 1, self.rows + 1), self.square_m, self.marker_m, dictionary
        )


@dataclass(frozen=True)
class BoardView:
    """The board found in one image.

    Attributes:
        image_points: (N, 2) float32 corners [px] as delivered (distorted).
        object_points: (N, 3) float32 the same corners on the board [m].
        size_px: (width, height) of the image.
        outline_px: (4, 2) the board's outer inner-corners, clockwise from the first
            (ROS camera_calibration's up-left, up-right, down-right, down-left).
        name: where the image came from (a file name, "view 3").
    """

    image_points: NDArray[np.float32]
    object_points: NDArray[np.float32]
    size_px: tuple[int, int]
    outline_px: F64
    name: str = ""


def detect_board(image_bgr: NDArray[np.uint8], board: Board, name: str = "") -> BoardView | str:
    """The board's corners in ``image_bgr`` (see the module docstring), or one line saying
    why not (no board; a board of another size)."""
    grey = np.asarray(
        image_bgr if image_bgr.ndim == 2 else cv2.cvtColor(image_bgr, cv2.COLOR_BGR2GRAY),
        dtype=np.uint8,
    )
    size = (int(grey.shape[1]), int(grey.shape[0]))
    if board.kind == "charuco":
        return _detect_charuco(grey, board, size, name)
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
    found, corners = cv2.findChessboardCorners(grey, board.pattern, flags=flags)
    if not found:
        return _why_no_chessboard(grey, board)
    points = np.asarray(corners, dtype=np.float32).reshape(-1, 2)
    c, r = board.pattern
    # OpenCV's tutorial window (11 px each side), narrowed where the squares are smaller
    # so a window never reaches the next corner (as ROS camera_calibration does)
    grid = points.reshape(r, c, 2)
    spacing = min(
        float(np.linalg.norm(np.diff(grid, axis=0), axis=2).min()),
        float(np.linalg.norm(np.diff(grid, axis=1), axis=2).min()),
    )
    radius = int(max(2, min(SUBPIX_WINDOW[0], spacing // 2)))
    border = min(
        float(points[:, 0].min()),
        float(points[:, 1].min()),
        size[0] - 1 - float(points[:, 0].max()),
        size[1] - 1 - float(points[:, 1].max()),
    )
    if border < radius + 2:
        # the refinement window would leave the picture (and the corners there drift)
        return "the board is at the edge of the picture: keep all of it a little inside"
    corners = cv2.cornerSubPix(grey, corners, (radius, radius), (-1, -1), SUBPIX_CRITERIA)
    points = np.asarray(corners, dtype=np.float32).reshape(-1, 2)
    outline = points[[0, c - 1, c * r - 1, c * (r - 1)]].astype(np.float64)
    return BoardView(points, board.object_points(), size, outline, name)


def pattern_seen(image_bgr: NDArray[np.uint8]) -> tuple[int, int] | None:
    """The inner corners (more, fewer) of the largest chessboard OpenCV's sector-based
    detector finds in the image (``findChessboardCornersSB`` with CALIB_CB_LARGER), or
    None. Partly hidden or steeply tilted boards may show fewer than they have."""
    grey = image_bgr if image_bgr.ndim == 2 else cv2.cvtColor(image_bgr, cv2.COLOR_BGR2GRAY)
    ok, _, meta = cv2.findChessboardCornersSBWithMeta(grey, (3, 3), cv2.CALIB_CB_LARGER)
    if not ok or meta is None:
        return None
    a, b = int(meta.shape[0]), int(meta.shape[1])
    return max(a, b), min(a, b)


def wrong_size_message(seen: tuple[int, int], board: Board) -> str:
    """The line for a board that has ``seen`` inner corners, not the ones given."""
    big, small = seen
    return (
        f"the chessboard has {big}x{small} inner corners, not {board.cols}x{board.rows}: "
        f"give --board {big}x{small} (COLSxROWS counts the INNER corners: a board of 10x7 "
        "squares has 9x6)"
    )


def board_size_problem(image_bgr: NDArray[np.uint8], board: Board) -> str | None:
    """For an image where ``board`` WAS found: one line when the chessboard there has
    more inner corners than given (OpenCV also finds a smaller pattern inside a larger
    board, which calibrates, but mislabels the board), else None."""
    if board.kind != "chessboard":
        return None
    seen = pattern_seen(image_bgr)
    given = (max(board.pattern), min(board.pattern))
    if seen is None or seen == given or not (seen[0] >= given[0] and seen[1] >= given[1]):
        return None
    return wrong_size_message(seen, board)


def _why_no_chessboard(grey: NDArray[np.uint8], board: Board) -> str:
    """The line for an image where the asked-for chessboard is not found."""
    del grey
    return (
        f"no {board.cols}x{board.rows} chessboard found (all of it in view, sharp, not in "
        "glare? the size counts INNER corners)"
    )


def _detect_charuco(
    grey: NDArray[np.uint8], board: Board, size: tuple[int, int], name: str
) -> BoardView | str:
    detector = cv2.aruco.CharucoDetector(board.charuco())
    corners, ids, _, marker_ids = detector.detectBoard(grey)
    if marker_ids is None or len(marker_ids) == 0:
        return "no ChArUco markers found (all of the board in view, sharp, not in glare?)"
    if ids is None or len(ids) < 6:
        return "too few ChArUco corners found (at least 6): hold the board closer or flatter"
    charuco: Any = board.charuco()  # (its stub types the corners as a sequence of arrays)
    obj, img = charuco.matchImagePoints(corners, ids)
    points = np.asarray(img, dtype=np.float32).reshape(-1, 2)
    hull = cv2.convexHull(points)
    quad = cv2.approxPolyN(hull, 4, epsilon_percentage=-1.0, ensure_convex=True).reshape(-1, 2)
    return BoardView(
        points,
        np.asarray(obj, dtype=np.float32).reshape(-1, 3),
        size,
        _clockwise_from_top_left(np.asarray(quad, np.float64)),
        name,
    )


def _clockwise_from_top_left(quad: F64) -> F64:
    centre = quad.mean(axis=0)
    order = np.argsort(np.arctan2(quad[:, 1] - centre[1], quad[:, 0] - centre[0]))
    ring = quad[order]  # clockwise on screen (v down)
    start = int(np.argmin(ring.sum(axis=1)))
    return np.roll(ring, -start, axis=0)


@dataclass(frozen=True)
class IntrinsicsCalibration:
    """What ``cv2.calibrateCameraExtended`` found.

    Attributes:
        intrinsics: K and the distortion (k1, k2, p1, p2, k3) at the views' image size.
        rms_px: RMS reprojection error over all corners [px].
        per_view_rms_px: the same per view, in the views' order [px].
        std: one standard deviation of fx, fy, cx, cy [px] and k1, k2, p1, p2, k3 [-].
        views: the views used.
        dropped: (name, its error [px], the RMS with it [px]) of each view dropped as an
            outlier (module docstring), in the order dropped.
    """

    intrinsics: Intrinsics
    rms_px: float
    per_view_rms_px: tuple[float, ...]
    std: dict[str, float]
    views: tuple[BoardView, ...]
    dropped: tuple[tuple[str, float, float], ...] = ()

    def relative_uncertainty(self, name: str) -> float:
        """1.96 σ / value of a parameter (OpenCV's interactive-calibration rule)."""
        value = abs(float(getattr(self.intrinsics, name)))
        return 1.96 * self.std[name] / value if value > 0 else float("inf")


PARAMETERS = ("fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3")


def calibrate_intrinsics(views: Sequence[BoardView]) -> IntrinsicsCalibration:
    """Solve K and the distortion from ``views`` (all of one image size), the views whose
    corners disagree with the rest dropped (module docstring).

    Raises:
        CalibrationError: fewer than :data:`MIN_VIEWS` views, views of different image
            sizes, or OpenCV failing to converge.
    """
    if len(views) < MIN_VIEWS:
        raise CalibrationError(
            f"{len(views)} view(s) with the board found: at least {MIN_VIEWS} are needed "
            "(10 or more for a good calibration); take more views"
        )
    sizes = sorted({v.size_px for v in views})
    if len(sizes) > 1:
        listed = ", ".join(f"{w}x{h}" for w, h in sizes)
        raise CalibrationError(
            f"the views are of different image sizes ({listed}): calibrate one camera "
            "resolution at a time (put each size in its own folder)"
        )
    result = _solve(views, sizes[0])
    dropped: list[tuple[str, float, float]] = []
    while len(result.views) > 2 * MIN_VIEWS and 4 * (len(dropped) + 1) <= len(views):
        errors = np.asarray(result.per_view_rms_px)
        worst = int(np.argmax(errors))
        if errors[worst] <= OUTLIER_RATIO * float(np.median(errors)):
            break
        rest = [v for k, v in enumerate(result.views) if k != worst]
        try:
            without = _solve(rest, sizes[0])
        except CalibrationError:
            break
        if without.rms_px >= OUTLIER_SHARE * result.rms_px:
            break
        dropped.append((result.views[worst].name, float(errors[worst]), result.rms_px))
        result = without
    return dataclasses.replace(result, dropped=tuple(dropped))


def _solve(views: Sequence[BoardView], size: tuple[int, int]) -> IntrinsicsCalibration:
    """``cv2.calibrateCameraExtended`` on ``views``, all of image ``size``."""
    width, height = size
    object_points = [v.object_points for v in views]
    image_points = [v.image_points.reshape(-1, 1, 2) for v in views]
    try:
        rms, k, dist, _, _, std_intrinsics, _, per_view = cv2.calibrateCameraExtended(
            object_points, image_points, (width, height), np.eye(3), np.zeros(5)
        )  # (the initial K and distortion are ignored without CALIB_USE_INTRINSIC_GUESS)
    except cv2.error as exc:
        raise CalibrationError(
            "OpenCV could not solve the calibration from these views "
            f"({str(exc).strip().splitlines()[-1]}): take views with the board tilted and "
            "in different parts of the picture"
        ) from exc
    d = np.asarray(dist, dtype=np.float64).ravel()
    d = np.concatenate([d, np.zeros(max(0, 5 - d.size))])[:5]
    std = np.asarray(std_intrinsics, dtype=np.float64).ravel()
    intrinsics = Intrinsics(
        width_px=width,
        height_px=height,
        fx=float(k[0, 0]),
        fy=float(k[1, 1]),
        cx=float(k[0, 2]),
        cy=float(k[1, 2]),
        skew=float(k[0, 1]),
        dist=(float(d[0]), float(d[1]), float(d[2]), float(d[3]), float(d[4])),
    )
    if not all(np.isfinite([intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy])):
        raise CalibrationError("the calibration diverged: take more varied views of the board")
    return IntrinsicsCalibration(
        intrinsics=intrinsics,
        rms_px=float(rms),
        per_view_rms_px=tuple(float(e) for e in np.asarray(per_view).ravel()),
        std={name: float(std[i]) for i, name in enumerate(PARAMETERS)},
        views=tuple(views),
    )


def intrinsic_value(intrinsics: Intrinsics, name: str) -> float:
    """fx, fy, cx, cy or a distortion coefficient of ``intrinsics`` by name."""
    if name in ("fx", "fy", "cx", "cy"):
        return float(getattr(intrinsics, name))
    return float(intrinsics.dist[("k1", "k2", "p1", "p2", "k3").index(name)])
