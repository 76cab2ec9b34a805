"""The robot steps' live path (``--port --camera``), on the simulated robot behind the same
Robot API: the page shows each frame with the squares and the floor grid drawn."""

from __future__ import annotations

import argparse
import io
from pathlib import Path

import pytest
from rich.console import Console

from floorbot.calibration.camera import CameraProfile
from floorbot.calibration.results import Results
from floorbot.calibration.sim_rig import open_sim_bench
from floorbot.cli import calibrate_live
from floorbot.live import LivePage
from floorbot.robot_profile import RobotProfile


def test_the_floor_step_on_the_robot_path_shows_its_frames(monkeypatch: pytest.MonkeyPatch,
                                                           tmp_path: Path) -> None:  # fmt: skip
    profile = RobotProfile()
    bench = open_sim_bench(CameraProfile(), profile)
    bench.robot.close()  # the live path opens its own link, on the simulator's port
    pages: list[LivePage] = []
    original = LivePage

    def recording_page(*args: object, **kwargs: object) -> LivePage:
        page = original(*args, **kwargs)  # type: ignore[arg-type]
        pages.append(page)
        return page

    monkeypatch.setattr(calibrate_live, "LivePage", recording_page)
    monkeypatch.setattr(calibrate_live, "open_source", lambda spec: (bench.frames, None))
    monkeypatch.setattr(
        "floorbot.link.transport.SerialTransport", lambda port: bench.sim.open_port()
    )
    monkeypatch.setattr("floorbot.clock.WallClock", lambda: bench.sim.clock)
    monkeypatch.setattr("sys.stdin", io.StringIO("\n" * 20))  # Enter, whenever it asks
    args = argparse.Namespace(camera="0", port="/dev/ttyACM0", no_page=False, page_port=0,
                              step="floor")  # fmt: skip
    results = Results()
    calibrate_live.run_robot_live(args, CameraProfile(), profile, ["floor"], results,
                                  Console(file=(tmp_path / "out.txt").open("w")))  # fmt: skip
    assert results.floor is not None and len(results.floor.placements) == 6
    frame = pages[0].panel("frame")
    assert frame is not None and frame.version >= 1
    steps = pages[0].panel("steps")
    assert steps is not None and "square" in str(steps.state()["data"])
