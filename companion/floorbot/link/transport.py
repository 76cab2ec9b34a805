"""Byte transports under the Robot: the serial port, and an in-memory pair for tests.

A :class:`Transport` moves raw bytes and nothing else (framing is
:mod:`floorbot.link.framing`'s job). Reads never block, so the Robot paces itself with its
injected clock; a transport whose device disappeared raises :class:`PortGone`.
"""

from __future__ import annotations

import contextlib
import errno
from collections import deque
from typing import Protocol

import serial

from floorbot.errors import LinkError

BAUD_RATE = 115200  # [baud], 8N1, docs/protocol.md
_READ_CHUNK = 4096  # [bytes] per read_available() call


class PortGone(LinkError):  # noqa: N818 (the name the project's API uses)
    """The serial device cannot be opened, or disappeared (unplugged, reset, claimed)."""


class Transport(Protocol):
    """A non-blocking, byte-oriented link to the firmware."""

    def write(self, data: bytes) -> None:
        """Send ``data`` (all of it). Raises PortGone when the device is gone."""
        ...

    def read_available(self) -> bytes:
        """Whatever bytes have arrived, b"" if none; never blocks. Raises PortGone."""
        ...

    def close(self) -> None:
        """Release the device; idempotent."""
        ...


def _open_failure(port: str, exc: Exception) -> PortGone:
    code = getattr(exc, "errno", None)
    if code in (errno.ENOENT, errno.ENODEV, errno.ENXIO):
        why = "no such device — is the Uno plugged in? (floorbot status --port ...)"
    elif code == errno.EACCES:
        why = "permission denied — add your user to the 'dialout' group and log in again"
    elif code == errno.EBUSY:
        why = "the port is busy — is a serial monitor or another floorbot using it?"
    elif code in (errno.ENOTTY, errno.EISDIR) or "Inappropriate ioctl" in str(exc):
        # pyserial wraps ENOTTY in "Could not configure port: (25, ...)" without an errno
        why = (
            "not a serial port (a file or another kind of device); the Uno shows up as "
            "/dev/ttyACM0 or /dev/ttyUSB0 (ls /dev/ttyACM* /dev/ttyUSB*)"
        )
    else:
        why = f"{exc} (floorbot status --port ...)"
    return PortGone(f"cannot open {port}: {why}")


class SerialTransport:
    """The Uno's USB serial port through pyserial: 115200 baud 8N1, no flow control.

    Opening flushes the receive buffer and sends a lone 0x00, which ends any partial frame
    the firmware holds (docs/protocol.md §1). Opening a real Uno usually resets it (DTR):
    the firmware answers only after its bootloader, up to ~2 s later, which the Robot's
    handshake window covers.

    Args:
        port: device path ("/dev/ttyACM0", "COM3") or a pyserial URL ("loop://").
        write_timeout_s: [s] a write that cannot finish in this time means the device has
            stopped reading; it raises PortGone.
    """

    def __init__(self, port: str, write_timeout_s: float = 0.5) -> None:
        self.port = port
        try:
            self._serial = serial.serial_for_url(
                port,
                baudrate=BAUD_RATE,
                bytesize=serial.EIGHTBITS,
                parity=serial.PARITY_NONE,
                stopbits=serial.STOPBITS_ONE,
                timeout=0,
                write_timeout=write_timeout_s,
                xonxoff=False,
                rtscts=False,
                dsrdtr=False,
            )
        except (serial.SerialException, OSError, ValueError) as exc:
            raise _open_failure(port, exc) from exc
        try:
            self._serial.reset_input_buffer()
        except (serial.SerialException, OSError) as exc:
            self._serial.close()
            raise self._gone(exc) from exc
        self.write(b"\x00")

    def _gone(self, exc: Exception) -> PortGone:
        return PortGone(f"lost the serial port {self.port}: {exc} — was the Uno unplugged?")

    def write(self, data: bytes) -> None:
        """Send ``data``; raises PortGone if the device is gone or stopped reading."""
        try:
            self._serial.write(data)
        except (serial.SerialException, OSError) as exc:
            raise self._gone(exc) from exc

    def read_available(self) -> bytes:
        """The bytes received so far (b"" if none), without blocking."""
        try:
            return bytes(self._serial.read(_READ_CHUNK))
        except (serial.SerialException, OSError) as exc:
            raise self._gone(exc) from exc

    def close(self) -> None:
        """Close the port; errors on closing a vanished device are ignored."""
        with contextlib.suppress(serial.SerialException, OSError):
            self._serial.close()


class LoopbackTransport:
    """One end of an in-memory byte pipe (see :func:`loopback_pair`).

    What one end writes, the other reads. Closing either end makes both raise PortGone,
    which is how a test pulls the cable.
    """

    def __init__(self, name: str, inbox: deque[bytes], outbox: deque[bytes]) -> None:
        self.name = name
        self._inbox = inbox
        self._outbox = outbox
        self._peer: LoopbackTransport | None = None
        self.closed = False

    def _check(self) -> None:
        peer_closed = self._peer is not None and self._peer.closed
        if self.closed or peer_closed:
            raise PortGone(f"loopback {self.name} is closed")

    def write(self, data: bytes) -> None:
        """Queue ``data`` for the other end."""
        self._check()
        if data:
            self._outbox.append(bytes(data))

    def read_available(self) -> bytes:
        """Everything the other end wrote since the last call."""
        self._check()
        data = b"".join(self._inbox)
        self._inbox.clear()
        return data

    def close(self) -> None:
        """Close both directions."""
        self.closed = True


def loopback_pair() -> tuple[LoopbackTransport, LoopbackTransport]:
    """Two connected ends: ("companion", "firmware")."""
    a_to_b: deque[bytes] = deque()
    b_to_a: deque[bytes] = deque()
    a = LoopbackTransport("companion", inbox=b_to_a, outbox=a_to_b)
    b = LoopbackTransport("firmware", inbox=a_to_b, outbox=b_to_a)
    a._peer, b._peer = b, a
    return a, b
