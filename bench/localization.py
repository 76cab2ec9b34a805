#!/usr/bin/env python3
"""Issue 9's evaluation: how well the robot knows where it is, side by side in one run.

For each world (the shipped ones and real floor plans from /work/shared/data/maps used as
worlds), one simulated cleaning session (the default strategy, camera perception, the
localizer; exploring, the map built while cleaning) of ``--minutes``, against the truth:

* the localizer: RMS and max position / heading error, localized share, confident wrong
  poses (localized and > 30 cm or 10° off);
* dead reckoning alone over the same session (its pose from the start, never corrected):
  RMS and final error, and its drift per 10 m driven;
* ms per localization update and per grid update (one core, medians).

Then relocalization from ``--starts`` random unknown starts per world: the robot is put
down at a random free pose, told nothing, with the world's plan as its global map (as if
``floorbot map`` had made a perfect one); the session's recovery turns it in place until
the seed's relocalization answers. Success: localized within ``--reloc-timeout`` and
within 30 cm / 10° of the truth; wrong: localized and farther off.

    .venv/bin/python bench/localization.py [--minutes 30] [--starts 50] [--worlds apartment ...]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from pathlib import Path

import numpy as np

from bench_worlds import real_worlds
from floorbot.control.navigation import Navigation
from floorbot.geometry import Pose2D, compose, wrap_angle
from floorbot.mapping.map_file import OccupancyPlan
from floorbot.robot_profile import RobotProfile
from floorbot.sim.eval.localization import WRONG_M, WRONG_RAD, localization_errors, true_pose_at
from floorbot.sim.run import SimRunConfig, simulate
from floorbot.sim.world.model import World
from floorbot.sim.world.raster import rasterize_world

PROFILE = Path(__file__).resolve().parents[1] / "calibration" / "robot.yaml"


def dead_reckoning_errors(nav: Navigation, start: Pose2D, times: list[float],
                          poses: list[Pose2D]) -> tuple[float, float, float, float]:  # fmt: skip
    """(RMS position [m], final position [m], drift per 10 m [m], heading drift per 10 m
    [deg]) of dead reckoning alone, from the start pose."""
    errs, head = [], []
    for b in nav.trajectory:
        believed = compose(start, b.odometry)
        true = true_pose_at(times, poses, b.t_s)
        errs.append(math.hypot(believed.x_m - true.x_m, believed.y_m - true.y_m))
        head.append(abs(wrap_angle(believed.theta_rad - true.theta_rad)))
    driven = max(nav.dead_reckoning.distance_m, 1e-6)
    rms = float(np.sqrt(np.mean(np.square(errs)))) if errs else math.nan
    final = errs[-1] if errs else math.nan
    return (
        rms,
        final,
        10.0 * final / driven,
        math.degrees(10.0 * head[-1] / driven) if head else math.nan,
    )


def session_row(world: World, minutes: float, seed: int) -> dict[str, float | str]:
    """One cleaning session's localization figures."""
    profile = RobotProfile.from_file(PROFILE)
    config = SimRunConfig(world=world, profile=profile, seed=seed, duration_s=60.0 * minutes)
    wall0 = time.perf_counter()
    run = simulate(config)
    wall = time.perf_counter() - wall0
    nav = run.navigation
    assert nav is not None
    times = [s.t_s for s in run.sim.trajectory]
    poses = [s.pose for s in run.sim.trajectory]
    loc = localization_errors(nav.trajectory, times, poses)
    dr_rms, dr_final, dr_per10, dr_head10 = dead_reckoning_errors(nav, world.start, times, poses)
    return {
        "world": world.name,
        "loc_rms_cm": 100 * loc.rms_position_m,
        "loc_max_cm": 100 * loc.max_position_m,
        "loc_rms_deg": loc.rms_heading_deg,
        "localized": 100 * loc.localized_fraction,
        "wrong": loc.confident_wrong,
        "dr_rms_cm": 100 * dr_rms,
        "dr_final_cm": 100 * dr_final,
        "dr_cm_per_10m": 100 * dr_per10,
        "dr_deg_per_10m": dr_head10,
        "coverage": 100 * run.sim.coverage.report().fraction,
        "localize_ms": statistics.median(nav.localize_ms) if nav.localize_ms else math.nan,
        "grid_ms": statistics.median(nav.grid_ms) if nav.grid_ms else math.nan,
        "wall_s": wall,
    }


