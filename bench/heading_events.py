"""Where a simulated clean's heading went wrong, from its run folder: the believed path
(``trajectory.csv``) against the simulator's truth (``true_trajectory.csv``).

Printed per run folder:

* the heading breakdowns: every time the heading error grew by ``--jump`` degrees or more
  within 5 s (when, where, and whether the body stood still meanwhile: a pin);
* the walls' axis relocks (``TrackingParams.relock``: the "heading set back" events of
  ``events.csv``): the error before and 1.2 s after (the event is logged with the frame's
  time, the belief changes a few frames later), counted right (after within 15°, and
  smaller), wrong, or beyond 45° before (what the axes cannot tell);
* the share of the session the body spent turning in place (moving under 5 cm/s and
  turning over 5°/s);
* the localization's errors over the whole session and over its first ``--early``
  seconds, in the world frame and aligned (the map's own frame: :mod:`floorbot.sim.eval.
  localization`), with the turn of the map's frame the alignment found.

    .venv/bin/python bench/heading_events.py RUNDIR [RUNDIR ...] [--jump 30]

A run folder is what ``floorbot clean --sim --out DIR`` writes (``DIR/<stamp>-<world>-
seed<N>/``); DIR itself is taken when it holds one such folder.
"""

from __future__ import annotations

import argparse
import bisect
import csv
import math
import sys
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

import run_folders
from floorbot.control.navigation import BeliefSample
from floorbot.geometry import Pose2D, wrap_angles
from floorbot.sim.eval.localization import LocalizationErrors, localization_errors

RELOCK = "heading set back"
TURN_SPEED_M_S = 0.05  # [m/s] moving slower than this, and turning faster than
TURN_RATE_DEG_S = 5.0  # [deg/s] this, the body turns in place


def rows(path: Path) -> list[dict[str, str]]:
    with path.open(encoding="utf-8") as f:
        return list(csv.DictReader(f))


def run_folder(path: Path) -> Path:
    """``path`` itself, or the one simulated run folder inside it (``run_folders``)."""
    return run_folders.run_folder(path, "true_trajectory.csv", "heading_events.py",
                                  "a simulated run folder (with trajectory.csv and "
                                  "true_trajectory.csv)")  # fmt: skip


class Run:
    """One run folder's believed and true paths, looked up by session time."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.believed = rows(folder / "trajectory.csv")
        self.truth = rows(folder / "true_trajectory.csv")
        self.t_believed = [float(r["t_s"]) for r in self.believed]
        self.t_true = [float(r["t_s"]) for r in self.truth]

    def true_at(self, t: float) -> dict[str, str]:
        return self.truth[min(bisect.bisect_left(self.t_true, t), len(self.truth) - 1)]

    def error_deg(self, t: float) -> float:
        """[deg] believed minus true heading at session time ``t`` [s]."""
        i = min(bisect.bisect_left(self.t_believed, t), len(self.believed) - 1)
        b, q = self.believed[i], self.true_at(t)
        return math.degrees(math.remainder(float(b["theta_rad"]) - float(q["theta_rad"]), math.tau))

    def steps(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
        """Per step of the true path: its time [s] (0 where the log repeats a time), the
        distance moved [m], and whether the body turned in place (moving under
        ``TURN_SPEED_M_S``, turning over ``TURN_RATE_DEG_S``)."""
        t = np.array([float(r["t_s"]) for r in self.truth])
        xy = np.array([[float(r["x_m"]), float(r["y_m"])] for r in self.truth])
        theta = np.array([float(r["theta_rad"]) for r in self.truth])
        dt = np.maximum(np.diff(t), 0.0)
        step = np.hypot(*np.diff(xy, axis=0).T) if len(t) > 1 else np.zeros(0)
        turn = np.degrees(np.abs(wrap_angles(np.diff(theta))))
        ok = dt > 0
        safe = np.where(ok, dt, 1.0)
        turning = ok & (step / safe < TURN_SPEED_M_S) & (turn / safe > TURN_RATE_DEG_S)
        return dt, step, turning

    def turning_s(self) -> tuple[float, float]:
        """[s] the time the body turned in place (:meth:`steps`), and the time the true
        path covers."""
        dt, _, turning = self.steps()
        return float(dt[turning].sum()), float(dt.sum())

    def errors(self, until_s: float) -> LocalizationErrors:
        """The localization's errors up to session time ``until_s`` [s]."""
        beliefs = [
            BeliefSample(float(r["t_s"]), pose_of(r), r["localized"] == "1",
                         float(r["position_std_m"]))
            for r in self.believed
            if float(r["t_s"]) <= until_s
        ]  # fmt: skip
        return localization_errors(beliefs, self.t_true, [pose_of(r) for r in self.truth])

    def errors_text(self, until_s: float) -> str:
        """The localization's errors up to session time ``until_s`` [s], world frame and
        aligned."""
        e = self.errors(until_s)
        return (f"RMS {100 * e.rms_position_m:.0f} cm / {e.rms_heading_deg:.1f}° in the world "
                f"frame, {100 * e.aligned_rms_position_m:.0f} cm / "
                f"{e.aligned_rms_heading_deg:.1f}° aligned (the map's frame turned "
                f"{-e.frame_rotation_deg:+.1f}°)")  # fmt: skip


