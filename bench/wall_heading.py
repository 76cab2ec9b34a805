"""How wrong the heading from the walls is, one camera scan at a time, and how its errors
hang together: what the floor of a heading fix (``TrackingParams.fix_floor_rad``, 0.5°,
added in variance to the std each fix claims) should be.

On the camera scans of ``bench/localization_replay.py``'s recordings, each scan's walls
(split-and-merge, as the tracker does) are placed at the TRUE pose and compared with the
apartment's axes (its walls run along x and y): the heading fix the tracker would take
(:func:`~floorbot.localization.heading.heading_fix`) is then pure error. Printed per seed:
the error's mean and std, the std the fix claims for itself, the correlation of fixes
1, 5, 15 and 45 fixes apart, and the std of the means of 5-s blocks (independent errors
would average down to std / √n there).

Found (seeds 0 and 1, 900 s): 2.2° of error, about what the fixes claim, but neighbours
correlate by 0.57 and 5-s means still err by 1.1-1.2° (independent: 0.35°): each frame's
fix is not news. A 2° floor for the walls' fixes took the localizer's position RMS on
three replayed recordings (``bench/localization_replay.py``) from 39.0 / 40.7 / 32.6 to
38.7 / 35.6 / 29.0 cm, but the one 30-minute main job run with it (seed 0) cleaned 21.5 %
against 35.3 % (its exploration gave the two doorways' frontiers up and never reached the
lower rooms): not adopted until more sessions say which way it goes.

    .venv/bin/python bench/wall_heading.py [--seeds 0 1] [--seconds 900] [--cache DIR]
        [--driven-by oracle|localizer]

With the same ``--cache`` as ``bench/localization_replay.py`` the recordings are shared.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from floorbot.localization.heading import DominantAxis, heading_fix
from floorbot.localization.segments import SegmentParams, split_and_merge
from floorbot.localization.tracking import TrackingParams, scan_points
from localization_replay import recorded, recording_arguments, recording_setup

BLOCK_S = 5.0  # [s] the blocks whose mean errors are compared
WALLS = SegmentParams(min_length_m=0.4)  # as the tracker splits a scan for its heading


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    recording_arguments(parser, 900.0, "oracle")
    args = parser.parse_args()
    profile, world = recording_setup(args, "wall_heading.py")
    axis = DominantAxis(0.0, 1.0, 10.0)  # the apartment's walls: along x and y
    params = TrackingParams()
    print(f"{args.world}, {args.seconds:.0f} s each, driven by the {args.driven_by}; the "
          f"tracker's fix floor now {math.degrees(params.fix_floor_rad):g}°")  # fmt: skip
    print(f"{'seed':>4} {'fixes':>6} {'mean°':>6} {'std°':>5} {'claimed°':>8} "
          f"{'r1':>5} {'r5':>5} {'r15':>5} {'r45':>5} {'5-s means std°':>15} "
          f"{'if independent':>15}")  # fmt: skip
    for seed in args.seeds:
        data = recorded(world, profile, seed, args.seconds, args.cache, args.driven_by)
        errors, claimed, times = [], [], []
        for t, scan, _, truth in data:
            points = scan_points(scan, params.hit_range_m)
            if len(points) < params.match.min_points:
                continue
            walls = [s.transformed(*truth) for s in split_and_merge(points, WALLS)]
            fix = heading_fix(walls, axis)
            if fix is not None:
                errors.append(math.degrees(fix.correction_rad))
                claimed.append(math.degrees(fix.std_rad))
                times.append(t)
        e, ts = np.array(errors), np.array(times)
        if len(e) < 50:
            print(f"{seed:4d} {len(e):6d} (too few fixes)")
            continue
        r = [float(np.corrcoef(e[:-k], e[k:])[0, 1]) for k in (1, 5, 15, 45)]
        blocks = [(ts >= a) & (ts < a + BLOCK_S) for a in np.arange(0.0, ts[-1], BLOCK_S)]
        means = np.array([e[b].mean() for b in blocks if b.sum() > 5])
        per_block = np.mean([b.sum() for b in blocks if b.sum() > 5])
        print(f"{seed:4d} {len(e):6d} {e.mean():6.2f} {e.std():5.2f} {np.median(claimed):8.2f} "
              + " ".join(f"{v:5.2f}" for v in r)
              + f" {means.std():15.2f} {e.std() / math.sqrt(per_block):15.2f}")  # fmt: skip


if __name__ == "__main__":
    main()
