"""Whole simulated sessions with the default strategy: seed 002's Dijkstra coverage with
the map and the localizer, through the firmware core, in virtual time."""

from __future__ import annotations

from pathlib import Path

from floorbot.robot_profile import RobotProfile
from floorbot.sim.run import SimRunConfig, build_report, simulate
from floorbot.sim.world.model import World

PROFILE = RobotProfile.from_file(Path(__file__).resolve().parents[3] / "calibration" / "robot.yaml")


def test_the_planner_and_follower_clean_a_room_without_touching_anything() -> None:
    # ground-truth ranges and pose: the planning and the driving alone
    config = SimRunConfig(World.named("empty_room"), profile=PROFILE, seed=1, duration_s=150.0,
                          perception="oracle", localization="oracle")  # fmt: skip
    run = simulate(config)
    assert run.outcome.completed
    # 27.7 % measured: lanes overlap by 1 cm (31.0 % edge to edge, which a robot that
    # wobbles does not keep: in the apartment 37 % against 44 % at 900 s)
    assert run.sim.coverage.report().fraction > 0.25
    assert run.sim.collisions == 0
    assert not any(run.sim.collision.collides(s.pose) for s in run.sim.trajectory)
    report = build_report(run)
    assert report["strategy"] == "dijkstra"
    planning = report["planning"]
    assert isinstance(planning, dict) and planning["plans"] >= 2


def test_with_the_camera_the_localizer_knows_where_it_is() -> None:
    config = SimRunConfig(World.named("empty_room"), profile=PROFILE, seed=2, duration_s=60.0)
    run = simulate(config)
    assert run.outcome.completed
    loc = build_report(run)["localization"]
    assert isinstance(loc, dict)
    assert loc["method"] == "localizer"
    assert loc["localized_fraction"] > 0.95
    assert loc["confident_wrong"] == 0
    # exploring, the scans are placed by dead reckoning and the walls' axis (not matched
    # against the map they draw): seeds 1-3 give 1.3 / 10.4 / 6.3 cm RMS here (dead
    # reckoning alone 83 / 8.7 / 65 cm)
    assert loc["rms_position_m"] < 0.15
    assert loc["rms_heading_deg"] < 6.0
    assert run.sim.coverage.report().fraction > 0.02
