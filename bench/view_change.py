#!/usr/bin/env python3
"""The camera's view change (``VirtualScan.view_change_levels``) of a still and of a
moving robot: the evidence behind the reactive strategy's stuck check.

Runs simulated sessions on the camera (reactive strategy) and labels every scan by the
robot's true motion: driving (moved > 3 cm over the view change's baseline, the last
third of a second) or still (for the last second: scanned all along, moved < 2 mm,
turned < 0.6°, the camera did not pan). Prints the distribution of the view change
[grey levels] for both, next to the strategy's threshold
(``ReactiveParams.stall_change_levels``).

    .venv/bin/python bench/view_change.py [--duration 60] [--worlds apartment empty_room]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from floorbot.control.reactive import ReactiveParams, ReactiveStrategy
from floorbot.link.robot import Robot
from floorbot.perception import Perception, VirtualScan
from floorbot.session import EventLog, run_session
from floorbot.sim.run import SimRunConfig, build_perception, build_simulator
from floorbot.sim.simulator import Simulator
from floorbot.sim.world.model import World

BASELINE_S = 1.0 / 3.0  # [s] 5 frames at 15 frames/s (CameraPerceptionParams.change_frames)
STILL_S = 1.0  # [s] "still" holds this long
STILL_SCANS = 15  # scans in STILL_S at least: the loop scanned all along (40 ms period)


class Recording:
    """A perception that passes the scans through and notes each one's view change with
    the robot's true pose and camera pan."""

    def __init__(self, inner: Perception, sim: Simulator) -> None:
        self.inner, self.sim = inner, sim
        self.name = inner.name
        self.rows: list[tuple[float, float | None, float, float, float, float]] = []

    def scan(self) -> VirtualScan:
        result = self.inner.scan()
        pose = self.sim.pose
        self.rows.append((self.sim.now_s, result.view_change_levels, pose.x_m, pose.y_m,
                          pose.theta_rad, self.sim.camera_pan_rad))  # fmt: skip
        return result


def samples(world: str, seed: int, duration_s: float) -> tuple[list[float], list[float]]:
    """(still, driving) view changes [grey levels] of one session."""
    config = SimRunConfig(World.named(world), seed=seed, duration_s=duration_s, strategy="reactive")
    sim = build_simulator(config)
    robot = Robot(sim.open_port, sim.clock, firmware=config.profile.firmware_settings())
    perception = Recording(build_perception(config, sim, robot), sim)
    strategy = ReactiveStrategy(0.5 * config.profile.footprint.width_m)
    run_session(robot, perception, strategy, sim.clock, duration_s, EventLog(sim.clock))
    rows = perception.rows
    times = np.array([r[0] for r in rows])
    still: list[float] = []
    driving: list[float] = []
    pans = np.array([r[5] for r in rows])
    for i, (t, change, x, y, theta, pan) in enumerate(rows):
        if change is None:
            continue
        j = int(np.searchsorted(times, t - BASELINE_S))
        _, _, x0, y0, _, _ = rows[j]
        if math.hypot(x - x0, y - y0) > 0.03:
            driving.append(change)
            continue
        # still: over the last second (longer than the baseline's frames), scanned
        # continuously (the loop's 40 ms), not moved, not turned, not panned
        k = int(np.searchsorted(times, t - STILL_S))
        window = rows[k : i + 1]
        steady = (
            len(window) >= STILL_SCANS
            and max(math.hypot(r[2] - x, r[3] - y) for r in window) < 0.002
            and max(abs(r[4] - theta) for r in window) < math.radians(0.6)
            and bool(np.all(pans[k : i + 1] == pan))
        )
        if steady:
            still.append(change)
    return still, driving


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=60.0, help="simulated s per world")
    parser.add_argument("--worlds", nargs="+", default=["apartment", "empty_room"])
    args = parser.parse_args()
    threshold = ReactiveParams().stall_change_levels
    print(f"view change [grey levels] over {BASELINE_S:.2f} s; stuck below {threshold}")
    print(f"{'world':12} | {'robot':8} | {'scans':>5} | {'p1':>6} | {'p5':>6} | {'median':>6} | "
          f"{'p99':>6} | {'max':>6}")  # fmt: skip
    for world in args.worlds:
        still, driving = samples(world, 0, args.duration)
        for label, values in (("still", still), ("driving", driving)):
            if not values:
                print(f"{world:12} | {label:8} | {0:>5} |")
                continue
            p1, p5, p50, p99, top = np.percentile(values, [1, 5, 50, 99, 100])
            print(f"{world:12} | {label:8} | {len(values):>5} | {p1:6.2f} | {p5:6.2f} | "
                  f"{p50:6.2f} | {p99:6.2f} | {top:6.2f}")  # fmt: skip


if __name__ == "__main__":
    main()
