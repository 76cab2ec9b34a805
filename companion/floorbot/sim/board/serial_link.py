"""The simulated USB serial cable between the companion and the firmware in the loop.

Bytes travel at 115200 baud 8N1 (86.8 µs each, in each direction) and can be dropped or
corrupted at configured rates; the cable can be pulled for a while. Opening the port
resets the board, as opening an Uno's port does (DTR), and the firmware then answers only
after the bootloader's delay. Time is the simulator's: integer microseconds.

The companion end is a :class:`floorbot.link.transport.Transport`, so the same
:class:`floorbot.link.robot.Robot` talks to the simulated robot and to a real one.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from floorbot.link.transport import BAUD_RATE, PortGone
from floorbot.sim.board.firmware import HostFirmware

BYTE_US = 10 * 1_000_000 / BAUD_RATE  # [µs] one byte, 8N1: start + 8 data + stop bits


@dataclass(frozen=True)
class LinkFaults:
    """Faults injected on the cable (both directions).

    Attributes:
        byte_drop_rate: probability [0..1] that a byte is lost on the line.
        byte_corrupt_rate: probability [0..1] that a byte arrives with one bit flipped.
        unplug_at_s: [s] simulated time at which the cable is pulled; None = never.
        unplug_for_s: [s] how long it stays out.
        boot_delay_s: [s] after the port is opened (which resets the board) the
            bootloader runs and the firmware does not listen yet (Optiboot: ~0.5 s).
    """

    byte_drop_rate: float = 0.0
    byte_corrupt_rate: float = 0.0
    unplug_at_s: float | None = None
    unplug_for_s: float = 2.0
    boot_delay_s: float = 0.5

    def __post_init__(self) -> None:
        for name in ("byte_drop_rate", "byte_corrupt_rate"):
            rate = getattr(self, name)
            if not 0.0 <= rate <= 1.0:
                raise ValueError(f"{name} must be within 0..1, got {rate}")
        if self.unplug_for_s < 0 or self.boot_delay_s < 0:
            raise ValueError("unplug_for_s and boot_delay_s must not be negative")


@dataclass
class LineCounters:
    """What happened on one direction of the line."""

    sent: int = 0
    dropped: int = 0
    corrupted: int = 0


class _Line:
    """One direction of the UART: a byte occupies the line for BYTE_US."""

    def __init__(self, faults: LinkFaults, rng: np.random.Generator) -> None:
        self._faults = faults
        self._rng = rng
        self._queue: deque[tuple[float, int]] = deque()  # (arrival [µs], byte)
        self._free_at_us = 0.0
        self.counters = LineCounters()

    def send(self, now_us: float, data: bytes) -> None:
        f = self._faults
        for byte in data:
            self._free_at_us = max(self._free_at_us, now_us) + BYTE_US
            self.counters.sent += 1
            if f.byte_drop_rate and self._rng.random() < f.byte_drop_rate:
                self.counters.dropped += 1
                continue
            if f.byte_corrupt_rate and self._rng.random() < f.byte_corrupt_rate:
                byte ^= 1 << int(self._rng.integers(8))
                self.counters.corrupted += 1
            self._queue.append((self._free_at_us, byte))

    def next_arrival_us(self) -> float | None:
        return self._queue[0][0] if self._queue else None

    def take_until(self, t_us: float) -> bytes:
        out = bytearray()
        while self._queue and self._queue[0][0] <= t_us:
            out.append(self._queue.popleft()[1])
        return bytes(out)

    def clear(self) -> None:
        self._queue.clear()


class SimSerialLink:
    """The cable and the board end of it.

    Args:
        firmware: the firmware in the loop.
        faults: what goes wrong on the cable.
        rng: randomness for the faults (deterministic for a seed).
    """

    def __init__(
        self, firmware: HostFirmware, faults: LinkFaults, rng: np.random.Generator
    ) -> None:
        self.firmware = firmware
        self.faults = faults
        self.to_firmware = _Line(faults, rng)
        self.to_companion = _Line(faults, rng)
        self._now_us = 0
        self._listening_from_us = 0  # the firmware reads its UART from this time on
        self._port: SimSerialPort | None = None
        self.opens = 0

    @property
    def now_us(self) -> int:
        """[µs] the link's time, which is the simulator's."""
        return self._now_us

    def plugged(self, t_us: int | None = None) -> bool:
        """True when the cable is in at ``t_us`` (default: now)."""
        f = self.faults
        if f.unplug_at_s is None:
            return True
        t_s = (self._now_us if t_us is None else t_us) / 1e6
        return not f.unplug_at_s <= t_s < f.unplug_at_s + f.unplug_for_s

    def open_port(self) -> SimSerialPort:
        """Open the companion end, which resets the board (DTR); PortGone if unplugged."""
        if not self.plugged():
            raise PortGone("cannot open the simulated port: the cable is unplugged")
        if self._port is not None:
            self._port.closed = True
        self.to_firmware.clear()
        self.to_companion.clear()
        self.firmware.reset()
        self._listening_from_us = self._now_us + round(self.faults.boot_delay_s * 1e6)
        self.opens += 1
        self._port = SimSerialPort(self)
        return self._port

    def advance(self, t_us: int) -> None:
        """Move the line and the firmware to ``t_us`` [µs]: deliver bytes in arrival order
        at the millisecond passes of the firmware's main loop, and put what the firmware
        sends on the line back."""
        if t_us <= self._now_us:
            return
        if self._port is not None and not self.plugged(t_us):
            self._port.closed = True  # the cable is pulled: bytes in flight are lost
            self._port = None
            self.to_firmware.clear()
            self.to_companion.clear()
        fw = self.firmware
        target_ms = t_us // 1000
        while True:
            arrival = self.to_firmware.next_arrival_us()
            if arrival is None or arrival > target_ms * 1000:
                self._run_firmware(target_ms)
                break
            # The first main-loop pass at or after the byte's arrival reads it.
            pass_ms = math.ceil(arrival / 1000)
            self._run_firmware(pass_ms - 1)
            data = self.to_firmware.take_until(pass_ms * 1000)
            if pass_ms * 1000 >= self._listening_from_us:
                fw.receive(data)  # before that the bootloader eats them
            self._run_firmware(pass_ms)
        self._now_us = t_us

    def _run_firmware(self, until_ms: int) -> None:
        if until_ms <= self.firmware.now_ms:
            return
        self.firmware.run_until(until_ms)
        sent = self.firmware.transmitted()
        if sent and self._port is not None and until_ms * 1000 >= self._listening_from_us:
            self.to_companion.send(until_ms * 1000, sent)

    def companion_receive(self) -> bytes:
        """Bytes that have reached the companion end by now."""
        return self.to_companion.take_until(self._now_us)


class SimSerialPort:
    """The companion's end of the simulated cable: a Transport."""

    def __init__(self, link: SimSerialLink) -> None:
        self._link = link
        self.closed = False

    def _check(self) -> None:
        if self.closed:
            raise PortGone("lost the simulated serial port: the cable was unplugged")

    def write(self, data: bytes) -> None:
        """Put ``data`` on the line towards the firmware."""
        self._check()
        self._link.to_firmware.send(self._link.now_us, data)

    def read_available(self) -> bytes:
        """The bytes that have arrived from the firmware."""
        self._check()
        return self._link.companion_receive()

    def close(self) -> None:
        """Close the port (the cable stays in)."""
        self.closed = True
