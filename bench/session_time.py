#!/usr/bin/env python3
"""Where a simulated clean's time and floor went, from its run folder: how the body moved
(``true_trajectory.csv``) and what the cleaning strip left (the run's saved state).

Printed per run folder, then the mean of each figure:

* **time**: turning in place (moving under 5 cm/s, turning over 5°/s:
  ``heading_events.Run.steps``), how many turns in place, driving slowly (2-15 cm/s, not turning)
  and how much of that lies within 1 s of a turn in place (slowing down for it, speeding
  up after it), standing still;
* **straight runs**: the distance driven between two turns in place, median, and the share
  of the path driven in runs over 1 m;
* **exploring** (until the "explored" line of ``events.csv``): how long, its plans
  (``report.json``), its turning in place and its straight runs;
* **path**: the true path, and how much of it went over floor the strip had already
  swept (each second of driving sweeping less than half a cleaning width of new floor per
  metre: the simulator's own coverage tracker, replayed on the true path);
* **floor left**: the cleanable floor not cleaned at the end (the simulator's coverage mask
  in ``state/``), split by its distance to the nearest obstacle (under 10 cm, 10-20 cm,
  farther: the strips along walls and furniture a lane keeps off), and the parts more
  than 0.4 m from any cleaned floor (rooms or corners never reached) of at least 0.05 m²,
  with where they lie.

    .venv/bin/python bench/session_time.py RUNDIR [RUNDIR ...]

A run folder is what ``floorbot clean --sim --out DIR`` writes (``DIR/<stamp>-<world>-
seed<N>/``); DIR itself is taken when it holds one such folder. The world and cleaning
width are the run's (``report.json``, the default robot profile).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import statistics
import sys
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

import run_folders
from floorbot.errors import FloorbotError
from floorbot.geometry import Pose2D
from floorbot.session.state import read_state
from floorbot.sim.eval.coverage import CleanableArea, CoverageTracker
from floorbot.sim.run import SimTruthMaps
from floorbot.sim.simulator import SimSetup, Simulator
from floorbot.sim.world.model import World
from heading_events import Run

SLOW_M_S = (0.02, 0.15)  # [m/s] driving slowly
NEAR_TURN_S = 1.0  # [s] slow driving this near a turn in place is slowing for it
LONG_RUN_M = 1.0
REDUNDANT_SHARE = 0.5  # a second of driving sweeping less than this share of new floor
UNREACHED_M = 0.4
UNREACHED_MIN_M2 = 0.05
WALL_BANDS_M = ((0.0, 0.1), (0.1, 0.2), (0.2, math.inf))


def motion(run: Run, explored_s: float) -> dict[str, float]:
    """The time and straight-run figures of one run's true path, and of its exploring
    (until session time ``explored_s`` [s])."""
    t = np.array([float(r["t_s"]) for r in run.truth])
    dt, step, spin = run.steps()
    ok = dt > 0
    v = np.where(ok, step / np.where(ok, dt, 1.0), 0.0)
    slow = ok & ~spin & (v >= SLOW_M_S[0]) & (v < SLOW_M_S[1])
    still = ok & ~spin & (v < SLOW_M_S[0])
    # slow samples within NEAR_TURN_S of a turn in place
    spin_t = t[1:][spin]
    near = np.zeros_like(slow)
    if spin_t.size:
        here = t[1:]
        k = np.searchsorted(spin_t, here)
        before = np.abs(spin_t[np.clip(k - 1, 0, spin_t.size - 1)] - here)
        after = np.abs(spin_t[np.clip(k, 0, spin_t.size - 1)] - here)
        near = np.minimum(before, after) <= NEAR_TURN_S
    episodes = int(np.count_nonzero(spin[1:] & ~spin[:-1]) + (1 if spin.size and spin[0] else 0))
    runs = _runs(step, spin)
    total = sum(runs)
    exploring = t[1:] < explored_s
    explore_runs = _runs(step[exploring], spin[exploring])
    return {
        "explore s": float(dt[exploring].sum()),
        "explore turning s": float(dt[exploring & spin].sum()),
        "explore run median m": statistics.median(explore_runs) if explore_runs else 0.0,
        "turning s": float(dt[spin].sum()),
        "turns": float(episodes),
        "slow s": float(dt[slow].sum()),
        "slow near turn s": float(dt[slow & near].sum()),
        "still s": float(dt[still].sum()),
        "run median m": statistics.median(runs) if runs else 0.0,
        "long runs %": 100.0 * sum(r for r in runs if r > LONG_RUN_M) / total if total else 0.0,
    }


def _runs(step: NDArray[np.float64], spin: NDArray[np.bool_]) -> list[float]:
    """[m] the distances driven between turns in place (over 2 cm)."""
    runs: list[float] = []
    length = 0.0
    for moved, turning in zip(step, spin, strict=True):
        if turning:
            if length > 0.02:
                runs.append(length)
            length = 0.0
        else:
            length += float(moved)
    if length > 0.02:
        runs.append(length)
    return runs


def explored_at(folder: Path) -> float:
    """[s] when the exploring ended (the "explored: ..." line of ``events.csv``); inf when
    it never did."""
    path = folder / "events.csv"
    if not path.is_file():
        sys.exit(f"session_time.py: {path}: expected the run's events (was the run recorded?)")
    with path.open(encoding="utf-8") as f:
        for event in csv.DictReader(f):
            if event.get("kind") == "coverage" and event.get("detail", "").startswith("explored"):
                return float(event["t_s"])
    return math.inf


def redundancy(run: Run, area: CleanableArea, width_m: float) -> dict[str, float]:
    """The path and the part of it over floor swept already (the coverage tracker replayed
    on the true path, judged a second at a time)."""
    tracker = CoverageTracker(area, width_m)
    cleanable = area.cleanable
    cell_m2 = area.resolution_m**2
    last_t, last_path, last_new = None, 0.0, 0
    redundant = 0.0
    for r in run.truth:
        t = float(r["t_s"])
        tracker.update(Pose2D(float(r["x_m"]), float(r["y_m"]), float(r["theta_rad"])))
        if last_t is None:
            last_t = t
            continue
        if t - last_t >= 1.0:
            new = int(np.count_nonzero(tracker.covered & cleanable))
            driven = tracker.path_length_m - last_path
            if driven > 0.02 and (new - last_new) * cell_m2 < REDUNDANT_SHARE * width_m * driven:
                redundant += driven
            last_t, last_path, last_new = t, tracker.path_length_m, new
    return {"path m": tracker.path_length_m, "over swept floor m": redundant}


def floor_left(
    folder: Path, area: CleanableArea
) -> tuple[dict[str, float], list[tuple[float, float, tuple[float, float, float, float]]]]:
    """The floor left per distance band, and the unreached parts: (area [m²], points of
    the cleanable floor, (x0, x1, y0, y1) [m])."""
    try:
        maps = read_state(folder / "state").map_part("truth", SimTruthMaps)
    except FloorbotError as exc:
        sys.exit(f"session_time.py: {exc}")
    covered = np.asarray(maps.covered) > 0
    if covered.shape != area.cleanable.shape:
        sys.exit(f"session_time.py: {folder}: the saved coverage mask is {covered.shape}, "
                 f"the world's cleanable area {area.cleanable.shape}: another world?")  # fmt: skip
    cleanable = area.cleanable
    res = area.resolution_m
    to_obstacle = _distance(~area.blocked) * res
    left = cleanable & ~covered
    n = max(int(np.count_nonzero(cleanable)), 1)
    bands: dict[str, float] = {}
    for lo, hi in WALL_BANDS_M:
        name = f"left {lo * 100:.0f}-{hi * 100:.0f} cm" if math.isfinite(hi) else (
            f"left > {lo * 100:.0f} cm")  # fmt: skip
        within = left & (to_obstacle >= lo) & (to_obstacle < hi)
        bands[name] = 100.0 * int(np.count_nonzero(within)) / n
    far = left & (_distance(~covered) * res > UNREACHED_M)
    labels, count = ndimage.label(far)
    parts: list[tuple[float, float, tuple[float, float, float, float]]] = []
    for k in range(1, count + 1):
        rows, cols = np.nonzero(labels == k)
        m2 = rows.size * res**2
        if m2 < UNREACHED_MIN_M2:
            continue
        x0, y0 = area.origin_x_m, area.origin_y_m
        extent = (float(x0 + cols.min() * res), float(x0 + (cols.max() + 1) * res),
                  float(y0 + rows.min() * res), float(y0 + (rows.max() + 1) * res))  # fmt: skip
        parts.append((float(m2), 100.0 * rows.size / n, extent))
    bands["unreached"] = float(sum(p[1] for p in parts))
    return bands, sorted(parts, reverse=True)


def _distance(free: NDArray[np.bool_]) -> NDArray[np.float32]:
    """[cells] each free cell's distance to the nearest cell that is not free."""
    return np.asarray(cv2.distanceTransform(free.astype(np.uint8), cv2.DIST_L2, 5), np.float32)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, metavar="RUNDIR")
    args = parser.parse_args()
    folders = [
        run_folders.run_folder(p, "true_trajectory.csv", "session_time.py",
                               "a simulated run folder (with true_trajectory.csv)")
        for p in args.runs
    ]  # fmt: skip
    areas: dict[str, CleanableArea] = {}
    figures: list[dict[str, float]] = []
    lines: list[str] = []  # every folder is read before anything is printed
    for folder in folders:
        if not (folder / "report.json").is_file():
            sys.exit(f"session_time.py: {folder}: expected its report.json")
        report = json.loads((folder / "report.json").read_text(encoding="utf-8"))
        world = str(report.get("world", ""))
        try:
            setup = SimSetup(World.named(world))
            if world not in areas:
                areas[world] = Simulator(setup).area
        except (FloorbotError, ValueError) as exc:
            sys.exit(f"session_time.py: {folder}: world {world!r}: {exc}")
        area = areas[world]
        run = Run(folder)
        explored_s = explored_at(folder)
        f = {"cleaned %": float(report["coverage_percent"]), **motion(run, explored_s),
             "explore plans": float(report.get("planning", {}).get("explore_plans", 0)),
             **redundancy(run, area, setup.profile.cleaning_width_m)}  # fmt: skip
        bands, parts = floor_left(folder, area)
        f.update(bands)
        figures.append(f)
        left = ", ".join(f"{k[5:]} from an obstacle {v:.1f} points"
                         for k, v in bands.items() if k.startswith("left"))  # fmt: skip
        lines += [
            f"{folder.name} ({world}, {float(report['duration_s']):.0f} s)",
            f"  time: turning in place {f['turning s']:.0f} s ({f['turns']:.0f} turns), "
            f"slow {f['slow s']:.0f} s ({f['slow near turn s']:.0f} s within "
            f"{NEAR_TURN_S:.0f} s of a turn), still {f['still s']:.0f} s",
            f"  exploring: {f['explore s']:.0f} s"
            + (" (never ended)" if math.isinf(explored_s) else "")
            + f", {f['explore plans']:.0f} plans, turning in place {f['explore turning s']:.0f}"
            f" s, straight runs median {f['explore run median m']:.2f} m",
            f"  straight runs between turns: median {f['run median m']:.2f} m, "
            f"{f['long runs %']:.0f} % of the path in runs over {LONG_RUN_M:.0f} m",
            f"  path {f['path m']:.1f} m, {f['over swept floor m']:.1f} m of it over floor "
            "swept already",
            f"  cleaned {f['cleaned %']:.2f} %; left: {left}; "
            f"unreached {bands['unreached']:.1f} points",
        ]
        lines += [
            f"    unreached: {m2:.2f} m² ({points:.1f} points) at x {x0:.2f}-{x1:.2f}, "
            f"y {y0:.2f}-{y1:.2f} m"
            for m2, points, (x0, x1, y0, y1) in parts
        ]
    print("\n".join(lines))
    if len(figures) > 1:
        print(f"\nmean of {len(figures)}:")
        for key in figures[0]:
            print(f"  {key:24s} {statistics.fmean(f[key] for f in figures):9.2f}")


if __name__ == "__main__":
    main()
