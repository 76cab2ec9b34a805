"""``floorbot calibrate``: the exact forms of issue 8, every bad input as one line with a
non-zero exit and nothing overwritten, and a wizard-made profile that ``floorbot clean
--sim`` accepts."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest

from floorbot.calibration.camera import CameraProfile
from floorbot.cli.main import main

REPO = Path(__file__).resolve().parents[3]


def run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    status = main(args)
    out, err = capsys.readouterr()
    return status, out, err


def one_line_error(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) >= 1 and lines[0].startswith("floorbot: error:"), err
    assert "Traceback" not in err
    return " ".join(lines)


def test_intrinsics_from_opencvs_sample_photographs(
    opencv_left_images: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "camera.yaml"
    status, text, _ = run(
        [
            "calibrate",
            "intrinsics",
            "--images",
            str(opencv_left_images),
            "--board",
            "9x6",
            "--square-mm",
            "25",
            "--out",
            str(out),
        ],
        capsys,
    )
    assert status == 0
    assert "board found in 13 of 13 images" in text
    profile = CameraProfile.from_file(out)
    assert profile.intrinsics.fx == pytest.approx(536.0, rel=0.005)
    assert profile.record is not None and profile.record.steps == "intrinsics"
    assert profile.record.intrinsics_views == 13
    # a second run keeps the first profile as a backup
    status, text, _ = run(
        ["calibrate", "intrinsics", "--images", str(opencv_left_images), "--out", str(out)], capsys
    )
    assert status == 0 and "the one it replaced" in text
    assert len(list(tmp_path.glob("camera.yaml.*.bak"))) == 1


def test_the_help_says_board_counts_inner_corners(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["calibrate", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "INNER corners" in text and "10x7 squares has 9x6" in text


def board_images(folder: Path, count: int, size: tuple[int, int] = (640, 480)) -> Path:
    from floorbot.calibration.intrinsics import Board
    from floorbot.calibration.sim_rig import board_poses, render_board

    folder.mkdir(parents=True, exist_ok=True)
    camera = CameraProfile().scaled(*size)
    rng = np.random.default_rng(5)
    for k, pose in enumerate(board_poses(camera, Board(), count, rng)):
        cv2.imwrite(str(folder / f"view{k:02d}.png"), render_board(camera, Board(), pose, rng))
    return folder


def bad_input_cases(tmp_path: Path) -> list[tuple[list[str], str]]:
    empty = tmp_path / "empty"
    empty.mkdir()
    blank = tmp_path / "blank"
    blank.mkdir()
    for k in range(3):
        cv2.imwrite(str(blank / f"b{k}.png"), np.full((480, 640, 3), 120, np.uint8))
    mixed = board_images(tmp_path / "mixed", 3)
    shutil.copy(board_images(tmp_path / "small", 1, (320, 240)) / "view00.png", mixed / "small.png")
    alike = tmp_path / "alike"
    alike.mkdir()
    one = sorted(board_images(tmp_path / "one", 1).iterdir())[0]
    for k in range(4):
        shutil.copy(one, alike / f"same{k}.png")
    broken = tmp_path / "broken.yaml"
    text = (
        (REPO / "calibration" / "camera.yaml")
        .read_text()
        .replace("height_m: 0.14000000000000001\n", "")
    )
    broken.write_text(text)
    return [
        (["calibrate", "intrinsics", "--images", str(empty)], "no images there"),
        (["calibrate", "intrinsics", "--images", str(tmp_path / "nope")], "no such folder"),
        (["calibrate", "intrinsics", "--images", str(blank)], "no 9x6 chessboard"),
        (["calibrate", "intrinsics", "--images", str(mixed)], "different sizes"),
        (
            ["calibrate", "intrinsics", "--images", str(board_images(tmp_path / "two", 2))],
            "at least 3",
        ),
        (["calibrate", "intrinsics", "--images", str(alike)], "all alike"),
        (
            ["calibrate", "intrinsics", "--images", str(mixed), "--board", "9by6"],
            "COLSxROWS of INNER corners",
        ),
        (["calibrate", "intrinsics", "--images", str(mixed), "--square-mm", "-2"], "--square-mm"),
        (
            ["calibrate", "intrinsics", "--camera", "/dev/video97"],
            "camera /dev/video97: no such device",
        ),
        (
            ["calibrate", "intrinsics", "--camera", str(tmp_path / "film.avi")],
            "no such camera, video file or folder",
        ),
        (["calibrate", "floor"], "drives the robot"),
        (["calibrate", "floor", "--sim", "--profile", str(broken)], "height_m"),
        (
            [
                "calibrate",
                "floor",
                "--sim",
                "--sim-floor",
                "plain",
                "--profile",
                str(tmp_path / "gone.yaml"),
            ],
            "no such file",
        ),
    ]


def test_every_bad_input_is_one_line_and_overwrites_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "camera.yaml"
    shutil.copy(REPO / "calibration" / "camera.yaml", out)
    before = out.read_bytes()
    for args, expected in bad_input_cases(tmp_path):
        status, _, err = run([*args, "--out", str(out)], capsys)
        assert status != 0, args
        assert expected in one_line_error(err), (args, err)
        assert out.read_bytes() == before, args
        assert not list(tmp_path.glob("camera.yaml.*.bak")), args


def test_a_wrong_board_count_names_the_real_one(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = board_images(tmp_path / "views", 4)
    status, _, err = run(
        [
            "calibrate",
            "intrinsics",
            "--images",
            str(folder),
            "--board",
            "7x5",
            "--out",
            str(tmp_path / "c.yaml"),
        ],
        capsys,
    )
    assert status != 0
    assert "--board 9x6" in one_line_error(err)
    assert not (tmp_path / "c.yaml").exists()


def test_floor_on_the_simulated_robot_makes_a_profile_clean_accepts(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "camera.yaml"
    status, text, _ = run(["calibrate", "floor", "--sim", "--out", str(out)], capsys)
    assert status == 0, text
    assert "floor (phase 1): 6 placements" in text
    profile = CameraProfile.from_file(out)
    assert profile.mount.height_m == pytest.approx(0.14, abs=1e-3)  # the simulator's camera
    status, text, _ = run(
        [
            "clean",
            "--sim",
            "--duration",
            "20",
            "--calibration",
            str(out),
            "--out",
            str(tmp_path / "runs"),
            "--no-progress",
        ],
        capsys,
    )
    assert status == 0, text
    report = json.loads(next((tmp_path / "runs").glob("*/report.json")).read_text())
    assert report["camera"]["calibration"] == profile.name


def test_intrinsics_from_a_video_file(
    board_film: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "camera.yaml"
    views = tmp_path / "views"
    status, text, _ = run(
        [
            "calibrate",
            "intrinsics",
            "--camera",
            str(board_film),
            "--no-page",
            "--save-views",
            str(views),
            "--out",
            str(out),
        ],
        capsys,
    )
    assert status == 0, text
    saved = sorted(views.iterdir())
    assert len(saved) >= 6
    assert CameraProfile.from_file(out).intrinsics.width_px == 320
    # the saved views solve again with --images
    status, text, _ = run(
        ["calibrate", "intrinsics", "--images", str(views), "--out", str(out)], capsys
    )
    assert status == 0 and f"board found in {len(saved)} of {len(saved)} images" in text


def test_targets_and_check(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    status, _, _ = run(["calibrate", "targets", "--out", str(tmp_path / "print")], capsys)
    assert status == 0
    assert sorted(p.name for p in (tmp_path / "print").iterdir()) == [
        "charuco-6x4-35mm.pdf",
        "chessboard-9x6-25mm.pdf",
        "square-21cm.pdf",
    ]
    status, _, _ = run(
        ["calibrate", "check", "--sim", "--out", str(tmp_path / "check.png")], capsys
    )
    assert status == 0
    image = cv2.imread(str(tmp_path / "check.png"))
    assert image is not None and image.shape == (480, 640, 3)
