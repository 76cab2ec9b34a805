"""Floor the camera claims where there is none: how often the camera scans say "free" beyond
a true obstacle, and the evidence behind the plain-column rule
(``floorbot.vision.geometry.PLAIN_GRADIENT_LEVELS``).

On the camera scans of a recorded clean (``bench/localization_replay.py``'s recording,
here driven by the localizer, as the robot lives it: ``--driven-by oracle`` for the true
pose, whose robot pins itself far less often), each ray is compared with the truth: a ray
cast in the simulator's world from where the camera truly was, along the same bearing. A
ray is "false free" when the scan says the floor is free more than 30 cm beyond the true
obstacle. Reported: the share of such rays, what they ran through (the world's objects,
the most first), and the frames with the lens against a face (half the true rays end
within 15 cm) whose scan still said "free" for most rays.

Then the frames are rendered again at their true poses (every ``--every``-th frame with
the camera at the centre, and every frame with the lens at a face) and the share of
:func:`~floorbot.vision.geometry.plain_columns` is printed for the two kinds of view: a
face at the lens shows no edge, a view into the room has one in nearly every column.

    .venv/bin/python bench/false_floor.py [--seeds 0 1] [--seconds 900] [--cache DIR]
        [--every 7] [--driven-by localizer|oracle]

With the same ``--cache`` as ``bench/localization_replay.py`` the recordings are shared
(delete it after a change to the perception: the scans are the perception's output).
"""

from __future__ import annotations

import argparse
import math
from collections import Counter

import numpy as np

from floorbot.geometry import Pose2D
from floorbot.perception import VirtualScan
from floorbot.sim.render.camera import SimCamera
from floorbot.sim.simulator import SimSetup, Simulator
from floorbot.sim.world.raycast import cast_rays
from floorbot.vision.geometry import PLAIN_GRADIENT_LEVELS, plain_columns
from localization_replay import recorded, recording_arguments, recording_setup

FALSE_FREE_M = 0.3  # [m] a ray free this far past the true obstacle is "false free"
FACE_M = 0.15  # [m] half the true rays end this near: the lens is against a face


def camera_xy(scan: VirtualScan, pose: Pose2D) -> tuple[float, float]:
    """Where the camera of ``scan`` was in the world, the robot at ``pose``."""
    ox, oy = scan.origin_xy_m
    c, s = math.cos(pose.theta_rad), math.sin(pose.theta_rad)
    return pose.x_m + c * ox - s * oy, pose.y_m + s * ox + c * oy


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    recording_arguments(parser, 900.0, "localizer")
    parser.add_argument("--every", type=int, default=7, help="render every n-th frame")
    args = parser.parse_args()
    if args.every < 1:
        raise SystemExit(f"false_floor.py: --every must be at least 1, got {args.every}")
    profile, world = recording_setup(args, "false_floor.py")
    sim = Simulator(SimSetup(world, profile))
    camera = SimCamera(sim)
    stops = sim.raster.blocking_ids(profile.height_m)
    names = [o.name or o.kind for o in sim.raster.objects]
    rays = false_free = face_frames = face_free = frames = 0
    through: Counter[str] = Counter()
    face_through: Counter[str] = Counter()  # the lens at a face, most rays false free: at what
    plain_share: dict[bool, list[float]] = {True: [], False: []}
    for seed in args.seeds:
        data = recorded(world, profile, seed, args.seconds, args.cache, args.driven_by)
        for index, (_, scan, _, truth) in enumerate(data):
            bearings = truth.theta_rad + scan.bearings_rad
            hits = cast_rays(sim.raster, camera_xy(scan, truth), bearings, scan.max_range_m,
                             stops=stops)  # fmt: skip
            free_to = np.where(scan.known, scan.ranges_m, 0.0)  # unknown: never free
            wrong = free_to > hits.range_m + FALSE_FREE_M
            frames += 1
            rays += wrong.size
            false_free += int(wrong.sum())
            through.update(names[i] for i in hits.object_id[wrong])
            face = float(np.median(hits.range_m)) < FACE_M
            face_frames += face
            if face and wrong.mean() > 0.5:
                face_free += 1
                face_through[names[int(np.bincount(hits.object_id[wrong]).argmax())]] += 1
            centred = abs(float(np.mean(scan.bearings_rad))) < 0.02
            if centred and (face or index % args.every == 0):
                try:
                    sim.teleport(truth)
                except ValueError:
                    continue  # (a pose the raster rounds into an obstacle)
                plain_share[face].append(float(plain_columns(camera.grab().image_bgr).mean()))
    print(f"{args.world}, seeds {args.seeds}, {args.seconds:.0f} s each, driven by the "
          f"{args.driven_by}: {frames} frames, {rays} rays")  # fmt: skip
    print(f"false free (> {100 * FALSE_FREE_M:.0f} cm past the true obstacle): {false_free} "
          f"rays, {100 * false_free / max(rays, 1):.1f} %")  # fmt: skip
    for name, n in through.most_common(8):
        print(f"  through {name:<24} {n:7d}")
    print(f"lens against a face (half the true rays within {100 * FACE_M:.0f} cm): "
          f"{face_frames} frames, {face_free} of them with most rays false free")  # fmt: skip
    for name, n in face_through.most_common(4):
        print(f"  against {name:<24} {n:7d}")
    print(f"plain columns (no edge ≥ {PLAIN_GRADIENT_LEVELS:g} levels/px), rendered again "
          "at the true poses:")  # fmt: skip
    for face, label in ((True, "lens against a face"), (False, "view into the room")):
        shares = np.array(plain_share[face])
        if len(shares) == 0:
            print(f"  {label:<20} no frame")
            continue
        print(f"  {label:<20} {len(shares):5d} frames, mean {100 * shares.mean():5.1f} % of "
              f"columns, frames over half plain {100 * (shares > 0.5).mean():5.1f} %")  # fmt: skip


if __name__ == "__main__":
    main()
