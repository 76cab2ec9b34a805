#!/usr/bin/env python3
"""The simulator's speed-up: simulated seconds per wall second of a whole session.

Runs the main job's session (reactive strategy, camera or oracle perception, the firmware core in
the loop, the USB cable at 115200 baud) on the default world and prints the speed-up of
the session itself and of the whole command (with world set-up and the run folder).

    .venv/bin/python bench/sim_speed.py [--duration 600] [--seeds 3]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from floorbot.cli.clean import record
from floorbot.sim.run import SimRunConfig, simulate
from floorbot.sim.world.model import DEFAULT_WORLD, World


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=600.0, help="simulated seconds")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--perception", choices=["camera", "oracle"], default="camera")
    args = parser.parse_args()
    world = World.named(DEFAULT_WORLD)
    print(
        f"world {DEFAULT_WORLD}, {args.duration:.0f} simulated s per session, "
        f"reactive/{args.perception}"
    )
    print(
        f"{'seed':>4} | {'session wall s':>14} | {'session ×':>9} | {'command wall s':>14} | "
        f"{'command ×':>9}"
    )
    session_x, command_x = [], []
    for seed in range(args.seeds):
        start = time.perf_counter()
        run = simulate(
            SimRunConfig(world, seed=seed, duration_s=args.duration, perception=args.perception)
        )
        with tempfile.TemporaryDirectory() as out:
            record(run, Path(out))
        total = time.perf_counter() - start
        session_x.append(args.duration / run.wall_time_s)
        command_x.append(args.duration / total)
        print(
            f"{seed:>4} | {run.wall_time_s:>14.2f} | {session_x[-1]:>9.1f} | {total:>14.2f} | "
            f"{command_x[-1]:>9.1f}"
        )
    print(
        f"median speed-up: session ×{statistics.median(session_x):.1f}, "
        f"whole command ×{statistics.median(command_x):.1f} (simulated s per wall s)"
    )


if __name__ == "__main__":
    main()
