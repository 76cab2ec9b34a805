#!/usr/bin/env python3
"""Coverage of the reactive baseline (seed 002's obstacle-avoiding loop) after 10 and 30
simulated minutes, on the default world and on a real floor plan (the LSE arena), with
the oracle perception (ground truth) and with the camera (rendered frames, segmented).

Coverage is the simulator's ground-truth metric: the share of the reachable free area
swept by the cleaning width. Several seeds, the median reported, with the collisions.

    .venv/bin/python bench/reactive_coverage.py [--seeds 3] [--minutes 10 30]
        [--perception oracle camera]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
from pathlib import Path

from bench_worlds import lse_arena
from floorbot.sim.run import PerceptionName, SimRunConfig, simulate
from floorbot.sim.simulator import Simulator
from floorbot.sim.world.model import DEFAULT_WORLD, World


def coverage_curve(
    world: World, seed: int, minutes: list[float], perception: PerceptionName
) -> tuple[list[float], int]:
    """Coverage [%] at each of ``minutes``, and the collision count at the end."""
    at: dict[float, float] = {}

    def sample(sim: Simulator) -> None:
        for m in minutes:
            if m not in at and sim.now_s >= 60.0 * m:
                at[m] = 100.0 * sim.coverage.report().fraction

    config = SimRunConfig(world, seed=seed, strategy="reactive",
                          duration_s=60.0 * max(minutes) + 1.0, perception=perception)  # fmt: skip
    run = simulate(config, watch=lambda sim: sim.every(1.0, sample))
    final = 100.0 * run.sim.coverage.report().fraction
    return [at.get(m, final) for m in minutes], run.sim.collisions


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--minutes", type=float, nargs="+", default=[10.0, 30.0])
    parser.add_argument("--perception", choices=["oracle", "camera"], nargs="+",
                        default=["oracle", "camera"])  # fmt: skip
    parser.add_argument("--default-world-only", action="store_true",
                        help="skip the LSE arena")  # fmt: skip
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        worlds = [World.named(DEFAULT_WORLD)]
        if not args.default_world_only:
            worlds.append(lse_arena(Path(folder)))
        header = " | ".join(f"{m:.0f} min" for m in args.minutes)
        print(f"reactive baseline, median of {args.seeds} seeds")
        print(f"{'world':<12} | {'perception':<10} | {header} | collisions")
        for world in worlds:
            for perception in args.perception:
                curves, hits = [], []
                for seed in range(args.seeds):
                    curve, collisions = coverage_curve(world, seed, args.minutes, perception)
                    curves.append(curve)
                    hits.append(collisions)
                medians = [
                    statistics.median(c[i] for c in curves) for i in range(len(args.minutes))
                ]
                cells = " | ".join(f"{v:5.1f} %" for v in medians)
                print(f"{world.name:<12} | {perception:<10} | {cells} | "
                      f"{statistics.median(hits):.0f}")  # fmt: skip


if __name__ == "__main__":
    main()
