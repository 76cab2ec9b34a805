"""Benchmark of the floor segmenters: prints figures, asserts nothing.

Usage:
    .venv/bin/python bench/bench_segmentation.py [--frames N] [--repeats R] [--direct-frames D]

What is timed, per resolution (640×480 and 320×240), all with OpenCV on ONE thread
(``cv2.setNumThreads(1)``) and ``time.perf_counter``, reporting medians:

* fast:    ``segment_moments(frame, MomentParams())``, every frame × ``--repeats``.
* direct:  ``segment_moments_direct`` on the same frames, once each; at 640×480 only on the
           first ``--direct-frames`` frames (about a second each).
* box:     ONE ``cv2.boxFilter(frame_f32, -1, (w, w))`` call, w = window_px (12 px), on
           the same frame already converted to 3-channel float32 (the conversion is not
           timed; the call allocates its output, as a normal call does). The floor of any
           windowed filter over the frame: one pass over every pixel of every channel.
* edges:   ``segment_edges(frame, EdgeParams())``, every frame × ``--repeats``.
* fused:   ``segment_fused(frame)`` (moments with a lenient reference, the horizon from the
           default calibration, boundary edges, column rule: ``floorbot segment``'s
           default), every frame × ``--repeats``, interleaved with its own boxFilter calls.
           The session segments with the moments alone (the "fast" column); its scan and
           temporal checks are timed by ``perception_path.py``.

The fast and box timings are interleaved call by call, so that load from other processes
falls on both alike. "IoU" is the smallest intersection-over-union of the fast and direct
floor masks over the frames both ran on.

Frames: the synthetic camera's views of the default world (the apartment) at N poses
spread along ``render_speed.py``'s path through its rooms (wood, tiles, the rug, walls,
furniture), rendered at each resolution with the default light.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from functools import partial
from typing import TypeVar

import cv2
import numpy as np

from floorbot.calibration.camera import CameraProfile
from floorbot.sim.render.camera import RenderConditions, render_view
from floorbot.sim.world.model import DEFAULT_WORLD, World
from floorbot.sim.world.raster import rasterize_world
from floorbot.vision import MomentParams, segment_edges, segment_moments, segment_moments_direct
from floorbot.vision.fused import segment_fused
from floorbot.vision.geometry import floor_geometry
from render_speed import camera_pose, path_poses

RESOLUTIONS = ((640, 480), (320, 240))  # (width, height) [px]
T = TypeVar("T")


def _timed(call: Callable[[], T]) -> tuple[float, T]:
    """(wall-clock seconds, result) of one call."""
    start = time.perf_counter()
    result = call()
    return time.perf_counter() - start, result


def _seconds(call: Callable[[], object]) -> float:
    return _timed(call)[0]


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    union = np.count_nonzero(a | b)
    return 1.0 if union == 0 else np.count_nonzero(a & b) / union


def apartment_frames(width: int, height: int, n_frames: int) -> list[np.ndarray]:
    """``n_frames`` rendered views spread evenly along the apartment path."""
    world = World.named(DEFAULT_WORLD)
    raster = rasterize_world(world, 0.01)
    poses = path_poses(raster, 0.05)
    camera = CameraProfile().scaled(width, height)
    rng = np.random.default_rng(0)
    frames = []
    for index in np.linspace(0, len(poses) - 1, n_frames).round().astype(int):
        rotation, position = camera_pose(camera, *poses[index])
        frame = render_view(raster, world, camera, rotation, position, RenderConditions(), rng)
        frames.append(frame.image_bgr)
    return frames


def bench_resolution(
    width: int, height: int, n_frames: int, repeats: int, n_direct: int
) -> dict[str, float]:
    """Medians [ms] and the fast/direct agreement at one resolution."""
    params = MomentParams()
    frames = apartment_frames(width, height, n_frames)
    frame_f32 = frames[0].astype(np.float32)
    window = (params.window_px, params.window_px)

    for frame in frames:  # warm-up: imports, allocator, caches
        segment_moments(frame, params)
        segment_edges(frame)
    cv2.boxFilter(frame_f32, -1, window)

    fast: list[float] = []
    box: list[float] = []
    edges: list[float] = []
    for _ in range(repeats):
        for frame in frames:
            fast.append(_seconds(partial(segment_moments, frame, params)))
            box.append(_seconds(partial(cv2.boxFilter, frame_f32, -1, window)))
    for _ in range(repeats):
        for frame in frames:
            edges.append(_seconds(partial(segment_edges, frame)))
    geometry = floor_geometry(CameraProfile(), width, height, 0.0)
    fused: list[float] = []
    box_fused: list[float] = []
    for _ in range(repeats):
        for frame in frames:
            fused.append(_seconds(partial(segment_fused, frame, None, geometry)))
            box_fused.append(_seconds(partial(cv2.boxFilter, frame_f32, -1, window)))

    direct: list[float] = []
    ious: list[float] = []
    for frame in frames[:n_direct]:
        seconds, reference = _timed(partial(segment_moments_direct, frame, params))
        direct.append(seconds)
        ious.append(_iou(segment_moments(frame, params).floor, reference.floor))

    ms = 1e3
    return {
        "fast": statistics.median(fast) * ms,
        "direct": statistics.median(direct) * ms,
        "box": statistics.median(box) * ms,
        "edges": statistics.median(edges) * ms,
        "fused": statistics.median(fused) * ms,
        "fused_box": statistics.median(fused) / statistics.median(box_fused),
        "iou": min(ious),
        "n_direct": float(len(direct)),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=5, help="frames per resolution")
    parser.add_argument("--repeats", type=int, default=20, help="timed passes over the frames")
    parser.add_argument(
        "--direct-frames", type=int, default=3, help="frames the direct version runs on at 640×480"
    )
    args = parser.parse_args()
    cv2.setNumThreads(1)

    print(f"OpenCV {cv2.__version__}, numpy {np.__version__}, cv2.setNumThreads(1): one core")
    print(
        f"frames: {args.frames} rendered apartment views; fast, boxFilter, edges: median of "
        f"{args.frames * args.repeats} calls; direct: median of one call per frame"
    )
    print(
        "boxFilter = one cv2.boxFilter(frame_f32, -1, (12, 12)) call on the frame as "
        "H×W×3 float32 (conversion not timed, output allocated by the call)"
    )
    header = (
        f"{'resolution':>10} | {'direct ms':>9} | {'fast ms':>7} | {'direct/fast':>11} | "
        f"{'boxFilter ms':>12} | {'fast/box':>8} | {'IoU f/d':>7} | {'edges ms':>8} | "
        f"{'fused ms':>8} | {'fused/box':>9}"
    )
    print(header)
    print("-" * len(header))
    rows = []
    for width, height in RESOLUTIONS:
        n_direct = args.direct_frames if width >= 640 else args.frames
        r = bench_resolution(width, height, args.frames, args.repeats, n_direct)
        rows.append((width, height, r))
        print(
            f"{f'{width}×{height}':>10} | {r['direct']:9.1f} | {r['fast']:7.2f} | "
            f"{r['direct'] / r['fast']:11.0f} | {r['box']:12.3f} | {r['fast'] / r['box']:8.2f} | "
            f"{r['iou']:7.4f} | {r['edges']:8.2f} | {r['fused']:8.2f} | {r['fused_box']:9.2f}"
        )
    print()
    for width, height, r in rows:
        print(
            f"{width}×{height}: direct timed on {int(r['n_direct'])} frame(s); goals: "
            f"fast ≥ 10× direct: {'yes' if r['direct'] / r['fast'] >= 10 else 'NO'}, "
            f"fast ≤ 8× boxFilter: {'yes' if r['fast'] / r['box'] <= 8 else 'NO'}, "
            f"fast ≤ 15 ms: {'yes' if r['fast'] <= 15 else 'NO'}, "
            f"IoU ≥ 0.99: {'yes' if r['iou'] >= 0.99 else 'NO'}; issue 11: the session's "
            f"segmentation (moments, fast) ≤ {3 if width >= 640 else 5}× boxFilter: "
            f"{'yes' if r['fast'] / r['box'] <= (3 if width >= 640 else 5) else 'NO'}, "
            f"fused ≤ {3 if width >= 640 else 5}×: "
            f"{'yes' if r['fused_box'] <= (3 if width >= 640 else 5) else 'NO'}"
        )


if __name__ == "__main__":
    main()
