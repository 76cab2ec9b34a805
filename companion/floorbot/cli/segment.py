"""``floorbot segment``: the floor in your own photos, before building the robot.

For each image (files, or every image in a folder), writes ``NAME.mask.png`` (255 floor,
0 not floor, 127 unknown) and ``NAME.overlay.png`` (the photo with the floor tinted
green, the rest red, unknown grey) at the image's own size. Any size (large photos are
segmented at 640 px wide and the mask scaled back), PNG with alpha (transparent pixels
are unknown), grey or 16-bit images are converted. With ``--calibration`` the fused
segmenter also uses the camera's horizon (the photo is taken as if by that camera, servo
centred); without it that step is skipped, and it says so.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile
from floorbot.errors import FloorbotError
from floorbot.fileformat import write_bytes_atomic
from floorbot.vision.camera_perception import SEGMENTERS, Segmenter, segment
from floorbot.vision.frame import MIN_FRAME_SIDE_PX, FloorMask
from floorbot.vision.geometry import floor_geometry
from floorbot.vision.overlay import MASK_FLOOR, MASK_UNKNOWN, mask_labels, overlay

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp", ".ppm", ".pgm")
#: [px] photos wider than this are segmented at this width (the segmenter's 12-px windows
#: are scaled for camera frames of 320-640 px).
WORK_WIDTH_PX = 640


def register(subparsers: Any) -> None:
    """Add the ``segment`` subcommand."""
    parser = subparsers.add_parser(
        "segment",
        help="show where the floor is in photos (writes mask and overlay images)",
        description=__doc__.split("\n\n")[1] if __doc__ else "",
    )
    parser.add_argument(
        "paths", nargs="+", type=Path, metavar="PATH", help="image files or folders of images"
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("."),
        metavar="DIR",
        help="where to write NAME.mask.png and NAME.overlay.png (default: .)",
    )
    parser.add_argument(
        "--segmenter",
        choices=SEGMENTERS,
        default="fused",
        help="fused (default: colour and texture, floor edges, the camera's horizon), "
        "moments (colour and texture only) or edges (edges only)",
    )
    parser.add_argument(
        "--calibration",
        type=Path,
        metavar="FILE",
        help="camera profile (calibration/camera.yaml): adds the horizon",
    )
    parser.set_defaults(handler=run)


def image_files(paths: list[Path]) -> list[Path]:
    """The image files named, folders expanded to their images (sorted, not recursive).

    Raises:
        FloorbotError: a path does not exist, or a folder holds no image.
    """
    files: list[Path] = []
    for path in paths:
        if path.is_dir():
            found = sorted(p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
            if not found:
                raise FloorbotError(
                    f"{path}: no image in this folder ({', '.join(IMAGE_SUFFIXES)})"
                )
            files.extend(found)
        elif path.is_file():
            files.append(path)
        else:
            raise FloorbotError(f"{path}: no such file or folder")
    return files


def load_image(path: Path) -> tuple[NDArray[np.uint8], NDArray[np.bool_]]:
    """The image as H×W×3 uint8 BGR and where it is transparent (H×W bool).

    Raises:
        FloorbotError: not an image OpenCV can read, or smaller than 8 px a side.
    """
    data = np.fromfile(str(path), dtype=np.uint8)
    image = cv2.imdecode(data, cv2.IMREAD_UNCHANGED) if data.size else None
    if image is None:
        raise FloorbotError(f"{path}: not an image (expected PNG, JPEG, BMP, TIFF or WebP)")
    if image.dtype == np.uint16:
        image = (np.asarray(image, dtype=np.uint16) >> 8).astype(np.uint8)
    elif image.dtype != np.uint8:
        raise FloorbotError(f"{path}: expected 8- or 16-bit pixels, found {image.dtype}")
    transparent = np.zeros(image.shape[:2], dtype=np.bool_)
    if image.ndim == 2:
        image = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    elif image.shape[2] == 4:
        transparent = image[:, :, 3] == 0
        image = cv2.cvtColor(image, cv2.COLOR_BGRA2BGR)
    elif image.shape[2] != 3:
        raise FloorbotError(f"{path}: expected 1, 3 or 4 channels, found {image.shape[2]}")
    if min(image.shape[:2]) < MIN_FRAME_SIDE_PX:
        raise FloorbotError(
            f"{path}: {image.shape[1]}x{image.shape[0]} px, expected at least "
            f"{MIN_FRAME_SIDE_PX} px a side"
        )
    return np.ascontiguousarray(image), transparent


def segment_image(
    image: NDArray[np.uint8],
    transparent: NDArray[np.bool_],
    segmenter: Segmenter,
    calibration: CameraProfile | None,
) -> tuple[NDArray[np.uint8], FloorMask]:
    """The 255/0/127 mask of an image at its own size, and the mask at the working size."""
    h, w = image.shape[:2]
    frame = image
    if w > WORK_WIDTH_PX:
        size = (WORK_WIDTH_PX, max(MIN_FRAME_SIDE_PX, round(h * WORK_WIDTH_PX / w)))
        frame = np.asarray(cv2.resize(image, size, interpolation=cv2.INTER_AREA), np.uint8)
    geometry = None
    if calibration is not None:
        geometry = floor_geometry(calibration, frame.shape[1], frame.shape[0], 0.0)
    mask = segment(segmenter, frame, None, geometry)
    labels = mask_labels(mask)
    if frame.shape[:2] != image.shape[:2]:
        labels = np.asarray(cv2.resize(labels, (w, h), interpolation=cv2.INTER_NEAREST), np.uint8)
    labels[transparent] = MASK_UNKNOWN
    return labels, mask


def _png(image: NDArray[np.uint8]) -> bytes:
    ok, encoded = cv2.imencode(".png", image)
    if not ok:
        raise FloorbotError("could not encode a PNG")
    return bytes(encoded.tobytes())


def run(args: argparse.Namespace) -> int:
    """Segment every image named; one line per image."""
    files = image_files(list(args.paths))
    calibration = CameraProfile.from_file(args.calibration) if args.calibration else None
    if not args.out.is_dir():
        if args.out.exists():
            raise FloorbotError(f"--out {args.out}: not a folder")
        args.out.mkdir(parents=True)
    if calibration is None and args.segmenter == "fused":
        print("no --calibration: the horizon step (which needs the camera's mount) is skipped")
    for path in files:
        image, transparent = load_image(path)
        labels, mask = segment_image(image, transparent, args.segmenter, calibration)
        write_bytes_atomic(args.out / f"{path.stem}.mask.png", _png(labels))
        write_bytes_atomic(args.out / f"{path.stem}.overlay.png", _png(overlay(image, labels)))
        share = float(np.count_nonzero(labels == MASK_FLOOR)) / labels.size
        detail = f"floor {share:.0%}" if mask.status == "ok" else f"unknown: {mask.reason}"
        print(f"{path}: {image.shape[1]}x{image.shape[0]}, {detail}")
    return 0
