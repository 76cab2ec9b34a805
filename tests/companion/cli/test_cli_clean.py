"""``floorbot clean``: the main job end to end, and its errors (clear, no traceback)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from floorbot.cli.main import main
from floorbot.mapping.map_file import plan_from_ros_map


def test_simulated_clean_writes_a_complete_run_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    status = main(["clean", "--sim", "--world", "empty_room", "--duration", "30", "--seed", "1",
                   "--out", str(tmp_path), "--no-progress"])  # fmt: skip
    assert status == 0
    [folder] = list(tmp_path.iterdir())
    assert {p.name for p in folder.iterdir()} == {
        "report.json", "coverage.png", "trajectory.csv", "events.csv",
        "map.yaml", "map.pgm", "map.png",
    }  # fmt: skip
    report = json.loads((folder / "report.json").read_text())
    assert report["format"] == "floorbot-report/1"
    assert report["completed"] is True
    assert report["world"] == "empty_room"
    assert 0 < report["coverage_percent"] <= 100
    assert report["path_length_m"] > 0
    assert report["duration_s"] >= 30
    assert report["link_errors"]["firmware"]["crc_errors"] == 0
    assert report["perception"] == "camera"  # the default
    assert report["camera"]["segmenter"] == "moments"
    assert report["strategy"] == "dijkstra"  # the default
    assert report["localization"]["method"] == "localizer"
    assert report["localization"]["confident_wrong"] == 0
    assert (folder / "coverage.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the map the robot built opens as a ROS map_server map
    plan = plan_from_ros_map(folder / "map.yaml")
    assert (plan.occupancy == 0).sum() * plan.resolution_m**2 > 1.0
    assert "coverage.png" in capsys.readouterr().out


def test_same_seed_same_session(tmp_path: Path) -> None:
    reports = []
    for n in range(2):
        out = tmp_path / str(n)
        main(["clean", "--sim", "--world", "empty_room", "--duration", "15", "--seed", "9",
              "--out", str(out), "--no-progress"])  # fmt: skip
        [folder] = list(out.iterdir())
        report = json.loads((folder / "report.json").read_text())
        reports.append({k: report[k] for k in ("coverage_percent", "path_length_m", "turns")})
    assert reports[0] == reports[1]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--world", "attic"], "unknown world 'attic': expected one of apartment"),
        (["--duration", "-5"], "--duration must be positive"),
        (["--byte-drop-rate", "2"], "byte_drop_rate must be within 0..1"),
        (["--profile", "nowhere.yaml"], "robot profile nowhere.yaml: no such file"),
        (["--map", "nowhere.yaml"], "map nowhere.yaml: no such file"),
        (["--start-unknown"], "--start-unknown needs --map FILE"),
        (["--zones", "nowhere.yaml"], "zones nowhere.yaml: no such file"),
    ],
)
def test_bad_arguments_give_a_clear_error(
    argv: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    status = main(["clean", "--sim", "--out", str(tmp_path), "--no-progress", *argv])
    err = capsys.readouterr().err
    assert status == 2
    assert message in " ".join(err.split())
    assert "Traceback" not in err
    assert not any(tmp_path.iterdir())  # nothing half-written


def test_malformed_world_file_names_the_file_and_key(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    world = tmp_path / "bad.yaml"
    world.write_text("format: floorbot-world/1\nname: bad\nstart: [1, 1]\nwalls: []\n")
    status = main(["clean", "--sim", "--world", str(world), "--out", str(tmp_path / "runs")])
    err = " ".join(capsys.readouterr().err.split())
    assert status == 2
    assert "bad.yaml" in err and "start" in err
    assert "Traceback" not in err


def test_hardware_clean_says_what_it_needs(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["clean", "--port", "/dev/ttyACM0"]) == 2
    assert "needs --camera N" in " ".join(capsys.readouterr().err.split())
    assert main(["clean", "--port", "/dev/ttyACM0", "--camera", "0", "--perception", "oracle"]) == 2
    assert "only in simulation" in " ".join(capsys.readouterr().err.split())
