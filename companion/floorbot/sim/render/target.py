"""The simulator's camera looking at a printed calibration board held in front of it.

The room renderer (render_camera.py) draws the floor and what stands on it; a board held
up in the air at any angle is a plane of its own, drawn here exactly: the board's image
(a chessboard or a ChArUco board, black on white with a margin) is mapped to the
undistorted image by the homography K [r1 r2 t] of its pose, integrated over each pixel
(drawn at 3× and area-averaged), then moved to where the real lens puts it (each
delivered pixel looks up its undistorted position, cached per camera), over a dim
textured background, with the sensor's light falloff, blur and noise. The corners are
where the board's pose and the TRUE camera put them, so a calibration made from these
frames can be checked against the camera that rendered them.

Frames: board x along its rows, y down its columns, z into the board [m], origin at the
first inner corner's square's outer corner (OpenCV's ChArUco convention); camera OpenCV
axes; images ``[row, col]``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile, Intrinsics

TargetKind = Literal["chessboard", "charuco"]
_SUPERSAMPLE = 3


@dataclass(frozen=True)
class TargetSpec:
    """A board as printed: ``cols`` x ``rows`` INNER corners, squares of ``square_m``
    [m], ChArUco markers of ``marker_m`` [m], a white margin of one square around it."""

    kind: TargetKind
    cols: int
    rows: int
    square_m: float
    marker_m: float = 0.018

    def image(self, px_per_square: int) -> NDArray[np.uint8]:
        """The printed board (grey), the squares' area plus a one-square margin."""
        squares_x, squares_y = self.cols + 1, self.rows + 1
        s = px_per_square
        if self.kind == "charuco":
            dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50)
            board = cv2.aruco.CharucoBoard(
                (squares_x, squares_y), self.square_m, self.marker_m, dictionary
            )
            size = (squares_x * s + 2 * s, squares_y * s + 2 * s)
            return np.asarray(board.generateImage(size, marginSize=s), dtype=np.uint8)
        cells = np.add.outer(np.arange(squares_y), np.arange(squares_x)) % 2 == 0
        inner = np.where(cells, 0, 255).astype(np.uint8)
        inner = np.kron(inner, np.ones((s, s), dtype=np.uint8))
        return np.pad(inner, s, constant_values=255)


@dataclass(frozen=True)
class BoardScene:
    """How the rest of the picture looks: a background level [grey], the board's white
    and black levels [grey], sensor noise [grey levels], lens blur sigma [px]."""

    background: float = 70.0
    white: float = 215.0
    black: float = 35.0
    noise_std: float = 2.0
    blur_px: float = 0.6
    vignetting: float = 0.2


class _Lookup:
    """Per camera: each delivered pixel's undistorted position, and the canvas that holds
    all of them (undistorted pixels shifted by ``origin``)."""

    def __init__(self, intrinsics: Intrinsics) -> None:
        w, h = intrinsics.width_px, intrinsics.height_px
        grid = np.stack(np.meshgrid(np.arange(w), np.arange(h)), axis=-1).reshape(-1, 1, 2)
        criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-10)
        k = intrinsics.K
        flat = cv2.undistortPoints(
            grid.astype(np.float64), k, intrinsics.D, R=None, P=k, criteria=criteria
        )
        points = np.asarray(flat, dtype=np.float64).reshape(h, w, 2)
        low = np.floor(points.reshape(-1, 2).min(axis=0)) - 2
        high = np.ceil(points.reshape(-1, 2).max(axis=0)) + 2
        self.origin = low
        self.canvas_size = (int(high[0] - low[0]) + 1, int(high[1] - low[1]) + 1)
        self.map_x = (points[..., 0] - low[0]).astype(np.float32)
        self.map_y = (points[..., 1] - low[1]).astype(np.float32)


@functools.lru_cache(maxsize=4)
def _lookup(intrinsics: Intrinsics) -> _Lookup:
    return _Lookup(intrinsics)


