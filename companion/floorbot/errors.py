"""User-facing errors.

Every error a user can cause (a malformed file, a wrong port, a mismatched firmware)
is raised as a :class:`FloorbotError` subclass whose message says what was wrong, where,
and what was expected. The CLI prints that message and exits non-zero, never a traceback.
"""

from __future__ import annotations

from pathlib import Path


class FloorbotError(Exception):
    """Base class of every error meant to be read by a user."""

    exit_code: int = 2


class FileFormatError(FloorbotError):
    """A data or config file does not match its documented format.

    Args:
        path: the file that was read.
        key: dotted path of the offending key inside the file ("furniture[2].size"),
            or "" when the problem is the file as a whole.
        expected: what the key should hold.
        found: what was found instead (optional).
    """

    def __init__(self, path: str | Path, key: str, expected: str, found: object = None) -> None:
        self.path = str(path)
        self.key = key
        self.expected = expected
        self.found = found
        where = f"{self.path}: {key}" if key else self.path
        message = f"{where}: expected {expected}"
        if found is not None:
            message += f", found {found!r}"
        super().__init__(message)


class LinkError(FloorbotError):
    """The serial link to the firmware failed (port, handshake, timeouts)."""

    exit_code = 3


class FirmwareMismatchError(LinkError):
    """The firmware speaks another protocol version than this companion."""


class HardwareFaultError(FloorbotError):
    """A fault on the robot side (link lost, camera lost) that stopped the session."""

    exit_code = 4
