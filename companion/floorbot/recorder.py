"""The run folder of a session: ``report.json``, ``coverage.png``, ``trajectory.csv``,
``events.csv``, and for a session that maps, ``map.yaml`` + ``map.pgm`` + ``map.png``.

Every file is written atomically (temporary file + rename), and ``report.json`` last, so
a folder with a report is complete; a session that failed still gets its report, with
``completed: false`` and the reason.
"""

from __future__ import annotations

import csv
import io
import json
import os
import re
import tempfile
from datetime import datetime, timezone
from pathlib import Path

from floorbot.control.navigation import Navigation
from floorbot.fileformat import write_text_atomic
from floorbot.mapping.map_file import write_ros_map
from floorbot.planning.zones import ZoneSet
from floorbot.session import EventLog
from floorbot.sim.eval.plot import plot_coverage, plot_robot_map
from floorbot.sim.simulator import Simulator

REPORT_FORMAT = "floorbot-report/1"


def new_run_folder(base: Path, label: str, now: datetime | None = None) -> Path:
    """Create ``base/<UTC timestamp>-<label>`` (with a counter if it exists); returns it."""
    stamp = (now or datetime.now(timezone.utc)).strftime("%Y%m%dT%H%M%SZ")
    safe = re.sub(r"[^A-Za-z0-9_.-]+", "-", label).strip("-") or "run"
    base.mkdir(parents=True, exist_ok=True)
    for n in range(1000):
        folder = base / (f"{stamp}-{safe}" if n == 0 else f"{stamp}-{safe}-{n}")
        try:
            folder.mkdir()
        except FileExistsError:
            continue
        return folder
    raise FileExistsError(f"{base}: no free run folder name for {stamp}-{safe}")


def write_events(path: Path, log: EventLog) -> None:
    """events.csv: t_s, kind, detail."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["t_s", "kind", "detail"])
    for event in log.events:
        writer.writerow([f"{event.t_s:.3f}", event.kind, event.detail])
    write_text_atomic(path, out.getvalue())


def write_trajectory(path: Path, sim: Simulator) -> None:
    """trajectory.csv: the true pose every ``trajectory_period_s`` (t_s, x_m, y_m, theta_rad)."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["t_s", "x_m", "y_m", "theta_rad"])
    for sample in sim.trajectory:
        p = sample.pose
        writer.writerow([f"{sample.t_s:.3f}", f"{p.x_m:.4f}", f"{p.y_m:.4f}", f"{p.theta_rad:.4f}"])
    write_text_atomic(path, out.getvalue())


def write_coverage_plot(
    path: Path,
    sim: Simulator,
    title: str,
    believed_xy: list[tuple[float, float]] | None = None,
    zones: ZoneSet | None = None,
) -> None:
    """coverage.png: the map, covered and missed area, the true path (and the believed
    one), collisions, zones."""
    fd, temp = tempfile.mkstemp(prefix=".coverage.", suffix=".png", dir=path.parent)
    os.close(fd)
    try:
        plot_coverage(
            sim.raster,
            sim.area,
            sim.coverage.covered,
            [(s.pose.x_m, s.pose.y_m) for s in sim.trajectory],
            sim.collision_points,
            temp,
            robot_height_m=sim.profile.height_m,
            title=title,
            believed_xy=believed_xy,
            zones=zones,
        )
        os.replace(temp, path)
    except BaseException:
        Path(temp).unlink(missing_ok=True)
        raise


def write_robot_map(folder: Path, navigation: Navigation) -> None:
    """map.yaml + map.pgm (ROS map_server: the map the robot built, in its map frame) and
    map.png (the same, with the floor it believes it cleaned and its believed path)."""
    plan = navigation.map.to_plan()
    write_ros_map(plan.occupancy, plan.resolution_m, (plan.origin_x_m, plan.origin_y_m),
                  folder / "map.yaml")  # fmt: skip
    fd, temp = tempfile.mkstemp(prefix=".map.", suffix=".png", dir=folder)
    os.close(fd)
    try:
        plot_robot_map(
            plan,
            navigation.swept,
            [(b.pose.x_m, b.pose.y_m) for b in navigation.trajectory],
            temp,
        )
        os.replace(temp, folder / "map.png")
    except BaseException:
        Path(temp).unlink(missing_ok=True)
        raise


def write_report(path: Path, report: dict[str, object]) -> None:
    """report.json, written last."""
    write_text_atomic(path, json.dumps({"format": REPORT_FORMAT, **report}, indent=2) + "\n")
