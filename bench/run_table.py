#!/usr/bin/env python3
"""Simulated cleans side by side, from their run folders: one row per folder and the mean.

Per run folder (what ``floorbot clean --sim --out DIR`` writes; DIR itself is taken when it
holds one such folder): the seed, the floor cleaned (``report.json``'s
``coverage_percent``), collisions, the path driven, the turning in place (from
``true_trajectory.csv``), and the localization's position and heading RMS in the world
frame and aligned (the map's own frame, :mod:`floorbot.sim.eval.localization`; worked out
from ``trajectory.csv`` and ``true_trajectory.csv``, so runs from before the report gave
the aligned figures compare too). The last row is the mean of each column. ``--at S``
(repeatable) adds the floor cleaned by session time S [s]: the simulator's own coverage
series, which the run's saved state (``state/``) holds every 5 s (the last sample at or
before S; a session that ended earlier gives its last). Give the folders of one variant per
call, or label them:

    .venv/bin/python bench/run_table.py [--at 600] RUNDIR [RUNDIR ...]
    .venv/bin/python bench/run_table.py --label base DIR0 DIR1 --label "turn 0.8" DIR2 DIR3
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

import run_folders
from coverage_sessions import fraction_at
from floorbot.errors import FloorbotError
from floorbot.session.state import read_state
from floorbot.sim.run import SimTruthSmall
from heading_events import Run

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
    """[%] the floor cleaned by each of ``times`` [s] (session time): the simulator's own
    coverage series in the run's saved state."""
    if not times:
        return []
    try:
        truth = read_state(folder / "state").part("truth", SimTruthSmall)
    except FloorbotError as exc:
        sys.exit(f"run_table.py: {exc}")
    start = truth.session_start_sim_s
    series = [(t - start, fraction) for t, fraction in truth.coverage_series]
    return [100.0 * fraction_at(series, t) for t in times]


def row(folder: Path, at: list[float]) -> tuple[list[str], list[float]]:
    """The printed cells and the numbers for the mean of one run folder."""
    if not (folder / "true_trajectory.csv").is_file():
        sys.exit(f"run_table.py: {folder}: not a simulated run (no true_trajectory.csv)")
    report = json.loads((folder / "report.json").read_text(encoding="utf-8"))
    run = Run(folder)
    turning, _ = run.turning_s()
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

    def read(folder: Path) -> tuple[list[str], list[float]]:
        marker, expected = "report.json", "a run folder (with report.json)"
        return row(run_folders.run_folder(folder, marker, "run_table.py", expected), at)

    # every folder is read before anything is printed
    found = [(label, [read(f) for f in folders]) for label, folders in given]
    if not found:
        sys.exit("run_table.py: expected at least one run folder")
    print(line([*COLUMNS, *(f"by {t:.0f} s" for t in at)]))
    for label, rows in found:
        if label:
            print(f"{label}:")
        for text, _ in rows:
            print(line(text))
        mean = np.mean(np.array([n for _, n in rows]), axis=0).tolist()
        print(line([f"mean of {len(rows)}", "", *cells(mean)]))


if __name__ == "__main__":
    main()
