#!/usr/bin/env python3
"""Coverage planners side by side: Dijkstra coverage (seed 002), boustrophedon, wavefront,
Spiral-STC, on the shipped worlds and the real floor plans in shared/data/maps (IPA
office/lab plans, the Willow Garage office, the LSE arena), in two settings:

- ``ipa``: ipa_coverage_planning's evaluation: 0.05 m map cells, a round 0.6 m robot
  (0.3 m radius), 0.3 m coverage radius (a 0.6 m strip), 0.3 m/s, 0.52 rad/s, turns above
  30°, execution time = L/v + Σ|Δθ|/ω; no margins;
- ``floorbot``: our robot: 0.26 x 0.18 m footprint, 0.16 m cleaning width, its profile's
  speeds, 0.02 m turn margin, 0.015 m edge margin; the shipped worlds rasterized at 0.02 m,
  the real plans at their own 0.05 m.

One table per setting (floorbot.planning.metrics says what each column is: ``cov %`` of
the reachable free area, every free cell the strip could sweep from a centre with the
robot's inscribed radius of clearance, the simulator's definition), then the replanning
times on the apartment, the planning time of a 100k-cell grid, and which goals are met.
``dijkstra`` is the whole plan (lanes, then the edge pass), ``dijkstra lanes`` its lanes
alone; the comparison planners have no edge pass.

    .venv/bin/python bench/coverage_planners.py [--setting ipa floorbot] [--maps NAME ...]
        [--planners NAME ...] [--plots FOLDER] [--skip-timing]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from floorbot.geometry import Pose2D
from floorbot.mapping.map_file import OCCUPIED, plan_from_image, plan_from_ros_map
from floorbot.planning.body import BodyModel
from floorbot.planning.boustrophedon import plan_boustrophedon
from floorbot.planning.coverage_grid import CoverageGrid, build_coverage_grid, clearance_field
from floorbot.planning.dijkstra_coverage import plan_coverage, replan_coverage
from floorbot.planning.grid_frame import GridFrame
from floorbot.planning.metrics import Motion, PlanMetrics, plan_metrics, reachable_free_area
from floorbot.planning.plan import CoveragePlan
from floorbot.planning.spiral_stc import plan_spiral_stc
from floorbot.planning.wavefront import plan_wavefront
from floorbot.robot_profile import RobotProfile
from floorbot.sim.world.model import World
from floorbot.sim.world.raster import rasterize_world

IPA_MAPS = (
    "lab_ipa_furnitures",
    "office_a_furnitures",
    "lab_a_scan_furnitures",
    "Freiburg52_scan_furnitures",
)
WORLDS = ("apartment", "empty_room", "corridor", "table_legs")
ROBOT_HEIGHT_M = 0.12


def _maps_folder() -> Path:
    """shared/data/maps beside the repository (or a worktree's parents), or $FLOORBOT_MAPS."""
    if "FLOORBOT_MAPS" in os.environ:
        return Path(os.environ["FLOORBOT_MAPS"])
    for parent in Path(__file__).resolve().parents:
        candidate = parent / "shared" / "data" / "maps"
        if candidate.is_dir():
            return candidate
    return Path("/work/shared/data/maps")


MAPS = _maps_folder()


@dataclass(frozen=True)
class MapCase:
    """One map: its occupancy grid, frame and start pose."""

    name: str
    occupancy: NDArray[np.int8]
    frame: GridFrame
    start: Pose2D


@dataclass(frozen=True)
class Setting:
    """One evaluation setting: the body, the speeds, the reachable area's centre clearance
    [m] and the resolution [m] the shipped worlds are rasterized at."""

    name: str
    body: BodyModel
    motion: Motion
    centre_clearance_m: float
    world_resolution_m: float


def settings() -> dict[str, Setting]:
    """The two settings (see the module doc)."""
    profile = RobotProfile()
    motion = profile.motion
    return {
        "ipa": Setting("ipa", BodyModel.disc(0.3, 0.6), Motion(0.3, 0.52), 0.3, 0.05),
        "floorbot": Setting(
            "floorbot",
            BodyModel.from_profile(profile),
            Motion(motion.forward_m_s_at_full, motion.spin_left_rad_s_at_full),
            profile.footprint.inscribed_radius_m,
            0.02,
        ),
    }


def open_start(occupancy: NDArray[np.int8], frame: GridFrame) -> Pose2D:
    """The free cell farthest from any obstacle, facing +x (a start in open floor)."""
    clearance = clearance_field(occupancy != 0, frame.resolution_m)
    row, col = np.unravel_index(int(np.argmax(clearance)), clearance.shape)
    x, y = frame.to_map(frame.fine_centre(row, col))
    return Pose2D(float(x), float(y), 0.0)


def world_case(name: str, resolution_m: float, *, own_start: bool = True) -> MapCase:
    """A shipped world rasterized at ``resolution_m`` [m]: what blocks the robot, occupied;
    starting at the world's start (made for our robot), else in the most open spot."""
    world = World.named(name)
    raster = rasterize_world(world, resolution_m)
    occupancy = np.where(raster.blocking_mask(ROBOT_HEIGHT_M), OCCUPIED, 0).astype(np.int8)
    frame = GridFrame(resolution_m, raster.origin_x_m, raster.origin_y_m)
    start = world.start if own_start else open_start(occupancy, frame)
    return MapCase(name, occupancy, frame, start)


def file_cases() -> list[MapCase]:
    """The real floor plans (0.05 m per pixel), read where they are."""
    cases = []
    paths = [(name, MAPS / "ipa" / f"{name}.png") for name in IPA_MAPS]
    paths.append(
        (
            "willow_garage",
            MAPS / "willow_garage" / "navigation_stage_stage_config_maps_willow-full-0.05.pgm",
        )
    )
    for name, path in paths:
        if path.exists():
            plan = plan_from_image(path, resolution_m=0.05)
            frame = GridFrame.of_plan(plan)
            cases.append(MapCase(name, plan.occupancy, frame, open_start(plan.occupancy, frame)))
    lse = MAPS / "willow_garage" / "roomba_stage_maps_lse_arena.yaml"
    if lse.exists():
        plan = plan_from_ros_map(lse, MAPS / "willow_garage" / "roomba_stage_maps_lse_arena.pgm")
        frame = GridFrame.of_plan(plan)
        cases.append(MapCase("lse_arena", plan.occupancy, frame, open_start(plan.occupancy, frame)))
    return cases


Planner = Callable[[CoverageGrid, Pose2D], CoveragePlan]


def planners() -> dict[str, Planner]:
    """Every planner by name."""
    return {
        "dijkstra": lambda grid, start: plan_coverage(grid, start),
        "dijkstra lanes": lambda grid, start: plan_coverage(grid, start, edge_pass=False),
        "boustrophedon": plan_boustrophedon,
        "wavefront": plan_wavefront,
        "spiral-stc": plan_spiral_stc,
    }


COLUMNS = (
    ("map", "<26"),
    ("planner", "<14"),
    ("cells", ">6"),
    ("cov %", ">6"),
    ("path m", ">7"),
    ("LB m", ">7"),
    ("L/LB", ">5"),
    ("turns", ">5"),
    ("rot rad", ">7"),
    ("exec min", ">8"),
    ("revis %", ">7"),
    ("grid ms", ">7"),
    ("plan ms", ">7"),
)


def row(values: list[str]) -> str:
    """One table row, aligned like the header."""
    return " ".join(f"{v:{spec}}" for v, (_, spec) in zip(values, COLUMNS, strict=True))


def run_setting(
    setting: Setting, cases: list[MapCase], chosen: list[str], plots: Path | None
) -> dict[tuple[str, str], PlanMetrics]:
    """Print the table of one setting; return the metrics by (map, planner)."""
    body, motion = setting.body, setting.motion
    shape = "round" if body.round_body else "rectangle"
    print(
        f"\nsetting {setting.name}: body {body.length_m:g} x {body.width_m:g} m {shape}, "
        f"strip {body.cleaning_width_m:g} m, v {motion.speed_m_s:g} m/s, "
        f"w {motion.turn_rate_rad_s:g} rad/s"
    )
    header = row([name for name, _ in COLUMNS])
    print(header)
    print("-" * len(header))
    every = planners()
    results = {}
    for case in cases:
        t0 = time.perf_counter()
        grid = build_coverage_grid(case.occupancy, case.frame, body)
        grid_ms = 1000.0 * (time.perf_counter() - t0)
        reachable = reachable_free_area(
            case.occupancy != 0, case.frame, case.start, setting.centre_clearance_m,
            body.cleaning_width_m,
        )  # fmt: skip
        for name in chosen:
            t0 = time.perf_counter()
            plan = every[name](grid, case.start)
            plan_ms = 1000.0 * (time.perf_counter() - t0)
            m = plan_metrics(plan, case.frame, reachable, body.cleaning_width_m, motion)
            results[(case.name, name)] = m
            values = [
                case.name, name, f"{int(grid.traversable.sum())}", f"{m.covered_pct:.1f}",
                f"{m.path_m:.1f}", f"{m.lower_bound_m:.1f}", f"{m.path_ratio:.2f}", f"{m.turns}",
                f"{m.rotation_rad:.0f}", f"{m.execution_s / 60:.1f}", f"{m.revisit_pct:.1f}",
                f"{grid_ms:.0f}", f"{plan_ms:.0f}",
            ]  # fmt: skip
            print(row(values))
            if plots is not None:
                from coverage_plots import save_plan_png

                name_part = name.replace(" ", "_")
                save_plan_png(
                    plots / f"{setting.name}_{case.name}_{name_part}.png", grid, plan, reachable
                )
    return results


def median_ms(run: Callable[[], object], repeat: int = 5) -> float:
    """Median wall time [ms] of ``repeat`` calls."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        run()
        times.append(1000.0 * (time.perf_counter() - t0))
    return statistics.median(times)


def replanning(setting: Setting) -> tuple[float, float, float]:
    """Replanning on the apartment after a third of its lanes: (lanes replan on a grid with a
    new box [ms], grid rebuild for the box [ms], replan after cells proved unreachable
    [ms])."""
    case = world_case("apartment", setting.world_resolution_m)
    grid = build_coverage_grid(case.occupancy, case.frame, setting.body)
    plan = plan_coverage(grid, case.start, edge_pass=False)
    cells = plan.cells()
    done = cells[: len(cells) // 3]
    covered = np.zeros(grid.shape, dtype=np.bool_)
    for i, j in done:
        covered[i, j] = True
    u, v = grid.anchor_uv[done[-1]]
    x, y = case.frame.to_map(np.array([u, v]))
    pose = Pose2D(float(x), float(y), 0.0)
    # a 0.4 m box turns up 0.6 m ahead of the robot (in the part not cleaned yet)
    occupancy = case.occupancy.copy()
    row_col = case.frame.fine_cell(case.frame.to_grid(np.array([x + 0.6, y])))
    r, c = int(row_col[0]), int(row_col[1])
    half = int(0.2 / case.frame.resolution_m)
    occupancy[r - half : r + half, c - half : c + half] = OCCUPIED
    rebuild_ms = median_ms(lambda: build_coverage_grid(occupancy, case.frame, setting.body))
    new_grid = build_coverage_grid(occupancy, case.frame, setting.body)
    replan_ms = median_ms(lambda: replan_coverage(new_grid, pose, covered, edge_pass=False))
    gone = np.zeros(grid.shape, dtype=np.bool_)
    gi, gj = grid.cell_of_uv(np.array([u + 0.48, v]))
    gone[int(gi) - 1 : int(gi) + 2, int(gj) - 1 : int(gj) + 2] = True

    def unreachable() -> None:
        replan_coverage(grid.without_cells(gone), pose, covered, edge_pass=False)

    return replan_ms, rebuild_ms, median_ms(unreachable)


def large_grid(setting: Setting) -> tuple[int, float, float]:
    """The IPA office_a plan at 0.115 m cells (~100k cells): (cells, grid build [ms],
    lanes plan [ms])."""
    case = next(c for c in file_cases() if c.name == "office_a_furnitures")
    body = dataclasses.replace(setting.body, cleaning_width_m=0.115)
    t0 = time.perf_counter()
    grid = build_coverage_grid(case.occupancy, case.frame, body)
    grid_ms = 1000.0 * (time.perf_counter() - t0)
    t0 = time.perf_counter()
    plan_coverage(grid, case.start, edge_pass=False)
    plan_ms = 1000.0 * (time.perf_counter() - t0)
    return int(grid.traversable.sum()), grid_ms, plan_ms


def goals(results: dict[str, dict[tuple[str, str], PlanMetrics]]) -> None:
    """Print each goal per setting, met or missed."""
    print("\ngoals (dijkstra = lanes + edge pass):")
    for setting, table in results.items():
        maps = sorted({m for m, _ in table})
        for planner in ("dijkstra", "dijkstra lanes"):
            got = [(m, table[(m, planner)]) for m in maps if (m, planner) in table]
            if not got:
                continue
            low = min(got, key=lambda item: item[1].covered_pct)
            high = max(got, key=lambda item: item[1].path_ratio)
            with_b = [m for m, _ in got if (m, "boustrophedon") in table]
            fewer = [
                m for m, v in got if m in with_b and v.turns < table[(m, "boustrophedon")].turns
            ]
            cov_ok = "met" if low[1].covered_pct >= 99 else "missed"
            ratio_ok = "met" if high[1].path_ratio <= 1.10 else "missed"
            print(f"  {setting:<8} {planner:<14} >= 99 % covered: {cov_ok} "
                  f"(lowest {low[1].covered_pct:.1f} % on {low[0]}); path <= 1.10 LB: {ratio_ok} "
                  f"(highest {high[1].path_ratio:.2f} on {high[0]}); "
                  f"fewer turns than boustrophedon: {len(fewer)} of {len(with_b)}")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--setting", nargs="+", default=["ipa", "floorbot"], choices=["ipa", "floorbot"]
    )
    parser.add_argument("--maps", nargs="+", default=None, help="map names (default: all)")
    parser.add_argument("--planners", nargs="+", default=list(planners()), choices=list(planners()))
    parser.add_argument("--plots", type=Path, default=None, help="folder for plan PNGs")
    parser.add_argument("--skip-timing", action="store_true", help="no replanning / 100k-cell runs")
    args = parser.parse_args()
    if args.plots is not None:
        args.plots.mkdir(parents=True, exist_ok=True)
    print(f"maps from {MAPS}")
    every = settings()
    files = file_cases()
    results = {}
    for name in args.setting:
        setting = every[name]
        # the worlds' starts are for our robot: the 0.6 m one starts in their most open spot
        own = setting.name == "floorbot"
        cases = [world_case(w, setting.world_resolution_m, own_start=own) for w in WORLDS]
        cases += files
        if args.maps:
            cases = [c for c in cases if c.name in args.maps]
        results[name] = run_setting(setting, cases, args.planners, args.plots)
    if "dijkstra" in args.planners or "dijkstra lanes" in args.planners:
        goals(results)
    if args.skip_timing:
        return
    ours = every["floorbot"]
    replan_ms, rebuild_ms, unreachable_ms = replanning(ours)
    print(
        "\nreplanning on the apartment (floorbot setting, after a third of the lanes, median of 5):"
    )
    print(f"  lanes replan on the grid with a new 0.4 m box: {replan_ms:.0f} ms "
          f"(goal <= 50 ms: {'met' if replan_ms <= 50 else 'missed'})")  # fmt: skip
    print(f"  rebuilding the grid for that box:              {rebuild_ms:.0f} ms")
    print(f"  replan after 9 cells proved unreachable:       {unreachable_ms:.0f} ms "
          "(grid.without_cells + replan)")  # fmt: skip
    cells, grid_ms, plan_ms = large_grid(ours)
    verdict = "met" if plan_ms <= 1000 else "missed"
    print(f"\nlarge grid: IPA office_a at 0.115 m cells, {cells} cells: grid {grid_ms:.0f} ms, "
          f"lanes plan {plan_ms:.0f} ms (goal <= 1 s: {verdict})")  # fmt: skip


if __name__ == "__main__":
    main()
