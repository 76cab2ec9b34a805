#!/usr/bin/env python3
"""Accuracy of the visual speedometer (:mod:`floorbot.vision.floor_motion`) on rendered
frames.

The simulated apartment at 320×240 through the shipped camera profile: from poses spread
over the rooms (a grid of ``--step-m``, 8 headings, the robot's own square clear), a
frame, then a second one after a known motion: straight drives of 0.5, 1.5 and 3 cm (the
session drives 1-2 cm between frames at 15 frames/s) and −1.5 cm, a turn in place of 4°
(the axle does not move; the turn given, as the visual gyro gives it), and no motion at
all (a pinned robot: only the sensor noise differs). Printed per motion: how many pairs
gave a distance, the median and 95th percentile of |measured − true|, and the median
ratio measured / true for the drives.
Also the tracker's rule (``TrackingParams.floor_advance_gate_m``: the wheels drove at
least that far and the floor shows less than ``floor_advance_gate_fraction`` of it): the
share of real drives it would have called "pinned" (a false override of dead reckoning),
and of the still pairs it catches; and the cost per frame.

    .venv/bin/python bench/floor_motion.py [--step-m 0.5]
"""

from __future__ import annotations

import math
import sys
import time

import cv2
import numpy as np

from apartment_views import ApartmentViews, parse_args
from floorbot.calibration.camera import CameraProfile
from floorbot.geometry import Pose2D
from floorbot.localization.tracking import TrackingParams
from floorbot.vision.floor_motion import FloorMotion


def main(argv: list[str] | None = None) -> int:
    camera, step_m = parse_args(__doc__ or "", argv)
    views = ApartmentViews(camera)
    frame = views.frame
    free = views.poses(step_m)
    motions = [("drive", d) for d in (0.005, 0.015, 0.03, -0.015)] + [("turn", 4.0), ("still", 0.0)]
    gate = TrackingParams()
    step_ms: list[float] = []
    print(f"{len(free)} poses of the apartment; 320x240 frames")
    head = ("motion", "measured", "median err", "95% err", "ratio", "gate trips")
    print(f"{head[0]:>13} {head[1]:>9} {head[2]:>11} {head[3]:>9} {head[4]:>6} {head[5]:>10}")
    for kind, amount in motions:
        errors, ratios, trips, got = [], [], 0, 0
        for pose in free:
            c, s = math.cos(pose.theta_rad), math.sin(pose.theta_rad)
            truth = amount if kind == "drive" else 0.0
            if kind == "turn":
                end = Pose2D(pose.x_m, pose.y_m, pose.theta_rad + math.radians(amount))
            else:
                end = Pose2D(pose.x_m + truth * c, pose.y_m + truth * s, pose.theta_rad)
            meter = FloorMotion(camera)
            meter.step(frame(pose), 0.0)
            second = frame(end)
            # a turn's sideways shift is read with the turn known (the visual gyro's)
            turn = math.radians(amount) if kind == "turn" else None
            t0 = time.perf_counter()
            moved = meter.step(second, 0.0, turn)
            step_ms.append(1e3 * (time.perf_counter() - t0))
            if moved is None:
                continue
            got += 1
            errors.append(100 * abs(moved - truth))
            if kind == "drive":
                ratios.append(moved / truth)
            # the tracker's rule with the wheels driven 1.5 cm (a pinned robot's wheels
            # roll on) or the true drive: a trip on a real drive is a false "pinned"
            wheels = abs(truth) if kind == "drive" else 0.015
            seen = moved if truth >= 0 else -moved
            gated = wheels >= gate.floor_advance_gate_m
            if gated and seen < gate.floor_advance_gate_fraction * wheels:
                trips += 1
        unit = "°" if kind == "turn" else " cm"
        label = f"{kind} {100 * amount if kind == 'drive' else amount:+g}{unit}"
        if not errors:
            print(f"{label:>13} {got:>4}/{len(free):<4} (no distance)")
            continue
        ratio = f"{np.median(ratios):.3f}" if ratios else "-"
        trip = f"{100 * trips / got:.1f} %" if kind != "turn" else "-"
        median, p95 = np.median(errors), np.percentile(errors, 95)
        share = f"{got}/{len(free)}"
        print(f"{label:>13} {share:>9} {median:>8.2f} cm {p95:>6.2f} cm {ratio:>6} {trip:>10}")
    print(f"speedometer step: {np.median(step_ms):.2f} ms median per frame (one core)")
    print("gate trips: on drives a false 'pinned'; on 'still' (wheels told 1.5 cm) a catch")
    real_textures(camera)
    return 0


def real_textures(camera: CameraProfile) -> None:
    """The speedometer on real textures laid on the floor: scikit-image's photographs of
    gravel, brick and grass (512×512, nobody here made them) spread over 1 m × 1 m of
    floor (2 mm a pixel) and seen through the camera profile (its homography and lens
    distortion, sensor noise σ 2 grey levels), before and after known drives along the
    photo's rows, its diagonal and its columns (the texture's own grain, if any, at three
    angles). The geometry is the profile's; the texture is real."""
    try:
        import skimage  # optional: for the photos only
    except ImportError:
        print("real textures: scikit-image is not installed (.venv/bin/pip install scikit-image)")
        return
    from pathlib import Path

    h, w = 240, 320
    us, vs = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    floor = camera.pixels_to_floor(np.stack([us.ravel(), vs.ravel()], axis=1), 0.0)
    rng = np.random.default_rng(1)
    print("real textures on the floor (drives read, cm; '-' no reading):")
    print(
        f"  {'texture':10} {'heading':>7}  "
        + "  ".join(f"{d:>6}" for d in ("0", "0.5", "1.5", "3"))
    )
    for name in ("gravel", "brick", "grass"):
        path = Path(skimage.__file__).parent / "data" / f"{name}.png"
        texture = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        if texture is None:
            print(f"  {name}: not found")
            continue
        scale = 1.0 / texture.shape[1]  # [m] per texture pixel

        def view(
            x_m: float, heading: float, tex: np.ndarray = texture, sc: float = scale
        ) -> np.ndarray:
            c, s = math.cos(heading), math.sin(heading)
            wx = 0.3 + x_m * c + c * floor[:, 0] - s * floor[:, 1]
            wy = 0.5 + x_m * s + s * floor[:, 0] + c * floor[:, 1]
            map_x = np.asarray((wx / sc).reshape(h, w), np.float32)
            map_y = np.asarray((wy / sc).reshape(h, w), np.float32)
            grey = cv2.remap(tex, map_x, map_y, cv2.INTER_LINEAR, borderValue=128)
            noisy = grey.astype(np.float64) + rng.normal(0.0, 2.0, grey.shape)
            grey = np.clip(noisy, 0, 255).astype(np.uint8)
            return np.asarray(cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR), np.uint8)

        for heading_deg in (0, 45, 90):
            heading = math.radians(heading_deg)
            cells = []
            for drive in (0.0, 0.005, 0.015, 0.03):
                meter = FloorMotion(camera)
                meter.step(view(0.0, heading), 0.0)
                moved = meter.step(view(drive, heading), 0.0)
                cells.append("-" if moved is None else f"{100 * moved:.2f}")
            print(f"  {name:10} {heading_deg:>6}°  " + "  ".join(f"{c:>6}" for c in cells))


if __name__ == "__main__":
    sys.exit(main())
