#!/usr/bin/env python3
"""Accuracy of the visual gyro (:mod:`floorbot.vision.visual_yaw`) on rendered frames.

The simulated apartment at 320×240 through the shipped camera profile: from poses spread
over the rooms (every 0.5 m on a grid, 8 headings, those whose frames have contrast), a
frame, then a second one after a known motion: turns in place of ±1°, ±4° and ±8° (the
session's turns give 3.8–5.3° between frames at 15 frames/s), and straight drives of
2 cm and 5 cm (0.25 m/s at 15 and 6 frames/s). Printed per motion: how many pairs gave an
angle, the median and 95th percentile of |measured − true|, and the median ratio measured /
true for the turns. Also the tracker's rule (``TrackingParams.visual_yaw_gate_rad``: the
wheels turned at least 2° and the image shows less than half of it): the share of real
turns it would have called "pinned" (a false override of dead reckoning), and the gyro's
cost per frame (it runs on every camera frame of the session). Last, on the real photos
that ship in packages (``bench/real_photos.py``'s): known sideways shifts of a window, read
frame to frame and, over a slow 24-frame pan, against the key frame (``last_key``).

    .venv/bin/python bench/visual_yaw.py [--step-m 0.5]
"""

from __future__ import annotations

import math
import sys
import time

import cv2
import numpy as np
import yaml
from numpy.typing import NDArray

from apartment_views import ApartmentViews, parse_args
from floorbot.calibration.camera import CameraProfile
from floorbot.geometry import Pose2D
from floorbot.localization.tracking import TrackingParams
from floorbot.vision.visual_yaw import VisualYaw, VisualYawParams, pixels_per_rad
from real_photos import LABELS, photo_path


def main(argv: list[str] | None = None) -> int:
    camera, step_m = parse_args(__doc__ or "", argv)
    views = ApartmentViews(camera)
    frame = views.frame
    free = views.poses(step_m)
    motions = [("turn", d) for d in (-8.0, -4.0, -1.0, 1.0, 4.0, 8.0)] + [
        ("drive", 0.02),
        ("drive", 0.05),
    ]
    gate = TrackingParams()
    step_ms: list[float] = []
    print(f"{len(free)} poses of the apartment; 320x240 frames")
    head = ("motion", "measured", "median err", "95% err", "ratio", "gate trips")
    print(f"{head[0]:>13} {head[1]:>9} {head[2]:>11} {head[3]:>8} {head[4]:>6} {head[5]:>10}")
    for kind, amount in motions:
        errors, ratios, trips, got = [], [], 0, 0
        for pose in free:
            if kind == "turn":
                end = Pose2D(pose.x_m, pose.y_m, pose.theta_rad + math.radians(amount))
                truth = math.radians(amount)
            else:
                c, s = math.cos(pose.theta_rad), math.sin(pose.theta_rad)
                end = Pose2D(pose.x_m + amount * c, pose.y_m + amount * s, pose.theta_rad)
                truth = 0.0
            gyro = VisualYaw(camera)
            gyro.step(frame(pose), 0.0)
            second = frame(end)
            t0 = time.perf_counter()
            yaw = gyro.step(second, 0.0)
            step_ms.append(1e3 * (time.perf_counter() - t0))
            if yaw is None:
                continue
            got += 1
            errors.append(abs(math.degrees(yaw - truth)))
            if kind == "turn":
                ratios.append(yaw / truth)
                # the tracker's rule, the wheels' turn true: a false "pinned"
                wheels = abs(truth)
                seen = abs(yaw) if yaw * truth > 0 else 0.0
                if (
                    wheels >= gate.visual_yaw_gate_rad
                    and seen < gate.visual_yaw_gate_fraction * wheels
                ):
                    trips += 1
        label = f"{kind} {amount:+g}{'°' if kind == 'turn' else ' m'}"
        if not errors:
            print(f"{label:>13} {got:>4}/{len(free):<4} (no angle)")
            continue
        ratio = f"{np.median(ratios):.3f}" if ratios else "-"
        tripped = kind == "turn" and abs(amount) >= math.degrees(gate.visual_yaw_gate_rad)
        trip = f"{100 * trips / got:.1f} %" if tripped else "-"
        median, p95 = np.median(errors), np.percentile(errors, 95)
        share = f"{got}/{len(free)}"
        print(f"{label:>13} {share:>9} {median:>9.2f}° {p95:>7.2f}° {ratio:>6} {trip:>10}")
    print(f"gyro step: {np.median(step_ms):.2f} ms median per frame (one core)")
    real_photos(camera)
    return 0


def real_photos(camera: CameraProfile) -> None:
    """The image shift measured on real photographs (``bench/real_photos.py``'s, which
    ship in packages: nobody here made them): a 320×240 window and the same window moved
    sideways by a known number of pixels, as a turn moves the view (the geometry of a
    turn is the simulator's to check; the texture here is real)."""
    per_rad = pixels_per_rad(camera, 320, 240, 0.5 * VisualYawParams().top_fraction)
    entries = yaml.safe_load(LABELS.read_text(encoding="utf-8"))["photos"]
    rows = []
    for entry in entries:
        path = photo_path(str(entry["path"]))
        image = cv2.imread(str(path), cv2.IMREAD_COLOR) if path.is_file() else None
        if image is None:
            continue
        photo: NDArray[np.uint8] = np.asarray(
            cv2.resize(image, (640, 480), interpolation=cv2.INTER_AREA), np.uint8
        )
        errors = []
        for shift in (2, 5, 10, 20):
            gyro = VisualYaw(camera)
            gyro.step(photo[120:360, 160:480], 0.0)
            yaw = gyro.step(photo[120:360, 160 - shift : 480 - shift], 0.0)
            errors.append("none" if yaw is None else f"{yaw * per_rad:+.2f}")
        rows.append((path.name, errors, key_frames(camera, photo, per_rad)))
    if not rows:
        print("real photos: none found (install opencv-doc; scikit-image for one more)")
        return
    print("real photos: the view moved right by 2 / 5 / 10 / 20 px, read as [px]; then")
    print("  24 frames moved 1.5 px each against the key frame: worst error [px], keys taken")
    for name, errors, (worst, keys) in rows:
        line = "  ".join(f"{e:>6}" for e in errors)
        print(f"  {name:22} {line}   key frames: {worst}, {keys} keys")


def key_frames(camera: CameraProfile, photo: NDArray[np.uint8], per_rad: float) -> tuple[str, int]:
    """A slow turn on a real photo: 24 frames, each window 1.5 px (rounded to whole pixels)
    further right, read against the key frame (``VisualYaw.last_key``); the worst error of
    the readings [px] and how many frames became the key."""
    gyro = VisualYaw(camera)
    taken: dict[int, int] = {}  # key frame -> its shift [px]
    worst, readings = 0.0, 0
    for k in range(24):
        shift = round(1.5 * k)
        gyro.step(photo[120:360, 160 - shift : 480 - shift], 0.0)
        key = gyro.last_key
        if key is None:
            continue
        if key.key_frame == key.frame:
            taken[key.frame] = shift
        elif key.yaw_rad is not None and key.key_frame in taken:
            worst = max(worst, abs(key.yaw_rad * per_rad - (shift - taken[key.key_frame])))
            readings += 1
            if abs(key.yaw_rad) >= gyro.params.rekey_rad:  # this frame is the key now
                taken[key.frame] = shift
    return (f"{worst:.2f}" if readings else "none", len(taken))


if __name__ == "__main__":
    sys.exit(main())
