"""``floorbot sim-uno``: the real Uno firmware in simavr, on a serial port of its own.

The firmware ELF built for the ATmega328P (``tools/pio-offline run -e uno_sim_offline``)
runs in simavr, its UART on a pseudo-terminal that opens like the Uno's USB port. The
first line printed is ``PORT <path>``; then it serves until Ctrl-C or SIGTERM. With it,
``floorbot clean --port <path> --camera footage.mp4`` is a dry run of the whole hardware
path: the serial link, the firmware's own protocol, watchdog and ramps, the camera
pipeline on recorded footage, the run record. The wheels do not turn (the board drives
no motors), so what the camera shows does not follow the commands.
"""

from __future__ import annotations

import argparse
import signal
import sys
import time
from pathlib import Path
from typing import Any

from floorbot.errors import FloorbotError
from floorbot.sim.board.simavr import BoardSample, SimavrUno

POLL_S = 0.1  # [s] how often the board is looked at


def register(subparsers: Any) -> None:
    """Add the ``sim-uno`` subcommand."""
    parser = subparsers.add_parser(
        "sim-uno",
        help="run the real Uno firmware in simavr on a serial port (a robot for dry runs)",
        description="Run the Uno firmware, as built for the ATmega328P, in the simavr "
        "simulator with its serial port on a pseudo-terminal. Prints `PORT <path>` first, "
        "then serves until Ctrl-C. Try the whole robot path without a robot: "
        "`floorbot clean --port <path> --camera footage.mp4`.",
    )
    parser.add_argument(
        "--elf", type=Path, metavar="FILE", help="the firmware ELF (default: the uno_sim build)"
    )
    parser.add_argument(
        "--outputs",
        action="store_true",
        help="print the motor outputs and the servo angle whenever they change",
    )
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Serve the simulated Uno until interrupted; 0 then, 1 if simavr stopped by itself."""
    if args.elf is not None and not args.elf.is_file():
        raise FloorbotError(f"--elf {args.elf}: no such file (a firmware ELF for the Uno)")

    def stop(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    # both explicitly: a process started in the background may have inherited SIGINT
    # ignored, and must still stop on it
    previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        with SimavrUno(args.elf) as board:
            print(f"PORT {board.port}", flush=True)
            print(f"the Uno firmware runs in simavr ({board.elf.name}); clean with it: "
                  f"floorbot clean --port {board.port} --camera FOOTAGE; Ctrl-C stops it",
                  file=sys.stderr, flush=True)  # fmt: skip
            return _serve(board, args.outputs)
    except KeyboardInterrupt:
        return 0
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _serve(board: SimavrUno, outputs: bool) -> int:
    shown: BoardSample | None = None
    while board.running:
        time.sleep(POLL_S)
        latest = board.latest()
        if outputs and latest is not None and latest != shown:
            same = shown is not None and (shown.motors, shown.servo_deg) == (
                latest.motors, latest.servo_deg
            )  # fmt: skip
            if not same:
                motors = " ".join(f"M{i + 1} {v:+4d}" for i, v in enumerate(latest.motors))
                print(f"t {latest.avr_time_s:9.3f} s  {motors}  servo {latest.servo_deg:3d}°",
                      flush=True)  # fmt: skip
            shown = latest
    raise FloorbotError("simavr stopped by itself (is the firmware ELF an uno_sim build?)")
