"""A simulated clean killed with SIGKILL leaves a run folder that ``--resume`` continues,
losing at most 2 s of progress; Ctrl-C ends a clean with the record closed (exit 130)."""

from __future__ import annotations

import csv
import itertools
import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from floorbot.cli.main import main
from floorbot.session.state import MAPS_PERIOD_S, read_state

CLEAN = [sys.executable, "-m", "floorbot.cli.main", "clean", "--sim", "--world", "empty_room",
         "--perception", "oracle", "--no-progress"]  # fmt: skip


def _start(out: Path, duration_s: float) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        [*CLEAN, "--duration", str(duration_s), "--out", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )


def _wait_for_state(out: Path, at_least_s: float, process: subprocess.Popen[bytes]) -> Path:
    """The run folder, once its saved state is ``at_least_s`` of session time old."""
    deadline = time.monotonic() + 120.0
    while time.monotonic() < deadline:
        assert process.poll() is None, process.stderr.read() if process.stderr else ""
        for state in out.glob("*/state/state.json"):
            try:
                if json.loads(state.read_text())["elapsed_s"] >= at_least_s:
                    return state.parent.parent
            except (ValueError, KeyError):
                pass  # never half a file (atomic), but be patient with the first one
        time.sleep(0.05)
    raise AssertionError("the session never saved its state")


def _rows(path: Path) -> list[list[str]]:
    with path.open(newline="") as handle:
        return list(csv.reader(handle))[1:]


def test_a_clean_killed_with_sigkill_is_resumed_from_its_saved_state(tmp_path: Path) -> None:
    process = _start(tmp_path, 40.0)
    folder = _wait_for_state(tmp_path, 8.0, process)
    process.send_signal(signal.SIGKILL)
    process.wait(timeout=10)
    # what the killed process left: a report that says it never ended, and its state
    report = json.loads((folder / "report.json").read_text())
    assert report["completed"] is False and report["end"] == "running"
    saved = read_state(folder / "state")
    last_pose_s = float(_rows(folder / "trajectory.csv")[-1][0])
    # at most 2 s of progress lost: the maps are at most MAPS_PERIOD_S older than the
    # last pose written, the small state at most that too
    assert last_pose_s - saved.maps_elapsed_s <= MAPS_PERIOD_S + 0.1
    assert last_pose_s - saved.elapsed_s <= MAPS_PERIOD_S
    killed_at_s = saved.elapsed_s

    assert main(["clean", "--resume", str(folder), "--no-progress"]) == 0
    report = json.loads((folder / "report.json").read_text())
    assert report["completed"] is True and report["end"] == "duration"
    assert report["duration_s"] == pytest.approx(40.0, abs=0.5)
    [resumed_at] = report["resumed"]["resumed_at_s"]
    [state_from] = report["resumed"]["state_from_s"]
    assert state_from == pytest.approx(killed_at_s)
    assert 0.0 <= resumed_at - state_from < 2.0  # the handshake of the new process
    # the records go on without a gap or a repeat: times rise, and the true pose goes on
    # from where the saved truth had it (the simulator's truth, restored)
    for name in ("trajectory.csv", "true_trajectory.csv", "events.csv"):
        times = [float(row[0]) for row in _rows(folder / name)]
        assert times == sorted(times), name
    true_rows = _rows(folder / "true_trajectory.csv")
    steps = [math.dist((float(a[1]), float(a[2])), (float(b[1]), float(b[2])))
             for a, b in itertools.pairwise(true_rows)]  # fmt: skip
    assert max(steps) < 0.05  # 0.1 s apart: no jump where the session resumed
    events = [(row[1], row[2]) for row in _rows(folder / "events.csv")]
    assert any(kind == "session" and detail.startswith("resumed from") for kind, detail in events)
    assert report["events"]["session"] >= 3  # the first start's events are counted too
    assert report["coverage_percent"] > 0
    assert report["collisions"] == 0
    # a completed session is not resumed again
    assert main(["clean", "--resume", str(folder), "--no-progress"]) == 2


def test_ctrl_c_stops_the_clean_and_closes_the_record(tmp_path: Path) -> None:
    process = _start(tmp_path, 600.0)
    folder = _wait_for_state(tmp_path, 3.0, process)
    process.send_signal(signal.SIGINT)
    assert process.wait(timeout=60) == 130
    report = json.loads((folder / "report.json").read_text())
    assert report["completed"] is False
    assert report["end"] == "interrupted" and report["end_reason"] == "interrupted"
    assert report["link_errors"]["firmware"] is not None  # the last STOP was answered
    assert (folder / "map.png").is_file() and (folder / "coverage.png").is_file()
    events = _rows(folder / "events.csv")
    assert events[-1][1:] == ["session", "ended: interrupted"]
    # an interrupted session can be resumed
    state = read_state(folder / "state")
    assert state.elapsed_s == pytest.approx(report["duration_s"], abs=0.6)


@pytest.mark.parametrize(
    ("duration", "why"),
    [(20.0, "not back when the session's time was up"), (60.0, "not back within 30 s")],
)
def test_a_link_that_never_comes_back_ends_the_session_not_completed(
    tmp_path: Path, duration: float, why: str
) -> None:
    argv = ["clean", "--sim", "--world", "empty_room", "--perception", "oracle",
            "--strategy", "reactive", "--duration", str(duration), "--unplug-at", "5",
            "--unplug-for", "1000", "--out", str(tmp_path), "--no-progress"]  # fmt: skip
    assert main(argv) == 1
    [folder] = list(tmp_path.iterdir())
    report = json.loads((folder / "report.json").read_text())
    assert report["completed"] is False and report["end"] == "link_lost"
    assert why in report["end_reason"]
    details = [row[2] for row in _rows(folder / "events.csv") if row[1] == "link"]
    assert details[0].startswith("lost:")
    assert not any(d.startswith("reconnected") for d in details)
