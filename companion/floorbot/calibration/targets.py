"""Printable calibration targets, PDFs at true scale (``floorbot calibrate targets``).

Each sheet is A4 with its physical size printed on it and a 10 cm check bar: print at
100 % ("actual size", never "fit to page"), then measure the bar with a ruler; a sheet
whose bar is not 100 mm is not at scale and would calibrate wrongly.

- ``square-21cm.pdf``: seed 002's 21 cm white reference square. A4 is 210 mm wide, so the
  square is the sheet itself cut 210 mm long: the sheet carries the cut line, and the bar
  and the text on the part cut off.
- ``chessboard-COLSxROWS-Nmm.pdf``: the chessboard (COLS × ROWS INNER corners).
- ``charuco-COLSxROWS-Nmm.pdf``: a ChArUco board (OpenCV's DICT_4X4_50 markers).

Drawn with matplotlib in millimetres on a figure of the sheet's exact size.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from floorbot.calibration.intrinsics import Board
from floorbot.calibration.square import SQUARE_SIDE_M
from floorbot.errors import FloorbotError
from floorbot.sim.render.target import TargetSpec

A4_MM = (210.0, 297.0)
MM_PER_INCH = 25.4
CHARUCO = Board("charuco", 6, 4, 0.035, 0.026)
"""The default ChArUco board: 7 × 5 squares of 35 mm (6 × 4 inner corners), 26 mm markers."""


def _sheet(width_mm: float, height_mm: float) -> tuple[Figure, Axes]:
    figure = plt.figure(figsize=(width_mm / MM_PER_INCH, height_mm / MM_PER_INCH))
    axes = figure.add_axes((0.0, 0.0, 1.0, 1.0))
    axes.set_xlim(0.0, width_mm)
    axes.set_ylim(0.0, height_mm)
    axes.set_aspect("equal")
    axes.axis("off")
    return figure, axes


def _check_bar(axes: Axes, x_mm: float, y_mm: float, vertical: bool = False) -> None:
    """A 100 mm bar with a tick every centimetre, labelled; from (x, y), rightwards or
    upwards."""
    for k in range(11):
        tall = 5.0 if k in (0, 5, 10) else 3.0
        if vertical:
            axes.add_patch(Rectangle((x_mm, y_mm + 10 * k - 0.15), tall, 0.3, color="black", lw=0))
        else:
            axes.add_patch(Rectangle((x_mm + 10 * k - 0.15, y_mm), 0.3, tall, color="black", lw=0))
    if vertical:
        axes.add_patch(Rectangle((x_mm, y_mm), 2.0, 100.0, color="black", lw=0))
        axes.text(
            x_mm + 7.0,
            y_mm + 50.0,
            "check bar: exactly 100 mm when printed at scale",
            ha="left",
            va="center",
            rotation=90,
            fontsize=7,
        )
    else:
        axes.add_patch(Rectangle((x_mm, y_mm), 100.0, 2.0, color="black", lw=0))
        axes.text(
            x_mm + 50.0,
            y_mm + 6.0,
            "check bar: exactly 100 mm when printed at scale",
            ha="center",
            va="bottom",
            fontsize=8,
        )


def _save(figure: Figure, path: Path) -> Path:
    try:
        figure.savefig(path, format="pdf")
    except OSError as exc:
        raise FloorbotError(f"cannot write {path}: {exc.strerror}") from exc
    finally:
        plt.close(figure)
    return path


def square_sheet(path: Path) -> Path:
    """The 21 cm square sheet (module docstring)."""
    return _save(draw_square_sheet(), path)


def draw_square_sheet() -> Figure:
    """The 21 cm square sheet's figure (A4, millimetre axes)."""
    width, height = A4_MM
    side = 1000.0 * SQUARE_SIDE_M
    figure, axes = _sheet(width, height)
    top = height - side  # the square is the top 210 mm of the sheet
    axes.plot([0.0, width], [top, top], color="black", lw=0.6, ls=(0, (4, 3)))
    axes.text(
        width / 2,
        top - 4.0,
        f"cut here: above this line is the {side:.0f} × {side:.0f} mm "
        "white square (seed 002's reference)",
        ha="center",
        va="top",
        fontsize=9,
    )
    axes.text(
        width / 2,
        top - 12.0,
        "print at 100 % (actual size), measure the bar, cut, and lay the square flat on the floor",
        ha="center",
        va="top",
        fontsize=8,
    )
    _check_bar(axes, (width - 100.0) / 2, 20.0)
    return figure


def board_sheet(path: Path, board: Board) -> Path:
    """A chessboard or ChArUco board on A4 (module docstring)."""
    return _save(draw_board_sheet(board), path)


def draw_board_sheet(board: Board) -> Figure:
    """A chessboard or ChArUco board on A4 landscape (or portrait if it fits better)."""
    spec = TargetSpec(board.kind, board.cols, board.rows, board.square_m, board.marker_m)
    square = 1000.0 * board.square_m
    w_mm, h_mm = (board.cols + 1) * square, (board.rows + 1) * square
    landscape = (A4_MM[1], A4_MM[0])
    width, height = landscape if w_mm >= h_mm else A4_MM
    if w_mm > width - 40.0 or h_mm > height - 24.0:
        raise FloorbotError(
            f"a {board.label} board ({w_mm:.0f} × {h_mm:.0f} mm) does not fit "
            "on A4 with its check bar: give smaller --square-mm"
        )
    figure, axes = _sheet(width, height)
    x0 = (width - w_mm) / 2 - 8.0  # the check bar goes in the right margin
    y0 = (height - h_mm) / 2
    px = 40  # pixels per square of the drawn image (sharp enough at any printer)
    image = spec.image(px)[px:-px, px:-px]  # without the margin: the squares' area only
    axes.imshow(
        image,
        cmap="gray",
        vmin=0,
        vmax=255,
        extent=(x0, x0 + w_mm, y0, y0 + h_mm),
        interpolation="nearest",
    )
    kind = "chessboard" if board.kind == "chessboard" else "ChArUco board (DICT_4X4_50)"
    axes.text(
        x0,
        y0 + h_mm + 3.0,
        f"{kind}: {board.cols + 1} × {board.rows + 1} squares of {square:g} mm = "
        f"{board.cols} × {board.rows} INNER corners (--board {board.cols}x{board.rows} "
        f"--square-mm {square:g}); {w_mm:g} × {h_mm:g} mm",
        ha="left",
        va="bottom",
        fontsize=7,
    )
    axes.text(
        x0,
        y0 - 3.0,
        "print at 100 % (actual size); glue it flat on card; measure the bar and a square",
        ha="left",
        va="top",
        fontsize=7,
    )
    _check_bar(axes, x0 + w_mm + 6.0, (height - 100.0) / 2, vertical=True)
    return figure


def write_targets(folder: Path, chessboard: Board) -> list[Path]:
    """The three sheets into ``folder`` (created); their paths."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FloorbotError(f"--out {folder}: cannot create the folder ({exc.strerror})") from exc
    board = chessboard if chessboard.kind == "chessboard" else Board()
    charuco = chessboard if chessboard.kind == "charuco" else CHARUCO
    mm = f"{1000 * board.square_m:g}mm"
    cmm = f"{1000 * charuco.square_m:g}mm"
    return [
        square_sheet(folder / "square-21cm.pdf"),
        board_sheet(folder / f"chessboard-{board.cols}x{board.rows}-{mm}.pdf", board),
        board_sheet(folder / f"charuco-{charuco.cols}x{charuco.rows}-{cmm}.pdf", charuco),
    ]
