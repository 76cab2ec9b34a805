"""The run report (``report.json``, format ``floorbot-report/1``), the same on hardware
and in simulation.

:class:`RunReport` holds what the companion itself knows of a session: how it ended, what
the robot believes it cleaned and mapped, how it localized and planned, the link's and
the firmware's counters, the camera. Whoever watched the session from outside adds a
section through :class:`ReportSection` (the simulator adds its ground truth: true
coverage, path length, collisions, localization errors against the true pose); its fields
are merged into the report's (a section's ``localization`` entries join the report's
``localization`` object), and a field both define is an error.

The keys are the report's interface (tests and benchmarks read them); new ones may be
added, existing ones keep their meaning.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from floorbot.control.coverage import PlanningStats
from floorbot.control.navigation import Navigation
from floorbot.link.channel import LinkCounters
from floorbot.link.status import Status

REPORT_FORMAT = "floorbot-report/1"


class ReportSection(Protocol):
    """A part of the report made outside the session (the simulator's ground truth)."""

    def report_fields(self) -> Mapping[str, object]:
        """The fields to merge into the report (nested objects merge too)."""
        ...


@dataclass(frozen=True)
class FirmwareCounters:
    """The firmware's own error counters, from its last status block."""

    crc_errors: int
    framing_errors: int
    command_errors: int
    watchdog_trips: int
    frames_ok: int

    @classmethod
    def of(cls, status: Status) -> FirmwareCounters:
        """The counters of a status block."""
        return cls(status.crc_errors, status.framing_errors, status.command_errors,
                   status.watchdog_trips, status.frames_ok)  # fmt: skip


@dataclass(frozen=True)
class LocalizationSummary:
    """How the robot knew where it was.

    Attributes:
        method: "localizer" or a test double's name ("oracle").
        start: "known" or "unknown".
        global_map: the map file matched against, or "built while cleaning".
        relocalizations, losses: counts.
        lost_time_s: [s] spent not localized.
        reanchors: times a robot building its own map went on from dead reckoning after
            failing to relocalize (``LocalizerParams.reanchor_after_s``).
    """

    method: str
    start: str
    global_map: str
    relocalizations: int
    losses: int
    lost_time_s: float
    reanchors: int = 0


@dataclass(frozen=True)
class MapSummary:
    """The robot's map at the end.

    Attributes:
        resolution_m: [m] cell size.
        known_area_m2: [m²] cells seen free or occupied.
        believed_cleaned_m2: [m²] floor the robot believes it swept.
        believed_coverage_percent: believed swept share of the floor it knows free.
    """

    resolution_m: float
    known_area_m2: float
    believed_cleaned_m2: float
    believed_coverage_percent: float


@dataclass(frozen=True)
class CameraSummary:
    """The camera: where its frames came from, how the floor was found, frame size and
    calibration."""

    source: str
    segmenter: str
    size_px: tuple[int, int]
    calibration: str


@dataclass(frozen=True)
class RobotSummary:
    """The robot's side of the link: its port and the firmware's HELLO (None before
    any handshake)."""

    port: str
    firmware_version: str | None
    protocol_version: int | None
    simulated_board: bool | None


@dataclass(frozen=True)
class ResumeSummary:
    """A session continued after its process ended: the session times [s] each
    continuation began at and the time of the state it started from (up to 2 s earlier:
    what was lost)."""

    resumed_at_s: tuple[float, ...]
    state_from_s: tuple[float, ...]


@dataclass(frozen=True)
class RunReport:
    """Everything report.json says that the companion knows (module docstring).

    Attributes:
        completed, end_reason, end: how the session ended (:class:`SessionOutcome`).
        strategy, perception: their names.
        duration_s: [s] session time, all continuations told.
        wall_time_s: [s] the last process's wall time.
        robot: the link's other end.
        link_companion: the companion's link counters (the last process's).
        link_firmware: the firmware's counters at the end (None if unreadable).
        events: events by kind.
        odometry_distance_m, odometry_rotation_deg: [m], [deg] dead reckoning's path.
        localization, map, planning, camera: None where the session had none.
        resumed: None unless continued with ``--resume``.
        sections: added from outside (the simulator's truth).
    """

    completed: bool
    end_reason: str
    end: str
    strategy: str
    perception: str
    duration_s: float
    wall_time_s: float
    robot: RobotSummary
    link_companion: LinkCounters
    link_firmware: FirmwareCounters | None
    events: dict[str, int]
    odometry_distance_m: float | None = None
    odometry_rotation_deg: float | None = None
    localization: LocalizationSummary | None = None
    map: MapSummary | None = None
    planning: PlanningStats | None = None
    camera: CameraSummary | None = None
    resumed: ResumeSummary | None = None
    sections: tuple[ReportSection, ...] = field(default=())

    def believed_coverage_percent(self) -> float | None:
        """The believed swept share of the known floor [%], None without a map."""
        return None if self.map is None else self.map.believed_coverage_percent

    def to_dict(self) -> dict[str, object]:
        """report.json's content."""
        report: dict[str, object] = {
            "format": REPORT_FORMAT,
            "completed": self.completed,
            "end_reason": self.end_reason,
            "end": self.end,
            "strategy": self.strategy,
            "perception": self.perception,
            "duration_s": round(self.duration_s, 3),
            "wall_time_s": round(self.wall_time_s, 3),
            "believed_coverage_percent": self.believed_coverage_percent(),
            "robot": dataclasses.asdict(self.robot),
            "link_errors": {
                "companion": dataclasses.asdict(self.link_companion),
                "firmware": None
                if self.link_firmware is None
                else dataclasses.asdict(self.link_firmware),
            },
            "events": dict(self.events),
            "resumed": None if self.resumed is None else _lists(self.resumed),
        }
        if self.odometry_distance_m is not None:
            report["odometry_distance_m"] = round(self.odometry_distance_m, 3)
            report["odometry_rotation_deg"] = round(self.odometry_rotation_deg or 0.0, 1)
        if self.localization is not None:
            report["localization"] = dataclasses.asdict(self.localization)
        if self.map is not None:
            report["map"] = dataclasses.asdict(self.map)
        if self.planning is not None:
            report["planning"] = planning_summary(self.planning)
        if self.camera is not None:
            report["camera"] = _lists(self.camera)
        for section in self.sections:
            merge_fields(report, section.report_fields())
        return report


def _lists(value: object) -> dict[str, object]:
    """A dataclass as a dict with its tuples as lists (as JSON shows them)."""
    out = dataclasses.asdict(value)  # type: ignore[call-overload]
    return {k: list(v) if isinstance(v, tuple) else v for k, v in out.items()}


def merge_fields(into: dict[str, object], fields: Mapping[str, object], where: str = "") -> None:
    """Merge ``fields`` into ``into``: objects merge key by key, anything else is added.

    Raises:
        ValueError: a key both hold that is not an object on both sides.
    """
    for key, value in fields.items():
        name = f"{where}.{key}".lstrip(".")
        current = into.get(key)
        if key not in into or current is None:
            into[key] = value
        elif isinstance(current, dict) and isinstance(value, Mapping):
            merge_fields(current, value, name)
        else:
            raise ValueError(f"report field {name} is given twice")


def planning_summary(stats: PlanningStats) -> dict[str, object]:
    """The ``planning`` object of the report."""
    plan_ms = stats.plan_ms or [math.nan]
    return {
        "planner": "dijkstra",
        "plans": stats.plans,
        "plan_ms_median": _finite(round(float(np.median(plan_ms)), 2)),
        "plan_ms_max": _finite(round(float(np.max(plan_ms)), 2)),
        "replans_for_obstacles": stats.replans_blocked,
        "explore_plans": stats.explore_plans,
        "edge_plans": stats.edge_plans,
        "side_looks": stats.side_looks,
        "lost_turns": stats.lost_turns,
        "stalls": stats.stalls,
        "crossings": stats.crossings,
        "crossings_failed": stats.crossings_failed,
    }


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def map_summary(navigation: Navigation) -> MapSummary:
    """The robot's map as the report shows it."""
    grid = navigation.map
    cell_m2 = grid.resolution_m**2
    known = np.abs(grid.log_odds) >= -grid.params.free_log_odds
    swept = navigation.swept
    floor = (grid.free() | swept) & ~grid.occupied()
    share = float((swept & floor).sum()) / max(int(floor.sum()), 1)
    return MapSummary(
        resolution_m=grid.resolution_m,
        known_area_m2=round(float(known.sum()) * cell_m2, 2),
        believed_cleaned_m2=round(navigation.swept_area_m2(), 2),
        believed_coverage_percent=round(100.0 * share, 2),
    )
