"""``floorbot flash``: build the firmware and upload it to the Uno with PlatformIO.

A thin wrapper around ``pio run -e uno -t upload`` run from the repository root (the
folder holding platformio.ini), so the firmware and this companion come from the same
checkout. PlatformIO's own output streams through unchanged; it is also kept, so a failure
is explained by what failed: PlatformIO could not download its platform or libraries (no
internet, or its registry unreachable: the port has nothing to do with it), or the upload
could not reach the Uno.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from collections import deque
from pathlib import Path
from typing import Any

from rich.console import Console

from floorbot.errors import FloorbotError

PIO_INSTALL = "pip install platformio"
PROJECT_FILE = "platformio.ini"
VENV_BIN = Path(sys.executable).parent
"""The folder of this Python's scripts: ``.venv/bin/floorbot flash`` finds ``.venv/bin/pio``
without an activated venv."""

# What PlatformIO prints when it cannot download what the build needs, lower case
DOWNLOAD_FAILURES = (
    "httpclienterror",
    "could not resolve",
    "name or service not known",
    "temporary failure in name resolution",
    "max retries exceeded",
    "connectionerror",
    "network is unreachable",
    "unknownpackageerror",
    "could not find the package",
    "internet",
)
# What avrdude and PlatformIO print when the upload cannot reach the board
UPLOAD_FAILURES = ("avrdude", "stk500", "could not open port", "permission denied", "ser_open")


class FlashError(FloorbotError):
    """The firmware cannot be flashed from here (no PlatformIO, no firmware sources)."""


def register(subparsers: Any) -> None:
    """Add the ``flash`` subcommand."""
    parser = subparsers.add_parser(
        "flash",
        help="build the firmware and upload it to the Uno (PlatformIO)",
        description="Build firmware/ for the Arduino Uno and upload it: runs "
        "`pio run -e uno -t upload` from the repository root, showing PlatformIO's output, "
        "and exits with its status. Needs PlatformIO (`pip install platformio`) and a clone "
        "of the floorbot repository.",
    )
    parser.add_argument(
        "--port",
        help="the Uno's serial port (/dev/ttyACM0, COM3); default: PlatformIO finds it",
    )
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Flash; the exit status is PlatformIO's."""
    return flash(args.port, Console())


def pio_arguments(port: str | None) -> list[str]:
    """The PlatformIO command line that builds and uploads the Uno firmware."""
    command = ["pio", "run", "-e", "uno", "-t", "upload"]
    if port is not None:
        command += ["--upload-port", port]
    return command


def find_repo_root(start: Path) -> Path:
    """The nearest folder at or above ``start`` that holds platformio.ini.

    Raises:
        FlashError: none does, e.g. floorbot was installed with pip rather than run from a
            clone of its repository.
    """
    for folder in (start, *start.parents):
        if (folder / PROJECT_FILE).is_file():
            return folder
    raise FlashError(
        f"cannot find the firmware: no {PROJECT_FILE} in {start} or any folder above it; "
        "expected floorbot to run from a clone of its repository (git clone it, then "
        "`pip install -e .` and `floorbot flash` inside the clone)"
    )


def flash(port: str | None, console: Console, start: Path | None = None) -> int:
    """Run PlatformIO's upload from the repository root above ``start``; its exit status.

    Args:
        port: upload port, None to let PlatformIO find the Uno.
        console: where the command line is announced (PlatformIO writes to the terminal).
        start: where the search for platformio.ini begins (default: this package's folder).

    Raises:
        FlashError: no repository root, or ``pio`` is not on PATH (the message says what to
            install and which command to run).
    """
    root = find_repo_root(start or Path(__file__).resolve().parent)
    command = pio_arguments(port)
    pio = find_pio()
    if pio is None:
        raise FlashError(
            f"PlatformIO's `pio` is not on PATH (nor in {VENV_BIN}); expected it installed: "
            f"run `{PIO_INSTALL}`, then `floorbot flash` again (or `cd {root} && "
            f"{' '.join(command)}`)"
        )
    console.print(f"$ {' '.join(command)}   (in {root})", markup=False, highlight=False)
    tail: deque[str] = deque(maxlen=400)
    try:
        with subprocess.Popen(
            [pio, *command[1:]],
            cwd=root,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            errors="replace",
        ) as proc:
            assert proc.stdout is not None
            for line in proc.stdout:
                sys.stdout.write(line)
                sys.stdout.flush()
                tail.append(line.lower())
        status = proc.returncode
    except OSError as exc:
        raise FlashError(f"cannot run {pio}: {exc.strerror or exc}") from exc
    if status != 0:
        console.print(f"PlatformIO exited with status {status}; {why_failed(tail, port)}",
                      markup=False, highlight=False)  # fmt: skip
    return status


def find_pio() -> str | None:
    """``pio`` on PATH, else the one beside this Python (an unactivated venv)."""
    found = shutil.which("pio")
    if found is not None:
        return found
    beside = VENV_BIN / "pio"
    return str(beside) if beside.is_file() else None


def why_failed(output: deque[str] | list[str], port: str | None) -> str:
    """One line on what PlatformIO's (lower-cased) output says went wrong."""
    text = "".join(output)
    if any(marker in text for marker in DOWNLOAD_FAILURES):
        return (
            "it could not download the Arduino platform or the libraries the build needs "
            "(no internet, or PlatformIO's registry unreachable; the Uno was not touched): "
            "run `floorbot flash` once where it is reachable, or build offline with "
            "tools/pio-offline (platformio-offline.ini)"
        )
    if any(marker in text for marker in UPLOAD_FAILURES):
        return (
            f"the upload could not reach the Uno: is it on {port or 'a serial port'} "
            "(--port), and no serial monitor or floorbot session holding it?"
        )
    return "its output above says why"
