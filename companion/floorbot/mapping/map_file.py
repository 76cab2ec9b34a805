"""Occupancy floor plans: a plain image, or a ROS map_server YAML + image.

The result is an :class:`OccupancyPlan` whose grid is ``occupancy[row, col]`` with row 0
the LOWEST y. Image files (and so ROS map_server maps) store the HIGHEST y in their
first row; the flip happens here and nowhere else.

Pixel classification follows map_server's ``image_loader.cpp`` (ROS 1 and 2 alike): the
pixel's channels are averaged (in ``trinary`` mode the alpha channel is averaged in too; in
``scale`` mode it is left out and a fully transparent pixel is unknown), ``negate`` flips
the average (``255 - avg``), then ``occ = (255 - avg) / 255``; ``occ > occupied_thresh``
is occupied, ``occ < free_thresh`` is free, anything between is unknown (``trinary``) or a
probability 1..99 (``scale``).

Writing (:func:`write_ros_map`) produces what map_server's ``map_saver`` writes: a binary
PGM (P5) with 0 for occupied, 254 for free and 205 for unknown, and a YAML with
``image``, ``resolution``, ``origin``, ``negate: 0``, ``occupied_thresh: 0.65`` and
``free_thresh: 0.196``, so the maps the robot builds open in standard tools and load back
here unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from floorbot.errors import FileFormatError
from floorbot.fileformat import (
    Fields,
    dump_yaml,
    load_yaml_document,
    write_bytes_atomic,
    write_text_atomic,
)

FREE = 0
OCCUPIED = 100
UNKNOWN = -1
MapMode = Literal["trinary", "scale"]


@dataclass(frozen=True, eq=False)
class OccupancyPlan:
    """An occupancy grid placed in the world.

    Attributes:
        occupancy: ``occupancy[row, col]``, row 0 = lowest y; 0 free, 100 occupied,
            -1 unknown, 1..99 occupancy probability [%] (``scale`` mode only).
        resolution_m: cell size [m].
        origin_x_m, origin_y_m: world position of the lower-left corner of cell [0, 0] [m].
        origin_yaw_rad: rotation of the grid about that corner [rad], CCW.
        source: the file the cells came from.
    """

    occupancy: NDArray[np.int8]
    resolution_m: float
    origin_x_m: float
    origin_y_m: float
    origin_yaw_rad: float
    source: Path

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, OccupancyPlan):
            return NotImplemented
        return np.array_equal(self.occupancy, other.occupancy) and (
            self.resolution_m,
            self.origin_x_m,
            self.origin_y_m,
            self.origin_yaw_rad,
        ) == (other.resolution_m, other.origin_x_m, other.origin_y_m, other.origin_yaw_rad)

    __hash__ = None  # type: ignore[assignment]

    def corners(self) -> list[tuple[float, float]]:
        """World-frame corners of the whole grid [m]."""
        rows, cols = self.occupancy.shape
        w, h = cols * self.resolution_m, rows * self.resolution_m
        c, s = math.cos(self.origin_yaw_rad), math.sin(self.origin_yaw_rad)
        return [
            (self.origin_x_m + c * u - s * v, self.origin_y_m + s * u + c * v)
            for u, v in ((0.0, 0.0), (w, 0.0), (w, h), (0.0, h))
        ]


def fill_small_holes(occupancy: NDArray[np.int8], max_cells: int) -> NDArray[np.int8]:
    """``occupancy`` with its small holes free: the unknown patches of at most
    ``max_cells`` cells (8-connected) whose every neighbour is free.

    A map the camera builds has such holes in open floor: cells it saw once free and once
    "obstacle" (one phantom frame), or crossed by one ray only, a cell or two among
    hundreds seen free. A planner that counts unknown as blocked inflates each by the
    body's radius: in the simulated apartment (seed 0, true pose, 600 s) three unknown
    cells beside the rug cut the living room's 31 coverage cells beyond it off from the
    rest. A patch touching anything not free (an obstacle's cells, unknown that goes on)
    is left as it is: an obstacle the camera saw has occupied cells, never a hole ringed
    by free floor.
    """
    if max_cells <= 0:  # (the session's default: no pass over the map at every plan)
        return occupancy
    unknown = occupancy == UNKNOWN
    if not unknown.any():
        return occupancy
    eight = np.ones((3, 3), dtype=np.bool_)
    labels, n = ndimage.label(unknown, structure=eight)
    sizes = np.bincount(labels.reshape(-1), minlength=n + 1)
    small = sizes <= max_cells
    small[0] = False
    patch = small[labels]
    # a patch is left when one of its cells touches a not-free cell outside the patches
    touching = ndimage.binary_dilation((occupancy != FREE) & ~patch, structure=eight)
    left = np.zeros(n + 1, dtype=np.bool_)
    left[labels[patch & touching]] = True
    holes = patch & ~left[labels]
    if not holes.any():
        return occupancy
    out = occupancy.copy()
    out[holes] = FREE
    return out


def read_image_gray(path: Path, mode: MapMode) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Channel average [0..255] of an 8-bit image as map_server takes it, image row order.

    Returns the average and a mask of fully transparent pixels (``scale`` mode only).
    """
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise FileFormatError(path, "", "a readable PNG or PGM image")
    if image.dtype != np.uint8:
        raise FileFormatError(path, "", "an 8-bit image", f"{image.dtype} pixels")
    pixels = np.asarray(image, dtype=np.float64)
    if pixels.ndim == 2:
        return pixels, np.zeros(pixels.shape, dtype=np.bool_)
    channels = pixels.shape[2]
    has_alpha = channels in (2, 4)
    if mode == "trinary" or not has_alpha:
        return pixels.mean(axis=2), np.zeros(pixels.shape[:2], dtype=np.bool_)
    return pixels[:, :, : channels - 1].mean(axis=2), pixels[:, :, channels - 1] == 0.0


def classify(
    average: NDArray[np.float64],
    transparent: NDArray[np.bool_],
    *,
    negate: bool,
    occupied_thresh: float,
    free_thresh: float,
    mode: MapMode,
) -> NDArray[np.int8]:
    """Occupancy values for channel averages, image row order kept (see module doc)."""
    colour = 255.0 - average if negate else average
    occ = (255.0 - colour) / 255.0
    result = np.full(average.shape, UNKNOWN, dtype=np.int8)
    if mode == "scale":
        ratio = (occ - free_thresh) / (occupied_thresh - free_thresh)
        scaled = (1.0 + 98.0 * ratio).astype(np.int8)  # map_server truncates too
        between = ~transparent
        result[between] = scaled[between]
    result[occ > occupied_thresh] = OCCUPIED
    result[occ < free_thresh] = FREE
    return result


def plan_from_image(
    path: Path,
    *,
    resolution_m: float,
    origin_x_m: float = 0.0,
    origin_y_m: float = 0.0,
    origin_yaw_rad: float = 0.0,
    negate: bool = False,
    occupied_thresh: float = 0.65,
    free_thresh: float = 0.196,
    mode: MapMode = "trinary",
) -> OccupancyPlan:
    """Load an occupancy image (255 free, 0 occupied unless ``negate``) as a plan.

    ``resolution_m`` is the cell size [m]; the origin is the lower-left corner of the image.
    """
    average, transparent = read_image_gray(path, mode)
    occupancy = classify(
        average,
        transparent,
        negate=negate,
        occupied_thresh=occupied_thresh,
        free_thresh=free_thresh,
        mode=mode,
    )
    flipped = np.ascontiguousarray(occupancy[::-1, :])  # first image row is the highest y
    flipped.setflags(write=False)
    return OccupancyPlan(flipped, resolution_m, origin_x_m, origin_y_m, origin_yaw_rad, path)


def plan_from_ros_map(yaml_path: Path, image_override: Path | None = None) -> OccupancyPlan:
    """Load a ROS map_server map (YAML + image) as map_server would.

    The image path in the YAML is resolved against the YAML's folder unless absolute.
    ``image_override`` replaces it (for copies whose image was renamed). Unknown keys are
    ignored, as map_server does.
    """
    data = load_yaml_document(yaml_path)
    if not isinstance(data, dict):
        raise FileFormatError(yaml_path, "", "a ROS map_server YAML mapping", type(data).__name__)
    fields = Fields(yaml_path, "", data)
    image_name = fields.str_("image")
    resolution = fields.float_("resolution", lo=0.0, lo_open=True)
    origin = fields.vector("origin", 3)
    negate = _read_negate(fields)
    occupied = fields.float_("occupied_thresh", 0.65, lo=0.0, hi=1.0)
    free = fields.float_("free_thresh", 0.196, lo=0.0, hi=1.0)
    if free >= occupied:
        raise fields.error("free_thresh", f"a number below occupied_thresh ({occupied:g})", free)
    mode = fields.str_("mode", "trinary", choices=("trinary", "scale"))
    image_path = image_override if image_override is not None else Path(image_name)
    if not image_path.is_absolute():
        image_path = yaml_path.parent / image_path
    if not image_path.is_file():
        raise fields.error("image", "the name of an existing image file", str(image_path))
    return plan_from_image(
        image_path,
        resolution_m=resolution,
        origin_x_m=origin[0],
        origin_y_m=origin[1],
        origin_yaw_rad=origin[2],
        negate=negate,
        occupied_thresh=occupied,
        free_thresh=free,
        mode="scale" if mode == "scale" else "trinary",
    )


def _read_negate(fields: Fields) -> bool:
    # map_server reads negate as an int; files write 0/1, some write true/false.
    if not fields.has("negate"):
        fields.int_("negate", 0)
        return False
    try:
        return fields.bool_("negate")
    except FileFormatError:
        return fields.int_("negate", lo=0, hi=1) == 1


#: map_saver's grey levels: occupied, free, unknown.
PGM_OCCUPIED, PGM_FREE, PGM_UNKNOWN = 0, 254, 205


def write_ros_map(
    occupancy: NDArray[np.int8],
    resolution_m: float,
    origin_xy_m: tuple[float, float],
    yaml_path: Path,
    origin_yaw_rad: float = 0.0,
) -> Path:
    """Write ``occupancy[row, col]`` (row 0 = lowest y; 0 free, 100 occupied, -1 unknown,
    1..99 by threshold) as a ROS map_server map: ``yaml_path`` and a PGM beside it with the
    same stem. Both files are written atomically, the PGM first. Returns the PGM path."""
    if occupancy.ndim != 2 or occupancy.size == 0:
        raise ValueError(f"a map must be a non-empty 2-D grid, got shape {occupancy.shape}")
    pixels = np.full(occupancy.shape, PGM_UNKNOWN, dtype=np.uint8)
    pixels[(occupancy >= 0) & (occupancy < 19.6)] = PGM_FREE
    pixels[occupancy > 65] = PGM_OCCUPIED
    rows, cols = occupancy.shape
    header = f"P5\n# CREATOR: floorbot {resolution_m:.3f} m/pix\n{cols} {rows}\n255\n".encode()
    pgm_path = yaml_path.with_suffix(".pgm")
    write_bytes_atomic(pgm_path, header + np.ascontiguousarray(pixels[::-1, :]).tobytes())
    document = {
        "image": pgm_path.name,
        "resolution": float(resolution_m),
        "origin": [float(origin_xy_m[0]), float(origin_xy_m[1]), float(origin_yaw_rad)],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    write_text_atomic(yaml_path, dump_yaml(document))
    return pgm_path
