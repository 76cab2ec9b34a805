"""``floorbot flash``: build the firmware and upload it to the Uno with PlatformIO.

A thin wrapper around ``pio run -e uno -t upload`` run from the repository root (the
folder holding platformio.ini), so the firmware and this companion come from the same
checkout. PlatformIO's own output streams through unchanged.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
from pathlib import Path
from typing import Any

from rich.console import Console

from floorbot.errors import FloorbotError

PIO_INSTALL = "pip install platformio"
PROJECT_FILE = "platformio.ini"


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
    pio = shutil.which(command[0])
    if pio is None:
        raise FlashError(
            f"PlatformIO's `pio` is not on PATH; expected it installed: run "
            f"`{PIO_INSTALL}`, then `floorbot flash` again (or `cd {root} && "
            f"{' '.join(command)}`)"
        )
    console.print(f"$ {' '.join(command)}   (in {root})", markup=False, highlight=False)
    try:
        completed = subprocess.run([pio, *command[1:]], cwd=root, check=False)
    except OSError as exc:
        raise FlashError(f"cannot run {pio}: {exc.strerror or exc}") from exc
    if completed.returncode != 0:
        console.print(
            f"PlatformIO exited with status {completed.returncode}; is the Uno on "
            f"{port or 'a serial port'} and no serial monitor holding it?",
            markup=False,
            highlight=False,
        )
    return completed.returncode
