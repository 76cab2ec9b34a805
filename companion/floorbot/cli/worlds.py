"""``floorbot worlds``: the worlds shipped with floorbot, for ``clean --sim --world``."""

from __future__ import annotations

import argparse
from typing import Any

from rich.console import Console
from rich.table import Table

from floorbot.sim.world.model import DEFAULT_WORLD, World, list_worlds


def register(subparsers: Any) -> None:
    """Add the ``worlds`` subcommand."""
    parser = subparsers.add_parser(
        "worlds",
        help="list the simulated worlds shipped with floorbot",
        description="List the worlds shipped with floorbot (use one with "
        "`floorbot clean --sim --world NAME`, or pass a world file instead).",
    )
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Print the table of shipped worlds."""
    del args
    table = Table(title="shipped worlds (docs/world-format.md for your own)")
    table.add_column("name")
    table.add_column("description")
    for name in list_worlds():
        world = World.named(name)
        label = f"{name} (default)" if name == DEFAULT_WORLD else name
        table.add_row(label, world.description)
    Console().print(table)
    return 0
