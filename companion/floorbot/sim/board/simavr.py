"""The real Uno firmware ELF (PlatformIO env ``uno_sim``) running in simavr, as a test
double of the board: its UART0 is a pseudo-terminal that pyserial opens like the Uno's
USB port, and the harness (firmware/simavr/uno_harness.c) reports what the simulated
motor shield and servo are driven with.

simavr runs paced to the wall clock, so this double is for tests and benchmarks that talk
to it in real time (with :class:`floorbot.clock.WallClock`).
"""

from __future__ import annotations

import shutil
import subprocess
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from floorbot.errors import FloorbotError

REPO_ROOT = Path(__file__).resolve().parents[4]
HARNESS_SOURCE = REPO_ROOT / "firmware" / "simavr" / "uno_harness.c"
HARNESS_BINARY = REPO_ROOT / "build" / "simavr" / "uno_harness"
ELF_CANDIDATES = (
    REPO_ROOT / ".pio" / "offline" / "uno_sim_offline" / "firmware.elf",  # tools/pio-offline
    REPO_ROOT / ".pio" / "build" / "uno_sim" / "firmware.elf",  # pio run -e uno_sim
)


class SimavrUnavailable(FloorbotError):  # noqa: N818 (reads as a state, like PortGone)
    """simavr, its development files or the uno_sim ELF are missing."""


@dataclass(frozen=True)
class BoardSample:
    """The outputs of the simulated board at one moment.

    Attributes:
        avr_time_s: [s] the AVR's own time since reset (cycle count / 16 MHz).
        wall_time_s: [s] time.monotonic() when the harness reported it.
        motors: ports M1..M4, -255..255 (+ = FORWARD).
        servo_deg: [deg]
    """

    avr_time_s: float
    wall_time_s: float
    motors: tuple[int, int, int, int]
    servo_deg: int


@dataclass(frozen=True)
class LineSample:
    """The serial line into the board's UART, as the harness counts it (bytes since start).

    Attributes:
        avr_time_s: [s] AVR time of the count; for a frame's 0x00, when the firmware could
            first read it.
        wall_time_s: [s] time.monotonic() when the harness reported it.
        delivered: bytes the UART received.
        overrun: bytes lost because the UART's 2-byte FIFO and shift register were full
            (what a real ATmega328P loses when its firmware does not read in time).
        refused: bytes that arrived while the receiver was off (before Serial.begin()).
    """

    avr_time_s: float
    wall_time_s: float
    delivered: int
    overrun: int
    refused: int


LINE_SAMPLES_KEPT = 100_000  # [samples] the newest line counts kept (one per frame)


def build_harness() -> Path:
    """Compile the harness if it is missing or older than its source; returns its path."""
    if HARNESS_BINARY.exists() and HARNESS_BINARY.stat().st_mtime >= HARNESS_SOURCE.stat().st_mtime:
        return HARNESS_BINARY
    cc = shutil.which("cc") or shutil.which("gcc")
    pkg_config = shutil.which("pkg-config")
    if cc is None or pkg_config is None:
        raise SimavrUnavailable("building the simavr harness needs a C compiler and pkg-config")
    flags = subprocess.run(
        [pkg_config, "--cflags", "--libs", "simavr"],
        capture_output=True,
        text=True,
        check=False,
    )
    if flags.returncode != 0:
        raise SimavrUnavailable(
            "simavr's development files are missing: apt-get install simavr libsimavr-dev "
            "libelf-dev pkg-config"
        )
    HARNESS_BINARY.parent.mkdir(parents=True, exist_ok=True)
    cmd = [
        cc,
        "-O2",
        "-Wall",
        "-Wextra",
        str(HARNESS_SOURCE),
        "-o",
        str(HARNESS_BINARY),
        *flags.stdout.split(),
        "-lelf",
        "-lpthread",
        "-lutil",
    ]
    result = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if result.returncode != 0:
        raise SimavrUnavailable(f"the simavr harness does not build:\n{result.stderr}")
    return HARNESS_BINARY


def find_elf() -> Path:
    """The newest uno_sim firmware ELF, built by tools/pio-offline or pio."""
    found = [p for p in ELF_CANDIDATES if p.exists()]
    if not found:
        raise SimavrUnavailable(
            "no uno_sim firmware ELF: build it with `tools/pio-offline run -e uno_sim_offline` "
            "(or `pio run -e uno_sim` online)"
        )
    return max(found, key=lambda p: p.stat().st_mtime)


class SimavrUno:
    """A running simavr with the firmware; use as a context manager.

    Args:
        elf: the firmware (default: :func:`find_elf`).
    """

    def __init__(self, elf: Path | None = None) -> None:
        harness = build_harness()
        self.elf = elf or find_elf()
        self._proc = subprocess.Popen(
            [str(harness), str(self.elf)],
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
        )
        assert self._proc.stdout is not None
        first = self._proc.stdout.readline().split()
        if len(first) != 2 or first[0] != "PTY":
            self.close()
            raise SimavrUnavailable(f"the simavr harness did not start: {' '.join(first)!r}")
        self.port = first[1]
        self._samples: list[BoardSample] = []
        self._line: deque[LineSample] = deque(maxlen=LINE_SAMPLES_KEPT)
        self._lock = threading.Condition()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self._proc.stdout is not None
        for line in self._proc.stdout:
            fields = line.split()
            if len(fields) == 7 and fields[0] == "IO":
                sample = BoardSample(
                    avr_time_s=int(fields[1]) / 1e6,
                    wall_time_s=time.monotonic(),
                    motors=(int(fields[2]), int(fields[3]), int(fields[4]), int(fields[5])),
                    servo_deg=int(fields[6]),
                )
                with self._lock:
                    self._samples.append(sample)
                    self._lock.notify_all()
            elif len(fields) == 5 and fields[0] == "RX":
                line_sample = LineSample(
                    avr_time_s=int(fields[1]) / 1e6,
                    wall_time_s=time.monotonic(),
                    delivered=int(fields[2]),
                    overrun=int(fields[3]),
                    refused=int(fields[4]),
                )
                with self._lock:
                    self._line.append(line_sample)

    @property
    def samples(self) -> list[BoardSample]:
        """Every output change reported so far, oldest first."""
        with self._lock:
            return list(self._samples)

    @property
    def line_samples(self) -> list[LineSample]:
        """The line's counts after each frame's 0x00 and each loss, oldest first (the
        newest LINE_SAMPLES_KEPT)."""
        with self._lock:
            return list(self._line)

    def line(self) -> LineSample | None:
        """The line's latest counts (None before the first)."""
        with self._lock:
            return self._line[-1] if self._line else None

    def latest(self) -> BoardSample | None:
        """The outputs now (None before the firmware wrote any)."""
        with self._lock:
            return self._samples[-1] if self._samples else None

    def wait_for(
        self, predicate: Callable[[BoardSample], bool], timeout_s: float
    ) -> BoardSample | None:
        """The first sample (already seen or coming) that satisfies ``predicate`` within
        ``timeout_s`` [s] of wall time, or None."""
        deadline = time.monotonic() + timeout_s
        seen = 0
        with self._lock:
            while True:
                for sample in self._samples[seen:]:
                    if predicate(sample):
                        return sample
                seen = len(self._samples)
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return None
                self._lock.wait(remaining)

    @property
    def running(self) -> bool:
        """True while simavr runs."""
        return self._proc.poll() is None

    def close(self) -> None:
        """Stop simavr."""
        if self._proc.poll() is None:
            self._proc.terminate()
            try:
                self._proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self._proc.kill()

    def __enter__(self) -> SimavrUno:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
