"""The printable targets: A4 PDFs, and boards at true scale (drawn, then found again by
OpenCV at a known resolution)."""

from __future__ import annotations

import re
from pathlib import Path

import cv2
import numpy as np
import pytest

from floorbot.calibration.intrinsics import Board, detect_board
from floorbot.calibration.targets import CHARUCO, draw_board_sheet, write_targets
from floorbot.errors import FloorbotError

PX_PER_MM = 6.0


def test_three_a4_sheets_are_written(tmp_path: Path) -> None:
    paths = write_targets(tmp_path / "targets", Board())
    assert [p.name for p in paths] == [
        "square-21cm.pdf",
        "chessboard-9x6-25mm.pdf",
        "charuco-6x4-35mm.pdf",
    ]
    for path in paths:
        data = path.read_bytes()
        assert data.startswith(b"%PDF")
        box = re.search(rb"/MediaBox \[ *0 0 ([\d.]+) ([\d.]+) *\]", data)
        assert box is not None
        w, h = sorted(float(v) for v in box.groups())
        assert (w, h) == pytest.approx((595.28, 841.89), abs=0.1)  # A4 in points


@pytest.mark.parametrize("board", [Board(), CHARUCO], ids=["chessboard", "charuco"])
def test_the_board_is_printed_at_true_scale(board: Board) -> None:
    figure = draw_board_sheet(board)
    figure.set_dpi(25.4 * PX_PER_MM)
    image = render_at(figure)
    view = detect_board(image, board)
    assert not isinstance(view, str), view
    grid = view.image_points.reshape(-1, 2)
    object_mm = view.object_points[:, :2] * 1000.0
    # least-squares scale between the board's corners and the picture's
    a = object_mm - object_mm.mean(axis=0)
    b = grid - grid.mean(axis=0)
    scale = float(np.sqrt((b**2).sum() / (a**2).sum()))
    assert scale == pytest.approx(PX_PER_MM, rel=0.005)


def render_at(figure: object) -> np.ndarray:
    import matplotlib.pyplot as plt

    canvas = figure.canvas  # type: ignore[attr-defined]
    canvas.draw()
    rgba = np.asarray(canvas.buffer_rgba())
    plt.close(figure)  # type: ignore[arg-type]
    return np.ascontiguousarray(cv2.cvtColor(rgba, cv2.COLOR_RGBA2BGR))


def test_a_board_too_big_for_a4_is_refused() -> None:
    with pytest.raises(FloorbotError, match="does not fit"):
        draw_board_sheet(Board(square_m=0.04))