def render_target_view(
    camera: CameraProfile,
    target: TargetSpec,
    R_cam_board: NDArray[np.float64],  # noqa: N803 (the rotation's conventional name)
    t_cam_board: NDArray[np.float64],
    rng: np.random.Generator,
    scene: BoardScene | None = None,
) -> NDArray[np.uint8]:
    """The frame (H×W×3 uint8 BGR, distorted as delivered) of ``target`` at the pose
    (R, t): a board point X [m] is at ``R @ X + t`` in the camera frame."""
    scene = scene or BoardScene()
    intrinsics = camera.intrinsics
    lookup = _lookup(intrinsics)
    r = np.asarray(R_cam_board, dtype=np.float64)
    t = np.asarray(t_cam_board, dtype=np.float64).reshape(3)
    # board metres -> undistorted pixels -> canvas (supersampled, shifted)
    board_to_image = intrinsics.K @ np.column_stack([r[:, 0], r[:, 1], t])
    ss = _SUPERSAMPLE
    to_canvas = np.array(
        [
            [ss, 0.0, (0.5 - lookup.origin[0]) * ss - 0.5],
            [0.0, ss, (0.5 - lookup.origin[1]) * ss - 0.5],
            [0.0, 0.0, 1.0],
        ]
    )
    # texture resolution: about one texel per canvas pixel where the board is nearest
    extent = np.array([(target.cols + 1) * target.square_m, (target.rows + 1) * target.square_m])
    outline = np.array([[0.0, 0.0], [extent[0], 0.0], [0.0, extent[1]], extent])
    depth = float(np.min(outline @ r[2, :2] + t[2]))
    px_per_square = int(np.clip(ss * intrinsics.fx * target.square_m / max(depth, 0.05), 8, 160))
    texture = target.image(px_per_square)
    # texture pixel (centre at i) -> board metres (the squares' area starts one square in)
    m_per_px = target.square_m / px_per_square
    texture_to_board = np.array(
        [
            [m_per_px, 0.0, (0.5 - px_per_square) * m_per_px],
            [0.0, m_per_px, (0.5 - px_per_square) * m_per_px],
            [0.0, 0.0, 1.0],
        ]
    )
    # only the board's box of the canvas is drawn supersampled
    width, height = lookup.canvas_size
    box = _box(board_to_image, extent, target.square_m, lookup.origin, (width, height))
    canvas = _background((width, height), scene, rng)
    if box is not None:
        x0, y0, x1, y1 = box
        shift = np.array([[1.0, 0.0, -x0 * ss], [0.0, 1.0, -y0 * ss], [0.0, 0.0, 1.0]])
        warp = shift @ to_canvas @ board_to_image @ texture_to_board
        size = ((x1 - x0) * ss, (y1 - y0) * ss)
        level = texture.astype(np.float32) * ((scene.white - scene.black) / 255.0) + scene.black
        board = cv2.warpPerspective(
            level,
            warp,
            size,
            flags=cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=0.0,
        )
        inside = cv2.warpPerspective(
            np.ones_like(level),
            warp,
            size,
            flags=cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=0.0,
        )
        board = cv2.resize(board, (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA)
        inside = cv2.resize(inside, (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA)
        patch = canvas[y0:y1, x0:x1]
        canvas[y0:y1, x0:x1] = board + (1.0 - inside) * patch
    frame = cv2.remap(
        canvas, lookup.map_x, lookup.map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE
    )
    h, w = frame.shape
    yy, xx = np.mgrid[0:h, 0:w]
    r2 = ((xx - (w - 1) / 2) ** 2 + (yy - (h - 1) / 2) ** 2) / ((w / 2) ** 2 + (h / 2) ** 2)
    frame = frame * (1.0 - scene.vignetting * r2)
    if scene.blur_px > 0:
        frame = cv2.GaussianBlur(frame, (0, 0), scene.blur_px)
    frame = frame + rng.normal(0.0, scene.noise_std, frame.shape)
    grey = np.clip(frame + 0.5, 0, 255).astype(np.uint8)
    return np.asarray(cv2.merge([grey, grey, grey]), dtype=np.uint8)


def _box(
    board_to_image: NDArray[np.float64],
    extent: NDArray[np.float64],
    margin_m: float,
    origin: NDArray[np.float64],
    size: tuple[int, int],
) -> tuple[int, int, int, int] | None:
    """The canvas pixels (x0, y0, x1, y1) that the board (``extent`` [m] of squares and a
    margin of ``margin_m`` [m] round it) covers, or None when it is out of the canvas
    (or behind the camera)."""
    lo, hi = -margin_m, extent + margin_m
    outline = np.array([[lo, lo, 1.0], [hi[0], lo, 1.0], [hi[0], hi[1], 1.0], [lo, hi[1], 1.0]])
    image = (board_to_image @ outline.T).T
    if np.any(image[:, 2] <= 1e-9):
        return None
    pixels = image[:, :2] / image[:, 2:3] - origin
    x0 = int(max(0, np.floor(pixels[:, 0].min()) - 2))
    y0 = int(max(0, np.floor(pixels[:, 1].min()) - 2))
    x1 = int(min(size[0], np.ceil(pixels[:, 0].max()) + 3))
    y1 = int(min(size[1], np.ceil(pixels[:, 1].max()) + 3))
    if x1 <= x0 or y1 <= y0:
        return None
    return x0, y0, x1, y1


def _background(
    size: tuple[int, int], scene: BoardScene, rng: np.random.Generator
) -> NDArray[np.float32]:
    """A dim, softly varying background (a room out of focus)."""
    w, h = size
    coarse = rng.uniform(-1.0, 1.0, (8, 10)).astype(np.float32)
    smooth = cv2.resize(coarse, (w, h), interpolation=cv2.INTER_CUBIC)
    return np.asarray(scene.background * (1.0 + 0.35 * smooth), dtype=np.float32)


def board_corners(target: TargetSpec) -> NDArray[np.float64]:
    """The inner corners on the board (N, 2) [m], row by row (OpenCV's order)."""
    grid = np.indices((target.cols, target.rows)).T.reshape(-1, 2).astype(np.float64)
    return (grid + 1.0) * target.square_m
