"""The README's dry run of the hardware path, end to end, as a user types it: ``floorbot
sim-uno`` (the real Uno ELF in simavr on a pseudo-terminal) and ``floorbot clean --port
<its port> --camera footage.avi`` (footage from the simulator's renderer), then Ctrl-C;
and a link pulled for good (simavr stopped under a clean)."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import cv2
import pytest

from floorbot.geometry import Pose2D
from floorbot.sim.render.camera import RenderConditions, SimCamera
from floorbot.sim.simulator import SimSetup, Simulator
from floorbot.sim.world.model import World

pytestmark = pytest.mark.simavr

FLOORBOT = [sys.executable, "-m", "floorbot.cli.main"]
FPS = 15.0


@pytest.fixture(scope="module")
def footage(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """20 s of what the robot's camera sees turning slowly on the spot in the empty room
    (320x240, MJPG), rendered by the simulator."""
    sim = Simulator(SimSetup(world=World.named("empty_room")))
    camera = SimCamera(sim, RenderConditions(), (320, 240))
    start = sim.pose
    path = tmp_path_factory.mktemp("footage") / "footage.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter.fourcc(*"MJPG"), FPS, (320, 240))
    for k in range(int(20 * FPS)):
        sim.teleport(Pose2D(start.x_m, start.y_m, start.theta_rad + 0.02 * k))
        writer.write(camera.grab().image_bgr)
    writer.release()
    return path


@pytest.fixture
def sim_uno() -> Iterator[tuple[subprocess.Popen[str], str]]:
    """``floorbot sim-uno`` running, and the port it printed first."""
    process = subprocess.Popen(
        [*FLOORBOT, "sim-uno"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    assert process.stdout is not None
    first = process.stdout.readline().split()
    assert len(first) == 2 and first[0] == "PORT", f"first line {first}"
    yield process, first[1]
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
        process.wait(timeout=10)


def _clean(port: str, camera: Path, out: Path, duration_s: float) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [*FLOORBOT, "clean", "--port", port, "--camera", str(camera), "--duration",
         str(duration_s), "--out", str(out), "--no-progress"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip


def _wait_until_running(out: Path, process: subprocess.Popen[str], at_least_s: float) -> Path:
    deadline = time.monotonic() + 60.0
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise AssertionError(f"clean ended early: {process.communicate()}")
        for state in out.glob("*/state/state.json"):
            try:
                if json.loads(state.read_text())["elapsed_s"] >= at_least_s:
                    return state.parent.parent
            except (ValueError, KeyError):
                pass
        time.sleep(0.1)
    raise AssertionError("the clean never got going")


def test_a_dry_run_of_the_hardware_path_then_ctrl_c(
    sim_uno: tuple[subprocess.Popen[str], str], footage: Path, tmp_path: Path
) -> None:
    board, port = sim_uno
    clean = _clean(port, footage, tmp_path, 120.0)
    folder = _wait_until_running(tmp_path, clean, 4.0)
    clean.send_signal(signal.SIGINT)
    out, err = clean.communicate(timeout=30)
    assert clean.returncode == 130, err
    assert "Traceback" not in err
    report = json.loads((folder / "report.json").read_text())
    assert report["completed"] is False and report["end"] == "interrupted"
    assert report["robot"]["port"] == port and report["robot"]["simulated_board"] is True
    assert report["robot"]["firmware_version"] == "0.1.0"
    assert report["camera"]["source"] == str(footage)
    assert report["camera"]["size_px"] == [320, 240]  # the footage plays at its own size
    # read before the goodbye; a loaded machine may have made the companion miss a
    # heartbeat while it computed (each trip is in the event log: the firmware stopped
    # the robot, which is what its watchdog is for)
    trips = report["link_errors"]["firmware"]["watchdog_trips"]
    assert "coverage_percent" not in report  # no ground truth on this path
    assert report["map"]["known_area_m2"] > 0  # it mapped what the footage showed
    assert any(p.name.endswith("-sample.jpg") for p in (folder / "frames").iterdir())
    assert len((folder / "trajectory.csv").read_text().splitlines()) > 10
    assert "robot on " + port in out  # the summary table
    # the robot was left stopped, and the session's end was a goodbye, not a fault
    status = subprocess.run([*FLOORBOT, "status", "--port", port], capture_output=True,
                            text=True, timeout=60, check=False)  # fmt: skip
    assert status.returncode == 0, status.stderr
    text = " ".join(status.stdout.split())
    assert "M1 +0 % M2 +0 % M3 +0 % M4 +0 %" in text
    assert f"link watchdog trips │ {trips} " in text  # the normal end was no trip
    assert "stopped by link watchdog" not in text
    board.send_signal(signal.SIGINT)
    assert board.wait(timeout=10) == 0


def test_a_link_pulled_for_good_ends_the_clean_not_completed(
    sim_uno: tuple[subprocess.Popen[str], str], footage: Path, tmp_path: Path
) -> None:
    board, port = sim_uno
    clean = _clean(port, footage, tmp_path, 8.0)
    folder = _wait_until_running(tmp_path, clean, 3.0)
    board.send_signal(signal.SIGINT)  # the simulated Uno is gone: its port with it
    board.wait(timeout=10)
    _, err = clean.communicate(timeout=60)
    assert clean.returncode == 1, err
    report = json.loads((folder / "report.json").read_text())
    assert report["completed"] is False and report["end"] == "link_lost"
    assert "not back" in report["end_reason"]
    assert report["duration_s"] == pytest.approx(8.0, abs=1.5)
    events = (folder / "events.csv").read_text()
    assert "reconnected" not in events
    assert math.isfinite(report["wall_time_s"])
