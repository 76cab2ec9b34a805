"""The run folder, written as the session goes, so that Ctrl-C, a crash or a lost link
always leave a valid record (and a killed process one that ``--resume`` continues):

=====================  =================================================================
``session.json``       what the session is (the resolved command line): written first
``events.csv``         t_s, kind, detail: a line per event, as it happens
``trajectory.csv``     the believed pose at each scan (t_s, x_m, y_m, theta_rad,
                       localized, position_std_m, and dead reckoning's pose in its own
                       frame: odometry_x_m, odometry_y_m, odometry_theta_rad)
``frames/``            camera frames with their floor masks (``NAME.jpg``,
                       ``NAME.mask.png``: 255 floor, 0 not floor, 127 unknown): one every
                       ``FRAME_PERIOD_S`` of session time and one at each stop
``map.yaml`` + ``.pgm`` the robot's map (ROS map_server), ``map.png`` its plot: every
                       ``PLOT_PERIOD_S`` of wall time and at the end
``state/``             the state ``--resume`` starts from (:mod:`floorbot.session.state`)
``report.json``        the report: a provisional one from the start (it says the session
                       is running; one left so was killed), the final one at the end
=====================  =================================================================

A simulated session adds its ground truth (``true_trajectory.csv``, ``coverage.png``).
Every whole-file write is atomic (temporary file + rename); the CSV files are appended
line by line and flushed, so a killed process leaves every line but the one being written.
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
import threading
import time
from collections.abc import Callable, Iterable
from datetime import datetime, timezone
from pathlib import Path
from typing import IO

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.control.navigation import BeliefSample
from floorbot.errors import FileFormatError
from floorbot.fileformat import write_bytes_atomic, write_text_atomic
from floorbot.geometry import Pose2D
from floorbot.perception import Perception, VirtualScan
from floorbot.session.loop import EventLog, SessionEvent
from floorbot.session.report import RunReport
from floorbot.vision.frame import FloorMask
from floorbot.vision.overlay import mask_labels

FRAME_PERIOD_S = 10.0  # [s] of session time between sampled camera frames
PLOT_PERIOD_S = 15.0  # [s] of wall time between rewrites of the map and the plots
#: Events at which the robot stops (an obstacle, no usable view...): a frame is kept.
STOP_EVENTS = frozenset({"obstacle", "blind", "stuck", "fault", "estop"})
SESSION_FILE = "session.json"
SESSION_FORMAT = "floorbot-session/1"
EVENTS_HEADER = ("t_s", "kind", "detail")
TRAJECTORY_HEADER = ("t_s", "x_m", "y_m", "theta_rad", "localized", "position_std_m",
                     "odometry_x_m", "odometry_y_m", "odometry_theta_rad")  # fmt: skip


def new_run_folder(base: Path, label: str, now: datetime | None = None) -> Path:
    """Create ``base/<UTC timestamp>-<label>`` (with a counter if it exists); returns it."""
    stamp = (now or datetime.now(timezone.utc)).strftime("%Y%m%dT%H%M%SZ")
    safe = re.sub(r"[^A-Za-z0-9_.-]+", "-", label).strip("-") or "run"
    base.mkdir(parents=True, exist_ok=True)
    for n in range(1000):
        folder = base / (f"{stamp}-{safe}" if n == 0 else f"{stamp}-{safe}-{n}")
        try:
            folder.mkdir()
        except FileExistsError:
            continue
        return folder
    raise FileExistsError(f"{base}: no free run folder name for {stamp}-{safe}")


def report_bytes(report: RunReport | dict[str, object]) -> bytes:
    """report.json's bytes; a figure that is not a number (NaN: nothing to measure) is
    written as null, which JSON readers understand."""
    content = report.to_dict() if isinstance(report, RunReport) else report
    return (json.dumps(_finite(content), indent=2, allow_nan=False) + "\n").encode()


def write_report(path: Path, report: RunReport | dict[str, object]) -> None:
    """report.json, atomically and synced (the last file of a record)."""
    write_bytes_atomic(path, report_bytes(report))


def _finite(value: object) -> object:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value


def write_session_file(folder: Path, arguments: dict[str, object]) -> None:
    """session.json: what the session is (the command line as resolved), for ``--resume``."""
    document = {"format": SESSION_FORMAT, "arguments": arguments}
    write_text_atomic(folder / SESSION_FILE, json.dumps(document, indent=2) + "\n")


def read_session_file(folder: Path) -> dict[str, object]:
    """The arguments session.json holds.

    Raises:
        FileFormatError: no session.json there, or not this format.
    """
    path = folder / SESSION_FILE
    if not path.is_file():
        raise FileFormatError(path, "", "the session file of a run folder (is it one?)")
    try:
        document = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise FileFormatError(path, "", "a JSON document", str(exc)) from exc
    if not isinstance(document, dict) or document.get("format") != SESSION_FORMAT:
        raise FileFormatError(path, "format", SESSION_FORMAT)
    arguments = document.get("arguments")
    if not isinstance(arguments, dict):
        raise FileFormatError(path, "arguments", "an object")
    return arguments


class CsvLog:
    """A CSV file appended row by row and flushed at once (a killed process loses at most
    the row being written). Reopening keeps the rows whose first column (a time [s]) is
    at most ``keep_until_s``: a resumed session goes on from its saved state."""

    def __init__(self, path: Path, header: Iterable[str], keep_until_s: float | None = None):
        self.path = path
        header = list(header)
        kept: list[list[str]] = []
        if keep_until_s is not None and path.is_file():
            kept = [row for row in _rows(path) if _time_of(row) <= keep_until_s + 1e-9]
        out = io.StringIO()
        writer = csv.writer(out, lineterminator="\n")
        writer.writerow(header)
        writer.writerows(kept)
        write_text_atomic(path, out.getvalue())
        self._file: IO[str] | None = path.open("a", newline="", encoding="utf-8")
        self._writer = csv.writer(self._file, lineterminator="\n")

    def append(self, rows: Iterable[Iterable[object]]) -> None:
        """Append rows and flush."""
        if self._file is None:
            return
        self._writer.writerows(rows)
        self._file.flush()

    def close(self) -> None:
        """Close the file (idempotent)."""
        if self._file is not None:
            self._file.close()
            self._file = None


def _rows(path: Path) -> list[list[str]]:
    with path.open(newline="", encoding="utf-8") as handle:
        rows = list(csv.reader(handle))
    return rows[1:]


def _time_of(row: list[str]) -> float:
    try:
        return float(row[0])
    except (IndexError, ValueError):
        return float("inf")  # a half-written last line: dropped


def read_trajectory(path: Path, until_s: float) -> list[BeliefSample]:
    """The believed trajectory trajectory.csv holds, up to ``until_s`` [s]."""
    if not path.is_file():
        return []
    samples = []
    for row in _rows(path):
        if len(row) != len(TRAJECTORY_HEADER) or _time_of(row) > until_s + 1e-9:
            continue
        t, x, y, theta, localized, std, ox, oy, otheta = row
        pose = Pose2D(float(x), float(y), float(theta))
        odometry = Pose2D(float(ox), float(oy), float(otheta))
        samples.append(BeliefSample(float(t), pose, localized == "1", float(std), odometry))
    return samples


class BackgroundWriter:
    """Writes files in a thread of its own: the session's thread hands over bytes (or a
    job that draws a picture from copies it took) and goes on, so a slow disk or a plot
    never holds up the link's heartbeat. Something handed over again under the same name
    before it was done is done once, with the newer content."""

    def __init__(self) -> None:
        self._pending: dict[str, Callable[[], None]] = {}
        self._lock = threading.Condition()
        self._closed = False
        self._busy = False
        self.error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="run-record", daemon=True)
        self._thread.start()

    def put(self, path: Path, data: bytes) -> None:
        """Write ``data`` to ``path`` soon (atomically, not synced)."""
        self.run(str(path), lambda: write_bytes_atomic(path, data, sync=False))

    def run(self, name: str, job: Callable[[], None]) -> None:
        """Run ``job`` soon in the writer's thread (it must use only what it holds)."""
        with self._lock:
            if self._closed:
                raise RuntimeError("the run record's writer is closed")
            self._pending[name] = job
            self._lock.notify_all()

    def flush(self) -> None:
        """Wait until everything handed over is done."""
        with self._lock:
            while self._pending or self._busy:
                self._lock.wait(0.1)

    def close(self) -> None:
        """Do what is pending, then stop the thread."""
        self.flush()
        with self._lock:
            self._closed = True
            self._lock.notify_all()
        self._thread.join(timeout=30.0)

    def _run(self) -> None:
        while True:
            with self._lock:
                while not self._pending and not self._closed:
                    self._lock.wait()
                if not self._pending:
                    return
                name = next(iter(self._pending))
                job = self._pending.pop(name)
                self._busy = True
            try:
                job()
            except Exception as exc:  # reported by the recorder at the end
                self.error = exc
            finally:
                with self._lock:
                    self._busy = False
                    self._lock.notify_all()


