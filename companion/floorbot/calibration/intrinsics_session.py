"""The interactive intrinsics session: frames in, views taken, a solution kept up to date.

Each frame goes to :meth:`IntrinsicsSession.offer`: the board is detected, the capture
gate (:class:`~floorbot.calibration.coverage.CaptureGate`: steady, sharp, new) decides,
and a view taken is saved as a PNG (so the session can be solved again with
``floorbot calibrate intrinsics --images DIR``). The solver runs in a background thread
(:class:`BackgroundSolver`) whenever the views changed, so the frame loop, the page and
the terminal never wait for it (ROS camera_calibration #762); when it fails, every view
is kept (ROS #1054) and the failure is shown with what to do. :meth:`undo` drops the
last view. :meth:`status` is what the page and the terminal show: the coverage bars, the
views, each parameter's uncertainty and what the "enough" rule still lacks.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.coverage import (
    Bar,
    CaptureDecision,
    CaptureGate,
    ViewParameters,
    coverage,
    enough_failures,
)
from floorbot.calibration.floor import CalibrationError
from floorbot.calibration.intrinsics import (
    Board,
    BoardView,
    IntrinsicsCalibration,
    calibrate_intrinsics,
    detect_board,
)

Frame = NDArray[np.uint8]


class BackgroundSolver:
    """Solves the latest views in a thread; a newer request replaces an older one."""

    def __init__(self, solve: Callable[[list[BoardView]], IntrinsicsCalibration]) -> None:
        self._solve = solve
        self._lock = threading.Lock()
        self._wanted: list[BoardView] | None = None
        self._wake = threading.Event()
        self._stop = False
        self.result: IntrinsicsCalibration | None = None
        self.error: str | None = None
        self.solved_views = 0
        self.busy = False
        self._thread = threading.Thread(target=self._run, name="intrinsics-solver", daemon=True)
        self._thread.start()

    def request(self, views: list[BoardView]) -> None:
        """Solve ``views`` (a copy) when the thread is free."""
        with self._lock:
            self._wanted = list(views)
        self._wake.set()

    def wait_idle(self, timeout_s: float = 30.0) -> None:
        """Block until nothing is pending (the final solve)."""
        deadline = threading.Event()
        for _ in range(int(timeout_s / 0.02)):
            with self._lock:
                if self._wanted is None and not self.busy:
                    return
            deadline.wait(0.02)

    def close(self) -> None:
        """Stop the thread."""
        self._stop = True
        self._wake.set()
        self._thread.join(timeout=5.0)

    def _run(self) -> None:
        while not self._stop:
            self._wake.wait()
            self._wake.clear()
            with self._lock:
                views, self._wanted = self._wanted, None
                self.busy = views is not None
            if views is None:
                continue
            try:
                if len(views) >= 3:
                    result = self._solve(views)
                    with self._lock:
                        self.result, self.error, self.solved_views = result, None, len(views)
                else:
                    with self._lock:
                        self.result, self.error, self.solved_views = None, None, len(views)
            except CalibrationError as exc:
                with self._lock:
                    self.error = str(exc)
            except Exception as exc:
                with self._lock:
                    self.error = f"the solver failed ({exc}); every view is kept"
            finally:
                with self._lock:
                    self.busy = False


@dataclass
class SessionStatus:
    """What the page and the terminal show."""

    views: int
    bars: tuple[Bar, ...]
    message: str
    failures: list[str]
    calibration: IntrinsicsCalibration | None
    solver_error: str | None
    enough: bool


@dataclass
class IntrinsicsSession:
    """The live session (module docstring).

    Attributes:
        board: the board.
        save_dir: where each view taken is written (``view-NNN.png``); None: not saved.
        gate: the capture gate.
    """

    board: Board
    save_dir: Path | None = None
    gate: CaptureGate = field(default_factory=CaptureGate)
    views: list[BoardView] = field(default_factory=list)
    params: list[ViewParameters] = field(default_factory=list)
    saved: list[Path] = field(default_factory=list)
    last_decision: CaptureDecision | None = None
    solver: BackgroundSolver = field(default_factory=lambda: BackgroundSolver(calibrate_intrinsics))

    def offer(self, frame: Frame, now_s: float) -> tuple[BoardView | str, CaptureDecision]:
        """Detect, decide, take; returns the detection and the decision."""
        view = detect_board(frame, self.board, f"view {len(self.views) + 1}")
        decision = self.gate.offer(now_s, frame, view, self.params)
        if decision.take and not isinstance(view, str) and decision.params is not None:
            self._take(frame, view, decision.params)
        self.last_decision = decision
        return view, decision

    def _take(self, frame: Frame, view: BoardView, params: ViewParameters) -> None:
        name = f"view-{len(self.views) + 1:03d}.png"
        if self.save_dir is not None:
            self.save_dir.mkdir(parents=True, exist_ok=True)
            path = self.save_dir / name
            if not cv2.imwrite(str(path), frame):
                raise CalibrationError(f"cannot write {path}: is the folder writable?")
            self.saved.append(path)
        self.views.append(
            BoardView(view.image_points, view.object_points, view.size_px, view.outline_px, name)
        )
        self.params.append(params)
        self.solver.request(self.views)

    def undo(self) -> bool:
        """Drop the last view (and its saved image); False when there is none."""
        if not self.views:
            return False
        self.views.pop()
        self.params.pop()
        if self.saved:
            self.saved.pop().unlink(missing_ok=True)
        self.solver.request(self.views)
        return True

    def status(self) -> SessionStatus:
        """The figures of now (module docstring)."""
        bars = coverage(self.params)
        result = self.solver.result if self.solver.solved_views == len(self.views) else None
        shown = self.solver.result
        failures = enough_failures(len(self.views), result, bars)
        message = self.last_decision.reason if self.last_decision is not None else "show the board"
        return SessionStatus(
            len(self.views), bars, message, failures, shown, self.solver.error, not failures
        )

    def finish(self) -> IntrinsicsCalibration:
        """The final solve of every view (waits for it).

        Raises:
            CalibrationError: the views cannot be solved (they are all kept).
        """
        self.solver.wait_idle()
        try:
            return calibrate_intrinsics(self.views)
        finally:
            self.solver.close()


def overlay(frame: Frame, board: Board, view: BoardView | str) -> Frame:
    """The frame with the detected corners drawn (OpenCV's colours), for the page."""
    out = frame.copy()
    if not isinstance(view, str):
        if board.kind == "chessboard":
            cv2.drawChessboardCorners(out, board.pattern, view.image_points.reshape(-1, 1, 2), True)
        else:
            for u, v in view.image_points:
                cv2.circle(out, (round(float(u)), round(float(v))), 3, (0, 255, 0), -1)
        cv2.polylines(out, [np.round(view.outline_px).astype(np.int32)], True, (255, 200, 0), 1)
    return out
