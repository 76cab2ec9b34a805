#!/usr/bin/env python3
"""Issue 10's full sessions: the Dijkstra coverage strategy against the reactive baseline,
side by side in one run, on the same world, seed and time.

Rows (each a whole simulated session of ``--minutes``):

* ``dijkstra camera localizer``: the default session (camera perception, seed 002's
  localization, exploring then cleaning);
* ``dijkstra camera oracle-pose``: the same with the true pose (a test double), to see what
  localization costs;
* ``dijkstra oracle``: ground-truth ranges and the true pose (the planner and follower
  alone);
* ``reactive camera``, ``reactive oracle``: seed 002's obstacle-avoiding loop.

Columns: coverage of the cleanable floor after 10 minutes and at the end, the time to 80 %
and 95 % coverage, collisions, path length against its lower bound (cleanable area /
cleaning width), turns (≥ 45°, the simulator's count), total rotation, the localization's
RMS error and confident-wrong poses, why the session ended, and the wall time.

    .venv/bin/python bench/coverage_sessions.py [--minutes 30] [--worlds apartment] [--seed 0]
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

from bench_worlds import real_worlds
from floorbot.robot_profile import RobotProfile
from floorbot.sim.run import SimRunConfig, build_report, simulate
from floorbot.sim.world.model import World

PROFILE = Path(__file__).resolve().parents[1] / "calibration" / "robot.yaml"
ROWS: dict[str, dict[str, str]] = {
    "dijkstra camera localizer": {"strategy": "dijkstra", "perception": "camera",
                                  "localization": "localizer"},
    "dijkstra camera oracle-pose": {"strategy": "dijkstra", "perception": "camera",
                                    "localization": "oracle"},
    "dijkstra oracle": {"strategy": "dijkstra", "perception": "oracle", "localization": "oracle"},
    "reactive camera": {"strategy": "reactive", "perception": "camera"},
    "reactive oracle": {"strategy": "reactive", "perception": "oracle"},
}  # fmt: skip


def fraction_at(series: list[tuple[float, float]], t_s: float) -> float:
    """The coverage fraction sampled last before ``t_s`` [s]."""
    before = [f for t, f in series if t <= t_s]
    return before[-1] if before else 0.0


def run_row(world: World, name: str, minutes: float, seed: int) -> str:
    spec = ROWS[name]
    profile = RobotProfile.from_file(PROFILE)
    config = SimRunConfig(world=world, profile=profile, seed=seed, duration_s=60.0 * minutes,
                          **spec)  # type: ignore[arg-type]  # fmt: skip
    t0 = time.perf_counter()
    run = simulate(config)
    wall = time.perf_counter() - t0
    report = build_report(run)
    start = run.log.start_s
    at10 = 100.0 * fraction_at(run.coverage_series, start + 600.0)
    cov = run.sim.coverage.report()
    lower = cov.cleanable_area_m2 / profile.cleaning_width_m
    loc = report.get("localization")
    loc_text = "-"
    if isinstance(loc, dict) and loc.get("method") == "localizer":
        loc_text = f"{100 * float(loc['rms_position_m']):.1f} cm / {loc['confident_wrong']}"

    def t(key: str) -> str:
        value = report.get(key)
        return "-" if value is None else f"{float(value) / 60:.1f}"  # type: ignore[arg-type]

    rotation = float(report.get("total_rotation_deg", math.nan))  # type: ignore[arg-type]
    return (f"{name:<28} {at10:>6.1f} {100 * cov.fraction:>6.1f} {t('time_to_80_percent_s'):>6} "
            f"{t('time_to_95_percent_s'):>6} {run.sim.collisions:>5} "
            f"{cov.path_length_m / lower:>6.2f} {cov.turns:>6} {rotation / 360:>6.0f} "
            f"{loc_text:>14}  {run.outcome.reason[:38]:<38} {wall:>6.0f}")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--minutes", type=float, default=30.0)
    parser.add_argument("--worlds", nargs="*", default=["apartment"],
                        help="shipped worlds or real plans (lse_arena, ...)")  # fmt: skip
    parser.add_argument("--rows", nargs="*", default=list(ROWS), choices=list(ROWS))
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    real = {w.name: w for w in real_worlds()}
    print(f"{args.minutes:g} min sessions, seed {args.seed}; coverage % of the cleanable floor; "
          "times in minutes; rotation in turns; localization RMS / confident wrong")  # fmt: skip
    for name in args.worlds:
        world = real[name] if name in real else World.named(name)
        print(f"\n{world.name}")
        print(f"{'session':<28} {'10 min':>6} {'end':>6} {'t80':>6} {'t95':>6} {'coll':>5} "
              f"{'L/LB':>6} {'turns':>6} {'rot':>6} {'loc':>14}  {'ended':<38} "
              f"{'wall s':>6}")  # fmt: skip
        for row in args.rows:
            print(run_row(world, row, args.minutes, args.seed), flush=True)


if __name__ == "__main__":
    main()
