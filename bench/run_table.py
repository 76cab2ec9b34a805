#!/usr/bin/env python3
"""Simulated cleans side by side, from their run folders: one row per folder and the mean.

Per run folder (what ``floorbot clean --sim --out DIR`` writes; DIR itself is taken when it
holds one such folder): the seed, the floor cleaned (``report.json``'s
``coverage_percent``), collisions, the path driven, the turning in place (from
``true_trajectory.csv``), and the localization's position and heading RMS in the world
frame and aligned (the map's own frame, :mod:`floorbot.sim.eval.localization`; worked out
from the two trajectories when the report predates the aligned figures). The last row is
the mean of each column. ``--at S`` (repeatable) adds the floor cleaned by session time S
[s], worked out again from ``true_trajectory.csv`` with the simulator's coverage tracker
(the world and robot profile the session recorded in ``session.json``). Give the folders of
one variant per call, or label them:

    .venv/bin/python bench/run_table.py [--at 600] RUNDIR [RUNDIR ...]
    .venv/bin/python bench/run_table.py --label base DIR0 DIR1 --label "turn 0.8" DIR2 DIR3
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import sys
from pathlib import Path

import numpy as np

import run_folders
from floorbot.cli.clean import load_profile, load_world
from floorbot.geometry import Pose2D
from floorbot.sim.eval.coverage import CoverageTracker, cleanable_area
from floorbot.sim.world.raster import rasterize_world
from heading_events import Run, moved_m

COLUMNS = ("run", "seed", "cleaned %", "collisions", "path m", "turning s", "RMS world",
           "RMS aligned")  # fmt: skip


def groups(argv: list[str]) -> tuple[list[float], list[tuple[str, list[Path]]]]:
    """The ``--at`` times [s], and (label, folders) in the order given; folders before any
    ``--label`` are unlabelled."""
    out: list[tuple[str, list[Path]]] = [("", [])]
    at: list[float] = []
    it = iter(argv)
    for arg in it:
        if arg in ("--label", "--at"):
            value = next(it, None)
            if value is None:
                sys.exit(f"run_table.py: {arg} needs a value")
            if arg == "--label":
                out.append((value, []))
                continue
            try:
                at.append(float(value))
            except ValueError:
                sys.exit(f"run_table.py: --at {value}: expected a time in seconds")
            if not at[-1] > 0:
                sys.exit(f"run_table.py: --at {value}: expected a time > 0")
        else:
            out[-1][1].append(Path(arg))
    return at, [(label, folders) for label, folders in out if folders]


def cleaned_by(folder: Path, times: list[float]) -> list[float]:
    """[%] the floor cleaned by each of ``times`` [s] (session time), from the true path."""
    if not times:
        return []
    arguments = json.loads((folder / "session.json").read_text(encoding="utf-8"))["arguments"]
    profile_path = arguments.get("profile")
    profile = load_profile(Path(profile_path) if profile_path else None)
    world = load_world(str(arguments.get("world") or "apartment"))
    area = cleanable_area(rasterize_world(world, 0.01), profile, world.start)
    tracker = CoverageTracker(area, profile.cleaning_width_m)
    total = float(area.cleanable.sum())
    out: list[float] = []
    pending = sorted(times)
    for r in Run(folder).truth:
        while pending and float(r["t_s"]) >= pending[0]:
            out.append(100.0 * float((tracker.covered & area.cleanable).sum()) / total)
            pending.pop(0)
        tracker.update(Pose2D(float(r["x_m"]), float(r["y_m"]), float(r["theta_rad"])))
    final = 100.0 * float((tracker.covered & area.cleanable).sum()) / total
    out.extend(final for _ in pending)  # (a session that ended before)
    order = sorted(range(len(times)), key=lambda i: times[i])
    by_time = dict(zip(order, out, strict=True))
    return [by_time[i] for i in range(len(times))]


def row(folder: Path, at: list[float]) -> tuple[list[str], list[float]]:
    """The printed cells and the numbers for the mean of one run folder."""
    if not (folder / "true_trajectory.csv").is_file():
        sys.exit(f"run_table.py: {folder}: not a simulated run (no true_trajectory.csv)")
    report = json.loads((folder / "report.json").read_text(encoding="utf-8"))
    run = Run(folder)
    turning = 0.0
    for a, b in itertools.pairwise(run.truth):
        dt = float(b["t_s"]) - float(a["t_s"])
        spin = abs(math.remainder(float(b["theta_rad"]) - float(a["theta_rad"]), math.tau))
        if dt > 0 and moved_m(a, b) / dt < 0.05 and math.degrees(spin) / dt > 5.0:
            turning += dt
    e = run.errors(math.inf)
    numbers = [float(report["coverage_percent"]), float(report["collisions"]),
               float(report["path_length_m"]), turning, 100 * e.rms_position_m,
               e.rms_heading_deg, 100 * e.aligned_rms_position_m,
               e.aligned_rms_heading_deg, *cleaned_by(folder, at)]  # fmt: skip
    return [folder.name, str(report.get("seed", "?")), *cells(numbers)], numbers


WIDTHS = (34, 4, 9, 10, 7, 9, 18, 18)


def line(texts: list[str]) -> str:
    """One row, the first cell left-aligned and the rest right-aligned (the ``--at``
    columns 10 wide)."""
    widths = WIDTHS + (10,) * (len(texts) - len(WIDTHS))
    pairs = enumerate(zip(texts, widths, strict=True))
    return "  ".join(f"{c:>{w}}" if i else f"{c:<{w}}" for i, (c, w) in pairs)


def cells(n: list[float]) -> list[str]:
    return [f"{n[0]:.2f}", f"{n[1]:.0f}", f"{n[2]:.1f}", f"{n[3]:.0f}",
            f"{n[4]:.0f} cm / {n[5]:.1f}°", f"{n[6]:.0f} cm / {n[7]:.1f}°",
            *(f"{v:.2f}" for v in n[8:])]  # fmt: skip


def main() -> None:
    argv = sys.argv[1:]
    if not argv or argv[0] in ("-h", "--help"):
        argparse.ArgumentParser(
            description=__doc__.split("\n\n")[0],
            usage="run_table.py [--at S] [--label NAME] RUNDIR ...",
        ).print_help()
        sys.exit(0 if argv else 2)
    at, given = groups(argv)
    found = [
        (label, [run_folders.run_folder(f, "report.json", "run_table.py", "a run folder (with "
                                        "report.json)") for f in folders])
        for label, folders in given
    ]  # fmt: skip
    if not found:
        sys.exit("run_table.py: expected at least one run folder")
    print(line([*COLUMNS, *(f"by {t:.0f} s" for t in at)]))
    for label, folders in found:
        if label:
            print(f"{label}:")
        rows = [row(f, at) for f in folders]
        for text, _ in rows:
            print(line(text))
        mean = np.mean(np.array([n for _, n in rows]), axis=0).tolist()
        print(line([f"mean of {len(rows)}", "", *cells(mean)]))


if __name__ == "__main__":
    main()
