"""``floorbot``: the command line.

Every subcommand lives in its own module of this package and exposes
``register(subparsers)``, which adds its parser and sets ``handler`` (a function taking
the parsed arguments and returning an exit status). Errors a user can cause arrive as
:class:`floorbot.errors.FloorbotError` and are printed as one clear message, never a
traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from rich.console import Console
from rich.markup import escape

from floorbot import __version__
from floorbot.cli import calibrate, clean, flash, motor_test, segment, sim_uno, status, worlds
from floorbot.cli import map as map_command
from floorbot.errors import FloorbotError

SUBCOMMANDS = (
    clean, map_command, calibrate, worlds, status, motor_test, flash, segment, sim_uno,
)  # fmt: skip

DESCRIPTION = """\
floorbot: a camera-guided robot vacuum on an Arduino Uno.

Run a simulated cleaning session (no robot needed):
  floorbot clean --sim
Map the simulated home first, then clean with the map:
  floorbot map --sim --out home.yaml
  floorbot clean --sim --map home.yaml
Bring up the robot (docs/hardware.md):
  floorbot flash --port /dev/ttyACM0
  floorbot status --port /dev/ttyACM0
  floorbot motor-test --port /dev/ttyACM0
Calibrate the camera and the robot (docs/calibration.md):
  floorbot calibrate all --port /dev/ttyACM0 --camera 0
Clean on the robot; or try it all without one (the real firmware in simavr, footage):
  floorbot clean --port /dev/ttyACM0 --camera 0
  floorbot sim-uno          (prints PORT /dev/pts/N)
  floorbot clean --port /dev/pts/N --camera footage.mp4
"""


def build_parser() -> argparse.ArgumentParser:
    """The parser with every subcommand."""
    parser = argparse.ArgumentParser(
        prog="floorbot",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"floorbot {__version__}")
    subparsers = parser.add_subparsers(title="commands", metavar="COMMAND", required=True)
    for module in SUBCOMMANDS:
        module.register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    err = Console(stderr=True)
    try:
        status: int = args.handler(args)
    except FloorbotError as exc:
        # escaped: messages hold brackets ("[deg]") that rich would read as markup
        err.print(
            f"[bold red]floorbot: error:[/] {escape(str(exc))}", highlight=False, soft_wrap=True
        )
        return exc.exit_code
    except KeyboardInterrupt:
        err.print("floorbot: interrupted")
        return 130
    return status


if __name__ == "__main__":
    sys.exit(main())
