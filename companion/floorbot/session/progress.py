"""What a person watching a session in the terminal sees: a live line while it runs
(session time, what the robot is doing, the link's health, the floor it believes it
cleaned; in simulation also the true coverage and the speed-up) and a summary table at
the end, the same on the robot and in simulation.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from floorbot.session.wiring import SessionResult, SessionView

UPDATE_PERIOD_S = 0.25  # [s] of wall time between updates of the line


class ProgressLine:
    """The live line (a :class:`~floorbot.session.wiring.SessionMonitor`).

    Args:
        duration_s: [s] the session's longest time (the bar's end).
        console: where it goes (the terminal).
        wall: the wall clock [s].

    A session with a ground truth (the simulator) adds its words (true coverage, speed-up).
    """

    def __init__(
        self,
        duration_s: float,
        console: Console | None = None,
        wall: Callable[[], float] = time.monotonic,
    ) -> None:
        self.duration_s = duration_s
        self._wall = wall
        self._next_s = -float("inf")
        self.progress = Progress(
            BarColumn(bar_width=16),
            TextColumn("{task.description}"),
            TimeElapsedColumn(),
            console=console,
            transient=False,
        )
        self._task = self.progress.add_task("connecting", total=duration_s)

    def start(self, view: SessionView) -> None:
        """The session is connected: the line appears."""
        self.progress.start()
        self._update(view)

    def tick(self, view: SessionView) -> None:
        """Update the line, at most every UPDATE_PERIOD_S of wall time."""
        now = self._wall()
        if now >= self._next_s:
            self._next_s = now + UPDATE_PERIOD_S
            self._update(view)

    def close(self, view: SessionView, result: SessionResult | None) -> None:
        """The last update (saying how it ended); the line stays on screen."""
        if result is not None:
            self._update(view, ended=result.outcome.end)
        self.progress.stop()

    def _update(self, view: SessionView, ended: str | None = None) -> None:
        elapsed = min(max(view.elapsed_s(), 0.0), self.duration_s)
        self.progress.update(self._task, completed=elapsed, description=line_text(view, ended))


def line_text(view: SessionView, ended: str | None = None) -> str:
    """The live line's words: what the robot does, session time, link, believed coverage
    (and the ground truth's words, in simulation)."""
    state = f"ended ({ended})" if ended is not None else view.state_text()
    parts = [f"{state} {view.elapsed_s():4.0f}/{view.config.duration_s:.0f} s"]
    if ended is None:
        parts.append(f"link {view.link_text()}")
    believed = view.believed_coverage_percent()
    if believed is not None:
        parts.append(f"{believed:.0f} % believed clean")
    if view.truth is not None:
        parts.append(view.truth.progress_text())
    return " · ".join(parts)


def print_summary(report: Mapping[str, object], folder: Path | None, console: Console) -> None:
    """The summary table of a finished session, from its report, and where its files are
    (on lines of their own, never cut short, so they can be copied)."""
    title = "cleaning session"
    if "world" in report:
        title += f": simulated {report['world']}, seed {report['seed']}"
    else:
        robot = report.get("robot")
        if isinstance(robot, Mapping):
            title += f": robot on {robot.get('port')}"
    table = Table(title=title, show_header=False)
    table.add_row("ended", str(report.get("end_reason")))
    table.add_row("strategy, perception", f"{report.get('strategy')}, {report.get('perception')}")
    duration = report.get("duration_s")
    wall = report.get("wall_time_s")
    if isinstance(duration, int | float) and isinstance(wall, int | float):
        table.add_row("session time, wall time", f"{duration:.0f} s, {wall:.1f} s")
    resumed = report.get("resumed")
    if isinstance(resumed, Mapping):
        at = ", ".join(f"{t:.0f} s" for t in resumed.get("resumed_at_s", []))
        table.add_row("resumed", f"at {at}")
    map_ = report.get("map")
    if isinstance(map_, Mapping):
        table.add_row(
            "believed cleaned",
            f"{map_.get('believed_coverage_percent')} % of the floor it knows "
            f"({map_.get('believed_cleaned_m2')} m²; {map_.get('known_area_m2')} m² mapped)",
        )
    if "coverage_percent" in report:
        table.add_row(
            "truly covered",
            f"{report['coverage_percent']} % of {report.get('cleanable_area_m2')} m² cleanable",
        )
        table.add_row(
            "path, turns ≥ 45°", f"{report.get('path_length_m')} m, {report.get('turns')}"
        )
        table.add_row("collisions", str(report.get("collisions")))
    elif "odometry_distance_m" in report:
        table.add_row("driven (dead reckoning)", f"{report['odometry_distance_m']} m")
    links = report.get("link_errors")
    if isinstance(links, Mapping) and isinstance(links.get("companion"), Mapping):
        c = links["companion"]
        table.add_row(
            "link",
            f"{c.get('retries', 0)} retries, {c.get('timeouts', 0)} timeouts, "
            f"{c.get('disconnects', 0)} disconnects, {c.get('reconnects', 0)} reconnects",
        )
    console.print(table)
    if folder is not None:
        for name, label in (("report.json", "report:"), ("map.png", "map:   "),
                            ("coverage.png", "plot:  ")):  # fmt: skip
            path = folder.resolve() / name
            if path.is_file():
                console.print(f"{label} {path}", soft_wrap=True, highlight=False, markup=False)
