"""``floorbot clean``: the main job end to end, and its errors (clear, no traceback)."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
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
        "report.json", "session.json", "coverage.png", "trajectory.csv", "true_trajectory.csv",
        "events.csv", "map.yaml", "map.pgm", "map.png", "frames", "state",
    }  # fmt: skip
    # the record written as the session went: frames with their masks, the believed path
    frames = sorted(p.name for p in (folder / "frames").iterdir())
    samples = [f for f in frames if f.endswith("-sample.jpg")]
    assert len(samples) == 3  # one every 10 s of the 30
    assert all(f.replace(".jpg", ".mask.png") in frames for f in frames if f.endswith(".jpg"))
    believed = (folder / "trajectory.csv").read_text().splitlines()
    assert believed[0].startswith("t_s,x_m,y_m,theta_rad,localized") and len(believed) > 100
    assert {p.name for p in (folder / "state").iterdir()} == {"state.json", "maps.npz"}
    report = json.loads((folder / "report.json").read_text())
    assert report["format"] == "floorbot-report/1"
    assert report["completed"] is True
    assert report["end"] == "duration"
    assert report["world"] == "empty_room"
    assert report["resumed"] is None
    assert 0 < report["believed_coverage_percent"] <= 100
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
        (["--duration", "60", "--kidnap-at", "90"], "--kidnap-at 90: must be a time within"),
        (["--camera-fails-at", "-1"], "--camera-fails-at -1: must be a time within"),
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


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        ([], "say where to clean: --sim"),
        (["--port", "/dev/ttyACM0"], "needs --camera SOURCE"),
        (
            ["--port", "/dev/ttyACM0", "--camera", "0", "--perception", "oracle"],
            "--perception oracle exists only in simulation",
        ),
        (
            ["--port", "/dev/ttyACM0", "--camera", "0", "--localization", "oracle"],
            "--localization oracle exists only in simulation",
        ),
        (
            ["--port", "/dev/ttyACM0", "--camera", "0", "--world", "apartment"],
            "--world: only for the simulated robot",
        ),
        (
            [
                "--port",
                "/dev/ttyACM0",
                "--camera",
                "0",
                "--stuck-wheel",
                "M1",
                "--byte-drop-rate",
                "0.1",
            ],
            "--byte-drop-rate, --stuck-wheel: only for the simulated",
        ),
        (["--port", "/dev/ttyACM0", "--camera", "0", "--fps", "0"], "--fps must be positive"),
        (["--sim", "--camera", "0"], "--camera is for the robot's camera"),
        (["--sim", "--fps", "10"], "--fps is for the robot's camera"),
        (["--sim", "--port", "/dev/ttyACM0"], "choose one"),
        (
            ["--port", "/dev/ttyACM0", "--camera", "/nowhere/footage.mp4"],
            "camera /nowhere/footage.mp4: no such camera, video file or folder",
        ),
        (["--resume", "/nowhere/run"], "--resume /nowhere/run: no such folder"),
    ],
)
def test_options_that_do_not_fit_the_target_are_clear_errors(
    argv: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    status = main(["clean", "--out", str(tmp_path), "--no-progress", *argv])
    err = " ".join(capsys.readouterr().err.split())
    assert status != 0
    assert message in err
    assert "Traceback" not in err
    assert not any(tmp_path.iterdir())  # nothing written


def test_a_robot_that_cannot_be_reached_leaves_no_run_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    footage = tmp_path / "footage"
    footage.mkdir()
    frame = np.full((240, 320, 3), 128, dtype=np.uint8)
    cv2.imwrite(str(footage / "0001.png"), frame)
    out = tmp_path / "runs"
    status = main(["clean", "--port", str(tmp_path / "ttyACM9"), "--camera", str(footage),
                   "--out", str(out), "--no-progress"])  # fmt: skip
    err = " ".join(capsys.readouterr().err.split())
    assert status == 3  # a link error
    assert "cannot open" in err and "ttyACM9" in err
    assert not out.exists() or not any(out.iterdir())


def test_live_prints_the_pages_address_and_a_taken_port_is_a_clear_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import socket

    args = ["clean", "--sim", "--world", "empty_room", "--perception", "oracle", "--duration",
            "5", "--out", str(tmp_path), "--no-progress", "--live"]  # fmt: skip
    assert main(args) == 0
    assert "live page: http://127.0.0.1:" in capsys.readouterr().out
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert main([*args, "--live-port", str(port)]) == 2
    err = capsys.readouterr().err
    assert f"--live-port {port}: cannot serve the page" in err
    assert "Traceback" not in err


def test_the_projects_profiles_are_used_from_any_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Started in a folder without calibration/, a clean reads the project's profiles (it
    once ran silently on the built-in robot, whose dead reckoning has no measured
    constants), and session.json names the files it read."""
    from floorbot.cli.clean import (
        DEFAULT_CALIBRATION,
        DEFAULT_PROFILE,
        PROJECT_DIR,
        default_file,
        load_profile,
    )
    from floorbot.robot_profile import RobotProfile

    monkeypatch.chdir(tmp_path)
    project_robot = PROJECT_DIR / DEFAULT_PROFILE
    assert default_file(DEFAULT_PROFILE) == project_robot.resolve()
    assert default_file(DEFAULT_CALIBRATION) == (PROJECT_DIR / DEFAULT_CALIBRATION).resolve()
    assert load_profile(None) == RobotProfile.from_file(project_robot)
    assert load_profile(None) != RobotProfile()
    out = tmp_path / "runs"
    status = main(["clean", "--sim", "--world", "empty_room", "--duration", "2", "--out",
                   str(out), "--no-progress"])  # fmt: skip
    assert status == 0
    [folder] = list(out.iterdir())
    arguments = json.loads((folder / "session.json").read_text())["arguments"]
    assert arguments["profile"] == str(project_robot.resolve())
    assert arguments["calibration"] == str((PROJECT_DIR / DEFAULT_CALIBRATION).resolve())


def test_a_profile_in_the_working_folder_comes_first(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from floorbot.cli.clean import DEFAULT_PROFILE, PROJECT_DIR, load_profile

    text = (PROJECT_DIR / DEFAULT_PROFILE).read_text(encoding="utf-8")
    assert "name: floorbot\n" in text
    (tmp_path / "calibration").mkdir()
    (tmp_path / DEFAULT_PROFILE).write_text(text.replace("name: floorbot\n", "name: mine\n"))
    monkeypatch.chdir(tmp_path)
    assert load_profile(None).name == "mine"
