"""How well the view against its key frame tells the body's turn, and what the localizer's
key frame check (``TrackingParams.key_view_gate_rad``) would take from it.

On the camera scans of ``bench/localization_replay.py``'s recordings, every frame the
visual gyro compared with an earlier key frame (``VirtualScan.view_key``) is set beside
what the body truly turned since that key frame (the simulator's truth) and what the wheels
were driven to turn (dead reckoning). Only frames within ``--move`` metres (by dead
reckoning) of where the key frame was taken count, as in the check. Printed:

* the image's error against the body's true turn (median, 95th percentile), all frames and
  those whose body turned 5° or more since the key;
* the frames where the wheels turned 6° or more since the key and the image disagrees
  beyond the check's gate (6° + 25 % of the image's turn): how many the truth sides
  with the image (the body was pinned or slid: the check is right to take the image)
  and how many with the wheels (a false check);
* the frames where the body truly turned 10° less or more than the wheels (pins, slides)
  and had a reading: how many of those the check catches.

    .venv/bin/python bench/key_view.py [--seeds 0 1] [--seconds 600] [--cache DIR]
        [--driven-by localizer|oracle] [--move 0.15]

With the same ``--cache`` as ``bench/localization_replay.py`` the recordings are shared
(recordings made before view_key existed have none: record them again).
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from floorbot.geometry import Pose2D
from floorbot.localization.tracking import TrackingParams, key_view_disagrees
from localization_replay import recorded, recording_arguments, recording_setup


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    recording_arguments(parser, 600.0, "localizer")
    parser.add_argument("--move", type=float, default=TrackingParams().key_view_max_move_m,
                        help="[m] farthest from the key frame's place a frame counts "
                        "(default: the check's own)")  # fmt: skip
    args = parser.parse_args()
    if not args.move > 0:
        raise SystemExit("key_view.py: --move must be > 0")
    profile, world = recording_setup(args, "key_view.py")
    p = TrackingParams()
    rows: list[tuple[float, float, float]] = []  # image, body, wheels [deg] since the key
    frames = 0
    for seed in args.seeds:
        data = recorded(world, profile, seed, args.seconds, args.cache, args.driven_by)
        at: dict[int, tuple[Pose2D, Pose2D]] = {}  # frame -> (odometry, truth)
        for _, scan, odo, truth in data:
            key = scan.view_key
            if key is None:
                continue
            frames += 1
            at.setdefault(key.frame, (odo, truth))
            then = at.get(key.key_frame)
            if key.yaw_rad is None or key.key_frame == key.frame or then is None:
                continue
            if math.hypot(odo.x_m - then[0].x_m, odo.y_m - then[0].y_m) > args.move:
                continue
            rows.append((
                math.degrees(key.yaw_rad),
                math.degrees(math.remainder(truth.theta_rad - then[1].theta_rad, math.tau)),
                math.degrees(odo.theta_rad - then[0].theta_rad),
            ))  # fmt: skip
    if not rows:
        raise SystemExit("key_view.py: no frame had a key view (recordings older than it?)")
    image, body, wheels = np.array(rows).T
    print(f"{frames} frames with a key view, {len(rows)} measured within "
          f"{args.move * 100:.0f} cm of their key frame's place")  # fmt: skip
    err = np.abs(image - body)
    turned = np.abs(body) >= 5.0
    print(
        f"image against the body's turn: median {np.median(err):.2f}°, 95 % "
        f"{np.percentile(err, 95):.2f}° (all); turned 5° or more ({turned.sum()}): "
        f"median {np.median(err[turned]):.2f}°, 95 % {np.percentile(err[turned], 95):.2f}°"
    )
    # the tracker's own rule, the wheels' turn standing for the belief's
    fires = np.array([key_view_disagrees(math.radians(w), math.radians(i), p)
                      for w, i in zip(wheels, image, strict=True)], dtype=np.bool_)  # fmt: skip
    right = fires & (np.abs(body - image) < np.abs(body - wheels))
    print(
        f"the check fires on {fires.sum()} frames: the truth sides with the image in "
        f"{right.sum()}, with the wheels in {(fires & ~right).sum()}"
    )
    slipped = np.abs(body - wheels) >= 10.0
    print(
        f"body and wheels 10° or more apart in {slipped.sum()} measured frames: the "
        f"check fires on {(slipped & fires).sum()}"
    )


if __name__ == "__main__":
    main()
