"""Intrinsics from board views: rendered views of a known camera, OpenCV's own sample
photographs against OpenCV's tutorial, ChArUco, and the boards of the wrong size."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from floorbot.calibration.camera import CameraProfile, Intrinsics
from floorbot.calibration.floor import CalibrationError
from floorbot.calibration.intrinsics import (
    Board,
    board_size_problem,
    calibrate_intrinsics,
    detect_board,
    pattern_seen,
)
from floorbot.calibration.sim_rig import board_poses, render_board

TRUE = CameraProfile(
    intrinsics=Intrinsics(
        fx=331.0, fy=329.5, cx=322.1, cy=236.8, dist=(-0.29, 0.085, 0.0006, -0.0004, -0.01)
    )
)


def views(board: Board, count: int, seed: int = 4) -> list:  # type: ignore[type-arg]
    rng = np.random.default_rng(seed)
    found = [
        detect_board(render_board(TRUE, board, p, rng), board)
        for p in board_poses(TRUE, board, count, rng)
    ]
    return [v for v in found if not isinstance(v, str)]


def test_rendered_views_of_a_known_camera_give_it_back() -> None:
    result = calibrate_intrinsics(views(Board(), 14))
    i = result.intrinsics
    assert abs(i.fx - 331.0) < 1.0 and abs(i.fy - 329.5) < 1.0
    assert abs(i.cx - 322.1) < 1.0 and abs(i.cy - 236.8) < 1.0
    assert abs(i.dist[0] + 0.29) < 0.005
    assert result.rms_px < 0.15
    assert len(result.per_view_rms_px) == len(result.views) == 14
    assert all(0.0 < s < 1.0 for s in result.std.values())
    assert result.relative_uncertainty("fx") == pytest.approx(1.96 * result.std["fx"] / i.fx)


def test_a_view_whose_corners_were_found_wrong_is_dropped() -> None:
    # as in seeds 1-3 of `calibrate all --sim`, one view whose corners disagree with the
    # others (here: four of them moved 2-3 px) drags K several px off
    found = views(Board(), 14)
    clean = calibrate_intrinsics(found)
    bad = found[5]
    points = bad.image_points.copy()
    points[[0, 1, 9, 10]] += np.array([2.5, -2.0], dtype=np.float32)
    spoilt = [*found[:5], type(bad)(points, bad.object_points, bad.size_px, bad.outline_px,
                                    "view 6"), *found[6:]]  # fmt: skip
    result = calibrate_intrinsics(spoilt)
    assert [name for name, _, _ in result.dropped] == ["view 6"]
    assert len(result.views) == len(result.per_view_rms_px) == 13
    _, error, rms_with = result.dropped[0]
    assert error > 3 * float(np.median(result.per_view_rms_px)) and result.rms_px < 0.5 * rms_with
    for name in ("fx", "fy", "cx", "cy"):
        assert abs(getattr(result.intrinsics, name) - getattr(clean.intrinsics, name)) < 0.5
    assert not clean.dropped  # consistent views: none is dropped


def test_charuco_views_calibrate_too() -> None:
    board = Board("charuco", 6, 4, 0.035, 0.026)
    found = views(board, 10, seed=7)
    assert len(found) >= 8
    result = calibrate_intrinsics(found)
    assert abs(result.intrinsics.fx - 331.0) < 3.0


def test_opencvs_sample_photographs_as_opencvs_tutorial_solves_them(
    opencv_left_images: Path,
) -> None:
    board = Board()
    files = sorted(opencv_left_images.glob("left*.jpg"))
    found = [detect_board(np.asarray(cv2.imread(str(f)), np.uint8), board, f.name) for f in files]
    assert all(not isinstance(v, str) for v in found)
    ours = calibrate_intrinsics([v for v in found if not isinstance(v, str)])
    # OpenCV's tutorial: findChessboardCorners, cornerSubPix 11x11, calibrateCamera
    objp = np.zeros((54, 3), np.float32)
    objp[:, :2] = np.indices((9, 6)).T.reshape(-1, 2) * 0.025
    points = []
    for f in files:
        grey = np.asarray(cv2.imread(str(f), cv2.IMREAD_GRAYSCALE), np.uint8)
        _, corners = cv2.findChessboardCorners(grey, (9, 6))
        points.append(
            cv2.cornerSubPix(
                grey,
                corners,
                (11, 11),
                (-1, -1),
                (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 0.001),
            )
        )
    rms, k, _, _, _ = cv2.calibrateCamera([objp] * len(points), points, (640, 480), None, None)
    for name, value in (("fx", k[0, 0]), ("fy", k[1, 1]), ("cx", k[0, 2]), ("cy", k[1, 2])):
        assert abs(getattr(ours.intrinsics, name) - value) / value < 0.005, name
    assert rms == pytest.approx(0.41, abs=0.01)
    # narrower refinement windows where the squares are small (left02): a lower RMS
    assert 0.3 < ours.rms_px <= rms
    # their worst view (left02.jpg, 4.6 times the median) carries no more than its share:
    # all 13 are kept, as OpenCV's tutorial keeps them
    assert not ours.dropped and len(ours.views) == 13


def test_too_few_views_and_mixed_sizes_are_said() -> None:
    found = views(Board(), 4)
    with pytest.raises(CalibrationError, match="at least 3"):
        calibrate_intrinsics(found[:2])
    small = found[0]
    other = type(small)(small.image_points, small.object_points, (320, 240), small.outline_px)
    with pytest.raises(CalibrationError, match="different image sizes"):
        calibrate_intrinsics([*found[1:], other])


def test_a_board_given_with_the_wrong_count_is_named_with_its_real_count() -> None:
    rng = np.random.default_rng(3)
    image = render_board(TRUE, Board(), board_poses(TRUE, Board(), 1, rng)[0], rng)
    assert pattern_seen(image) == (9, 6)
    smaller = Board(cols=8, rows=6)
    # OpenCV may find an 8x6 pattern inside the 9x6 board: the count is wrong all the same
    problem = board_size_problem(image, smaller)
    assert problem is not None and "9x6" in problem and "--board 9x6" in problem
    larger = detect_board(image, Board(cols=10, rows=7))
    assert isinstance(larger, str) and "no 10x7 chessboard" in larger
    assert board_size_problem(image, Board()) is None
