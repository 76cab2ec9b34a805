"""Shared fixtures for the companion tests (also: OpenCV's sample chessboard photographs,
and a short film of a simulated person showing the board to the simulated camera)."""

from __future__ import annotations

import glob
import os
import shutil
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from floorbot.calibration.camera import CameraProfile
from floorbot.calibration.intrinsics import Board
from floorbot.calibration.sim_rig import SimBoardCamera, board_poses


@pytest.fixture
def write_yaml(tmp_path: Path) -> Callable[..., Path]:
    """Write a data tree (or text) as YAML under tmp_path and return the path."""

    def write(data: object, name: str = "world.yaml") -> Path:
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        text = data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False)
        path.write_text(text, encoding="utf-8")
        return path

    return write


OPENCV_SAMPLES = "/usr/share/doc/opencv-doc/examples/data"


@pytest.fixture(scope="session")
def opencv_left_images(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder with OpenCV's left01..14.jpg (9x6 inner corners), from Debian's opencv-doc.

    Missing: the test FAILS with what to install (CI installs it), unless
    FLOORBOT_SKIP_OPENCV_SAMPLES=1 says to skip."""
    files = sorted(glob.glob(os.path.join(OPENCV_SAMPLES, "left[0-9][0-9].jpg")))
    if not files:
        if os.environ.get("FLOORBOT_SKIP_OPENCV_SAMPLES") == "1":
            pytest.skip("OpenCV's sample views are not installed (FLOORBOT_SKIP_OPENCV_SAMPLES=1)")
        pytest.fail(
            f"no left01..14.jpg in {OPENCV_SAMPLES}: apt-get install opencv-doc (or set "
            "FLOORBOT_SKIP_OPENCV_SAMPLES=1 to skip these tests)"
        )
    folder = tmp_path_factory.mktemp("left")
    for f in files:
        shutil.copy(f, folder)
    return folder


@pytest.fixture(scope="session")
def board_film(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 10 frame/s MJPG film (320x240) of the 9x6 board held still at 7 places in turn."""
    truth = CameraProfile().scaled(320, 240)
    board = Board()
    rng = np.random.default_rng(11)
    poses = board_poses(truth, board, 7, rng, margin_px=16.0)
    camera = SimBoardCamera(truth, board, poses, rng, hold_s=1.0, move_s=0.4, rate_hz=10.0)
    path = tmp_path_factory.mktemp("film") / "board.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter.fourcc(*"MJPG"), 10.0, (320, 240))
    while camera.pose_at(camera.now_s) is not None:
        writer.write(camera.grab())
    writer.release()
    return path