class FrameTap:
    """A frame source that keeps the last frame it handed out (the run record and the
    live page show it with its floor mask). Forwards ``frame_count`` when the source
    has one; otherwise counts its grabs (every grab of such a source is a new frame)."""

    def __init__(self, source: object) -> None:
        self.source = source
        self.last: NDArray[np.uint8] | None = None
        self._grabs = 0

    def grab(self) -> NDArray[np.uint8]:
        """The source's next frame (kept)."""
        frame: NDArray[np.uint8] = self.source.grab()  # type: ignore[attr-defined]
        self.last = frame
        self._grabs += 1
        return frame

    def frame_shape(self) -> tuple[int, int]:
        """(rows, cols) [px] of the source's frames: its own ``frame_shape`` when it has one
        (the simulated camera: no frame rendered, so its noise is the session's alone),
        else the shape of a frame grabbed for it (not kept)."""
        shape = getattr(self.source, "frame_shape", None)
        if shape is not None:
            return int(shape[0]), int(shape[1])
        frame: NDArray[np.uint8] = self.source.grab()  # type: ignore[attr-defined]
        return int(frame.shape[0]), int(frame.shape[1])

    @property
    def frame_count(self) -> int:
        """New frames delivered so far."""
        count = getattr(self.source, "frame_count", None)
        return self._grabs if count is None else int(count)

    def close(self) -> None:
        """Release the source."""
        self.source.close()  # type: ignore[attr-defined]


