"""The emergency stop from the terminal: ``e`` (or ``E``) while a session runs.

:class:`EmergencyKey` is a :class:`~floorbot.session.wiring.SessionMonitor` that reads
the terminal's keys in a thread of its own, one at a time (the terminal in cbreak mode:
no Enter needed, Ctrl-C still interrupts), and asks the session for an emergency stop
(:class:`~floorbot.session.loop.SessionControl`) when ``e`` is pressed. Other keys are
ignored. The terminal's mode is restored when the session ends. Not a terminal (a script,
a pipe): it does nothing.
"""

from __future__ import annotations

import contextlib
import io
import os
import select
import sys
import threading
from typing import Any

from floorbot.session.loop import SessionControl
from floorbot.session.wiring import SessionResult, SessionView

KEYS = frozenset(b"eE")
POLL_S = 0.1  # [s] the reader's longest wait before it looks whether to stop


class EmergencyKey:
    """Reads ``fd`` (default: the standard input, when it is a terminal)."""

    def __init__(self, control: SessionControl, fd: int | None = None) -> None:
        self.control = control
        self.fd = _stdin_fd() if fd is None else fd
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._saved: Any = None

    @property
    def on_terminal(self) -> bool:
        """True when the input is a terminal (the keys can be read)."""
        return self.fd is not None and os.isatty(self.fd)

    @property
    def active(self) -> bool:
        """True when the keys are read (the input is a terminal)."""
        return self._thread is not None

    def start(self, view: SessionView | None = None) -> None:
        """Put the terminal in cbreak mode and start reading."""
        if self.fd is None or not os.isatty(self.fd):
            return
        import termios
        import tty

        with contextlib.suppress(termios.error):
            self._saved = termios.tcgetattr(self.fd)
            tty.setcbreak(self.fd)
        self._thread = threading.Thread(target=self._read, name="estop-key", daemon=True)
        self._thread.start()

    def tick(self, view: SessionView) -> None:
        """Nothing: the keys are read in their own thread."""

    def close(self, view: SessionView | None = None, result: SessionResult | None = None) -> None:
        """Stop reading and restore the terminal."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)
            self._thread = None
        if self._saved is not None and self.fd is not None:
            import termios

            with contextlib.suppress(termios.error):
                termios.tcsetattr(self.fd, termios.TCSADRAIN, self._saved)
            self._saved = None

    def _read(self) -> None:
        assert self.fd is not None
        while not self._stop.is_set():
            ready, _, _ = select.select([self.fd], [], [], POLL_S)
            if not ready:
                continue
            try:
                data = os.read(self.fd, 32)
            except OSError:
                return
            if not data:
                return
            if any(byte in KEYS for byte in data):
                self.control.request_estop("the E key in the terminal")


def _stdin_fd() -> int | None:
    """The standard input's descriptor, None when there is none (closed, or replaced by
    an object without one, as pytest does)."""
    try:
        return None if sys.stdin is None else sys.stdin.fileno()
    except (AttributeError, ValueError, io.UnsupportedOperation):
        return None