def perfect_map(world: World, profile: RobotProfile) -> OccupancyPlan:
    """The world's blocking raster at 3 cm as a map file would hold it."""
    raster = rasterize_world(world, 0.03)
    blocked = raster.blocking_mask(profile.height_m)
    x0, _, y0, _ = raster.extent_m
    occupancy = np.where(blocked, 100, 0).astype(np.int8)
    return OccupancyPlan(occupancy, 0.03, x0, y0, 0.0, Path(f"<{world.name} plan>"))


def relocalization_trials(world: World, starts: int, timeout_s: float, seed: int
                          ) -> dict[str, float | str]:  # fmt: skip
    """Random unknown starts against a perfect map (module docstring)."""
    import dataclasses

    from floorbot.sim.simulator import SimSetup, Simulator

    profile = RobotProfile.from_file(PROFILE)
    prior = perfect_map(world, profile)
    probe = Simulator(SimSetup(world=world, profile=profile, seed=seed))
    rng = np.random.default_rng(seed)
    ok = wrong = 0
    found_at: list[float] = []
    for k in range(starts):
        start = probe.random_free_pose(rng)
        config = SimRunConfig(
            world=dataclasses.replace(world, start=start), profile=profile, seed=seed + k,
            duration_s=timeout_s, prior_map=prior, start_known=False,
        )  # fmt: skip
        run = simulate(config)
        nav = run.navigation
        assert nav is not None
        first = next((b for b in nav.trajectory if b.localized), None)
        if first is None:
            continue
        true = true_pose_at([s.t_s for s in run.sim.trajectory],
                            [s.pose for s in run.sim.trajectory], first.t_s)  # fmt: skip
        off = math.hypot(first.pose.x_m - true.x_m, first.pose.y_m - true.y_m)
        turned = abs(wrap_angle(first.pose.theta_rad - true.theta_rad))
        if off <= WRONG_M and turned <= WRONG_RAD:
            ok += 1
            found_at.append(first.t_s - run.log.start_s)
        else:
            wrong += 1
    return {
        "world": world.name,
        "starts": starts,
        "success": 100.0 * ok / max(starts, 1),
        "wrong": wrong,
        "median_s": statistics.median(found_at) if found_at else math.nan,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--minutes", type=float, default=30.0, help="session length [min]")
    parser.add_argument("--starts", type=int, default=50, help="unknown starts per world")
    parser.add_argument("--reloc-timeout", type=float, default=60.0, help="[s] per start")
    parser.add_argument("--worlds", nargs="*", help="world names (default: all)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-real", action="store_true", help="only the shipped worlds")
    args = parser.parse_args()
    worlds = [World.named(n) for n in ("apartment", "empty_room", "corridor", "table_legs")]
    if not args.no_real:
        worlds += real_worlds()
    if args.worlds:
        worlds = [w for w in worlds if w.name in args.worlds]
    print(
        f"sessions: {args.minutes:g} min, camera perception, the default strategy; seed {args.seed}"
    )
    print(f"{'world':<22} {'loc rms cm':>10} {'max cm':>7} {'rms deg':>7} {'loc %':>6} "
          f"{'wrong':>5} | {'DR rms cm':>9} {'DR final':>8} {'cm/10m':>7} {'deg/10m':>7} | "
          f"{'cov %':>6} {'loc ms':>6} {'grid ms':>7} {'wall s':>7}")  # fmt: skip
    for world in worlds:
        r = session_row(world, args.minutes, args.seed)
        print(f"{r['world']:<22} {r['loc_rms_cm']:>10.1f} {r['loc_max_cm']:>7.1f} "
              f"{r['loc_rms_deg']:>7.2f} {r['localized']:>6.1f} {r['wrong']:>5} | "
              f"{r['dr_rms_cm']:>9.1f} {r['dr_final_cm']:>8.1f} {r['dr_cm_per_10m']:>7.1f} "
              f"{r['dr_deg_per_10m']:>7.1f} | {r['coverage']:>6.1f} {r['localize_ms']:>6.2f} "
              f"{r['grid_ms']:>7.2f} {r['wall_s']:>7.0f}",
              flush=True)  # fmt: skip
    if args.starts > 0:
        print(f"\nrelocalization: {args.starts} random unknown starts per world, "
              f"{args.reloc_timeout:g} s each, a perfect map of the world")  # fmt: skip
        print(f"{'world':<22} {'success %':>9} {'wrong':>5} {'median s':>8}")
        for world in worlds:
            r = relocalization_trials(world, args.starts, args.reloc_timeout, args.seed)
            print(f"{r['world']:<22} {r['success']:>9.1f} {r['wrong']:>5} {r['median_s']:>8.1f}",
                  flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