class ScanTap:
    """A perception that keeps the last scan it handed out (the live page draws it)."""

    def __init__(self, perception: Perception) -> None:
        self.perception = perception
        self.name = perception.name
        self.last: VirtualScan | None = None

    def scan(self) -> VirtualScan:
        """The perception's scan (kept)."""
        self.last = self.perception.scan()
        return self.last


class RunRecorder:
    """Keeps a run folder up to date while a session runs (module docstring).

    Args:
        folder: the run folder (created; a resumed session's, reopened).
        log: the session's event log (each event is written as it is logged).
        frames: the camera tap and a function giving the last floor mask, or None (a
            perception without a camera).
        keep_until_s: resuming: the rows up to this session time [s] are kept, the rest
            (after the saved state, lost) dropped; None for a new session.
        wall: the wall clock [s] (the plots are rewritten by it).

    The wiring calls :meth:`tick` between the strategy's steps with the session time,
    and :meth:`close` at the end.
    """

    def __init__(
        self,
        folder: Path,
        log: EventLog,
        frames: tuple[FrameTap, Callable[[], FloorMask | None]] | None = None,
        keep_until_s: float | None = None,
        wall: Callable[[], float] = time.monotonic,
    ) -> None:
        self.folder = folder
        self.writer = BackgroundWriter()
        self.events = CsvLog(folder / "events.csv", EVENTS_HEADER, keep_until_s)
        self._trajectory: CsvLog | None = None
        self._keep_until_s = keep_until_s
        self._frames = frames
        self._wall = wall
        self._next_frame_s = -float("inf")
        self._frames_written = 0
        self._written_samples = 0
        self._last_stop_frame: tuple[str, int] | None = None
        log.listeners.append(self._on_event)
        self._log = log

    @property
    def frames_folder(self) -> Path:
        """Where sampled frames go."""
        return self.folder / "frames"

    def trajectory_log(self, already: int) -> None:
        """Start trajectory.csv (the believed poses); ``already`` samples of the belief are
        in it from before (a resumed session's)."""
        self._trajectory = CsvLog(self.folder / "trajectory.csv", TRAJECTORY_HEADER,
                                  self._keep_until_s)  # fmt: skip
        self._written_samples = already

    def write_trajectory(self, samples: list[BeliefSample]) -> None:
        """Append the believed poses not written yet."""
        if self._trajectory is None:
            return
        new = samples[self._written_samples :]
        self._written_samples = len(samples)
        self._trajectory.append(
            (f"{b.t_s:.3f}", f"{b.pose.x_m:.4f}", f"{b.pose.y_m:.4f}", f"{b.pose.theta_rad:.4f}",
             int(b.localized), f"{b.position_std_m:.4f}", f"{b.odometry.x_m:.4f}",
             f"{b.odometry.y_m:.4f}", f"{b.odometry.theta_rad:.4f}")
            for b in new
        )  # fmt: skip

    def tick(self, elapsed_s: float) -> None:
        """Between the strategy's steps: a frame when one is due."""
        due = self._frames is not None and elapsed_s >= self._next_frame_s
        if due and self.save_frame(elapsed_s, "sample"):
            self._next_frame_s = elapsed_s + FRAME_PERIOD_S

    def save_frame(self, elapsed_s: float, why: str) -> bool:
        """Write the last frame and its floor mask as ``frames/<time>-<why>``; False when
        there is none yet."""
        if self._frames is None:
            return False
        tap, mask_of = self._frames
        frame, mask = tap.last, mask_of()
        if frame is None or mask is None or mask.floor.shape != frame.shape[:2]:
            return False  # no frame yet, or not yet segmented: a frame goes with its mask
        if self._last_stop_frame == (why, tap.frame_count):
            return True  # this frame is in the record already for the same reason
        self._last_stop_frame = (why, tap.frame_count)
        self.frames_folder.mkdir(exist_ok=True)
        stem = f"{max(elapsed_s, 0.0):07.1f}s-{why}"  # names sort by time
        self.writer.put(self.frames_folder / f"{stem}.jpg", _encode(".jpg", frame))
        labels = _encode(".png", mask_labels(mask))
        self.writer.put(self.frames_folder / f"{stem}.mask.png", labels)
        self._frames_written += 1
        return True

    def _on_event(self, event: SessionEvent) -> None:
        self.events.append([(f"{event.t_s:.3f}", event.kind, event.detail)])
        if event.kind in STOP_EVENTS:
            self.save_frame(event.t_s, event.kind)

    def plots_due(self, next_at: list[float]) -> bool:
        """True when the plots are due by the wall clock (``next_at`` holds the next
        time; it is moved on)."""
        now = self._wall()
        if now < next_at[0]:
            return False
        next_at[0] = now + PLOT_PERIOD_S
        return True

    def close(self) -> None:
        """Write what is pending and close the files (the report is the caller's); a file
        that could not be written is an event of the log."""
        self.writer.flush()
        if self.writer.error is not None:
            self._log("record", f"a file of the run record was not written: {self.writer.error}")
        self._log.listeners[:] = [f for f in self._log.listeners if f != self._on_event]
        self.writer.close()
        self.events.close()
        if self._trajectory is not None:
            self._trajectory.close()


def _encode(suffix: str, image: NDArray[np.uint8]) -> bytes:
    ok, encoded = cv2.imencode(suffix, image)
    if not ok:
        raise ValueError(f"the image could not be encoded as {suffix}")
    return bytes(encoded.tobytes())
