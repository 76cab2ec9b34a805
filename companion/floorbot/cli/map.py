"""``floorbot map``: explore the home and save its map, for later cleans (``--map``).

The robot explores frontier after frontier (the coverage strategy's exploring phase,
localizing against the map as it builds it) until nothing reachable is left unseen, then
the map is written as a ROS map_server map: ``FILE`` (YAML) and a PGM beside it, plus a
PNG to look at. The map frame is where the robot started (in simulation, the world frame),
so ``floorbot clean --map FILE`` started from the same place knows where it is.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from rich.console import Console

from floorbot.cli.clean import load_calibration, load_profile, load_world
from floorbot.errors import FloorbotError
from floorbot.mapping.map_file import write_ros_map
from floorbot.session.plots import plot_robot_map
from floorbot.session.progress import ProgressLine
from floorbot.sim.run import SimRunConfig, simulate
from floorbot.sim.world.model import DEFAULT_WORLD


def register(subparsers: Any) -> None:
    """Add the ``map`` subcommand."""
    parser = subparsers.add_parser(
        "map",
        help="explore the home and save its map (--sim: the simulated home)",
        description="Drive around until every reachable part of the home has been seen, "
        "then save the map the robot built (ROS map_server YAML + PGM, and a PNG). Clean with "
        "it later: `floorbot clean --map FILE`.",
    )
    target = parser.add_mutually_exclusive_group(required=True)
    target.add_argument("--sim", action="store_true", help="map the simulated home")
    target.add_argument("--port", help="map with the robot on this serial port (not yet)")
    parser.add_argument(
        "--world",
        default=DEFAULT_WORLD,
        help=f"the simulated home: a shipped world (default {DEFAULT_WORLD}) or a world file",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of all randomness (default 0)")
    parser.add_argument("--duration", type=float, default=900.0, metavar="S",
                        help="the longest the exploration may take [s] (default 900)")  # fmt: skip
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("map.yaml"),
        metavar="FILE",
        help="the map to write (default map.yaml; .pgm and .png beside it)",
    )
    parser.add_argument("--profile", type=Path, metavar="FILE", help="robot profile")
    parser.add_argument("--calibration", type=Path, metavar="FILE", help="camera calibration")
    parser.add_argument(
        "--no-progress", action="store_true", help="no live progress line (for scripts)"
    )
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Explore and save the map."""
    if args.port is not None:
        raise FloorbotError(
            "`floorbot map --port` is not there yet: map with --sim, or clean on the robot, "
            "which explores and saves its map in the run folder"
        )
    if args.duration <= 0:
        raise FloorbotError(f"--duration must be positive, got {args.duration}")
    if args.out.suffix not in (".yaml", ".yml"):
        raise FloorbotError(f"--out {args.out}: expected a .yaml file name (the map's YAML)")
    if not args.out.parent.is_dir():
        raise FloorbotError(f"--out {args.out}: the folder {args.out.parent} does not exist")
    config = SimRunConfig(
        world=load_world(args.world), profile=load_profile(args.profile), seed=args.seed,
        duration_s=args.duration, calibration=load_calibration(args.calibration),
        explore_only=True,
    )  # fmt: skip
    monitors = [] if args.no_progress else [ProgressLine(args.duration)]
    result = simulate(config, monitors=monitors)
    nav = result.navigation
    assert nav is not None
    plan = nav.map.to_plan()
    pgm = write_ros_map(plan.occupancy, plan.resolution_m, (plan.origin_x_m, plan.origin_y_m),
                        args.out)  # fmt: skip
    png = args.out.with_suffix(".png")
    plot_robot_map(plan, nav.swept, [(b.pose.x_m, b.pose.y_m) for b in nav.trajectory], png)
    console = Console()
    known = float(((plan.occupancy >= 0).sum()) * plan.resolution_m**2)
    console.print(f"{result.outcome.reason}; {known:.1f} m² mapped in "
                  f"{result.sim.now_s - result.log.start_s:.0f} s", highlight=False)  # fmt: skip
    console.print(
        f"map: {args.out.resolve()} (+ {pgm.name}, {png.name})", soft_wrap=True, highlight=False
    )
    return 0 if result.outcome.completed else 1
