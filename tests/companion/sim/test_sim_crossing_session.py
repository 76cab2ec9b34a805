"""A floor marking the perception takes for an obstacle, in a whole simulated session: the
robot crosses it and cleans beyond; with crossings off, it never goes past it.

The marking is a test double of what the camera does at a change of floor material (the
tiles in the apartment's openings): ground-truth ranges, but a line across the room at
``LINE_X_M`` stops two rays in three frames (the frames the parallax check cannot clear),
while the third sees the floor beyond. The simulated body drives over it: it is flat.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import floorbot.control.coverage as coverage_module
import floorbot.sim.run as run_module
from floorbot.geometry import transform_points
from floorbot.perception import VirtualScan
from floorbot.robot_profile import RobotProfile
from floorbot.sim.oracle import OracleRangeSensor
from floorbot.sim.run import SimRunConfig, build_report, simulate
from floorbot.sim.world.model import World

PROFILE = RobotProfile.from_file(Path(__file__).resolve().parents[3] / "calibration" / "robot.yaml")
LINE_X_M = 3.0  # [m] the marking, across the empty room (4 m x 3 m, start at x = 2)


class MarkingSeenAsObstacle(OracleRangeSensor):
    """Ground-truth ranges, cut at the line x = LINE_X_M in two frames of three."""

    frames = 0  # this sensor's scans so far (set per instance on the first)

    def scan(self) -> VirtualScan:
        scan = super().scan()
        self.frames += 1
        if self.frames % 3 == 0:
            return scan
        pose = self._sim.pose
        origin = transform_points(pose, np.array([scan.origin_xy_m]))[0]
        angles = pose.theta_rad + scan.bearings_rad
        cos = np.cos(angles)
        with np.errstate(divide="ignore", invalid="ignore"):
            to_line = (LINE_X_M - origin[0]) / cos
        cut = (to_line > 0) & (to_line < scan.ranges_m)
        return dataclasses.replace(scan, ranges_m=np.where(cut, to_line, scan.ranges_m))


def run(monkeypatch: pytest.MonkeyPatch, crossing: bool) -> tuple[float, int]:
    monkeypatch.setattr(run_module, "OracleRangeSensor", MarkingSeenAsObstacle)
    if not crossing:
        params = dataclasses.replace(coverage_module.CoverageParams(), crossing=None)
        monkeypatch.setattr(coverage_module, "CoverageParams", lambda: params)
    config = SimRunConfig(World.named("empty_room"), profile=PROFILE, seed=1, duration_s=300.0,
                          perception="oracle", localization="oracle")  # fmt: skip
    result = simulate(config)
    assert result.outcome.completed
    farthest = max(s.pose.x_m for s in result.sim.trajectory)
    planning = build_report(result)["planning"]
    assert isinstance(planning, dict)
    crossings = planning["crossings"]
    assert isinstance(crossings, int)
    return farthest, crossings


def test_the_robot_crosses_a_marking_and_cleans_beyond(monkeypatch: pytest.MonkeyPatch) -> None:
    farthest, crossings = run(monkeypatch, crossing=True)
    assert crossings >= 1
    assert farthest > LINE_X_M + 0.4  # the body went well past the line


def test_without_crossings_the_marking_closes_the_room(monkeypatch: pytest.MonkeyPatch) -> None:
    farthest, crossings = run(monkeypatch, crossing=False)
    assert crossings == 0
    assert farthest < LINE_X_M
