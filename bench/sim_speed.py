#!/usr/bin/env python3
"""The simulator's speed-up: simulated seconds per wall second of a whole session.

Runs the main job's session (reactive strategy, camera or oracle perception, the firmware core in
the loop, the USB cable at 115200 baud) on the default world and prints the speed-up of
the session itself and of the whole command (with world set-up and the run folder), by
wall time and by the process's CPU time (on a machine shared with other jobs the wall
time also counts their turns; the CPU time is what the session itself costs one core).

With ``--parts`` the session's CPU time is split into where it goes: the synthetic
camera's rendering, the perception's segmentation and virtual scan (or the oracle's ray
casting), the simulator (physics, the cable and the firmware core), and the rest (the
strategy, the companion's link layer, the session loop).

    .venv/bin/python bench/sim_speed.py [--duration 600] [--seeds 3] [--perception camera]
                                        [--parts]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path
from typing import Any

import cv2

from floorbot.session.wiring import RecordSpec
from floorbot.sim.oracle import OracleRangeSensor
from floorbot.sim.render.camera import SimCamera
from floorbot.sim.run import SimRunConfig, simulate
from floorbot.sim.simulator import Simulator
from floorbot.sim.world.model import DEFAULT_WORLD, World
from floorbot.vision import camera_perception

PARTS: tuple[tuple[str, object, str], ...] = (
    ("render (synthetic camera)", SimCamera, "grab"),
    ("segmentation (vision)", camera_perception, "segment"),
    ("virtual scan (vision)", camera_perception, "virtual_scan"),
    ("ground-truth ranges (oracle perception)", OracleRangeSensor, "scan"),
    ("simulator (physics, cable, firmware)", Simulator, "advance"),
)


@contextmanager
def cpu_timed(owner: object, name: str, totals: dict[str, float], label: str) -> Iterator[None]:
    """While inside, every call of ``owner.name`` adds its CPU time [s] to
    ``totals[label]`` (calls nested in an already timed call are not counted twice)."""
    original: Callable[..., Any] = getattr(owner, name)
    depth = [0]

    def timed(*args: Any, **kwargs: Any) -> Any:
        if depth[0]:
            return original(*args, **kwargs)
        depth[0] += 1
        start = time.process_time()
        try:
            return original(*args, **kwargs)
        finally:
            totals[label] = totals.get(label, 0.0) + time.process_time() - start
            depth[0] -= 1

    setattr(owner, name, timed)
    try:
        yield
    finally:
        setattr(owner, name, original)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=600.0, help="simulated seconds")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--perception", choices=["camera", "oracle"], default="camera")
    parser.add_argument("--parts", action="store_true", help="split the CPU time into parts")
    args = parser.parse_args()
    cv2.setNumThreads(1)
    world = World.named(DEFAULT_WORLD)
    print(
        f"world {DEFAULT_WORLD}, {args.duration:.0f} simulated s per session, "
        f"reactive/{args.perception}, one core"
    )
    print(
        f"{'seed':>4} | {'session wall s':>14} | {'session ×':>9} | {'session CPU s':>13} | "
        f"{'CPU ×':>6} | {'command wall s':>14} | {'command ×':>9}"
    )
    session_x, cpu_x, command_x = [], [], []
    totals: dict[str, float] = {}
    cpu_total = 0.0
    for seed in range(args.seeds):
        start = time.perf_counter()
        with ExitStack() as stack, tempfile.TemporaryDirectory() as out:
            if args.parts:
                for label, owner, name in PARTS:
                    stack.enter_context(cpu_timed(owner, name, totals, label))
            cpu_start = time.process_time()
            # the run folder is written as the session goes (its last plots after it)
            run = simulate(
                SimRunConfig(
                    world, seed=seed, duration_s=args.duration, perception=args.perception
                ),
                record=RecordSpec(Path(out), "bench", {}),
            )
            cpu_s = time.process_time() - cpu_start
        total = time.perf_counter() - start
        cpu_total += cpu_s
        session_x.append(args.duration / run.wall_time_s)
        cpu_x.append(args.duration / cpu_s)
        command_x.append(args.duration / total)
        print(
            f"{seed:>4} | {run.wall_time_s:>14.2f} | {session_x[-1]:>9.1f} | {cpu_s:>13.2f} | "
            f"{cpu_x[-1]:>6.1f} | {total:>14.2f} | {command_x[-1]:>9.1f}"
        )
    print(
        f"median speed-up: session ×{statistics.median(session_x):.1f} by wall time, "
        f"×{statistics.median(cpu_x):.1f} by CPU time; whole command "
        f"×{statistics.median(command_x):.1f} (simulated s per wall s)"
    )
    if args.parts:
        simulated = args.duration * args.seeds
        print(
            f"{'where the session CPU time goes':<40} | {'CPU s':>7} | {'share':>6} | ms per sim s"
        )
        rest = cpu_total - sum(totals.values())
        for label, seconds in [*totals.items(), ("the rest (strategy, link, session)", rest)]:
            if seconds == 0.0:
                continue
            print(
                f"{label:<40} | {seconds:>7.2f} | {seconds / cpu_total:>6.1%} | "
                f"{1e3 * seconds / simulated:>6.1f}"
            )


if __name__ == "__main__":
    main()
