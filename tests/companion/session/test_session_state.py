"""The saved state of a session: each part's typed state goes to disk and comes back the
same, and a belief restored from it goes on exactly as the original would have."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
import pytest
from numpy.typing import NDArray
from synthetic_scans import polygon_room, scan_from

from floorbot.control.coverage import CoverageState, CoverageStrategy, PlanningStats
from floorbot.control.navigation import RESUME_FLOOR_M, Navigation, NavigationState
from floorbot.errors import FileFormatError
from floorbot.geometry import Pose2D
from floorbot.link.status import Status, TelemetrySample
from floorbot.localization.filter import PoseFilter
from floorbot.mapping.grid import GridState, OccupancyGrid
from floorbot.robot_profile import MotionConstants, RobotProfile
from floorbot.session.state import decode, encode, encode_maps, read_state, write_state

PROFILE = RobotProfile(measured_motion=MotionConstants(0.3, 0.3, 3.0, 3.0))
ROOM = polygon_room([(0.3, 0.3), (4.3, 0.3), (4.3, 2.3), (0.3, 2.3)], (4.6, 2.6))
START = Pose2D(1.0, 1.3, 0.0)


@dataclass(frozen=True)
class Inner:
    pose: Pose2D | None
    mode: Literal["explore", "clean"]
    mask: NDArray[np.bool_]


@dataclass(frozen=True)
class Outer:
    when_s: float
    count: int
    never_s: float
    points: list[tuple[float, float]]
    layers: dict[str, NDArray[np.float32]]
    inner: Inner


def _outer() -> Outer:
    mask = np.array([[True, False], [False, True]])
    layers = {"swept": np.arange(6, dtype=np.float32).reshape(2, 3)}
    return Outer(1.5, 3, -math.inf, [(0.1, 0.2)], layers, Inner(Pose2D(1, 2, 3), "clean", mask))


@pytest.mark.parametrize("inline", [True, False], ids=["inline", "npz"])
def test_a_nested_state_comes_back_equal(inline: bool) -> None:
    arrays: dict[str, np.ndarray] | None = None if inline else {}
    data = encode(_outer(), arrays)
    back = decode(Outer, data, arrays or {}, "state.json")
    original = _outer()
    assert (back.when_s, back.count, back.never_s, back.points) == (1.5, 3, -math.inf, [(0.1, 0.2)])
    assert back.inner.pose == Pose2D(1, 2, 3) and back.inner.mode == "clean"
    assert np.array_equal(back.inner.mask, original.inner.mask)
    assert back.inner.mask.dtype == np.bool_
    assert np.array_equal(back.layers["swept"], original.layers["swept"])
    assert back.layers["swept"].dtype == np.float32


def test_a_state_that_does_not_fit_names_the_key() -> None:
    data = encode(_outer(), None)
    assert isinstance(data, dict)
    data["inner"]["mode"] = "dance"
    with pytest.raises(FileFormatError, match=r"state\.json: inner\.mode: expected one of"):
        decode(Outer, data, {}, "state.json")
    del data["count"]
    with pytest.raises(FileFormatError, match="count"):
        decode(Outer, data, {}, "state.json")


def test_the_state_files_are_read_back(tmp_path: Path) -> None:
    grid = OccupancyGrid()
    grid.update(scan_from(ROOM, START), START)
    write_state(tmp_path, 12.5, {"outer": _outer()})
    (tmp_path / "maps.npz").write_bytes(encode_maps(11.0, {"grid": grid.to_state()}))
    saved = read_state(tmp_path)
    assert (saved.elapsed_s, saved.maps_elapsed_s) == (12.5, 11.0)
    assert saved.part("outer", Outer).inner.pose == Pose2D(1, 2, 3)
    back = saved.map_part("grid", GridState)
    assert np.array_equal(back.log_odds, grid.log_odds)
    with pytest.raises(FileFormatError, match=r"parts\.missing"):
        saved.part("missing", Outer)
    (tmp_path / "maps.npz").write_bytes(b"not an archive")
    with pytest.raises(FileFormatError, match=r"maps\.npz"):
        read_state(tmp_path)


def test_a_grid_restored_holds_its_evidence_layers_and_origin() -> None:
    grid = OccupancyGrid()
    grid.update(scan_from(ROOM, START), START)
    grid.layer("swept")[5, 5] = True
    grid.ensure_contains(-6.0, 1.0, -1.0, 1.0)  # grown: another origin and shape
    copy = OccupancyGrid()
    copy.restore(grid.to_state())
    assert copy.shape == grid.shape
    assert (copy.origin_x_m, copy.origin_y_m) == (grid.origin_x_m, grid.origin_y_m)
    assert np.array_equal(copy.log_odds, grid.log_odds)
    assert np.array_equal(copy.layer("swept"), grid.layer("swept"))
    coarse = OccupancyGrid(dataclasses.replace(grid.params, resolution_m=0.05))
    with pytest.raises(ValueError, match=r"0\.03 m cells"):
        coarse.restore(grid.to_state())


def test_a_filter_restored_predicts_as_the_original() -> None:
    original = PoseFilter(Pose2D(1, 2, 0.3), np.diag([0.01, 0.02, 0.003]))
    original.predict(Pose2D(0.2, 0.01, 0.1))
    original.update(Pose2D(1.2, 2.05, 0.42), np.diag([0.001, 0.001, 0.001]))
    copy = PoseFilter(Pose2D(0, 0, 0), np.eye(3))
    copy.restore(original.to_state())
    for f in (original, copy):
        f.predict(Pose2D(0.3, 0.0, -0.2))
    assert np.allclose(copy.state, original.state) and np.allclose(
        copy.full_covariance, original.full_covariance
    )
    with pytest.raises(ValueError, match=r"\(6,\) mean"):
        copy.restore(dataclasses.replace(original.to_state(), mean=np.zeros(3)))


def telemetry(t_s: float, duty: float, uptime_s: float) -> TelemetrySample:
    """A sample received at session time ``t_s`` [s], sent at firmware ``uptime_s`` [s]."""
    status = Status(
        uptime_s=uptime_s, target_left_duty=duty, target_right_duty=duty,
        port_duty=(duty, duty, duty, duty), servo_deg=115, pan_rad=0.0, pan_settled=True,
        estop_latched=False, link_ok=True, watchdog_stopped=False, motor_test_active=False,
        telemetry_on=True, link_age_s=0.0, frames_ok=0, crc_errors=0, framing_errors=0,
        command_errors=0, watchdog_trips=0, rx_bytes=0, ticks_left=None, ticks_right=None,
    )  # fmt: skip
    return TelemetrySample(t_s, 0, status)


def _drive(nav: Navigation, steps: range, uptime_offset_s: float = 0.0) -> None:
    """Half duty straight ahead down the room, a scan every 4 telemetry samples."""
    for k in steps:
        t = 0.02 * k
        nav.on_telemetry(telemetry(t, 0.5, t + uptime_offset_s))
        if k % 4 == 0:
            nav.on_scan(scan_from(ROOM, Pose2D(START.x_m + 0.15 * t, START.y_m, 0.0)), t)


def test_a_belief_restored_from_disk_goes_on_where_it_was(tmp_path: Path) -> None:
    nav = Navigation(PROFILE, start=START)
    _drive(nav, range(40))
    write_state(tmp_path, 0.78, {"navigation": nav.to_state()})
    (tmp_path / "maps.npz").write_bytes(encode_maps(0.78, {"grid": nav.map_state()}))
    saved = read_state(tmp_path)
    resumed = Navigation(PROFILE, start=START)
    resumed.restore(saved.part("navigation", NavigationState),
                    saved.map_part("grid", GridState), list(nav.trajectory))  # fmt: skip
    assert resumed.dead_reckoning.pose == nav.dead_reckoning.pose
    assert np.array_equal(resumed.map.log_odds, nav.map.log_odds)
    assert np.array_equal(resumed.swept, nav.swept)
    restored, kept = resumed.localizer, nav.localizer
    assert restored.tracker.filter.pose == kept.tracker.filter.pose  # type: ignore[attr-defined]
    # the pose's uncertainty grew by the resume floor (the robot stood: unseen motion 0)
    grown = restored.tracker.filter.covariance - kept.tracker.filter.covariance  # type: ignore[attr-defined]
    assert grown[0, 0] == pytest.approx(RESUME_FLOOR_M**2)
    # the new firmware session's uptime starts afresh (the session clock goes on): the
    # belief drives on from there, its samples placed on the session clock again
    _drive(resumed, range(40, 80), uptime_offset_s=-0.8)
    truth_x = START.x_m + 0.15 * 0.02 * 76
    assert resumed.localized
    assert abs(resumed.trajectory[-1].pose.x_m - truth_x) < 0.05


def test_the_coverage_strategy_state_comes_back() -> None:
    nav = Navigation(PROFILE, start=START)
    strategy = CoverageStrategy(nav, PROFILE)
    state = CoverageState(
        "clean", True, [(1.0, 1.5)], [(2.0, 1.0, 0.5)], [(3.0, 1.0, -0.5)],
        PlanningStats(plans=4, plan_ms=[1.5, 2.5], edge_plans=1),
    )  # fmt: skip
    strategy.restore(decode(CoverageState, encode(state, None), {}, "state.json"))
    assert strategy.to_state() == state
