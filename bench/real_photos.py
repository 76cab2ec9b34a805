#!/usr/bin/env python3
"""The segmenters on real indoor photographs nobody here made, with hand-drawn floor masks.

The photos ship in packages (Debian's ``opencv-doc``, PyPI's ``scikit-image``) and are read
where those install them; the masks are polygons in ``bench/data/real_photos.yaml`` (how
they were drawn is said there). A photo whose package is not installed is skipped and
named. Each photo is resized to 640×480 (as issue 11 measured) and segmented by seed 002's
moments, seed 000's edges and the fused segmenter (no calibration: its geometry step is
skipped), next to the trivial baseline "the bottom half is floor". "Unknown" counts as not
floor. Printed: IoU, precision, recall per photo and segmenter, whole-frame unknown, and
the median IoU per segmenter. Last, the share of each photo's columns that
:func:`~floorbot.vision.geometry.plain_columns` calls plain (no edge at all: a face at the
lens; a view into a room should have none).

    apt-get install opencv-doc; .venv/bin/pip install scikit-image   # the photos
    .venv/bin/python bench/real_photos.py
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

import cv2
import numpy as np
import yaml
from numpy.typing import NDArray

from floorbot.vision.camera_perception import SEGMENTERS, segment
from floorbot.vision.geometry import plain_columns

LABELS = Path(__file__).parent / "data" / "real_photos.yaml"
SIZE = (640, 480)


def photo_path(spec: str) -> Path:
    """The installed file of a ``path`` entry (``skimage:NAME`` is scikit-image's data)."""
    if spec.startswith("skimage:"):
        try:
            import skimage  # optional: for the photos only
        except ImportError:
            return Path("scikit-image is not installed")
        return Path(skimage.__file__).parent / "data" / spec.split(":", 1)[1]
    return Path(spec)


def truth_mask(entry: dict[str, object], shape: tuple[int, int]) -> NDArray[np.bool_]:
    """The floor mask the polygons of one entry draw, at the photo's own size."""
    mask = np.zeros(shape, dtype=np.uint8)
    for polygon in entry.get("floor", []):  # type: ignore[attr-defined]
        cv2.fillPoly(mask, [np.asarray(polygon, dtype=np.int32)], 1)
    for polygon in entry.get("exclude", []):  # type: ignore[attr-defined]
        cv2.fillPoly(mask, [np.asarray(polygon, dtype=np.int32)], 0)
    for x, y, r in entry.get("circles", []):  # type: ignore[attr-defined]
        cv2.circle(mask, (int(x), int(y)), int(r), 0, -1)
    for x0, y0, x1, y1, width in entry.get("lines", []):  # type: ignore[attr-defined]
        cv2.line(mask, (int(x0), int(y0)), (int(x1), int(y1)), 0, int(width))
    return mask > 0


def scores(floor: NDArray[np.bool_], truth: NDArray[np.bool_]) -> tuple[float, float, float]:
    """(IoU, precision, recall) of a floor mask."""
    tp = int(np.count_nonzero(floor & truth))
    fp = int(np.count_nonzero(floor & ~truth))
    fn = int(np.count_nonzero(~floor & truth))
    return tp / max(tp + fp + fn, 1), tp / max(tp + fp, 1), tp / max(tp + fn, 1)


def main() -> None:
    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()
    cv2.setNumThreads(1)
    entries = yaml.safe_load(LABELS.read_text(encoding="utf-8"))["photos"]
    names = [*SEGMENTERS, "bottom half"]
    ious: dict[str, list[float]] = {name: [] for name in names}
    unknown: dict[str, int] = dict.fromkeys(names, 0)
    print(f"{'photo':16} | " + " | ".join(f"{n:^17}" for n in names))
    print(f"{'':16} | " + " | ".join(f"{'IoU  prec  rec':^17}" for _ in names))
    used = 0
    plain: list[tuple[str, float]] = []
    for entry in entries:
        path = photo_path(str(entry["path"]))
        image = cv2.imread(str(path), cv2.IMREAD_COLOR) if path.is_file() else None
        if image is None:
            print(f"{entry['name']:16} | skipped: {path} not found (install {entry['source']})")
            continue
        used += 1
        truth = cv2.resize(truth_mask(entry, image.shape[:2]).view(np.uint8), SIZE,
                           interpolation=cv2.INTER_NEAREST) > 0  # fmt: skip
        frame = cv2.resize(image, SIZE, interpolation=cv2.INTER_AREA)
        plain.append((str(entry["name"]), float(plain_columns(frame.astype(np.uint8)).mean())))
        cells = []
        for name in names:
            if name == "bottom half":
                floor = np.zeros(truth.shape, dtype=np.bool_)
                floor[truth.shape[0] // 2 :] = True
                status = "ok"
            else:
                mask = segment(name, frame)  # type: ignore[arg-type]
                floor, status = mask.floor, mask.status
            iou, precision, recall = scores(floor, truth)
            ious[name].append(iou)
            unknown[name] += status != "ok"
            cells.append(
                f"{iou:4.2f} {precision:4.2f} {recall:4.2f}" + ("?" if status != "ok" else " ")
            )
        print(f"{entry['name']:16} | " + " | ".join(f"{c:^17}" for c in cells))
    if used == 0:
        print("no photo found: install opencv-doc (Debian) and scikit-image (PyPI)")
        return
    print(f"\n{used} photos at {SIZE[0]}x{SIZE[1]} ('?' = the whole frame unknown)")
    for name in names:
        print(f"{name:12} median IoU {statistics.median(ious[name]):.3f}, "
              f"whole-frame unknown {unknown[name]} / {used}")  # fmt: skip
    print("plain columns (vision.geometry.plain_columns): "
          + ", ".join(f"{name} {100 * share:.1f} %" for name, share in plain))  # fmt: skip


if __name__ == "__main__":
    main()