def pose_of(row: dict[str, str]) -> Pose2D:
    return Pose2D(float(row["x_m"]), float(row["y_m"]), float(row["theta_rad"]))


def moved_m(a: dict[str, str], b: dict[str, str]) -> float:
    return math.hypot(float(b["x_m"]) - float(a["x_m"]), float(b["y_m"]) - float(a["y_m"]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, metavar="RUNDIR")
    parser.add_argument("--jump", type=float, default=30.0, help="[deg] a breakdown's size")
    parser.add_argument("--early", type=float, default=600.0,
                        help="[s] the errors are also given up to this time")  # fmt: skip
    args = parser.parse_args()
    if not (args.jump > 0 and args.early > 0):
        sys.exit("heading_events.py: --jump and --early must be > 0")
    for given in args.runs:
        run = Run(run_folder(given))
        print(f"{run.folder.name}:")
        t, last_jump = 5.0, -math.inf
        while t <= run.t_believed[-1]:
            before, now = run.error_deg(t - 5.0), run.error_deg(t)
            grew = abs(math.degrees(math.remainder(math.radians(now - before), math.tau)))
            if grew >= args.jump and t - last_jump > 5.0:
                a, b = run.true_at(t - 5.0), run.true_at(t)
                print(f"  breakdown at {t - 5.0:.0f}-{t:.0f} s: {before:+.0f}° -> {now:+.0f}° "
                      f"at ({float(b['x_m']):.2f}, {float(b['y_m']):.2f}), body moved "
                      f"{100 * moved_m(a, b):.0f} cm")  # fmt: skip
                last_jump = t
            t += 0.5
        counts = {"right": 0, "wrong": 0, "beyond 45°": 0}
        for event in rows(run.folder / "events.csv"):
            if RELOCK not in event["detail"]:
                continue
            at = float(event["t_s"])
            before, after = run.error_deg(at - 0.3), run.error_deg(at + 1.2)
            kind = ("beyond 45°" if abs(before) > 45.0
                    else "right" if abs(after) <= 15.0 and abs(after) < abs(before)
                    else "wrong")  # fmt: skip
            counts[kind] += 1
            print(f"  relock at {at:.0f} s: {before:+.0f}° -> {after:+.0f}° ({kind})")
        print("  relocks: " + ", ".join(f"{n} {k}" for k, n in counts.items()))
        turning, total = run.turning_s()
        print(f"  turning in place: {turning:.0f} of {total:.0f} s ({100 * turning / total:.0f} %)")
        for label, until in (
            ("whole session", math.inf),
            (f"first {args.early:.0f} s", args.early),
        ):
            print(f"  localization, {label}: {run.errors_text(until)}")


if __name__ == "__main__":
    main()
