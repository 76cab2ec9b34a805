"""ROS camera_calibration's coverage bars, the near-duplicate rule, the capture gate's
timeline, and the stated "enough" rule."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from floorbot.calibration.coverage import (
    CaptureGate,
    coverage,
    enough_failures,
    is_near_duplicate,
    view_parameters,
)
from floorbot.calibration.intrinsics import BoardView


def view(outline: list[tuple[float, float]], size: tuple[int, int] = (640, 480)) -> BoardView:
    points = np.array(outline, dtype=np.float32)
    return BoardView(points, np.zeros((4, 3), np.float32), size, points.astype(np.float64))


def test_a_square_board_in_the_middle() -> None:
    # 160 x 160 px, centred: X = (320 - 80) / (640 - 160), Size = sqrt(160² / (640·480))
    v = view([(240, 160), (400, 160), (400, 320), (240, 320)])
    x, y, size, skew = view_parameters(v)
    assert x == pytest.approx(0.5) and y == pytest.approx(0.5)
    assert size == pytest.approx(160 / math.sqrt(640 * 480))
    assert skew == pytest.approx(0.0, abs=1e-12)


def test_skew_is_twice_the_corner_angle_off_square() -> None:
    # top-right corner angle 90° - 10°
    dx = 160 * math.tan(math.radians(10))
    v = view([(240, 160), (400, 160), (400 + dx, 320), (240 + dx, 320)])
    assert view_parameters(v)[3] == pytest.approx(2 * math.radians(10), rel=1e-6)


def test_bars_fill_with_range_and_size_and_skew_start_at_zero() -> None:
    bars = coverage([(0.1, 0.2, 0.1, 0.05), (0.8, 0.6, 0.3, 0.5)])
    assert [b.name for b in bars] == ["X", "Y", "Size", "Skew"]
    assert bars[0].progress == pytest.approx(1.0)  # 0.7 of 0.7
    assert bars[1].progress == pytest.approx(0.4 / 0.7)
    assert bars[2].progress == pytest.approx(0.3 / 0.4)  # from 0, not from 0.1
    assert bars[3].progress == 1.0
    assert all(b.progress == 0.0 for b in coverage([]))


def test_a_view_within_l1_of_0_2_is_a_near_duplicate() -> None:
    taken = [(0.5, 0.5, 0.3, 0.1)]
    assert is_near_duplicate((0.55, 0.55, 0.33, 0.12), taken)  # L1 0.15
    assert not is_near_duplicate((0.6, 0.6, 0.3, 0.11), taken)  # L1 0.21


def textured(sharp: bool) -> np.ndarray:
    image = np.full((480, 640, 3), 128, np.uint8)
    for k in range(0, 640, 16):
        cv2.rectangle(image, (k, 0), (k + 7, 479), (20, 20, 20), -1)
    return image if sharp else cv2.GaussianBlur(image, (0, 0), 6.0)


BOARD = view([(240, 160), (400, 160), (400, 320), (240, 320)])


def test_the_gate_takes_a_board_held_still_for_0_8_s_once() -> None:
    gate = CaptureGate()
    frame = textured(True)
    decisions = [gate.offer(t, frame, BOARD, []) for t in np.arange(0.0, 1.21, 0.1)]
    taken = [
        round(t, 1) for t, d in zip(np.arange(0.0, 1.21, 0.1), decisions, strict=True) if d.take
    ]
    assert taken == [0.8]  # still since 0.0, and once only until it moves
    assert "move the board" in decisions[-1].reason


def test_the_gate_waits_while_the_board_moves_more_than_a_twentieth_of_the_diagonal() -> None:
    gate = CaptureGate()
    frame = textured(True)
    step = math.hypot(640, 480) / 20 + 1
    for k in range(10):
        moved = view(
            [
                (240 + k * step, 160),
                (400 + k * step, 160),
                (400 + k * step, 320),
                (240 + k * step, 320),
            ]
        )
        assert not gate.offer(0.1 * k, frame, moved, []).take


def test_the_gate_rejects_blur_and_duplicates() -> None:
    blurred = CaptureGate()
    last = [blurred.offer(t, textured(False), BOARD, []) for t in (0.0, 0.9)][-1]
    assert not last.take and "blurred" in last.reason
    duplicate = CaptureGate()
    params = view_parameters(BOARD)
    last = [duplicate.offer(t, textured(True), BOARD, [params]) for t in (0.0, 0.9)][-1]
    assert not last.take and "like a view already taken" in last.reason
    nothing = CaptureGate().offer(0.0, textured(True), "no chessboard found", [])
    assert not nothing.take and nothing.reason == "no chessboard found"


def test_the_enough_rule_says_what_still_fails() -> None:
    failures = enough_failures(4, None, coverage([(0.5, 0.5, 0.2, 0.0)]))
    assert failures[0] == "views: 4 of at least 10"
    assert "no solution yet" in failures
    assert any(f.startswith("X bar at 0 %") for f in failures)
