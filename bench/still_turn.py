"""How much the camera's view changes when the wheels turn and the body does or does not:
the evidence behind ``TrackingParams.still_turn_levels`` (the localizer's check that a
turn of the wheels a blank view does not follow did not happen).

On the camera scans of ``bench/localization_replay.py``'s recordings (a clean driven by
the true pose), every pair of frames whose wheels turned at least ``--gate`` degrees is
sorted by what the body truly did: turned (at least half the wheels' turn) or pinned
(under a fifth of it). For each, the view change (``VirtualScan.view_change_levels``) is
summarised, for blank frames (no known ray, or every known ray free to the camera's
reach: ``tracking.sees_nothing``, the only ones the check looks at) and for all frames.
A second table does the same for the straight drives (wheels ≥ 6 mm, under 2°), sorted
into moved (at least half the wheels' distance) and pinned (under a fifth): the evidence
behind ``TrackingParams.still_advance_levels``, the same check on distances.

    .venv/bin/python bench/still_turn.py [--seeds 0 1] [--seconds 900] [--cache DIR]
        [--gate 1.0] [--levels 2.0] [--driven-by oracle|localizer]

With the same ``--cache`` as ``bench/localization_replay.py`` the recordings are shared.
"""

from __future__ import annotations

import argparse
import itertools
import math

import numpy as np
from numpy.typing import NDArray

from floorbot.geometry import relative, wrap_angle
from floorbot.localization.tracking import sees_nothing
from localization_replay import recorded, recording_arguments, recording_setup


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    recording_arguments(parser, 900.0, "oracle")
    parser.add_argument("--gate", type=float, default=1.0, help="[deg] wheels' turn per frame")
    parser.add_argument("--levels", type=float, default=2.0, help="[grey levels] threshold")
    args = parser.parse_args()
    if not (args.gate > 0 and args.levels > 0):
        raise SystemExit("still_turn.py: --gate and --levels must be > 0")
    profile, world = recording_setup(args, "still_turn.py")
    turns: list[tuple[float, float, bool, float]] = []  # wheels, body [deg], blank, change
    straight: list[tuple[float, float, bool, float]] = []  # wheels, body [m], blank, change
    for seed in args.seeds:
        data = recorded(world, profile, seed, args.seconds, args.cache, args.driven_by)
        for (_, _, odo0, true0), (_, scan, odo1, true1) in itertools.pairwise(data):
            change = scan.view_change_levels
            if change is None:
                continue
            wheels = math.degrees(wrap_angle(odo1.theta_rad - odo0.theta_rad))
            if abs(wheels) >= args.gate:
                body = math.degrees(wrap_angle(true1.theta_rad - true0.theta_rad))
                turns.append((wheels, body, sees_nothing(scan), change))
            if abs(wheels) < 2.0:
                drive, went = relative(odo0, odo1), relative(true0, true1)
                if math.hypot(drive.x_m, drive.y_m) >= 0.006:
                    straight.append((math.hypot(drive.x_m, drive.y_m),
                                     math.hypot(went.x_m, went.y_m), sees_nothing(scan),
                                     change))  # fmt: skip
    a = np.array(turns, dtype=np.float64).reshape(-1, 4)
    wheel_deg, body_deg, blank, changes = a.T
    turned = np.abs(body_deg) >= 0.5 * np.abs(wheel_deg)
    pinned = np.abs(body_deg) < 0.2 * np.abs(wheel_deg)
    print(f"{args.world}, seeds {args.seeds}, {args.seconds:.0f} s each: {len(a)} frame pairs "
          f"whose wheels turned ≥ {args.gate:g}°")  # fmt: skip
    table(blank, changes, (("turned", turned), ("pinned", pinned)), args.levels)
    s = np.array(straight, dtype=np.float64).reshape(-1, 4)
    wheels_m, body_m, s_blank, s_changes = s.T
    print(f"{len(s)} frame pairs whose wheels drove ≥ 6 mm and turned under 2° "
          "(TrackingParams.still_advance_levels)")  # fmt: skip
    moved, held = body_m >= 0.5 * wheels_m, body_m < 0.2 * wheels_m
    table(s_blank, s_changes, (("moved", moved), ("pinned", held)), args.levels)


def table(
    blank: NDArray[np.float64],
    changes: NDArray[np.float64],
    kinds: tuple[tuple[str, NDArray[np.bool_]], ...],
    levels: float,
) -> None:
    """The view change's spread per kind of frame pair, blank frames and all."""
    print(f"{'frames':<8} {'body':<8} {'n':>6} {'change p5':>10} {'p50':>6} {'p95':>6} "
          f"{'< ' + format(levels, 'g'):>6}")  # fmt: skip
    for name, where in (("blank", blank == 1), ("all", np.ones(len(blank), dtype=bool))):
        for what, kind in kinds:
            c = changes[where & kind]
            if len(c) == 0:
                print(f"{name:<8} {what:<8} {0:6d}")
                continue
            p5, p50, p95 = np.percentile(c, [5, 50, 95])
            below = int((c < levels).sum())
            print(f"{name:<8} {what:<8} {len(c):6d} {p5:10.2f} {p50:6.2f} {p95:6.2f} {below:6d}")


if __name__ == "__main__":
    main()
