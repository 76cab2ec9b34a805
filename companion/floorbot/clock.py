"""Time as the rest of the package sees it: an injected :class:`Clock`, never ``time.*``.

On hardware the session uses :class:`WallClock`; the simulator provides a virtual clock
whose ``sleep`` advances the simulation, so code that waits through the clock runs the
same, deterministically, against the simulated robot.
"""

from __future__ import annotations

import time
from typing import Protocol


class Clock(Protocol):
    """A monotonic clock that can wait."""

    def now(self) -> float:
        """Monotonic time [s]; only differences are meaningful."""
        ...

    def sleep(self, seconds: float) -> None:
        """Let ``seconds`` [s] pass (a non-positive value returns at once)."""
        ...


class WallClock:
    """The real clock: ``time.monotonic`` and ``time.sleep``."""

    def now(self) -> float:
        """Monotonic wall time [s]."""
        return time.monotonic()

    def sleep(self, seconds: float) -> None:
        """Block the thread for ``seconds`` [s]."""
        if seconds > 0:
            time.sleep(seconds)
