#!/usr/bin/env python3
"""How long the search for a crossing takes, and what it holds in memory, on real floor
plans (/work/shared/data/maps, read where they are) cut in two by a marking.

For each plan (0.05 m per pixel, the floorbot body, the start in its most open spot), one
column of pixels 1 m east of the start is made occupied from the plan's top to its bottom:
a 5 cm line across the whole home, as the camera maps a change of floor material. The
coverage grid of the cut plan is built once; then :func:`floorbot.planning.crossing.
find_crossing` runs from the start (median of ``--repeat``). Printed: coverage cells, the
reachable turn cells and the target cells beyond (the candidates it compares), the crossing
found (the length of its drive), the median ms, and the peak memory of one more search
(tracemalloc, numpy's arrays included; traced apart, as tracing slows it down).

    .venv/bin/python bench/crossing_speed.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import statistics
import time
import tracemalloc

import numpy as np

from coverage_planners import file_cases, settings
from floorbot.mapping.map_file import OCCUPIED
from floorbot.planning.coverage_grid import build_coverage_grid
from floorbot.planning.crossing import find_crossing
from floorbot.planning.graph import enter_grid


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=3, help="searches per plan (default 3)")
    args = parser.parse_args()
    if args.repeat < 1:
        parser.error("--repeat must be at least 1")
    body = settings()["floorbot"].body
    cases = file_cases()
    if not cases:
        raise SystemExit("crossing_speed.py: no floor plans found under /work/shared/data/maps")
    print(f"{'plan':<28} {'cells':>7} {'near':>6} {'beyond':>7} {'drive m':>8} "
          f"{'ms':>9} {'peak MB':>8}")  # fmt: skip
    for case in cases:
        occupancy = case.occupancy.copy()
        frame = case.frame
        col = int((case.start.x_m + 1.0 - frame.origin_x_m) / frame.resolution_m)
        if not 0 <= col < occupancy.shape[1]:
            print(f"{case.name:<28} (the plan ends within 1 m east of its start: skipped)")
            continue
        occupancy[:, col] = OCCUPIED
        grid = build_coverage_grid(occupancy, frame, body)
        occupied = occupancy >= OCCUPIED
        entry = enter_grid(grid, case.start)
        if entry is None:
            print(f"{case.name:<28} (no safe way onto the grid from the start: skipped)")
            continue
        component = grid.component
        here = component[entry.cell]
        near = int((grid.turn_cell.reshape(-1) & (component == here)).sum())
        beyond = int((grid.target.reshape(-1) & (component >= 0) & (component != here)).sum())
        times = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            crossing = find_crossing(grid, occupied, case.start)
            times.append(1e3 * (time.perf_counter() - t0))
        tracemalloc.start()  # one more search for the memory (tracing slows it down)
        find_crossing(grid, occupied, case.start)
        peak_mb = tracemalloc.get_traced_memory()[1] / 1e6
        tracemalloc.stop()
        drive = (
            "none"
            if crossing is None
            else f"{np.hypot(*np.subtract(crossing.end_xy, crossing.start_xy)):.2f}"
        )
        print(f"{case.name:<28} {grid.traversable.size:>7} {near:>6} {beyond:>7} {drive:>8} "
              f"{statistics.median(times):>9.1f} {peak_mb:>8.1f}", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
