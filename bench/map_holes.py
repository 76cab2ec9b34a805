"""What the small holes of a robot-built map do to the planner: the coverage grid of a run
folder's map with the holes kept unknown, and with them filled as the session's option
fills them (``CoverageParams.hole_max_cells``, off by default;
:func:`floorbot.mapping.map_file.fill_small_holes`).

Printed per run folder, both ways:

* the holes filled (unknown patches ringed by free floor) and their cells;
* the coverage grid's target cells, how many parts (connected components) hold 6 or
  more of them, and the share of them in the largest part: floor cut off by a hole's
  inflation is a part of its own;
* the frontiers (8-connected groups of free cells next to unknown) the exploring would
  go and look at.

    .venv/bin/python bench/map_holes.py RUNDIR [RUNDIR ...] [--max-cells 6]

A run folder is what ``floorbot clean --out DIR`` writes (``DIR/<stamp>-<world>-seed<N>/``,
with ``map.yaml``); DIR itself is taken when it holds one such folder. The map file holds
what the robot believed at the end; the strips it crossed (free for its planner) are not
in it.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np
from scipy import ndimage

import run_folders
from floorbot.cli.clean import load_profile
from floorbot.control.coverage import CoverageParams
from floorbot.errors import FloorbotError
from floorbot.mapping.map_file import UNKNOWN, OccupancyPlan, fill_small_holes, plan_from_ros_map
from floorbot.planning.body import BodyModel
from floorbot.planning.coverage_grid import coverage_grid_from_plan
from floorbot.planning.explore import frontier_cells

MIN_PART = 6  # target cells: the crossing search's smallest part worth driving to
HOLE_CELLS = 6  # [map cells] the holes filled by default (54 cm² at 3 cm)


def run_folder(path: Path) -> Path:
    """``path`` itself, or the one run folder inside it (``run_folders``)."""
    return run_folders.run_folder(path, "map.yaml", "map_holes.py",
                                  "a run folder (with map.yaml)")  # fmt: skip


def figures(plan: OccupancyPlan, body: BodyModel, max_cells: int) -> dict[str, float]:
    """The planner's view of ``plan`` with holes of at most ``max_cells`` filled (0: none)."""
    occupancy = fill_small_holes(plan.occupancy, max_cells)
    filled = (occupancy != plan.occupancy) & (plan.occupancy == UNKNOWN)
    holes = ndimage.label(filled, structure=np.ones((3, 3), dtype=np.bool_))[1]
    grid = coverage_grid_from_plan(dataclasses.replace(plan, occupancy=occupancy), body)
    component = grid.component[grid.target.reshape(-1)]
    _, sizes = np.unique(component, return_counts=True)
    fronts = ndimage.label(frontier_cells(occupancy), structure=np.ones((3, 3), dtype=np.bool_))[1]
    return {
        "holes": holes,
        "cells": int(filled.sum()),
        "targets": int(grid.target.sum()),
        "parts": int((sizes >= MIN_PART).sum()),
        "largest": float(sizes.max() / sizes.sum()) if len(sizes) else 0.0,
        "frontiers": fronts,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, metavar="RUNDIR", help="run folders")
    parser.add_argument(
        "--max-cells", type=int, default=HOLE_CELLS,
        help=f"the largest hole filled [map cells] (default {HOLE_CELLS})",
    )  # fmt: skip
    args = parser.parse_args(argv)
    if args.max_cells <= 0:
        parser.error(f"--max-cells must be > 0, got {args.max_cells}")
    folders = [run_folder(p) for p in args.runs]
    try:
        profile = load_profile(None)  # (calibration/robot.yaml: here, else the project's)
        plans = [plan_from_ros_map(f / "map.yaml") for f in folders]
    except FloorbotError as exc:
        sys.exit(f"map_holes.py: {exc}")
    p = CoverageParams()
    body = BodyModel.from_profile(profile, lane_overlap_m=p.lane_overlap_m,
                                  turn_margin_m=p.turn_margin_m)  # fmt: skip
    print(f"holes of at most {args.max_cells} cells filled; parts of {MIN_PART}+ target cells")
    print(f"{'run':48} {'holes':>12} {'targets':>11} {'parts':>7} {'largest part':>15} "
          f"{'frontiers':>11}")  # fmt: skip
    for folder, plan in zip(folders, plans, strict=True):
        kept = figures(plan, body, 0)
        filled = figures(plan, body, args.max_cells)
        largest = f"{100 * kept['largest']:>5.1f} → {100 * filled['largest']:<5.1f}%"
        print(f"{folder.name[:48]:48} {filled['holes']:>5} ({filled['cells']:>4} c) "
              f"{kept['targets']:>4} → {filled['targets']:<4} {kept['parts']:>2} → "
              f"{filled['parts']:<2} {largest} "
              f"{kept['frontiers']:>4} → {filled['frontiers']:<4}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
